//! MJCF export of the robot (MuJoCo's XML), so that MuJoCo simulates the very chain, inertias,
//! limits and soles gaitlab plans for (checked in `python/tests/test_mujoco.py`: MuJoCo's mass
//! matrix and inverse dynamics against gaitlab's to 1e-9 relative).
//!
//! * Bodies nest along the chain from the stance foot (link 0) to the swing foot (link 12);
//!   each body's `pos`/`quat` is the fixed part of its modified-DH transform,
//!   `Rot_x(α) · Trans_x(d) · Rot_z(θ_offset) · Trans_z(r)` (as in the URDF export), and its
//!   hinge turns about the body's z axis, so MuJoCo's joint angle is gaitlab's q_j.
//! * `<inertial>`: the link's mass, centre of mass (link frame) and full inertia tensor about
//!   it (`fullinertia`); the geometry adds no mass (`inertiafromgeom="false"`).
//! * `range` is [q_min, q_max] (limited), `actuatorfrcrange` ±tau_max; no armature, no
//!   damping (a controller sets damping as it needs).
//! * Sites `sole0` (R0 on link 0) and `sole13` (R13 on link 12); each foot has its sole box
//!   (width × length × plate thickness, the plate above the sole plane), the only geometry that
//!   collides, with the floor plane only (not with each other: rapier's feet do not either),
//!   friction μ, and the contact softness `solref` / `solimp` of [`MjcfOptions`].
//! * `fixed_base`: link 0 welded to the world with R0 as the world frame and gravity
//!   (−g, 0, 0) — gaitlab's own frame, for dynamics checks — and no floor. Otherwise link 0
//!   gets a free joint and its sole lies at the origin of a z-up world (R0's x up → world z,
//!   y right → world −y, z forward → world x), above a floor plane.

use crate::kinematics::dh_transform;
use crate::model::Robot;
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use std::fmt::Write;

/// What the MJCF holds beside the robot.
#[derive(Debug, Clone, PartialEq)]
pub struct MjcfOptions {
    /// Stance foot welded to the world in gaitlab's frame (no floor), or free above a floor.
    pub fixed_base: bool,
    /// Ground friction coefficient μ (sliding; MuJoCo's `friction` first component).
    pub friction: f64,
    /// MuJoCo's time step (s).
    pub timestep: f64,
    /// Contact `solref` (time constant (s), damping ratio) of the soles: MuJoCo's soft contact;
    /// the time constant must be at least twice the time step. Default (0.5 ms, ζ = 2),
    /// measured on the nominal gait, ten half steps at 0.05 ms (`gaitlab.mujoco.replay` with
    /// `contact={"solref": …}`, MuJoCo's default `solimp` then), against the impact map / the
    /// plan: impact jump 4.1 %, impulse 4.3 %, plan CoP 1.21 mm, plan normal force 1.43 % of the
    /// weight RMS; at (2 ms, ζ = 1): 16 %, 20 %, 1.59 mm, 1.50 %; (1 ms, ζ = 1): 9.9 %, 15.7 %,
    /// 1.54 mm, 1.55 %; (1 ms, ζ = 2): 5.6 %, 11.6 %, 1.79 mm, 1.21 %; stiffer or more damped,
    /// the CoP drifts (2 ms, ζ = 3: 5.2 mm).
    pub solref: (f64, f64),
    /// Contact `solimp` (d0, dmax, width (m)) of the soles: the impedance d rises from d0 at
    /// zero penetration to dmax at `width` (MuJoCo's midpoint 0.5 and power 2). Default
    /// (0.85, 0.95, 1 mm); MuJoCo's own (0.9, 0.95, 1 mm) holds a sole at rest only ~1 µm deep,
    /// and a stance foot at the end of the chain (the left one: the free joint is the right
    /// foot's) rises between steps by the joint integration's second-order term, which the
    /// contact takes back with the sole resting ~0.8 µm shallower: its corners then drop in and
    /// out (1.9 % of the weight RMS against the plan over the left stances, 0.6 % over the
    /// right; README, Python). With d0 = 0.85 the resting depth is 1.7× larger and, on the
    /// nominal gait's ten half steps at 0.05 ms: impact jump 4.0 %, impulse 4.3 %, plan CoP
    /// 1.00 mm, plan normal force 0.61 % of the weight RMS (d0 = 0.87: 4.1 %, 4.3 %, 1.00 mm,
    /// 0.62 %; d0 = 0.8: 4.6 %, 10.6 %, 1.50 mm, 0.65 %).
    pub solimp: (f64, f64, f64),
}

impl Default for MjcfOptions {
    fn default() -> Self {
        MjcfOptions {
            fixed_base: false,
            friction: 0.7,
            timestep: 5e-5,
            solref: (0.0005, 2.0),
            solimp: (0.85, 0.95, 0.001),
        }
    }
}

impl MjcfOptions {
    /// Checks the values (a message naming the field).
    pub fn validate(&self) -> Result<(), String> {
        if !(self.friction.is_finite() && (0.0..=10.0).contains(&self.friction)) {
            return Err(format!(
                "friction: must be in [0, 10], got {}",
                self.friction
            ));
        }
        if !(self.timestep.is_finite() && self.timestep >= 1e-6 && self.timestep <= 0.05) {
            return Err(format!(
                "timestep: must be in [1e-6, 0.05] s, got {}",
                self.timestep
            ));
        }
        let (tc, z) = self.solref;
        if !(tc.is_finite() && z.is_finite() && tc > 0.0 && z > 0.0) {
            return Err(format!("solref: both must be > 0, got ({tc}, {z})"));
        }
        let (d0, dmax, width) = self.solimp;
        let unit = |d: f64| d.is_finite() && d > 0.0 && d < 1.0;
        if !(unit(d0) && unit(dmax) && width.is_finite() && width > 0.0) {
            return Err(format!(
                "solimp: d0 and dmax must be in (0, 1) and the width > 0, got ({d0}, {dmax}, {width})"
            ));
        }
        Ok(())
    }
}

/// The rotation taking R0 components to the z-up world's (columns: images of x0, y0, z0).
pub fn world_rotation() -> Matrix3<f64> {
    Matrix3::from_columns(&[Vector3::z(), -Vector3::y(), Vector3::x()])
}

/// The robot as an MJCF document (see the module documentation).
pub fn to_mjcf(robot: &Robot, o: &MjcfOptions) -> String {
    let mut s = String::new();
    let g = robot.gravity;
    let _ = writeln!(
        s,
        "<!-- gaitlab MJCF export: the modified-DH chain of Table 1 from the stance foot (link 0, frame R0)\n     to the swing foot; joint angles are gaitlab's q. {} -->",
        if o.fixed_base {
            "Stance foot welded to the world, world = R0 (x0 up), gravity along -x0."
        } else {
            "Free stance foot; world z up, x forward (R0: x0 -> z, y0 -> -y, z0 -> x)."
        }
    );
    let _ = writeln!(s, r#"<mujoco model="{}">"#, esc(&robot.name));
    let _ = writeln!(
        s,
        r#"  <compiler angle="radian" autolimits="true" inertiafromgeom="false" boundmass="0" boundinertia="0"/>"#
    );
    let gravity = if o.fixed_base {
        format!("{} 0 0", num(-g))
    } else {
        format!("0 0 {}", num(-g))
    };
    let _ = writeln!(
        s,
        r#"  <option timestep="{}" gravity="{gravity}" integrator="Euler" cone="elliptic"/>"#,
        num(o.timestep)
    );
    let _ = writeln!(s, "  <default>");
    let _ = writeln!(
        s,
        r#"    <geom contype="0" conaffinity="0" condim="3" friction="{} 0.005 0.0001" solref="{} {}" solimp="{} {} {}"/>"#,
        num(o.friction),
        num(o.solref.0),
        num(o.solref.1),
        num(o.solimp.0),
        num(o.solimp.1),
        num(o.solimp.2)
    );
    let _ = writeln!(s, "  </default>");
    let _ = writeln!(s, "  <worldbody>");
    if !o.fixed_base {
        let _ = writeln!(
            s,
            r#"    <geom name="floor" type="plane" size="0 0 1" contype="1" conaffinity="2"/>"#
        );
    }
    let nl = robot.links.len();
    let mut indent = String::from("    ");
    for (k, l) in robot.links.iter().enumerate() {
        if k == 0 {
            let rot = if o.fixed_base {
                Matrix3::identity()
            } else {
                world_rotation()
            };
            let _ = writeln!(
                s,
                r#"{indent}<body name="{}" pos="0 0 0" quat="{}">"#,
                esc(&l.name),
                quat(&rot)
            );
        } else {
            let jt = &robot.joints[k - 1];
            let f = dh_transform(&jt.dh, 0.0);
            let _ = writeln!(
                s,
                r#"{indent}<body name="{}" pos="{}" quat="{}">"#,
                esc(&l.name),
                vec3(&f.pos),
                quat(&f.rot)
            );
        }
        indent.push_str("  ");
        if k == 0 && !o.fixed_base {
            let _ = writeln!(s, r#"{indent}<freejoint name="root"/>"#);
        }
        if k > 0 {
            let jt = &robot.joints[k - 1];
            let lim = &jt.limits;
            let _ = writeln!(
                s,
                r#"{indent}<joint name="{}" type="hinge" axis="0 0 1" range="{} {}" actuatorfrcrange="{} {}"/>"#,
                esc(&jt.name),
                num(lim.q_min),
                num(lim.q_max),
                num(-lim.tau_max),
                num(lim.tau_max)
            );
        }
        let i = &l.inertia;
        let off = |a: usize, b: usize| 0.5 * (i[(a, b)] + i[(b, a)]);
        let _ = writeln!(
            s,
            r#"{indent}<inertial pos="{}" mass="{}" fullinertia="{} {} {} {} {} {}"/>"#,
            vec3(&l.com),
            num(l.mass),
            num(i[(0, 0)]),
            num(i[(1, 1)]),
            num(i[(2, 2)]),
            num(off(0, 1)),
            num(off(0, 2)),
            num(off(1, 2))
        );
        if k == 0 {
            let _ = writeln!(s, r#"{indent}<site name="sole0" pos="0 0 0"/>"#);
            foot(
                &mut s,
                &indent,
                robot,
                "sole0_box",
                &Matrix3::identity(),
                &Vector3::zeros(),
                1.0,
            );
        } else if k == nl - 1 {
            let f13 = dh_transform(&robot.frame13, 0.0);
            let _ = writeln!(
                s,
                r#"{indent}<site name="sole13" pos="{}" quat="{}"/>"#,
                vec3(&f13.pos),
                quat(&f13.rot)
            );
            foot(
                &mut s,
                &indent,
                robot,
                "sole13_box",
                &f13.rot,
                &f13.pos,
                -1.0,
            );
        }
    }
    for _ in 0..nl {
        indent.truncate(indent.len() - 2);
        let _ = writeln!(s, "{indent}</body>");
    }
    let _ = writeln!(s, "  </worldbody>");
    let _ = writeln!(s, "</mujoco>");
    s
}

/// The sole box of a foot: the sole rectangle (width along y, length along z of the sole
/// frame) times the plate thickness along x, on the `side` (±1) of the sole plane; `rot`,
/// `pos` place the sole frame in the link frame. MuJoCo's box sizes are half sizes.
fn foot(
    s: &mut String,
    indent: &str,
    robot: &Robot,
    name: &str,
    rot: &Matrix3<f64>,
    pos: &Vector3<f64>,
    side: f64,
) {
    let ft = &robot.foot;
    let centre = pos + rot * Vector3::new(side * 0.5 * ft.thickness, ft.center[0], ft.center[1]);
    let _ = writeln!(
        s,
        r#"{indent}<geom name="{name}" type="box" size="{} {} {}" pos="{}" quat="{}" contype="2" conaffinity="1"/>"#,
        num(0.5 * ft.thickness),
        num(0.5 * ft.width),
        num(0.5 * ft.length),
        vec3(&centre),
        quat(rot)
    );
}

/// MuJoCo's quaternion (w x y z) of a rotation matrix.
fn quat(r: &Matrix3<f64>) -> String {
    let q = UnitQuaternion::from_matrix(r);
    let q = q.quaternion();
    format!("{} {} {} {}", num(q.w), num(q.i), num(q.j), num(q.k))
}

fn num(x: f64) -> String {
    let x = if x == 0.0 { 0.0 } else { x };
    format!("{x:?}")
}

fn vec3(v: &Vector3<f64>) -> String {
    format!("{} {} {}", num(v.x), num(v.y), num(v.z))
}

fn esc(name: &str) -> String {
    name.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_quaternions_rebuild_every_dh_rotation() {
        let robot = Robot::spejbl();
        for j in 0..=crate::model::NJ {
            let f = dh_transform(robot.dh(j), 0.0);
            let q = UnitQuaternion::from_matrix(&f.rot);
            let back = q.to_rotation_matrix().into_inner();
            assert!((back - f.rot).abs().max() < 1e-14, "row {j}");
        }
        assert!((world_rotation().determinant() - 1.0).abs() < 1e-15);
    }
}

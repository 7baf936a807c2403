//! URDF export of the robot (paper Table 1 geometry, Table 2 masses), so that any rigid-body
//! library can load gaitlab's model and reproduce its torques (checked independently in
//! `tests/urdf.rs`, and by hand against Pinocchio with `tests/pinocchio_check.py`).

use crate::kinematics::dh_transform;
use crate::model::{Dh, Robot, NJ};
use nalgebra::{Matrix3, Vector3};
use std::fmt::Write;

/// The robot as a URDF document.
///
/// * The root link is the stance foot (link 0); its frame is R0 (x0 up, z0 forward).
/// * Joints 1..12 are one revolute joint per row of Table 1, in chain order, parent link j−1,
///   child link j, axis z of frame j. Each joint's `<origin>` is the fixed part of the modified
///   DH transform, `Rot_x(α) · Trans_x(d) · Rot_z(θ_offset) · Trans_z(r)` (Trans_z(r) lies along
///   the joint axis, so it commutes with Rot_z(q) and belongs in the origin too): the URDF joint
///   angle is gaitlab's q_j, zero at the DH zero.
/// * Each link's `<inertial>` carries its exact mass, its centre of mass in the link frame and
///   its full inertia tensor about the centre of mass in link-frame axes.
/// * `<limit>` carries q_min, q_max, dq_max and tau_max from the robot file.
/// * A fixed joint carries the swing sole frame R13 (`sole13`, no inertia) on link 12.
/// * Both feet get a box (sole size × plate thickness) as visual and collision geometry.
///
/// Numbers are written with full `f64` precision (shortest round-trip form); `rpy` is the
/// URDF fixed-axis roll–pitch–yaw, R = Rz(yaw) · Ry(pitch) · Rx(roll), extracted robustly at
/// the ±π/2 pitch singularity that SPEJBL's hip rows reach.
pub fn to_urdf(robot: &Robot) -> String {
    let mut s = String::new();
    let _ = writeln!(s, r#"<?xml version="1.0"?>"#);
    let _ = writeln!(
        s,
        "<!-- gaitlab URDF export: modified-DH chain of Table 1 from the stance foot (root, frame R0, x0 up)\n     to the swing foot; gravity in the root frame is ({}, 0, 0) m/s^2. -->",
        num(-robot.gravity)
    );
    let _ = writeln!(s, r#"<robot name="{}">"#, esc(&robot.name));
    let nl = robot.links.len();
    for (k, l) in robot.links.iter().enumerate() {
        let _ = writeln!(s, r#"  <link name="{}">"#, esc(&l.name));
        let _ = writeln!(s, "    <inertial>");
        let _ = writeln!(s, r#"      <origin xyz="{}" rpy="0 0 0"/>"#, vec3(&l.com));
        let _ = writeln!(s, r#"      <mass value="{}"/>"#, num(l.mass));
        let i = &l.inertia;
        // The file guarantees symmetry; average the off-diagonal pairs all the same.
        let off = |a: usize, b: usize| 0.5 * (i[(a, b)] + i[(b, a)]);
        let _ = writeln!(
            s,
            r#"      <inertia ixx="{}" ixy="{}" ixz="{}" iyy="{}" iyz="{}" izz="{}"/>"#,
            num(i[(0, 0)]),
            num(off(0, 1)),
            num(off(0, 2)),
            num(i[(1, 1)]),
            num(off(1, 2)),
            num(i[(2, 2)])
        );
        let _ = writeln!(s, "    </inertial>");
        if k == 0 {
            // Stance sole: R0 on the sole, the plate above it (x0 up).
            foot_geometry(&mut s, robot, &Matrix3::identity(), &Vector3::zeros(), 1.0);
        } else if k == nl - 1 {
            // Swing sole: R13 on the sole, x13 points into the ground, the plate is at x13 < 0.
            let f13 = dh_transform(&robot.frame13, 0.0);
            foot_geometry(&mut s, robot, &f13.rot, &f13.pos, -1.0);
        }
        let _ = writeln!(s, "  </link>");
    }
    for (j, jt) in robot.joints.iter().enumerate() {
        let lim = &jt.limits;
        let _ = writeln!(s, r#"  <joint name="{}" type="revolute">"#, esc(&jt.name));
        let _ = writeln!(s, r#"    <parent link="{}"/>"#, esc(&robot.links[j].name));
        let _ = writeln!(
            s,
            r#"    <child link="{}"/>"#,
            esc(&robot.links[j + 1].name)
        );
        let _ = writeln!(s, "    {}", origin(&jt.dh));
        let _ = writeln!(s, r#"    <axis xyz="0 0 1"/>"#);
        let _ = writeln!(
            s,
            r#"    <limit lower="{}" upper="{}" velocity="{}" effort="{}"/>"#,
            num(lim.q_min),
            num(lim.q_max),
            num(lim.dq_max),
            num(lim.tau_max)
        );
        let _ = writeln!(s, "  </joint>");
    }
    debug_assert_eq!(robot.joints.len(), NJ);
    let _ = writeln!(s, r#"  <link name="sole13"/>"#);
    let _ = writeln!(s, r#"  <joint name="sole13_fixed" type="fixed">"#);
    let _ = writeln!(
        s,
        r#"    <parent link="{}"/>"#,
        esc(&robot.links[nl - 1].name)
    );
    let _ = writeln!(s, r#"    <child link="sole13"/>"#);
    let _ = writeln!(s, "    {}", origin(&robot.frame13));
    let _ = writeln!(s, "  </joint>");
    let _ = writeln!(s, "</robot>");
    s
}

/// `<origin>` of the fixed part of a DH row (the transform at q = 0).
fn origin(dh: &Dh) -> String {
    let f = dh_transform(dh, 0.0);
    format!(
        r#"<origin xyz="{}" rpy="{}"/>"#,
        vec3(&f.pos),
        vec3(&rpy(&f.rot))
    )
}

/// Visual and collision box of a foot: the sole rectangle (width along y, length along z of
/// the sole frame) times the plate thickness along x, on the `side` (±1) of the sole plane.
/// `rot`, `pos` place the sole frame in the link frame.
fn foot_geometry(s: &mut String, robot: &Robot, rot: &Matrix3<f64>, pos: &Vector3<f64>, side: f64) {
    let ft = &robot.foot;
    let centre_sole = Vector3::new(side * 0.5 * ft.thickness, ft.center[0], ft.center[1]);
    let centre = pos + rot * centre_sole;
    let size = format!("{} {} {}", num(ft.thickness), num(ft.width), num(ft.length));
    for tag in ["visual", "collision"] {
        let _ = writeln!(s, "    <{tag}>");
        let _ = writeln!(
            s,
            r#"      <origin xyz="{}" rpy="{}"/>"#,
            vec3(&centre),
            vec3(&rpy(rot))
        );
        let _ = writeln!(s, r#"      <geometry><box size="{size}"/></geometry>"#);
        let _ = writeln!(s, "    </{tag}>");
    }
}

/// URDF roll–pitch–yaw of a rotation, R = Rz(yaw) · Ry(pitch) · Rx(roll). The yaw is taken
/// from the first column; M = Rz(yaw)ᵀ R is then exactly Ry(pitch) · Rx(roll) whatever the
/// yaw's conditioning, and pitch and roll are read from M. This stays exact at the ±π/2 pitch
/// singularity that SPEJBL's hip rows reach (the first column is then ~1e-17 and the yaw is
/// arbitrary, but M absorbs it).
pub(crate) fn rpy(r: &Matrix3<f64>) -> Vector3<f64> {
    let yaw = r[(1, 0)].atan2(r[(0, 0)]);
    let (sy, cy) = yaw.sin_cos();
    let m00 = cy * r[(0, 0)] + sy * r[(1, 0)];
    let m11 = -sy * r[(0, 1)] + cy * r[(1, 1)];
    let m12 = -sy * r[(0, 2)] + cy * r[(1, 2)];
    let pitch = (-r[(2, 0)]).atan2(m00);
    let roll = (-m12).atan2(m11);
    Vector3::new(roll, pitch, yaw)
}

fn num(x: f64) -> String {
    let x = if x == 0.0 { 0.0 } else { x }; // no "-0.0"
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
    use nalgebra::Rotation3;

    fn from_rpy(v: &Vector3<f64>) -> Matrix3<f64> {
        Rotation3::from_euler_angles(v.x, v.y, v.z).into_inner()
    }

    #[test]
    fn rpy_round_trips_including_the_pitch_singularity() {
        let h = std::f64::consts::FRAC_PI_2;
        let cases = [
            (0.3, -0.2, 1.1),
            (0.0, h, 0.0),
            (0.4, h, 0.0),
            (-0.7, -h, 0.0),
            (2.9, 0.1, -3.0),
        ];
        for (a, b, c) in cases {
            let r = from_rpy(&Vector3::new(a, b, c));
            let back = from_rpy(&rpy(&r));
            assert!((r - back).abs().max() < 1e-14, "{a} {b} {c}");
        }
        // Every DH row of SPEJBL.
        let robot = Robot::spejbl();
        for j in 0..=NJ {
            let f = dh_transform(robot.dh(j), 0.0);
            assert!((from_rpy(&rpy(&f.rot)) - f.rot).abs().max() < 1e-14);
        }
    }
}

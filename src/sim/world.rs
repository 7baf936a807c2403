//! The rapier world built from a [`Robot`]: one rigid body per link, a reduced-coordinate
//! multibody rooted at the pelvis (link 6) with the 12 revolute joints where the DH table puts
//! them, a box collider under each foot whose bottom face is the sole plane (R0 for link 0, R13
//! for link 12), and a fixed half-space ground.
//!
//! * Each body's local frame is its link's DH frame translated to the link's centre of mass (same
//!   axes), so every body's centre of mass is at its local origin and the link-frame inertia
//!   tensor is the body's local tensor (rapier stores it as principal moments and a rotation; a
//!   test checks the full tensor survives).
//! * Joint j (1-based) rotates link j about z_j relative to link j−1. For the right leg
//!   (j ≤ 6) the multibody runs the other way (parent link j, child link j−1), so the joint axis
//!   is −z_j there; either way the joint coordinate equals the model's q_j and a positive
//!   generalized force is the model's τ_j.
//! * PD with feed-forward goes through the multibody's implicit joint springs (see
//!   `notes/rapier.md`): damping k_d and a spring k_p with rest angle
//!   `q_d + (k_d q̇_d + τ_ff)/k_p`, i.e. `τ = τ_ff + k_p(q_d − q⁺) + k_d(q̇_d − q̇⁺)` solved by
//!   the multibody LU, never by the contact PGS.
//! * The default multibody damping (0.1 on every angular DoF) is zeroed, bodies never sleep,
//!   restitution is 0 with the `Min` rule, friction uses the Coulomb model, and only feet and
//!   ground collide.

use super::frame::{from_pose, inverse, to_pose, to_vec, translation, Side, WorldFrame};
use super::settings::SimSettings;
use super::SimError;
use crate::kinematics::{dh_transform, forward_kinematics, jacobian_at, Frame};
use crate::model::{Robot, NJ, NL};
use crate::shapes::sole_box;
use nalgebra::{Matrix3, Vector3};
use rapier3d_f64::dynamics::{
    CoefficientCombineRule, FrictionModel, GenericJointBuilder, JointAxesMask, MassProperties,
    Multibody, MultibodyJointHandle, RigidBodyBuilder, RigidBodyHandle, SpringCoefficients,
};
use rapier3d_f64::geometry::{ColliderBuilder, ColliderHandle, Group, InteractionGroups};
use rapier3d_f64::math::Vector;
use rapier3d_f64::pipeline::PhysicsWorld;

/// Index of the right (link 0) and left (link 12) foot in per-foot arrays.
pub const RIGHT: usize = 0;
/// See [`RIGHT`].
pub const LEFT: usize = 1;

/// Index of a side in per-foot arrays.
pub fn foot_index(side: Side) -> usize {
    match side {
        Side::Right => RIGHT,
        Side::Left => LEFT,
    }
}

/// The link that carries a foot.
pub fn foot_link(side: Side) -> usize {
    match side {
        Side::Right => 0,
        Side::Left => NL - 1,
    }
}

/// The simulated robot and its ground.
pub struct SimWorld {
    /// The rapier world (public for diagnostics; the harness only reads it between steps).
    pub world: PhysicsWorld,
    /// Model R0 ↔ world mapping and gravity.
    pub frame: WorldFrame,
    /// Body of each link.
    pub bodies: [RigidBodyHandle; NL],
    /// Multibody joint handle of joint j+1 (index j).
    pub joints: [MultibodyJointHandle; NJ],
    /// Ground collider.
    pub ground: ColliderHandle,
    /// Foot colliders, [`RIGHT`] and [`LEFT`].
    pub feet: [ColliderHandle; 2],
    link_id: [usize; NL],
    assembly: [usize; NJ],
    com: [Vector3<f64>; NL],
    mass: [f64; NL],
    /// Sole frame of each foot in its link frame (identity for link 0, DH row 13 for link 12).
    sole_in_link: [Frame<f64>; 2],
    kp: [f64; NJ],
    kd: [f64; NJ],
    /// Factor on both gains for the coming steps (see [`SimWorld::set_gain_scale`]).
    gain_scale: f64,
    dt: f64,
    substeps: usize,
    robot: Robot,
}

/// Rotation whose x axis is `sign · z` (the local frame of a rapier revolute joint turns about
/// its x axis).
fn x_to_z(sign: f64) -> Matrix3<f64> {
    if sign > 0.0 {
        Matrix3::from_columns(&[Vector3::z(), Vector3::x(), Vector3::y()])
    } else {
        Matrix3::from_columns(&[-Vector3::z(), Vector3::x(), -Vector3::y()])
    }
}

fn frame(rot: Matrix3<f64>, pos: Vector3<f64>) -> Frame<f64> {
    Frame { rot, pos }
}

impl SimWorld {
    /// Builds the world with the robot at q = 0, its pelvis where it is when the right sole
    /// lies on the ground at the world origin. Call [`SimWorld::set_state`] before stepping.
    pub fn new(robot: &Robot, settings: &SimSettings) -> Result<SimWorld, SimError> {
        settings.validate()?;
        check_robot(robot)?;
        let wf = WorldFrame::new(robot.gravity);
        let mut w = PhysicsWorld::new();
        w.gravity = to_vec(&wf.gravity);
        let ip = &mut w.integration_parameters;
        ip.dt = settings.dt;
        ip.num_solver_iterations = settings.solver_iterations;
        ip.friction_model = FrictionModel::Coulomb;
        if let Some((f, z)) = settings.contact_softness {
            let c = SpringCoefficients {
                natural_frequency: f,
                damping_ratio: z,
            };
            ip.contact_softness = c;
            ip.static_contact_softness = c;
        }

        let com: [Vector3<f64>; NL] = std::array::from_fn(|k| robot.links[k].com);
        let mass: [f64; NL] = std::array::from_fn(|k| robot.links[k].mass);
        let f0 = forward_kinematics(robot, &[0.0; NJ]);
        let r0_world = frame(wf.rot, Vector3::zeros());

        // Bodies.
        let mut bodies = Vec::with_capacity(NL);
        for k in 0..NL {
            let l = &robot.links[k];
            let body_world = r0_world.compose(&f0[k]).compose(&translation(&com[k]));
            let rb = RigidBodyBuilder::dynamic()
                .pose(to_pose(&body_world))
                .additional_mass_properties(mass_properties(l.mass, &l.inertia))
                .linear_damping(0.0)
                .angular_damping(0.0)
                .can_sleep(false)
                .build();
            bodies.push(w.bodies.insert(rb));
        }
        let bodies: [RigidBodyHandle; NL] = bodies.try_into().expect("NL bodies");

        // Joints, from the pelvis outward: left leg 7..12, then right leg 6..1.
        let mut joints = [MultibodyJointHandle::invalid(); NJ];
        let order: Vec<usize> = (6..NJ).chain((0..6).rev()).collect();
        for &j in &order {
            let a = dh_transform(robot.dh(j), 0.0); // frame j+1 in frame j at q = 0
            let (parent, child, f1, f2) = if j >= 6 {
                // parent link j, child link j+1 (0-based links).
                let rb = x_to_z(1.0);
                let f1 = translation(&-com[j])
                    .compose(&a)
                    .compose(&frame(rb, Vector3::zeros()));
                let f2 = translation(&-com[j + 1]).compose(&frame(rb, Vector3::zeros()));
                (j, j + 1, f1, f2)
            } else {
                // parent link j+1, child link j.
                let rb = x_to_z(-1.0);
                let f1 = translation(&-com[j + 1]).compose(&frame(rb, Vector3::zeros()));
                let f2 = translation(&-com[j])
                    .compose(&a)
                    .compose(&frame(rb, Vector3::zeros()));
                (j + 1, j, f1, f2)
            };
            let data = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
                .local_frame1(to_pose(&f1))
                .local_frame2(to_pose(&f2))
                .contacts_enabled(false)
                .build();
            joints[j] = w
                .multibody_joints
                .insert(bodies[parent], bodies[child], data, true)
                .ok_or_else(|| SimError::Build(format!("rapier refused joint {}", j + 1)))?;
        }

        // Feet and ground.
        // The boxes are the shared definition (`shapes::sole_box`), so the planner's shape
        // clearance measures the very boxes that collide here.
        let boxes = [sole_box(robot, 0), sole_box(robot, 1)];
        let sole_in_link = [boxes[0].sole_in_link, boxes[1].sole_in_link];
        let feet_groups =
            InteractionGroups::new(Group::GROUP_1, Group::GROUP_2, Default::default());
        let ground_groups =
            InteractionGroups::new(Group::GROUP_2, Group::GROUP_1, Default::default());
        let mut feet = [ColliderHandle::invalid(); 2];
        for (i, &link) in [0usize, NL - 1].iter().enumerate() {
            let b = &boxes[i];
            let pose = translation(&-com[link])
                .compose(&b.sole_in_link)
                .compose(&translation(&b.centre_in_sole));
            let h = b.half_extents;
            let c = ColliderBuilder::cuboid(h.x, h.y, h.z)
                .position(to_pose(&pose))
                .density(0.0)
                .friction(settings.friction)
                .friction_combine_rule(CoefficientCombineRule::Min)
                .restitution(0.0)
                .restitution_combine_rule(CoefficientCombineRule::Min)
                .collision_groups(feet_groups)
                .build();
            feet[i] = w
                .colliders
                .insert_with_parent(c, bodies[link], &mut w.bodies);
        }
        let ground_body = w.bodies.insert(RigidBodyBuilder::fixed().build());
        let up = rapier3d_f64::na::Unit::new_unchecked(to_vec(&wf.up()));
        let g = ColliderBuilder::halfspace(up)
            .friction(settings.friction)
            .friction_combine_rule(CoefficientCombineRule::Min)
            .restitution(0.0)
            .restitution_combine_rule(CoefficientCombineRule::Min)
            .collision_groups(ground_groups)
            .build();
        let ground = w
            .colliders
            .insert_with_parent(g, ground_body, &mut w.bodies);

        for &b in &bodies {
            w.bodies[b].recompute_mass_properties_from_colliders(&w.colliders);
        }

        // Multibody bookkeeping.
        let (mb, _) = w
            .multibody_joints
            .get(joints[0])
            .ok_or_else(|| SimError::Build("multibody missing".into()))?;
        let mut link_id = [0usize; NL];
        for (k, lid) in link_id.iter_mut().enumerate() {
            let id = mb
                .links()
                .position(|l| l.rigid_body_handle() == bodies[k])
                .ok_or_else(|| SimError::Build(format!("link {k} is not in the multibody")))?;
            *lid = id;
        }
        if mb.root().rigid_body_handle() != bodies[6] || mb.num_links() != NL {
            return Err(SimError::Build(
                "the multibody is not rooted at the pelvis".into(),
            ));
        }
        let mut assembly = [0usize; NJ];
        for j in 0..NJ {
            let child = if j >= 6 { j + 1 } else { j };
            assembly[j] = mb.link(link_id[child]).expect("link").assembly_id();
        }

        let mut sim = SimWorld {
            world: w,
            frame: wf,
            bodies,
            joints,
            ground,
            feet,
            link_id,
            assembly,
            com,
            mass,
            sole_in_link,
            kp: settings.kp,
            kd: settings.kd,
            gain_scale: 1.0,
            dt: settings.dt,
            substeps: settings.solver_iterations,
            robot: robot.clone(),
        };
        {
            let mb = sim.multibody_mut();
            mb.damping_mut().fill(0.0);
        }
        Ok(sim)
    }

    /// The multibody (the whole robot).
    pub fn multibody(&self) -> &Multibody {
        self.world
            .multibody_joints
            .get(self.joints[0])
            .expect("the robot's multibody exists")
            .0
    }

    fn multibody_mut(&mut self) -> &mut Multibody {
        self.world
            .multibody_joints
            .get_mut(self.joints[0])
            .expect("the robot's multibody exists")
            .0
    }

    /// Time step (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Number of substeps per step.
    pub fn substeps(&self) -> usize {
        self.substeps
    }

    /// Places the robot: physical joint angles and rates, the stance foot `side` with its sole
    /// frame at `sole_world` (a proper rotation: R0 of link 0, or R13 of link 12) and at rest;
    /// the pelvis velocity follows from the model's kinematics with that foot fixed.
    pub fn set_state(
        &mut self,
        side: Side,
        q: &[f64; NJ],
        dq: &[f64; NJ],
        sole_world: &Frame<f64>,
    ) -> Result<(), SimError> {
        let z = Vector3::zeros();
        self.set_state_moving(side, q, dq, sole_world, (&z, &z))
    }

    /// [`SimWorld::set_state`] with the foot `side` moving: `base` is its sole frame's twist
    /// (velocity of the sole origin, angular velocity) in the sole frame's own axes — for the
    /// right foot, the model's ⁰V₀ and ⁰ω₀ of R0 — so the robot can start in flight (a drop).
    pub fn set_state_moving(
        &mut self,
        side: Side,
        q: &[f64; NJ],
        dq: &[f64; NJ],
        sole_world: &Frame<f64>,
        base: (&Vector3<f64>, &Vector3<f64>),
    ) -> Result<(), SimError> {
        if q.iter().chain(dq.iter()).any(|x| !x.is_finite())
            || base.0.iter().chain(base.1.iter()).any(|x| !x.is_finite())
        {
            return Err(SimError::Reference("non-finite initial state".into()));
        }
        let f = forward_kinematics(&self.robot, q);
        let stance_in_r0 = match side {
            Side::Right => Frame::identity(),
            Side::Left => f[NL],
        };
        let t0 = sole_world.compose(&inverse(&stance_in_r0));
        let pelvis_body = t0.compose(&f[6]).compose(&translation(&self.com[6]));
        // Twist of the pelvis COM with the stance foot fixed, in physical R0 axes.
        let p = f[6].apply(&self.com[6]);
        let dqv = nalgebra::SVector::<f64, NJ>::from_column_slice(dq);
        let mut tw = jacobian_at(&f, 6, &p) * dqv;
        if side == Side::Left {
            tw -= jacobian_at(&f, NJ, &p) * dqv;
        }
        // The base's own motion, carried to the pelvis (in R0 axes, about R0's origin).
        let (v_s, w_s) = (stance_in_r0.rot * base.0, stance_in_r0.rot * base.1);
        let v_origin = v_s - w_s.cross(&stance_in_r0.pos);
        let lin = t0.rot * (tw.fixed_rows::<3>(0) + v_origin + w_s.cross(&p));
        let ang = t0.rot * (tw.fixed_rows::<3>(3) + w_s);

        let root = self.bodies[6];
        self.world.bodies[root].set_position(to_pose(&pelvis_body), true);
        self.world.bodies[root].set_linvel(to_vec(&lin), true);
        self.world.bodies[root].set_angvel(to_vec(&ang), true);
        let (link_id, assembly) = (self.link_id, self.assembly);
        let h = self.joints[0];
        let w = &mut self.world;
        let (mb, _) = w.multibody_joints.get_mut(h).expect("multibody");
        for j in 0..NJ {
            let child = if j >= 6 { j + 1 } else { j };
            let l = mb.link_mut(link_id[child]).expect("link");
            let c = l.joint.coords()[3];
            l.joint.apply_displacement(&[q[j] - c]);
        }
        {
            let mut v = mb.generalized_velocity_mut();
            v.fill(0.0);
            for i in 0..3 {
                v[i] = lin[i];
                v[3 + i] = ang[i];
            }
            for j in 0..NJ {
                v[assembly[j]] = dq[j];
            }
        }
        mb.forward_kinematics(&w.bodies, true);
        mb.update_rigid_bodies(&mut w.bodies, true);
        Ok(())
    }

    /// Scales both PD gains of the following [`SimWorld::set_targets`] calls (and the torque
    /// reconstruction) by `s` (clamped to ≥ 10⁻⁹: the feed-forward is folded into the spring's
    /// rest angle, so the stiffness must stay positive). 1 restores the settings' gains; 0 makes
    /// the joints feed-forward only (used over an impact window, where the model's impact is
    /// passive).
    pub fn set_gain_scale(&mut self, s: f64) {
        self.gain_scale = s.max(1e-9);
    }

    fn kp_eff(&self) -> [f64; NJ] {
        self.kp.map(|k| k * self.gain_scale)
    }

    fn kd_eff(&self) -> [f64; NJ] {
        self.kd.map(|k| k * self.gain_scale)
    }

    /// Sets the implicit PD springs for the coming step (physical joint order) and returns the
    /// rest angles used: `τ = τ_ff + k_p(q_d − q⁺) + k_d(q̇_d − q̇⁺)`.
    pub fn set_targets(
        &mut self,
        q_d: &[f64; NJ],
        dq_d: &[f64; NJ],
        tau_ff: &[f64; NJ],
    ) -> [f64; NJ] {
        let (kp, kd) = (self.kp_eff(), self.kd_eff());
        let (link_id, assembly) = (self.link_id, self.assembly);
        let mb = self.multibody_mut();
        let mut rest = [0.0; NJ];
        for j in 0..NJ {
            rest[j] = q_d[j] + (kd[j] * dq_d[j] + tau_ff[j]) / kp[j];
            mb.damping_mut()[assembly[j]] = kd[j];
            let child = if j >= 6 { j + 1 } else { j };
            mb.link_mut(link_id[child])
                .expect("link")
                .joint
                .set_spring(3, kp[j], rest[j]);
        }
        rest
    }

    /// The joint torque the implicit spring applied over the last step, reconstructed from the
    /// spring law at the substeps' end states, assuming the state varies linearly over the step:
    /// `τ = k_p(rest − q̃) − k_d q̇̃` with `x̃ = x⁻ + (n+1)/(2n)·(x⁺ − x⁻)` for n substeps (exact for
    /// one substep).
    pub fn applied_torque(
        &self,
        rest: &[f64; NJ],
        q_prev: &[f64; NJ],
        dq_prev: &[f64; NJ],
        q: &[f64; NJ],
        dq: &[f64; NJ],
    ) -> [f64; NJ] {
        let n = self.substeps as f64;
        let c = (n + 1.0) / (2.0 * n);
        let (kp, kd) = (self.kp_eff(), self.kd_eff());
        std::array::from_fn(|j| {
            let qt = q_prev[j] + c * (q[j] - q_prev[j]);
            let dqt = dq_prev[j] + c * (dq[j] - dq_prev[j]);
            kp[j] * (rest[j] - qt) - kd[j] * dqt
        })
    }

    /// Sets the time step of the following steps (s). rapier derives everything per step from
    /// `integration_parameters.dt` — the contact springs' ERP/CFM from their natural frequency
    /// and damping ratio, the multibody's implicit joint springs (dt²·k_p, dt·k_d on its mass
    /// matrix) — so changing it here changes them for those steps only; the contact softness
    /// itself (Hz, ζ) is a property of the contact and stays.
    pub fn set_dt(&mut self, dt: f64) {
        self.dt = dt;
        self.world.integration_parameters.dt = dt;
    }

    /// Advances one step.
    pub fn step(&mut self) {
        self.world.step();
    }

    /// Physical joint angles and rates, read from the multibody's coordinates.
    pub fn joint_state(&self) -> ([f64; NJ], [f64; NJ]) {
        let mb = self.multibody();
        let v = mb.generalized_velocity();
        let mut q = [0.0; NJ];
        let mut dq = [0.0; NJ];
        for j in 0..NJ {
            let child = if j >= 6 { j + 1 } else { j };
            q[j] = mb.link(self.link_id[child]).expect("link").joint.coords()[3];
            dq[j] = v[self.assembly[j]];
        }
        (q, dq)
    }

    /// World pose of link k's DH frame.
    pub fn link_frame(&self, k: usize) -> Frame<f64> {
        let b = from_pose(self.world.bodies[self.bodies[k]].position());
        b.compose(&translation(&-self.com[k]))
    }

    /// World pose of a foot's sole frame (R0 of link 0, R13 of link 12).
    pub fn sole_frame(&self, side: Side) -> Frame<f64> {
        self.link_frame(foot_link(side))
            .compose(&self.sole_in_link[foot_index(side)])
    }

    /// Total linear momentum (world, kg·m/s) and centre of mass (world) of the robot, from the
    /// multibody's generalized velocity and body Jacobians (the rigid bodies' own velocities lag
    /// a substep).
    pub fn momentum_and_com(&self) -> (Vector3<f64>, Vector3<f64>) {
        let mb = self.multibody();
        let v = mb.generalized_velocity();
        let mut p = Vector3::zeros();
        let mut c = Vector3::zeros();
        let mut m = 0.0;
        for k in 0..NL {
            let jac = mb.body_jacobian(self.link_id[k]);
            let mut vk = Vector3::zeros();
            for r in 0..3 {
                let mut s = 0.0;
                for (col, vc) in v.iter().enumerate() {
                    s += jac[(r, col)] * vc;
                }
                vk[r] = s;
            }
            p += vk * self.mass[k];
            let pos = self.world.bodies[self.bodies[k]].position().translation;
            c += super::frame::from_vec(pos) * self.mass[k];
            m += self.mass[k];
        }
        (p, c / m)
    }

    /// World velocity of a link's centre of mass and its angular velocity.
    pub fn link_twist(&self, k: usize) -> (Vector3<f64>, Vector3<f64>) {
        let mb = self.multibody();
        let v = mb.generalized_velocity();
        let jac = mb.body_jacobian(self.link_id[k]);
        let mut out = [0.0; 6];
        for (r, o) in out.iter_mut().enumerate() {
            for (col, vc) in v.iter().enumerate() {
                *o += jac[(r, col)] * vc;
            }
        }
        (
            Vector3::new(out[0], out[1], out[2]),
            Vector3::new(out[3], out[4], out[5]),
        )
    }

    /// The robot this world was built from.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }
}

/// Mass properties with the centre of mass at the body origin and the full inertia tensor
/// (link-frame axes) as principal moments and axes. The principal axes are computed here with
/// nalgebra: rapier's `MassProperties::with_inertia_matrix` (glamx eigen-solver) returned a
/// wrong principal frame for tensors with repeated moments, e.g. diag(3.4, 2.7, 2.7)·10⁻⁵.
fn mass_properties(mass: f64, inertia: &Matrix3<f64>) -> MassProperties {
    let e = nalgebra::SymmetricEigen::new(*inertia);
    let mut v = e.eigenvectors;
    if v.determinant() < 0.0 {
        v.column_mut(2).neg_mut();
    }
    let rot = to_pose(&frame(v, Vector3::zeros())).rotation;
    let d = e.eigenvalues;
    MassProperties::with_principal_inertia_frame(
        Vector::ZERO,
        mass,
        Vector::new(d[0], d[1], d[2]),
        rot,
    )
}

/// Checks the robot can be simulated (positive masses and sizes, finite values).
fn check_robot(robot: &Robot) -> Result<(), SimError> {
    let bad = |what: String| Err(SimError::Build(what));
    if robot.links.len() != NL || robot.joints.len() != NJ {
        return bad("the robot must have 13 links and 12 joints".into());
    }
    for (k, l) in robot.links.iter().enumerate() {
        if !(l.mass.is_finite() && l.mass > 0.0) {
            return bad(format!("link {k} has mass {}", l.mass));
        }
        if l.inertia.iter().any(|x| !x.is_finite()) || l.com.iter().any(|x| !x.is_finite()) {
            return bad(format!("link {k} has a non-finite inertia or COM"));
        }
    }
    let f = &robot.foot;
    for (n, v) in [
        ("width", f.width),
        ("length", f.length),
        ("thickness", f.thickness),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return bad(format!("foot {n} is {v}"));
        }
    }
    if !(robot.gravity.is_finite() && robot.gravity > 0.0) {
        return bad(format!("gravity is {}", robot.gravity));
    }
    Ok(())
}

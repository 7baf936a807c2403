//! The human-readable summary printed by `gaitlab model`.

use crate::kinematics::{center_of_mass, forward_kinematics};
use crate::model::{Robot, NJ};
use std::fmt::Write;

impl Robot {
    /// Total mass, link table, joint table with limits, foot and gravity.
    pub fn summary(&self) -> String {
        let mut s = String::new();
        let c = center_of_mass(self, &[0.0; NJ]);
        let _ = writeln!(
            s,
            "robot {}: {} links, {} joints, total mass {:.4} kg, weight {:.3} N",
            self.name,
            self.links.len(),
            NJ,
            self.total_mass(),
            self.weight()
        );
        let _ = writeln!(
            s,
            "gravity {:.4} m/s² along −x0; centre of mass at q = 0: ({:.4}, {:.4}, {:.4}) m in R0",
            self.gravity, c.x, c.y, c.z
        );
        let _ = writeln!(
            s,
            "foot sole {:.3} × {:.3} m (l_p × L_p), centre (y, z) = ({:.3}, {:.3}) m in R0/R13",
            self.foot.width, self.foot.length, self.foot.center[0], self.foot.center[1]
        );
        let _ = writeln!(
            s,
            "\nlinks (centre of mass in the link frame, principal moments about it)"
        );
        let _ = writeln!(
            s,
            "{:>3} {:<22} {:>8} {:>26} {:>30}",
            "k", "name", "mass kg", "com (m)", "principal inertia (kg·m²)"
        );
        for (k, l) in self.links.iter().enumerate() {
            let mut ev: Vec<f64> = nalgebra::SymmetricEigen::new(l.inertia)
                .eigenvalues
                .iter()
                .cloned()
                .collect();
            ev.sort_by(|a, b| a.total_cmp(b));
            let _ = writeln!(
                s,
                "{k:>3} {:<22} {:>8.4} ({:>7.4}, {:>7.4}, {:>7.4}) ({:.3e}, {:.3e}, {:.3e})",
                l.name, l.mass, l.com.x, l.com.y, l.com.z, ev[0], ev[1], ev[2]
            );
        }
        let _ = writeln!(s, "\njoints (Table 1, modified DH) and limits");
        let _ = writeln!(
            s,
            "{:>3} {:<18} {:>8} {:>8} {:>7} {:>7} {:>16} {:>9} {:>8}",
            "j", "name", "α", "θ off", "r", "d", "q range (rad)", "q̇max", "Γmax"
        );
        for (j, jt) in self.joints.iter().enumerate() {
            let (dh, l) = (&jt.dh, &jt.limits);
            let _ = writeln!(
                s,
                "{:>3} {:<18} {:>8.4} {:>8.4} {:>7.4} {:>7.4} [{:>6.3}, {:>6.3}] {:>9.2} {:>8.2}",
                j + 1,
                jt.name,
                dh.alpha(),
                dh.theta_offset,
                dh.r,
                dh.d,
                l.q_min,
                l.q_max,
                l.dq_max,
                l.tau_max
            );
        }
        let f = &self.frame13;
        let _ = writeln!(
            s,
            "{:>3} {:<18} {:>8.4} {:>8.4} {:>7.4} {:>7.4}",
            13,
            "swing sole (fixed)",
            f.alpha(),
            f.theta_offset,
            f.r,
            f.d
        );
        let fk = forward_kinematics(self, &[0.0; NJ]);
        let _ = writeln!(
            s,
            "\nat q = 0 the swing sole R13 is at ({:.4}, {:.4}, {:.4}) m in R0",
            fk[13].pos.x, fk[13].pos.y, fk[13].pos.z
        );
        let _ = writeln!(
            s,
            "leg exchange E signs (joint 1..12): {:?}",
            self.exchange_signs.map(|v| v as i32)
        );
        s
    }
}

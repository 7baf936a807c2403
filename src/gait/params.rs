//! The 43 optimisation parameters of §4.2 and the parameter file.
//!
//! Order: q_int1 (12), q_int2 (12), q̇⁻ (12), then the seven double-support parameters
//! y_lf, z_lf, φ_lf, x_h, y_h, z_h, θ_h. The parameter file is TOML with those names as keys:
//! `q_int1 = [12 numbers]`, `q_int2 = [...]`, `dq_minus = [...]`, and one number for each of
//! the seven posture parameters. T_s is not a parameter (it is an input of the planner).

use crate::kinematics::ik::Posture;
use crate::model::NJ;
use crate::scalar::Real;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Number of parameters.
pub const NP: usize = 43;
pub const Q_INT1: usize = 0;
pub const Q_INT2: usize = 12;
pub const DQ_MINUS: usize = 24;
pub const POSTURE: usize = 36;
pub const POSTURE_NAMES: [&str; 7] = ["y_lf", "z_lf", "phi_lf", "x_h", "y_h", "z_h", "theta_h"];

/// The name of parameter k (e.g. `q_int1[3]`, 1-based joint numbers, or `z_lf`).
pub fn name(k: usize) -> String {
    match k {
        0..=11 => format!("q_int1[{}]", k + 1),
        12..=23 => format!("q_int2[{}]", k - 11),
        24..=35 => format!("dq_minus[{}]", k - 23),
        _ => POSTURE_NAMES[k - POSTURE].to_string(),
    }
}

/// Splits a parameter vector into its parts.
pub fn posture<T: Real>(p: &[T; NP]) -> Posture<T> {
    let s = &p[POSTURE..];
    Posture {
        y_lf: s[0],
        z_lf: s[1],
        phi_lf: s[2],
        x_h: s[3],
        y_h: s[4],
        z_h: s[5],
        theta_h: s[6],
    }
}

pub fn joint_block<T: Real>(p: &[T; NP], start: usize) -> [T; NJ] {
    std::array::from_fn(|i| p[start + i])
}

/// The parameter file (TOML). Unknown keys are rejected.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ParamFile {
    pub q_int1: [f64; NJ],
    pub q_int2: [f64; NJ],
    pub dq_minus: [f64; NJ],
    pub y_lf: f64,
    pub z_lf: f64,
    pub phi_lf: f64,
    pub x_h: f64,
    pub y_h: f64,
    pub z_h: f64,
    pub theta_h: f64,
}

#[derive(Debug, thiserror::Error)]
pub enum ParamError {
    #[error("{file}: cannot read")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}: malformed parameter file: {message}")]
    Parse { file: String, message: String },
    #[error("{file}: {field}: must be a finite number, got {value}")]
    NotFinite {
        file: String,
        field: String,
        value: f64,
    },
}

impl ParamFile {
    pub fn from_vector(p: &[f64; NP]) -> Self {
        ParamFile {
            q_int1: joint_block(p, Q_INT1),
            q_int2: joint_block(p, Q_INT2),
            dq_minus: joint_block(p, DQ_MINUS),
            y_lf: p[POSTURE],
            z_lf: p[POSTURE + 1],
            phi_lf: p[POSTURE + 2],
            x_h: p[POSTURE + 3],
            y_h: p[POSTURE + 4],
            z_h: p[POSTURE + 5],
            theta_h: p[POSTURE + 6],
        }
    }

    pub fn to_vector(&self) -> [f64; NP] {
        let mut p = [0.0; NP];
        p[Q_INT1..Q_INT1 + NJ].copy_from_slice(&self.q_int1);
        p[Q_INT2..Q_INT2 + NJ].copy_from_slice(&self.q_int2);
        p[DQ_MINUS..DQ_MINUS + NJ].copy_from_slice(&self.dq_minus);
        p[POSTURE..].copy_from_slice(&[
            self.y_lf,
            self.z_lf,
            self.phi_lf,
            self.x_h,
            self.y_h,
            self.z_h,
            self.theta_h,
        ]);
        p
    }

    pub fn parse(text: &str, file: &str) -> Result<[f64; NP], ParamError> {
        let pf: ParamFile = toml::from_str(text).map_err(|e| ParamError::Parse {
            file: file.to_string(),
            message: e.to_string().trim_end().replace('\n', "\n  "),
        })?;
        let p = pf.to_vector();
        for (k, v) in p.iter().enumerate() {
            if !v.is_finite() {
                return Err(ParamError::NotFinite {
                    file: file.to_string(),
                    field: name(k),
                    value: *v,
                });
            }
        }
        Ok(p)
    }

    pub fn load(path: &Path) -> Result<[f64; NP], ParamError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ParamError::Io {
            file: file.clone(),
            source,
        })?;
        Self::parse(&text, &file)
    }

    pub fn to_toml(&self) -> String {
        let mut s = String::from(
            "# gaitlab gait parameters (paper §4.2): intermediate configurations q_int1, q_int2 (rad),\n\
             # pre-impact joint rates dq_minus (rad/s), and the double-support posture: left foot\n\
             # position y_lf, z_lf (m) and yaw phi_lf (rad) in R0, middle of the hips x_h, y_h, z_h (m)\n\
             # and pelvis pitch theta_h (rad). Joint order: 1 right ankle roll … 12 left ankle roll.\n",
        );
        s.push_str(&toml::to_string(self).expect("parameters serialise"));
        s
    }
}

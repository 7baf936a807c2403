//! The 43 optimisation parameters of §4.2 and the parameter file.
//!
//! Order: q_int1 (12), q_int2 (12), q̇⁻ (12), then the seven double-support parameters
//! y_lf, z_lf, φ_lf, x_h, y_h, z_h, θ_h. The parameter file is TOML with those names as keys:
//! `q_int1 = [12 numbers]`, `q_int2 = [...]`, `dq_minus = [...]`, and one number for each of
//! the seven posture parameters. T_s is not a parameter (it is an input of the planner).
//! Reading checks the array lengths and that every value lies within its stated [`bound`].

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

/// The parameter file as read: arrays of any length, checked by [`ParamFile::parse`].
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ParamFileIn {
    q_int1: Vec<f64>,
    q_int2: Vec<f64>,
    dq_minus: Vec<f64>,
    y_lf: f64,
    z_lf: f64,
    phi_lf: f64,
    x_h: f64,
    y_h: f64,
    z_h: f64,
    theta_h: f64,
}

/// Largest |joint angle| of an intermediate configuration (rad): one turn.
pub const MAX_ANGLE: f64 = std::f64::consts::TAU;
/// Largest |pre-impact joint rate| (rad/s): 15 turns a second, far above any servo.
pub const MAX_RATE: f64 = 100.0;
/// Largest |foot or hip coordinate| of the double-support posture (m).
pub const MAX_LENGTH: f64 = 10.0;
/// Largest |yaw of the left foot| and |pitch of the pelvis| (rad): half a turn.
pub const MAX_POSTURE_ANGLE: f64 = std::f64::consts::PI;

/// The bound on |parameter k| (see the constants): a value beyond it is not a gait.
pub fn bound(k: usize) -> (f64, &'static str) {
    match k {
        0..=23 => (MAX_ANGLE, "rad"),
        24..=35 => (MAX_RATE, "rad/s"),
        _ => match POSTURE_NAMES[k - POSTURE] {
            "phi_lf" | "theta_h" => (MAX_POSTURE_ANGLE, "rad"),
            _ => (MAX_LENGTH, "m"),
        },
    }
}

/// Checks that every parameter is finite and within its [`bound`]; errors name `file` and the
/// parameter.
pub fn check(p: &[f64; NP], file: &str) -> Result<(), ParamError> {
    for (k, v) in p.iter().enumerate() {
        let (b, unit) = bound(k);
        if !v.is_finite() {
            return Err(ParamError::NotFinite {
                file: file.to_string(),
                field: name(k),
                value: *v,
            });
        }
        if v.abs() > b {
            return Err(ParamError::OutOfRange {
                file: file.to_string(),
                field: name(k),
                value: *v,
                bound: b,
                unit,
            });
        }
    }
    Ok(())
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
    #[error("{file}: {field}: {} is out of range (|value| ≤ {bound:.4} {unit})", crate::scalar::show(*value))]
    OutOfRange {
        file: String,
        field: String,
        value: f64,
        bound: f64,
        unit: &'static str,
    },
    #[error("{file}: {field}: expected {expected} values (joints 1..12), found {found}")]
    Length {
        file: String,
        field: String,
        expected: usize,
        found: usize,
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
        let pf: ParamFileIn = toml::from_str(text).map_err(|e| ParamError::Parse {
            file: file.to_string(),
            message: e.to_string().trim_end().replace('\n', "\n  "),
        })?;
        let block = |field: &str, v: &[f64]| -> Result<[f64; NJ], ParamError> {
            v.try_into().map_err(|_| ParamError::Length {
                file: file.to_string(),
                field: field.to_string(),
                expected: NJ,
                found: v.len(),
            })
        };
        let p = ParamFile {
            q_int1: block("q_int1", &pf.q_int1)?,
            q_int2: block("q_int2", &pf.q_int2)?,
            dq_minus: block("dq_minus", &pf.dq_minus)?,
            y_lf: pf.y_lf,
            z_lf: pf.z_lf,
            phi_lf: pf.phi_lf,
            x_h: pf.x_h,
            y_h: pf.y_h,
            z_h: pf.z_h,
            theta_h: pf.theta_h,
        }
        .to_vector();
        check(&p, file)?;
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

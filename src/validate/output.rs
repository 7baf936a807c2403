//! Writing a validated replay: the per-step time series (CSV) and the summary (JSON). Files are written
//! atomically (`<file>.tmp`, then renamed). Numbers use Rust's shortest round-trip formatting,
//! so identical runs give identical files; a value that does not exist (a CoP without load, a
//! prediction at the end of a half step) is an empty CSV cell or a JSON `null`.
//!
//! CSV columns, all in the model convention of the row's half step (joint labelling E·q and
//! the mirrored frame during a left-foot stance):
//! `time, half_step, t_half, stance (R/L), holding, passive, included, q1..q12, dq1..dq12,
//! tau1..tau12` (applied), `tau_ff1..12, q_ref1..12`, then for the stance and the swing foot
//! `fx, fy, fz, mx, my, mz, cop_y, cop_z` (ground on foot, in the foot's own model-convention
//! sole frame — x up — about its sole origin; for the stance foot that is R0), then the model on
//! the simulated motion `pred_fx..pred_mz, pred_cop_y, pred_cop_z, pred_tau1..12` next to the
//! mean measured stance wrench `meas_fx..meas_mz` it is compared with, and the plan
//! `plan_fx..plan_mz, plan_cop_y, plan_cop_z`, and `stance_slip_mm, stance_tilt_deg`.

use super::Validation;
use crate::dynamics::Wrench;
use crate::io::{write_atomic, WriteError};
use crate::model::NJ;
use crate::sim::Side;
use std::fmt::Write as _;
use std::path::Path;

fn push_opt(s: &mut String, v: Option<f64>) {
    s.push(',');
    if let Some(x) = v.filter(|x| x.is_finite()) {
        let _ = write!(s, "{x}");
    }
}

fn push_wrench(s: &mut String, w: Option<&Wrench<f64>>) {
    for i in 0..6 {
        push_opt(s, w.map(|w| w.to_array()[i]));
    }
}

fn push_cop(s: &mut String, c: Option<(f64, f64)>) {
    push_opt(s, c.map(|c| c.0));
    push_opt(s, c.map(|c| c.1));
}

fn cop_of(w: &Wrench<f64>, min_normal: f64) -> Option<(f64, f64)> {
    (w.force.x > min_normal).then(|| w.cop())
}

impl Validation {
    /// The CSV header (see the module doc).
    pub fn csv_header() -> String {
        let mut h = String::from("time,half_step,t_half,stance,holding,passive,included");
        for name in ["q", "dq", "tau", "tau_ff", "q_ref"] {
            for j in 1..=NJ {
                let _ = write!(h, ",{name}{j}");
            }
        }
        for foot in ["stance", "swing"] {
            for c in ["fx", "fy", "fz", "mx", "my", "mz", "cop_y", "cop_z"] {
                let _ = write!(h, ",{foot}_{c}");
            }
        }
        for c in ["fx", "fy", "fz", "mx", "my", "mz", "cop_y", "cop_z"] {
            let _ = write!(h, ",pred_{c}");
        }
        for j in 1..=NJ {
            let _ = write!(h, ",pred_tau{j}");
        }
        for c in ["fx", "fy", "fz", "mx", "my", "mz"] {
            let _ = write!(h, ",meas_{c}");
        }
        for c in ["fx", "fy", "fz", "mx", "my", "mz", "cop_y", "cop_z"] {
            let _ = write!(h, ",plan_{c}");
        }
        h.push_str(",stance_slip_mm,stance_tilt_deg\n");
        h
    }

    /// The time series as CSV text.
    pub fn timeseries_csv(&self) -> String {
        let replay = &self.replay;
        let min_normal = replay.settings.cop_min_normal_frac * replay.weight;
        let mut s = Self::csv_header();
        s.reserve(replay.records.len() * 2048);
        for (r, c) in replay.records.iter().zip(&self.comparison.steps) {
            let v = &c.view;
            let _ = write!(
                s,
                "{},{},{},{},{},{},{}",
                r.t,
                r.half_step,
                r.t_half,
                match r.stance {
                    Side::Right => "R",
                    Side::Left => "L",
                },
                r.holding as u8,
                r.passive as u8,
                c.included as u8
            );
            for a in [&v.q, &v.dq, &v.tau, &v.tau_ff, &v.q_ref] {
                for x in a.iter() {
                    let _ = write!(s, ",{x}");
                }
            }
            for i in 0..2 {
                push_wrench(&mut s, Some(&v.local[i]));
                push_cop(&mut s, v.cop[i]);
            }
            let pred = c.predicted.as_ref();
            push_wrench(&mut s, pred.map(|p| &p.reaction));
            push_cop(&mut s, pred.and_then(|p| cop_of(&p.reaction, min_normal)));
            for j in 0..NJ {
                push_opt(&mut s, pred.map(|p| p.tau[j]));
            }
            push_wrench(&mut s, c.measured.as_ref().map(|m| &m.stance));
            push_wrench(&mut s, Some(&c.plan));
            push_cop(&mut s, cop_of(&c.plan, min_normal));
            let _ = writeln!(s, ",{},{}", r.stance_slip * 1e3, r.stance_tilt.to_degrees());
        }
        s
    }

    /// Writes the time series (atomically).
    pub fn write_timeseries_csv(&self, path: &Path) -> Result<(), WriteError> {
        write_atomic(path, self.timeseries_csv().as_bytes())
    }

    /// The summary as JSON: `half_steps_completed`, `fell`, `fall_reason`, `metrics`
    /// (name → value or null), the settings that matter and the touchdowns.
    pub fn summary_json(&self) -> serde_json::Value {
        let mut metrics = serde_json::Map::new();
        for (k, v) in self.comparison.metrics.pairs() {
            metrics.insert(k, v.map_or(serde_json::Value::Null, |x| x.into()));
        }
        let r = &self.replay;
        let s = &r.settings;
        serde_json::json!({
            "half_steps_completed": r.half_steps_completed,
            "fell": r.fell,
            "fall_reason": r.fall_reason,
            "metrics": metrics,
            "steps": r.records.len(),
            "ts": r.ts,
            "weight_n": r.weight,
            "settings": {
                "dt": s.dt,
                "solver_iterations": s.solver_iterations,
                "friction": s.friction,
                "kp": s.kp.to_vec(),
                "kd": s.kd.to_vec(),
                "half_steps": s.half_steps,
                "first_stance": s.first_stance,
            },
            "touchdowns": r.touchdowns,
            "link_contact_first": self.link_contacts.first.as_ref().map(|(t, a, b)| {
                serde_json::json!({ "t": t, "links": [a, b] })
            }),
        })
    }

    /// The summary as text: outcome and every metric.
    pub fn summary_text(&self) -> String {
        let r = &self.replay;
        let mut s = format!(
            "half steps completed: {} of {}{}\n",
            r.half_steps_completed,
            r.settings.half_steps,
            if r.fell {
                format!(" — FELL: {}", r.fall_reason.as_deref().unwrap_or("unknown"))
            } else {
                String::new()
            }
        );
        for (k, v) in self.comparison.metrics.pairs() {
            let v = v.map_or("—".to_string(), |x| format!("{x:.6}"));
            s.push_str(&format!("  {k:<42} {v}\n"));
        }
        s
    }

    /// Writes the summary (atomically).
    pub fn write_summary_json(&self, path: &Path) -> Result<(), WriteError> {
        let text = serde_json::to_string_pretty(&self.summary_json()).map_err(|e| WriteError {
            path: path.to_path_buf(),
            source: std::io::Error::other(e),
        })?;
        write_atomic(path, (text + "\n").as_bytes())
    }
}

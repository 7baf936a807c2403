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
        push_f64(s, x);
    }
}

/// Appends `x` exactly as Rust's `{}` (`Display`) writes it — the shortest digits that read
/// back as `x`, in plain decimal notation without an exponent (`-0`, `100`, `0.0000001`,
/// `NaN`, `inf`) — but with the digits from `ryu` (Ryū, Adams 2018: the same shortest,
/// closest round-trip digits), several times faster than the `fmt` machinery. The test
/// `float_text_is_display_identical` (tests/threads.rs) checks it against `{}` on random bit
/// patterns.
///
/// The two differ only on ties (two shortest digit strings equally close to `x`: ryu takes the
/// even one, `{}` the larger, e.g. 1658206780088562.25 → `.2` and `.3`). A tie needs the exact
/// decimal value of x = m·2^e (m odd) to have at most 18 significant digits; with e ≤ −27 it has
/// at least those of 5^27 ≈ 7.5e18, 19, so such values go to ryu and the others to `{}`.
pub fn push_f64(s: &mut String, x: f64) {
    let bits = x.to_bits();
    let (frac, biased) = (bits & ((1 << 52) - 1), ((bits >> 52) & 0x7ff) as i32);
    let (m, e) = match biased {
        0 => (frac, -1074),
        _ => (frac | (1 << 52), biased - 1075),
    };
    let tie_possible = m == 0 || e + m.trailing_zeros() as i32 > -27;
    if !x.is_finite() || tie_possible {
        let _ = write!(s, "{x}");
        return;
    }
    let mut buf = ryu::Buffer::new();
    let t = buf.format_finite(x);
    let (mantissa, exp) = match t.split_once('e') {
        None => {
            // Plain notation already; `Display` drops ryu's trailing ".0" of whole numbers.
            s.push_str(t.strip_suffix(".0").unwrap_or(t));
            return;
        }
        Some((m, e)) => (m, e.parse::<i32>().unwrap_or(0)),
    };
    let (sign, mantissa) = match mantissa.strip_prefix('-') {
        Some(m) => ("-", m),
        None => ("", mantissa),
    };
    s.push_str(sign);
    // d.ddd × 10^exp: the decimal point goes after `point` digits.
    let (int, frac) = mantissa.split_once('.').unwrap_or((mantissa, ""));
    let point = int.len() as i32 + exp;
    let digits = int.len() + frac.len();
    let digit = |k: usize| {
        if k < int.len() {
            &int[k..k + 1]
        } else {
            &frac[k - int.len()..k - int.len() + 1]
        }
    };
    if point <= 0 {
        s.push_str("0.");
        for _ in 0..-point {
            s.push('0');
        }
        s.push_str(int);
        s.push_str(frac);
    } else if point as usize >= digits {
        s.push_str(int);
        s.push_str(frac);
        for _ in digits..point as usize {
            s.push('0');
        }
    } else {
        for k in 0..point as usize {
            s.push_str(digit(k));
        }
        s.push('.');
        for k in point as usize..digits {
            s.push_str(digit(k));
        }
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
            push_f64(&mut s, r.t);
            let _ = write!(s, ",{},", r.half_step);
            push_f64(&mut s, r.t_half);
            s.push_str(match r.stance {
                Side::Right => ",R,",
                Side::Left => ",L,",
            });
            for (k, b) in [r.holding, r.passive, c.included].into_iter().enumerate() {
                if k > 0 {
                    s.push(',');
                }
                s.push(if b { '1' } else { '0' });
            }
            for a in [&v.q, &v.dq, &v.tau, &v.tau_ff, &v.q_ref] {
                for x in a.iter() {
                    s.push(',');
                    push_f64(&mut s, *x);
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
            s.push(',');
            push_f64(&mut s, r.stance_slip * 1e3);
            s.push(',');
            push_f64(&mut s, r.stance_tilt.to_degrees());
            s.push('\n');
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

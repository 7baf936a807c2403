//! Tick label text: as many decimals as the axis span needs, scientific notation for very
//! large or small magnitudes, powers of ten written `10⁻³` on log axes.

use super::axis::Axis;

/// Formats a tick value of `axis` (`max_ticks` is the requested number of labels).
pub(crate) fn format(v: f64, axis: &Axis, max_ticks: usize) -> String {
    if axis.log {
        format_log(v)
    } else {
        let step = (axis.t1 - axis.t0) / max_ticks.max(1) as f64;
        format_linear(v, step, axis.t0.abs().max(axis.t1.abs()))
    }
}

/// A tick's label: [`format`], or on a category axis (`categories` not empty) the name of the
/// category at that integer position and nothing between them.
pub(crate) fn label(v: f64, axis: &Axis, max_ticks: usize, categories: &[String]) -> String {
    if categories.is_empty() {
        return format(v, axis, max_ticks);
    }
    let k = v.round();
    if (v - k).abs() < 1e-6 && k >= 0.0 {
        categories.get(k as usize).cloned().unwrap_or_default()
    } else {
        String::new()
    }
}

/// The number of ticks to ask for: a category axis asks for one per category (unit steps).
pub(crate) fn count(max_ticks: usize, categories: &[String]) -> usize {
    if categories.is_empty() {
        max_ticks
    } else {
        categories.len() + 1
    }
}

fn format_linear(v: f64, step: f64, magnitude: f64) -> String {
    if !v.is_finite() {
        return String::new();
    }
    if v.abs() < step * 1e-6 {
        return "0".into();
    }
    if magnitude >= 1e5 || magnitude < 1e-3 {
        // Significant digits needed to tell neighbouring ticks apart.
        let digits = ((magnitude / step).log10().ceil().max(0.0) as usize).min(8);
        return scientific(v, digits);
    }
    let decimals = (-(step.log10().floor())).clamp(0.0, 9.0) as usize;
    format!("{v:.decimals$}")
}

fn format_log(v: f64) -> String {
    if !(v.is_finite() && v > 0.0) {
        return String::new();
    }
    let e = v.log10().round();
    if (v / 10f64.powf(e) - 1.0).abs() < 1e-6 {
        let e = e as i32;
        return if (-2..=4).contains(&e) {
            format!("{}", 10f64.powi(e))
        } else {
            format!("10{}", superscript(e))
        };
    }
    if (1e-3..1e5).contains(&v) {
        let decimals = (2 - v.log10().floor() as i32).max(0) as usize;
        trim(format!("{v:.decimals$}"))
    } else {
        scientific(v, 2)
    }
}

/// `v` as `m.mmme±x` with `digits` decimals in the mantissa, trailing zeros removed.
fn scientific(v: f64, digits: usize) -> String {
    let s = format!("{v:.digits$e}");
    match s.split_once('e') {
        Some((m, e)) => format!("{}e{e}", trim(m.to_string())),
        None => s,
    }
}

fn trim(s: String) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

fn superscript(e: i32) -> String {
    const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut out = String::new();
    if e < 0 {
        out.push('⁻');
    }
    for c in e.unsigned_abs().to_string().chars() {
        out.push(DIGITS[c.to_digit(10).unwrap_or(0) as usize]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels() {
        assert_eq!(format_linear(0.5, 0.1, 1.0), "0.5");
        assert_eq!(format_linear(-1e-17, 0.1, 1.0), "0");
        assert_eq!(format_linear(200.0, 50.0, 300.0), "200");
        assert_eq!(format_linear(1.5e6, 2e5, 2e6), "1.5e6");
        assert_eq!(format_log(1000.0), "1000");
        assert_eq!(format_log(1e-5), "10⁻⁵");
        assert_eq!(format_log(20.000000001), "20");
    }
}

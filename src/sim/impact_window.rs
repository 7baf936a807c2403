//! The window of one impact, as the comparison measures it (the replay keeps its controller
//! passive over the longest window it can be plus the post-impact fit).
//!
//! rapier's contact is compliant, so a touchdown is not one step but a force pulse lasting a few
//! milliseconds (set by the contact stiffness, not by the time step), sometimes preceded by a
//! corner grazing the ground a few milliseconds earlier. The window opens at the first step with
//! a normal impulse on the landing foot and ends after the last step, within
//! `impact_window_steps`, whose landing normal force reaches `impact_settle_frac` × the weight;
//! after it the foot carries a finite force and the impulsive part is over. (A landing so soft
//! that the force never reaches that level spans the whole `impact_window_steps`.)

use super::SimSettings;

/// The landing normal force (N) above which a step belongs to the impact's force pulse.
pub fn pulse_threshold(settings: &SimSettings, weight: f64) -> f64 {
    settings.impact_settle_frac * weight
}

/// Number of steps of the window that starts with `forces[0]` (the landing foot's mean normal
/// force in each step from the first contact on): at most `settings.impact_window_steps`, and
/// `None` if `forces` is too short to tell.
pub fn window_steps(forces: &[f64], settings: &SimSettings, weight: f64) -> Option<usize> {
    window_steps_within(forces, settings.impact_window_steps, settings, weight)
}

/// [`window_steps`] with the window's largest length given in records (`max`; the records of
/// an impact window may be finer than `settings.dt`, so the caller counts them by time).
pub fn window_steps_within(
    forces: &[f64],
    max: usize,
    settings: &SimSettings,
    weight: f64,
) -> Option<usize> {
    if max == 0 || forces.len() < max {
        return None;
    }
    let threshold = pulse_threshold(settings, weight);
    Some(
        forces[..max]
            .iter()
            .rposition(|&f| f >= threshold)
            .map_or(max, |i| i + 1),
    )
}

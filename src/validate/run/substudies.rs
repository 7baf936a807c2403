//! The studies a scenario asks for beside its replay, each a set of replays on the scenario's
//! setup run on the worker threads: the time-step convergence of the model error, the
//! smallest detectable mismatch, the detection table, the simulator's floor and push recovery.

use super::*;

/// The convergence study's replays at time step `dt`: the scenario's settings at `dt`, and
/// when that steps finer inside the impact windows, the same replay at a fixed step.
fn convergence_row_jobs(setup: &Setup, dt: f64) -> (ReplayJob, Option<ReplayJob>) {
    let st = setup.settings.clone().with_dt(dt);
    let fixed = st
        .fine_impacts()
        .then(|| ReplayJob::new(st.clone().fixed_step(), "convergence study, fixed step"));
    (ReplayJob::new(st, "convergence study"), fixed)
}

/// Every replay of the convergence study ([`convergence_row_jobs`] at each of its time steps).
pub(super) fn convergence_jobs(scn: &Scenario, setup: &Setup) -> Vec<ReplayJob> {
    let mut jobs = Vec::new();
    for &dt in &scn.spec.convergence {
        let (variable, fixed) = convergence_row_jobs(setup, dt);
        jobs.extend(fixed);
        jobs.push(variable);
    }
    jobs
}

/// The convergence study: the scenario rerun at each of its `convergence` time steps (the
/// replays of [`convergence_jobs`], run).
pub(super) fn convergence_study(
    scn: &Scenario,
    setup: &Setup,
    replays: &Replays,
) -> Option<Convergence> {
    if scn.spec.convergence.is_empty() {
        return None;
    }
    let rows = scn
        .spec
        .convergence
        .iter()
        .map(|&dt| {
            let (variable, fixed) = convergence_row_jobs(setup, dt);
            let r = replays.get(&variable);
            // The fixed-step column: the same replay without the fine impact windows.
            let fixed_step = fixed.map(|job| {
                let m = &replays.get(&job).metrics;
                IMPACT_METRICS
                    .iter()
                    .map(|k| (k.to_string(), m.get(*k).copied().flatten()))
                    .collect()
            });
            ConvergenceRow {
                dt,
                metrics: r.metrics.clone(),
                fixed_step,
                half_steps_completed: r.half_steps_completed,
            }
        })
        .collect();
    Some(convergence_summary(rows, setup.settings.dt))
}

/// The detection study: the mismatch at each `detect` factor; the smallest one that fails a
/// tolerance.
pub(super) fn detection_study(
    scn: &Scenario,
    setup: &Setup,
    tolerances: &BTreeMap<String, f64>,
    progress: &mut dyn FnMut(ScenarioProgress),
) -> Result<Option<Detection>, ValidateError> {
    let (Some(m), Some(l)) = (&scn.spec.mismatch, setup.link) else {
        return Ok(None);
    };
    if m.detect.is_empty() {
        return Ok(None);
    }
    let rows = in_parallel(&m.detect, progress, |&factor, progress| {
        let (sim_r, model_r) = mismatched(&setup.robot, l, m, factor);
        // The model drives the feed-forward as well as the predictions, so each factor is
        // simulated anew.
        let g = model_view_in(&model_r, &setup.planned, &setup.file)?;
        let what = format!("detection, mass ×{factor}");
        let run = Run {
            sim_robot: &sim_r,
            model_gait: &g,
            settings: &setup.settings,
            push: None,
        };
        let r = setup.replay(&run, &what, progress)?;
        let failing = Judged::of(&r, tolerances).failing();
        Ok(DetectionRow {
            factor,
            detected: !failing.is_empty() || r.replay.fell,
            failing,
        })
    })?;
    let smallest = rows
        .iter()
        .filter(|r| r.detected)
        .map(|r| (r.factor - 1.0).abs())
        .fold(None, |a: Option<f64>, b| Some(a.map_or(b, |a| a.min(b))));
    Ok(Some(Detection {
        link: setup.robot.links[l].name.clone(),
        rows,
        smallest_detected: smallest,
    }))
}

/// The detection table: each link's mass, inertia and centre-of-mass error in the model, tried
/// smallest first until a verdict fails (see [`super::sensitivity`]).
pub(super) fn sensitivity_study(
    scn: &Scenario,
    setup: &Setup,
    tolerances: &BTreeMap<String, f64>,
    progress: &mut dyn FnMut(ScenarioProgress),
) -> Result<Option<Sensitivity>, ValidateError> {
    let Some(spec) = &scn.spec.sensitivity else {
        return Ok(None);
    };
    // One task per (link, quantity) row: its errors are tried in order, up to the first
    // detected one.
    let cells: Vec<(usize, Quantity)> = (0..setup.robot.links.len())
        .flat_map(|l| Quantity::ALL.map(|q| (l, q)))
        .filter(|(_, q)| !q.errors(spec).is_empty())
        .collect();
    let tol = VisibilityTolerances {
        torque: tolerances.get("mb_torque_rms_nm").copied(),
        cop: tolerances.get("mb_cop_rms_mm").copied(),
        bias: tolerances.get("mb_torque_bias_max_frac").copied(),
    };
    let com_visibility = if spec.com_mm.is_empty() {
        Vec::new()
    } else {
        com_visibility(&setup.robot, &setup.planned, 200, tol)
    };
    let rows = in_parallel(&cells, progress, |&(l, q), progress| {
        let link = &setup.robot.links[l];
        let errors = q.errors(spec);
        let seen = com_visibility.get(l).filter(|_| q == Quantity::Com);
        {
            let mut row = SensitivityRow {
                link: link.name.clone(),
                quantity: q,
                smallest_detected: None,
                failing: Vec::new(),
                tried: 0,
                axis: seen.map(|v| v.axis_name()),
                largest_tried: None,
            };
            for &e in errors {
                row.largest_tried = Some(e);
                let model_r = q.apply(&setup.robot, l, e, seen.map_or(0, |v| v.axis));
                let g = model_view_in(&model_r, &setup.planned, &setup.file)?;
                let what = format!(
                    "detection table, {} {} {}",
                    link.name,
                    q.name(),
                    q.format(e)
                );
                let run = Run {
                    sim_robot: &setup.sim_robot,
                    model_gait: &g,
                    settings: &setup.settings,
                    push: None,
                };
                let r = setup.replay(&run, &what, progress)?;
                row.tried += 1;
                let failing = Judged::of(&r, tolerances).failing();
                if !failing.is_empty() || r.replay.fell {
                    row.smallest_detected = Some(e);
                    row.failing = failing;
                    break;
                }
            }
            Ok(row)
        }
    })?;
    let visibility = match spec.inertia.last() {
        Some(&e) => inertia_visibility(&setup.robot, &setup.planned, e, 200),
        None => Vec::new(),
    };
    Ok(Some(Sensitivity {
        rows,
        visibility,
        com_visibility,
        tolerances: tol,
    }))
}

/// `task` on every item on the worker threads ([`crate::parallel::ordered_map`]): the results
/// in the order of `items`, the first error (in that order) if any, and the progress events in
/// the order a sequential run gives them.
pub(super) fn in_parallel<T: Sync, R: Send>(
    items: &[T],
    progress: &mut dyn FnMut(ScenarioProgress),
    task: impl Fn(&T, &mut dyn FnMut(ScenarioProgress)) -> Result<R, ValidateError> + Sync,
) -> Result<Vec<R>, ValidateError> {
    crate::parallel::ordered_map(
        items,
        |_, item, emit: &mut dyn FnMut(ScenarioProgress)| task(item, emit),
        progress,
    )
    .into_iter()
    .collect()
}

/// The replays of the floor's jobs.
pub(super) fn floor_replay_jobs(jobs: &[FloorJob]) -> Vec<ReplayJob> {
    jobs.iter()
        .map(|job| ReplayJob::new(job.settings.clone(), format!("floor, {}", job.label)))
        .collect()
}

/// The floor estimate: the scenario's run of `steps` steps repeated at the refined steps and
/// the contact variants ([`floor_jobs`]; those not among `replays` yet are run), then
/// [`floors`].
pub(super) fn floor_study(
    setup: &Setup,
    metrics: &BTreeMap<String, Option<f64>>,
    steps: usize,
    replays: &mut Replays,
    progress: &mut dyn FnMut(ScenarioProgress),
) -> Result<Floors, ValidateError> {
    let jobs = floor_jobs(&setup.settings, steps as f64);
    let wanted = floor_replay_jobs(&jobs);
    replays.run(setup, wanted.clone(), progress)?;
    let job_metrics: Vec<_> = wanted
        .iter()
        .map(|job| replays.get(job).metrics.clone())
        .collect();
    Ok(floors(setup.settings.dt, metrics, &jobs, &job_metrics))
}

pub(super) fn convergence_summary(rows: Vec<ConvergenceRow>, nominal_dt: f64) -> Convergence {
    let pts: Vec<(f64, f64)> = rows
        .iter()
        .filter_map(|r| {
            r.value(CENTRAL_METRIC)
                .filter(|v| *v > 0.0)
                .map(|v| (r.dt.ln(), v.ln()))
        })
        .collect();
    let order = if pts.len() >= 2 {
        let n = pts.len() as f64;
        let (mx, my) = (
            pts.iter().map(|p| p.0).sum::<f64>() / n,
            pts.iter().map(|p| p.1).sum::<f64>() / n,
        );
        let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
        let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
        Some(sxy / sxx)
    } else {
        None
    };
    let mut sorted: Vec<&ConvergenceRow> = rows.iter().collect();
    sorted.sort_by(|a, b| b.dt.total_cmp(&a.dt));
    let vals: Vec<Option<f64>> = sorted.iter().map(|r| r.value(CENTRAL_METRIC)).collect();
    let monotone = vals
        .windows(2)
        .all(|w| matches!((w[0], w[1]), (Some(a), Some(b)) if b < a));
    let last_gain = match (
        vals.len() >= 2,
        vals.last().copied().flatten(),
        vals.get(vals.len().saturating_sub(2)).copied().flatten(),
    ) {
        (true, Some(b), Some(a)) if a > 0.0 => 1.0 - b / a,
        _ => 0.0,
    };
    let note = if last_gain < 0.2 {
        format!(
            "the error plateaus (last halving of dt gained {:.0} %): what remains is not the time step but the \
             contact model — rapier's compliant contact (the stance foot rocks and sinks by a fraction of a mm, \
             which the fixed-foot model cannot see; the moving-base `mb_` metrics show how much of it that is) \
             and impacts spread over several steps instead of an instantaneous jump",
            100.0 * last_gain
        )
    } else {
        format!(
            "the error is still shrinking at the smallest step (last halving gained {:.0} %)",
            100.0 * last_gain
        )
    };
    let (impacts_converge, impact_note) = impact_convergence(&sorted, nominal_dt);
    Convergence {
        observed_order: order,
        monotone,
        impacts_converge,
        note,
        impact_note,
        rows,
    }
}

/// The impact errors across the time steps (`sorted` coarsest first): at the finest step at
/// most half their value at the scenario's own step `nominal_dt`, and at no finer step above
/// it; and where they stop improving.
pub(super) fn impact_convergence(sorted: &[&ConvergenceRow], nominal_dt: f64) -> (bool, String) {
    let mut ok = sorted.len() >= 2;
    let mut parts = Vec::new();
    for key in IMPACT_METRICS {
        // The fixed-step values where the row has them: with fine impact windows the impact
        // errors are those of the fine step at every dt.
        let vals: Vec<(f64, f64)> = sorted
            .iter()
            .filter_map(|r| {
                r.fixed_step
                    .as_ref()
                    .unwrap_or(&r.metrics)
                    .get(key)
                    .copied()
                    .flatten()
                    .map(|v| (r.dt, v))
            })
            .collect();
        let reference = vals.iter().copied().min_by(|a, b| {
            (a.0 - nominal_dt)
                .abs()
                .total_cmp(&(b.0 - nominal_dt).abs())
        });
        let (Some(r), Some(last)) = (reference, vals.last()) else {
            ok = false;
            continue;
        };
        let finer: Vec<&(f64, f64)> = vals.iter().filter(|v| v.0 < r.0).collect();
        let best = vals
            .iter()
            .copied()
            .fold(r, |a, b| if b.1 < a.1 { b } else { a });
        ok &= !finer.is_empty() && last.1 <= 0.5 * r.1 && finer.iter().all(|v| v.1 <= r.1);
        parts.push(format!(
            "`{key}` {:.3} at {} s → {:.3} at {} s (smallest {:.3} at {} s)",
            r.1, r.0, last.1, last.0, best.1, best.0
        ));
    }
    (ok, parts.join("; "))
}

/// RMS joint tracking error of each half step (rad).
pub(super) fn tracking_per_half_step(result: &Validation) -> Vec<f64> {
    let mut per: BTreeMap<usize, (f64, usize)> = BTreeMap::new();
    for r in &result.replay.records {
        if r.holding {
            continue;
        }
        let e = per.entry(r.half_step).or_insert((0.0, 0));
        for j in 0..NJ {
            e.0 += (r.q[j] - r.q_ref[j]).powi(2);
        }
        e.1 += NJ;
    }
    per.values().map(|(s, n)| (s / *n as f64).sqrt()).collect()
}

/// Recovered: the robot did not fall, and in the last half step the tracking error is back
/// within 10 % of the unperturbed run's.
pub(super) fn recovery_summary(result: &Validation, unperturbed: &Validation) -> Recovery {
    let rms = tracking_per_half_step(result);
    let base = tracking_per_half_step(unperturbed);
    let (last, base_last) = (
        rms.last().copied(),
        base.get(rms.len().saturating_sub(1)).copied(),
    );
    let recovered = !result.replay.fell
        && matches!((last, base_last), (Some(l), Some(b)) if l <= 1.1 * b + 1e-6);
    let note = match (result.replay.fell, last, base_last) {
        (true, _, _) => format!("the robot fell: {}", result.replay.fall_reason.as_deref().unwrap_or("unknown")),
        (false, Some(l), Some(b)) => format!(
            "{}: the last half step tracks to {:.3} mrad RMS against {:.3} mrad without the push (first half step {:.3} mrad)",
            if recovered { "recovered" } else { "not recovered within the run" },
            l * 1e3,
            b * 1e3,
            rms[0] * 1e3
        ),
        _ => "not enough half steps to judge".into(),
    };
    Recovery {
        tracking_rms_per_half_step: rms,
        recovered,
        note,
    }
}

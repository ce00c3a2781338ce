//! The plan's size checked before anything is allocated: designs, terrain cases and runs as
//! checked products, terrain samples, each run's steps and the memory, against `[limits]`.

use super::runs::{run_duration_s, run_steps_f64, Design, DesignState, TerrainCase};
use crate::study::limits::{self, over, Limits, Size};
use crate::study::spec::{Model, Terrain};
use crate::text::number;

/// The key of the factor with the most values (`study` when there is none).
pub(super) fn largest(factors: &[(String, u64)]) -> &str {
    factors
        .iter()
        .max_by_key(|(_, n)| *n)
        .map_or("study", |(k, _)| k.as_str())
}

/// The product of `factors` (key, count) in checked arithmetic, or an error naming the largest
/// factor when it exceeds `max` (the ceiling `[limits] limit`).
pub(super) fn product(
    factors: &[(String, u64)],
    what: &str,
    limit: &str,
    max: u64,
) -> std::result::Result<u64, String> {
    let n = factors
        .iter()
        .try_fold(1u64, |acc, (_, k)| acc.checked_mul(*k));
    if let Some(n) = n.filter(|&n| n <= max) {
        return Ok(n);
    }
    let terms: Vec<String> = factors.iter().map(|(k, n)| format!("{n} ({k})")).collect();
    Err(over(
        &format!("key `{}`", largest(factors)),
        &format!("the number of {what}, {},", terms.join(" × ")),
        n.map_or("more than 2^64".to_string(), |n| n.to_string()),
        limit,
        max,
    ))
}

/// Counts every terrain case's profile samples ([`Terrain::samples`]) into `size`, refusing a
/// profile or a total over `[limits] max_terrain_samples` (NaN and infinite counts included).
pub(super) fn size_terrains(
    size: &mut Size,
    terrains: &[TerrainCase],
    spacing_m: f64,
    lim: &Limits,
) -> std::result::Result<(), String> {
    let max = lim.max_terrain_samples;
    let refuse = |what: String, n: f64| {
        over(
            "key `simulation.terrain_spacing_m` or the course's length",
            &what,
            format!("{n:.4e}"),
            "max_terrain_samples",
            max,
        )
    };
    for (t, case) in terrains.iter().enumerate() {
        let n = case.terrain.samples(spacing_m);
        if !at_most(n, max as f64) {
            return Err(refuse(
                format!(
                    "the profile of terrain case {t} ({} m: {}) at simulation.terrain_spacing_m = {spacing_m} m; its number of samples",
                    case.terrain.length_m(),
                    case.terrain.length_keys()
                ),
                n,
            ));
        }
        let total = size.terrain_samples.saturating_add(n as u64);
        if total > max {
            return Err(refuse(
                format!("the samples of the profiles of terrain cases 0 to {t}"),
                total as f64,
            ));
        }
        size.terrain_samples = total;
        size.max_profile_samples = size.max_profile_samples.max(n as u64);
    }
    Ok(())
}

/// x ≤ max, false when x is NaN.
pub(super) fn at_most(x: f64, max: f64) -> bool {
    x <= max
}

/// Counts the steps of every run into `size` (the plan's order: design, terrain, speed),
/// refusing a run over `[limits] max_steps_per_run`, a run whose metrics window holds less than
/// one step, and a total over `[limits] max_run_steps`. A design with a fixed
/// `simulation.duration_s` is counted once for all its runs.
pub(super) fn size_runs(
    size: &mut Size,
    designs: &[Design],
    terrains: &[TerrainCase],
    speeds_kmh: &[f64],
    lim: &Limits,
) -> std::result::Result<(), String> {
    let (mut min, mut max) = (u32::MAX, 0u32);
    let per_design = (terrains.len() * speeds_kmh.len()) as u64;
    for (d, design) in designs.iter().enumerate() {
        let DesignState::Ready(model, _) = &design.state else {
            continue;
        };
        let fixed = model.simulation.duration_s > 0.0;
        for (t, case) in terrains
            .iter()
            .enumerate()
            .take(if fixed { 1 } else { usize::MAX })
        {
            for (s, &v) in speeds_kmh
                .iter()
                .enumerate()
                .take(if fixed { 1 } else { usize::MAX })
            {
                let run = (d as u64 * terrains.len() as u64 + t as u64) * speeds_kmh.len() as u64
                    + s as u64;
                let steps = check_run(model, &case.terrain, v, run, lim)?;
                let runs = if fixed { per_design } else { 1 };
                size.run_steps = (steps as u64)
                    .checked_mul(runs)
                    .and_then(|n| size.run_steps.checked_add(n))
                    .filter(|&n| n <= lim.max_run_steps)
                    .ok_or_else(|| {
                        over(
                            "key `simulation.dt_s` or the runs' length",
                            &format!("the run-steps of runs 0 to {}", run + runs - 1),
                            format!("more than {}", lim.max_run_steps),
                            "max_run_steps",
                            lim.max_run_steps,
                        )
                    })?;
                (min, max) = (min.min(steps), max.max(steps));
            }
        }
    }
    (size.min_steps, size.max_steps) = if max > 0 { (min, max) } else { (0, 0) };
    Ok(())
}

/// The steps of run `run` (design `model` over `terrain` at `speed_kmh`), refused over
/// `[limits] max_steps_per_run` or with a metrics window of less than one step.
pub(super) fn check_run(
    model: &Model,
    terrain: &Terrain,
    speed_kmh: f64,
    run: u64,
    lim: &Limits,
) -> std::result::Result<u32, String> {
    let sim = &model.simulation;
    let duration_s = run_duration_s(model, terrain, speed_kmh);
    // Called on every run of the plan: the explanation is built only for an error.
    let how = || {
        if sim.duration_s > 0.0 {
            format!("simulation.duration_s = {} s", number(duration_s))
        } else {
            format!(
                "simulation.duration_s = 0: the time to cross the {} m course ({}) at speed_kmh = {}",
                number(terrain.length_m()),
                terrain.length_keys(),
                number(speed_kmh)
            )
        }
    };
    let steps = run_steps_f64(model, terrain, speed_kmh);
    if !at_most(steps, lim.max_steps_per_run as f64) {
        return Err(over(
            if sim.duration_s > 0.0 {
                "keys `simulation.duration_s` and `simulation.dt_s`"
            } else {
                "keys `speed_kmh`, `simulation.dt_s` and the course's length"
            },
            &format!(
                "run {run} lasts {} s ({}) in steps of simulation.dt_s = {} s; its number of steps",
                number(duration_s),
                how(),
                number(sim.dt_s)
            ),
            format!("{steps:.4e}"),
            "max_steps_per_run",
            lim.max_steps_per_run,
        ));
    }
    if !at_most(sim.dt_s, duration_s - sim.metrics_from_s) {
        return Err(format!(
            "keys `simulation.metrics_from_s` and `simulation.duration_s`: the metrics window of run {run} is empty: the run lasts {} s ({}) and metrics start at simulation.metrics_from_s = {} s, which leaves less than one step of {} s; expected metrics_from_s at most the run's duration less one step",
            number(duration_s),
            how(),
            number(sim.metrics_from_s),
            number(sim.dt_s)
        ));
    }
    Ok(steps as u32)
}

/// Refuses a plan whose estimated memory on the engine that holds most exceeds
/// `[limits] max_memory_bytes`.
pub(super) fn check_memory(
    size: &Size,
    design_axes: u64,
    lim: &Limits,
) -> std::result::Result<(), String> {
    let m = size.largest_memory(design_axes);
    if m.total() <= lim.max_memory_bytes {
        return Ok(());
    }
    Err(over(
        "the study's size",
        &format!(
            "the estimated memory of a run ({} designs: {}, profiles: {}, batches: {}, process: {})",
            size.designs,
            limits::bytes_label(m.designs),
            limits::bytes_label(m.profiles),
            limits::bytes_label(m.batches),
            limits::bytes_label(m.process)
        ),
        format!("{} B", m.total()),
        "max_memory_bytes",
        lim.max_memory_bytes,
    ))
}

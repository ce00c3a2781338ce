//! How a batch is dispatched: the workgroup grid, the chunk of steps one dispatch advances every
//! run by (so that no dispatch runs long), and the run-steps each dispatch integrates.

use super::runs::{Chunk, RunSpec};

/// Invocations per workgroup (`@workgroup_size` of `shaders/main.wgsl`).
pub const WORKGROUP_SIZE: u32 = 64;
/// Run-steps one dispatch aims at (in quarter-car steps); a dispatch advances each run by this
/// over the batch size and the model's step cost.
pub const RUN_STEPS_PER_DISPATCH: u64 = 1 << 24;
/// The most quarter-car steps one invocation takes per dispatch: lavapipe was seen to end an
/// invocation early, without an error, after about 4300 (an in-plane run of 610 steps).
pub const MAX_STEPS_PER_INVOCATION: u64 = 2048;

/// Work of the seat's 1/3-octave bands in one step, in quarter-car steps: 120 filter sections
/// cost about one more quarter-car step on the CPU engine, but some ten on lavapipe, whose
/// compiler spills the 1.3 KB of band states (`hydrogas bench --bands`); priced at the larger,
/// so that no invocation of a dispatch runs long.
pub const BANDS_STEP_COST: u64 = 10;

/// How a batch of `runs` runs is dispatched, a step of each costing `step_cost` quarter-car steps
/// (and [`BANDS_STEP_COST`] more with `bands`): the workgroup grid, one row while the adapter's
/// `per_dim` workgroups allow and rows of `per_dim` beyond, and the chunk of steps each dispatch
/// advances every run by.
pub(super) fn dispatch_size(
    runs: usize,
    step_cost: u64,
    bands: bool,
    per_dim: u32,
) -> ((u32, u32), Chunk) {
    let groups = (runs as u32).div_ceil(WORKGROUP_SIZE);
    let (gx, gy) = if groups <= per_dim {
        (groups, 1)
    } else {
        (per_dim, groups.div_ceil(per_dim))
    };
    let cost = step_cost + if bands { BANDS_STEP_COST } else { 0 };
    let chunk_steps = (RUN_STEPS_PER_DISPATCH / (runs as u64 * cost))
        .clamp(1, (MAX_STEPS_PER_INVOCATION / cost).max(1)) as u32;
    let chunk = Chunk {
        runs: runs as u32,
        steps: chunk_steps,
        row_width: gx * WORKGROUP_SIZE,
        one: 1.0,
    };
    ((gx, gy), chunk)
}

/// The run-steps each of `dispatches` dispatches of `chunk` steps integrates over runs of
/// `specs[i].steps` steps, in O(runs + dispatches): a run takes `chunk` in each dispatch before
/// the one it ends in and its remainder there.
pub(super) fn dispatch_run_steps(specs: &[RunSpec], chunk: u32, dispatches: u32) -> Vec<u64> {
    let k = dispatches as usize;
    // Runs whose last (partial or whole) chunk is dispatch j, and the steps they take in it.
    let (mut ending, mut last) = (vec![0u64; k + 1], vec![0u64; k + 1]);
    for s in specs.iter().filter(|s| s.steps > 0) {
        let j = ((s.steps - 1) / chunk) as usize;
        ending[j] += 1;
        last[j] += (s.steps - j as u32 * chunk) as u64;
    }
    let mut active = specs.iter().filter(|s| s.steps > 0).count() as u64;
    (0..k)
        .map(|j| {
            active -= ending[j];
            active * chunk as u64 + last[j]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::{dispatch_run_steps, RunSpec};

    /// Each dispatch's run-steps are what a run integrates between its steps k·chunk and
    /// (k + 1)·chunk, summed over the runs (counted the slow way), and they add up to the batch.
    #[test]
    fn dispatches_count_the_run_steps_they_integrate() {
        let spec = |steps| RunSpec {
            steps,
            ..RunSpec::default()
        };
        let specs: Vec<RunSpec> = [0, 1, 64, 65, 130, 7, 128, 200]
            .into_iter()
            .map(spec)
            .collect();
        for chunk in [1, 7, 64, 100, 256] {
            let max = specs.iter().map(|s| s.steps).max().unwrap();
            let k = max.div_ceil(chunk);
            let fast = dispatch_run_steps(&specs, chunk, k);
            let slow: Vec<u64> = (0..k)
                .map(|d| {
                    let (a, b) = (d * chunk, (d + 1) * chunk);
                    specs
                        .iter()
                        .map(|s| (s.steps.min(b) - s.steps.min(a)) as u64)
                        .sum()
                })
                .collect();
            assert_eq!(fast, slow, "chunk {chunk}");
            assert_eq!(
                fast.iter().sum::<u64>(),
                specs.iter().map(|s| s.steps as u64).sum::<u64>()
            );
        }
    }
}

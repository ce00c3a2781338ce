//! `hydrogas run`: study → Arrow file, with a closing summary.

use super::{thread_pool, Backend};
use hydrogas::engine::cpu::{run_range, Prepared};
use hydrogas::engine::{Precision, Status};
use hydrogas::error::{Error, Result};
use hydrogas::output::arrow::{record_batch, schema, ArrowFile, Provenance};
use hydrogas::real::Real;
use hydrogas::study::plan::Plan;
use hydrogas::study::Study;
use std::path::Path;
use std::time::Instant;

pub fn run(
    study_path: &Path,
    output: &Path,
    backend: Backend,
    precision: Precision,
    threads: Option<usize>,
    batch_runs: u64,
    quiet: bool,
) -> Result<()> {
    if batch_runs == 0 {
        return Err(Error::Input {
            file: "command line".into(),
            message: "argument `--batch-runs`: expected at least 1 run per batch, got 0".into(),
        });
    }
    let plan = Plan::new(Study::load(study_path)?)?;
    match backend {
        Backend::Gpu => {
            return Err(Error::Run(
                "no GPU engine in this build of hydrogas: use `--backend cpu` (or `auto`, which falls back to the CPU)"
                    .into(),
            ))
        }
        Backend::Auto if !quiet => eprintln!("backend auto: no GPU engine in this build; running on the CPU engine"),
        _ => {}
    }
    let pool = thread_pool(threads)?;
    let provenance = Provenance {
        backend: "cpu".into(),
        adapter: "cpu".into(),
        precision: precision.as_str().into(),
    };
    let start = Instant::now();
    let summary = pool.install(|| match precision {
        Precision::F32 => write_all::<f32>(&plan, output, &provenance, batch_runs),
        Precision::F64 => write_all::<f64>(&plan, output, &provenance, batch_runs),
    })?;
    let wall_s = start.elapsed().as_secs_f64();
    if !quiet {
        let counts: Vec<String> = summary
            .statuses
            .iter()
            .filter(|(_, n)| *n > 0)
            .map(|(s, n)| format!("{n} {}", s.as_str()))
            .collect();
        eprintln!(
            "{}: {} runs ({}) in {:.2} s on cpu/{} with {} threads: {:.3e} run-steps/s, {:.1} runs/s -> {}",
            plan.study.info.name,
            plan.runs(),
            counts.join(", "),
            wall_s,
            precision.as_str(),
            pool.current_num_threads(),
            summary.run_steps as f64 / wall_s,
            plan.runs() as f64 / wall_s,
            output.display()
        );
    }
    Ok(())
}

/// Counts of a finished run.
pub struct Summary {
    pub statuses: [(Status, u64); 4],
    pub run_steps: u64,
}

fn write_all<R: Real>(
    plan: &Plan,
    output: &Path,
    provenance: &Provenance,
    batch_runs: u64,
) -> Result<Summary> {
    let schema = schema(plan, provenance)?;
    let mut file = ArrowFile::create(output, &schema)?;
    let prepared = Prepared::<R>::new(plan);
    let mut summary = Summary {
        statuses: [
            (Status::Ok, 0),
            (Status::Diverged, 0),
            (Status::NoEquilibrium, 0),
            (Status::Invalid, 0),
        ],
        run_steps: 0,
    };
    let mut first = 0;
    while first < plan.runs() {
        let last = (first + batch_runs).min(plan.runs());
        let results = run_range(plan, &prepared, first..last);
        for r in &results {
            summary.run_steps += r.steps as u64;
            for (s, n) in summary.statuses.iter_mut() {
                if *s == r.status {
                    *n += 1;
                }
            }
        }
        file.write(&record_batch(plan, &schema, first, &results)?)?;
        first = last;
    }
    file.finish()?;
    Ok(summary)
}

//! Throughput of the CPU engine on the paper's sweep, in run-steps per second (criterion
//! reports "elements/s", one element being one RK4 step of one run).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use hydrogas::engine::cpu::CpuPrecision;
use hydrogas::engine::cpu::{run_range, Prepared};
use hydrogas::study::plan::Plan;
use hydrogas::study::Study;
use std::path::Path;

fn paper_plan() -> Plan {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/paper_csky_sweep.toml");
    Plan::new(Study::load(&path).expect("bundled study")).expect("valid plan")
}

fn bench_precision<R: CpuPrecision>(c: &mut Criterion, plan: &Plan) {
    let prepared = Prepared::<R>::new(plan);
    let runs = 0..plan.runs();
    let run_steps: u64 = run_range(plan, &prepared, runs.clone())
        .iter()
        .map(|r| r.steps as u64)
        .sum();
    let mut g = c.benchmark_group("cpu_engine");
    g.throughput(Throughput::Elements(run_steps));
    g.sample_size(10);
    g.bench_function(format!("paper_csky_sweep/{}", R::NAME), |b| {
        b.iter(|| run_range(plan, &prepared, runs.clone()))
    });
    g.finish();
}

fn cpu_engine(c: &mut Criterion) {
    let plan = paper_plan();
    bench_precision::<f32>(c, &plan);
    bench_precision::<f64>(c, &plan);
}

criterion_group!(benches, cpu_engine);
criterion_main!(benches);

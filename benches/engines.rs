//! Throughput of each engine in run-steps per second (criterion's "elements/s", one element
//! being one RK4 step of one run) on the shared workload of `hydrogas bench`, at 10^3 and 10^4
//! runs: the CPU engine in f32 (eight-lane groups) and f64, and the GPU engine on the first
//! adapter wgpu finds (lavapipe where there is no GPU); and at 10^3 runs the same with the seat's
//! 1/3-octave bands on (`+bands`), which prices them.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use hydrogas::bench::bench_plan;
use hydrogas::engine::cpu::{run_range, CpuPrecision, Prepared};
use hydrogas::engine::gpu::GpuEngine;
use hydrogas::study::plan::Plan;
use hydrogas::study::spec::ModelKind;

const STEPS: u32 = 2000;

fn run_steps(plan: &Plan) -> u64 {
    plan.runs() * STEPS as u64
}

fn cpu<R: CpuPrecision>(c: &mut Criterion, plan: &Plan, label: &str) {
    let prepared = Prepared::<R>::new(plan);
    let mut g = c.benchmark_group("cpu");
    g.throughput(Throughput::Elements(run_steps(plan)));
    g.sample_size(10);
    g.bench_function(format!("{}/{}runs{label}", R::NAME, plan.runs()), |b| {
        b.iter(|| run_range(plan, &prepared, 0..plan.runs()))
    });
    g.finish();
}

fn engines(c: &mut Criterion) {
    let gpu = GpuEngine::new(true).ok();
    for (model, runs, bands) in [
        (ModelKind::QuarterCar, 1_000, false),
        (ModelKind::QuarterCar, 10_000, false),
        (ModelKind::QuarterCar, 1_000, true),
        (ModelKind::InPlane, 1_000, false),
    ] {
        let plan = bench_plan(model, runs, STEPS, bands).expect("bench plan");
        let label = match (model, bands) {
            (ModelKind::InPlane, _) => "-in-plane",
            (_, true) => "+bands",
            _ => "",
        };
        cpu::<f32>(c, &plan, label);
        cpu::<f64>(c, &plan, label);
        if let Some(gpu) = &gpu {
            let prepared = Prepared::<f32>::new(&plan);
            let mut g = c.benchmark_group("gpu");
            g.throughput(Throughput::Elements(run_steps(&plan)));
            g.sample_size(10);
            g.bench_function(format!("{}/{}runs{label}", gpu.adapter.name, runs), |b| {
                b.iter(|| {
                    gpu.run_range(&plan, &prepared, 0..plan.runs())
                        .expect("gpu run")
                })
            });
            g.finish();
        }
    }
}

criterion_group!(benches, engines);
criterion_main!(benches);

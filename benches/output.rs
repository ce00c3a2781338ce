//! Writing result rows: record batches built from run results, then Arrow IPC or Parquet on
//! disk, 65 536 rows of the paper sweep's columns (the results of its 186 runs, repeated). What
//! a GPU that finishes runs faster than they can be written would wait for.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use hydrogas::engine::cpu::{run_range, Prepared};
use hydrogas::output::arrow::{record_batch, schema, Provenance};
use hydrogas::output::file::{Format, ResultFile};
use hydrogas::study::limits::ROWS_PER_RECORD_BATCH;
use hydrogas::study::plan::Plan;
use hydrogas::study::Study;
use std::path::Path;

const ROWS: u64 = 65_536;

fn write(c: &mut Criterion) {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/paper_csky_sweep.toml"),
    )
    .unwrap();
    // The paper sweep's designs at 2200 speeds: enough run ids for ROWS rows.
    let text = text.replace(
        "speed_kmh = [10, 20, 30, 40, 50, 60]",
        "speed_kmh = { from = 10.0, to = 60.0, steps = 2200 }",
    );
    let plan = Plan::new(Study::parse(Path::new("paper.toml"), text).unwrap()).unwrap();
    assert!(plan.runs() >= ROWS, "{} runs", plan.runs());
    let sample = run_range(&plan, &Prepared::<f32>::new(&plan), 0..186);
    let results: Vec<_> = (0..ROWS as usize)
        .map(|i| sample[i % sample.len()].clone())
        .collect();
    let provenance = Provenance {
        backend: "cpu".into(),
        adapter: "cpu".into(),
        precision: "f32".into(),
    };
    let schema = schema(&plan, &provenance).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut g = c.benchmark_group("output");
    g.sample_size(10);
    g.throughput(Throughput::Elements(ROWS));
    for format in [Format::Arrow, Format::Parquet] {
        let path = hydrogas::output::target::Target::File(
            dir.path().join(format!("rows.{}", format.extension())),
        );
        g.bench_function(format!("{}/{ROWS}rows", format.extension()), |b| {
            b.iter(|| {
                let mut file = ResultFile::create_as(&path, &schema, format).unwrap();
                for (k, chunk) in results.chunks(ROWS_PER_RECORD_BATCH as usize).enumerate() {
                    let first = k as u64 * ROWS_PER_RECORD_BATCH;
                    file.write(&record_batch(&plan, &schema, first, chunk).unwrap())
                        .unwrap();
                }
                file.finish().unwrap();
            })
        });
    }
    g.finish();
}

criterion_group!(benches, write);
criterion_main!(benches);

//! Parquet results: the same rows, types and metadata as Arrow IPC, in files and dataset
//! directories (shards, resume, byte-stable), read by the analysis commands as Arrow is.

mod common;

use arrow::record_batch::RecordBatch;
use common::{hydrogas, parts, run_cpu, run_ok, study};
use std::path::Path;

/// The rows of a dataset directory (through the analyses' reader) or of one file.
fn rows(path: &Path) -> RecordBatch {
    if path.is_dir() {
        hydrogas::output::reader::read_results(&[path.to_path_buf()], |_| true)
            .unwrap()
            .table
    } else {
        let (schema, batches) = hydrogas::output::file::read_file(path, |_| true).unwrap();
        arrow::compute::concat_batches(&schema, &batches).unwrap()
    }
}

/// Same columns (names, types, nullability) and the same values, row for row.
fn assert_same_rows(a: &RecordBatch, b: &RecordBatch) {
    assert_eq!(a.schema().fields(), b.schema().fields());
    assert_eq!(a.num_rows(), b.num_rows());
    for (i, f) in a.schema().fields().iter().enumerate() {
        assert_eq!(
            a.column(i).to_data(),
            b.column(i).to_data(),
            "column {}",
            f.name()
        );
    }
}

#[test]
fn a_parquet_file_holds_the_rows_types_and_metadata_of_the_arrow_file() {
    let dir = tempfile::tempdir().unwrap();
    // The quarter-car sweep, and an in-plane study with its per-station list columns.
    for name in ["paper_csky_sweep.toml", "in_plane_bump.toml"] {
        let s = study(name);
        let arrow = dir.path().join("r.arrow");
        let parquet = dir.path().join("r.parquet");
        run_cpu(&s, arrow.to_str().unwrap(), &[]);
        run_cpu(&s, parquet.to_str().unwrap(), &[]);
        assert_eq!(&std::fs::read(&parquet).unwrap()[..4], b"PAR1", "{name}");
        let (a, p) = (rows(&arrow), rows(&parquet));
        assert_same_rows(&a, &p);
        for key in [
            "hydrogas.study",
            "hydrogas.base_parameters",
            "hydrogas.seed",
        ] {
            assert_eq!(
                a.schema().metadata().get(key),
                p.schema().metadata().get(key),
                "{name}: {key}"
            );
        }
        // `--format` says the same as the name.
        let flagged = dir.path().join("f.parquet");
        run_cpu(&s, flagged.to_str().unwrap(), &["--format", "parquet"]);
        assert_eq!(
            std::fs::read(&flagged).unwrap(),
            std::fs::read(&parquet).unwrap()
        );
    }
    // A name that says the other format is refused before any run.
    let wrong = dir.path().join("x.arrow");
    let o = hydrogas(&[
        "run",
        &study("paper_csky_sweep.toml"),
        "-o",
        wrong.to_str().unwrap(),
        "--format",
        "parquet",
        "-q",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("expected a name ending in `.parquet`"));
    assert!(!wrong.exists());
}

#[test]
fn parquet_datasets_are_byte_stable_across_shards_batches_and_threads_and_resume() {
    let dir = tempfile::tempdir().unwrap();
    let s = study("paper_csky_sweep.toml");
    let single = dir.path().join("single.arrow");
    run_cpu(&s, single.to_str().unwrap(), &[]);
    let run = |out: &Path, extra: &[&str]| {
        let target = format!("{}/", out.display());
        let mut args = vec![
            "run",
            s.as_str(),
            "-o",
            target.as_str(),
            "--format",
            "parquet",
            "--part-runs",
            "40",
            "--backend",
            "cpu",
            "-q",
        ];
        args.extend_from_slice(extra);
        hydrogas(&args)
    };
    let one = dir.path().join("one");
    assert!(run(&one, &[]).status.success());
    assert_eq!(parts(&one).len(), 5);
    assert_same_rows(&rows(&single), &rows(&one));
    let split = dir.path().join("split");
    for k in 0..3 {
        assert!(run(&split, &["--shard", &format!("{k}/3")])
            .status
            .success());
    }
    assert_eq!(parts(&one), parts(&split));
    let small = dir.path().join("small");
    assert!(run(&small, &["--batch-runs", "7", "--threads", "1"])
        .status
        .success());
    assert_eq!(parts(&one), parts(&small));
    // A truncated Parquet part is found and written again.
    let part = small.join("part-000002.parquet");
    let len = std::fs::metadata(&part).unwrap().len();
    std::fs::OpenOptions::new()
        .write(true)
        .open(&part)
        .unwrap()
        .set_len(len - 100)
        .unwrap();
    assert!(run(&small, &["--resume"]).status.success());
    assert_eq!(parts(&one), parts(&small));
    // Resuming in the other format is refused, naming the format the parts are in.
    let o = hydrogas(&[
        "run",
        &s,
        "-o",
        &format!("{}/", small.display()),
        "--part-runs",
        "40",
        "--resume",
        "-q",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("holds parquet parts") && err.contains("--format parquet"),
        "{err}"
    );
}

#[test]
fn pareto_and_summarize_read_parquet_as_they_read_arrow() {
    let dir = tempfile::tempdir().unwrap();
    let s = study("precharge_robustness_in_plane.toml");
    let mut outputs = Vec::new();
    for format in ["arrow", "parquet"] {
        let ds = format!("{}/{format}/", dir.path().display());
        run_cpu(&s, &ds, &["--format", format, "--part-runs", "50"]);
        let front = dir.path().join(format!("front-{format}.arrow"));
        let pareto = run_ok(&[
            "pareto",
            &ds,
            "--minimize",
            "accel_wk_rms_mps2",
            "--minimize",
            "sws_used_fraction",
            "--by",
            "speed_kmh",
            "-o",
            front.to_str().unwrap(),
        ]);
        let summary = dir.path().join(format!("summary-{format}.parquet"));
        run_ok(&[
            "summarize",
            &ds,
            "--by",
            "design_id",
            "-o",
            summary.to_str().unwrap(),
        ]);
        outputs.push((
            String::from_utf8_lossy(&pareto.stdout)
                .replace(&ds, "DATASET")
                .replace(front.to_str().unwrap(), "FRONT"),
            rows(&front),
            rows(&summary),
        ));
    }
    assert!(outputs[0].0.contains("front of"), "{}", outputs[0].0);
    assert_eq!(outputs[0].0, outputs[1].0);
    assert_same_rows(&outputs[0].1, &outputs[1].1);
    assert_same_rows(&outputs[0].2, &outputs[1].2);
}

//! Helpers shared by the command-line tests: the binary, bundled studies and result columns.
#![allow(dead_code)]

use arrow::array::{Float64Array, StringArray, UInt32Array, UInt64Array};
use arrow::record_batch::RecordBatch;
use hydrogas::output::file::read_batches;
use std::path::Path;
use std::process::{Command, Output};

pub fn hydrogas(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hydrogas"))
        .args(args)
        .output()
        .expect("the binary runs")
}

pub fn study(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("studies")
        .join(name)
        .display()
        .to_string()
}

/// Runs the binary and asserts that it succeeded; its output.
pub fn run_ok(args: &[&str]) -> Output {
    let out = hydrogas(args);
    assert!(
        out.status.success(),
        "{args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// `hydrogas run STUDY -o OUT --backend cpu -q EXTRA…`, asserted to succeed.
pub fn run_cpu(study: &str, out: &str, extra: &[&str]) -> Output {
    let mut args = vec!["run", study, "-o", out, "--backend", "cpu", "-q"];
    args.extend_from_slice(extra);
    run_ok(&args)
}

pub fn table(path: &Path) -> RecordBatch {
    let batches = read_batches(path).unwrap();
    arrow::compute::concat_batches(&batches[0].schema(), &batches).unwrap()
}

pub fn f64_col(t: &RecordBatch, name: &str) -> Float64Array {
    t.column_by_name(name)
        .unwrap_or_else(|| panic!("column {name}"))
        .as_any()
        .downcast_ref::<Float64Array>()
        .unwrap()
        .clone()
}

pub fn str_col(t: &RecordBatch, name: &str) -> StringArray {
    t.column_by_name(name)
        .unwrap()
        .as_any()
        .downcast_ref::<StringArray>()
        .unwrap()
        .clone()
}

pub fn u64_col(t: &RecordBatch, name: &str) -> UInt64Array {
    t.column_by_name(name)
        .unwrap_or_else(|| panic!("column {name}"))
        .as_any()
        .downcast_ref::<UInt64Array>()
        .unwrap()
        .clone()
}

pub fn u32_col(t: &RecordBatch, name: &str) -> UInt32Array {
    t.column_by_name(name)
        .unwrap_or_else(|| panic!("column {name}"))
        .as_any()
        .downcast_ref::<UInt32Array>()
        .unwrap()
        .clone()
}

/// Runs the paper sweep on the CPU into `dir`, returning the result file.
pub fn paper_runs(dir: &Path) -> std::path::PathBuf {
    let runs = dir.join("paper.arrow");
    run_ok(&[
        "run",
        &study("paper_csky_sweep.toml"),
        "-o",
        runs.to_str().unwrap(),
        "--backend",
        "cpu",
        "-q",
    ]);
    runs
}

/// The parts of a dataset directory (`part-*`, any format), by name, with their bytes.
pub fn parts(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with("part-")
        })
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

/// A GPU engine on any adapter (lavapipe too); None, with a message, when there is none, unless
/// `HYDROGAS_REQUIRE_GPU=1`, which makes it a failure.
pub fn gpu_engine() -> Option<hydrogas::engine::gpu::GpuEngine> {
    match hydrogas::engine::gpu::GpuEngine::new(true) {
        Ok(g) => Some(g),
        Err(e) if std::env::var("HYDROGAS_REQUIRE_GPU").as_deref() == Ok("1") => {
            panic!("HYDROGAS_REQUIRE_GPU=1 but no GPU engine: {e}")
        }
        Err(e) => {
            eprintln!("skipping GPU test: {e} (set HYDROGAS_REQUIRE_GPU=1 to make this a failure)");
            None
        }
    }
}

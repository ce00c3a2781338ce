//! Stop signals during `run`: Ctrl-C (SIGINT) and a scheduler's SIGTERM stop at the next batch,
//! discard the part in flight, keep every finished part and exit 128 + the signal; a second
//! signal ends the process at once; `--resume` then completes the same dataset.
#![cfg(unix)]

mod common;

use common::{parts, study};
use hydrogas::output::dataset::{part_is_complete, read_manifest};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn spawn(args: &[String]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_hydrogas"))
        .args(args)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn signal(child: &Child, name: &str) {
    let ok = Command::new("kill")
        .args([&format!("-{name}"), &child.id().to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok, "kill -{name}");
}

/// Waits (at most a minute) until `path` exists.
fn wait_for(path: &Path) {
    let start = Instant::now();
    while !path.exists() {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "{} never appeared",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Files of `dir` whose names start with `.` (temporary files in progress).
fn hidden(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.file_name().unwrap().to_string_lossy().starts_with('.'))
        .collect()
}

fn dataset_args(out: &Path) -> Vec<String> {
    [
        "run",
        &study("iso8608_classes.toml"),
        "-o",
        &format!("{}/", out.display()),
        "--part-runs",
        "4",
        "--threads",
        "1",
        "--backend",
        "cpu",
        "--progress-every",
        "1000",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

#[test]
fn ctrl_c_keeps_finished_parts_discards_the_one_in_flight_and_resume_completes() {
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    let status = Command::new(env!("CARGO_BIN_EXE_hydrogas"))
        .args(dataset_args(&whole))
        .stderr(Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    let stopped = dir.path().join("stopped");
    let child = spawn(&dataset_args(&stopped));
    // Once part 5 is whole, Ctrl-C: the run is inside a later part, with 18 parts to go.
    wait_for(&stopped.join("part-000005.arrow"));
    signal(&child, "INT");
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{err}");
    assert!(
        err.contains("SIGINT: stopped") && err.contains("--resume"),
        "{err}"
    );
    assert!(hidden(&stopped).is_empty(), "{:?}", hidden(&stopped));
    let manifest = read_manifest(&stopped.join("_manifest-0000-of-0001.json"))
        .unwrap()
        .unwrap();
    assert!(!manifest.complete);
    let kept = parts(&stopped);
    assert!(kept.len() >= 6 && kept.len() < 24, "{} parts", kept.len());
    assert_eq!(manifest.parts.len(), kept.len());
    for (&i, &rows) in &manifest.parts {
        let range = manifest.part_range(i);
        assert_eq!(rows, range.end - range.start);
        assert!(part_is_complete(
            &stopped.join(format!("part-{i:06}.arrow")),
            &range
        ));
    }
    let log: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(stopped.join("_run-0000-of-0001.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(log["interrupted_by"], "SIGINT");
    assert_eq!(log["runs_done"], 4 * kept.len() as u64);
    eprintln!("SIGINT after part 5: {} of 24 parts kept", kept.len());
    let mut resume = dataset_args(&stopped);
    resume.push("--resume".into());
    let status = Command::new(env!("CARGO_BIN_EXE_hydrogas"))
        .args(&resume)
        .stderr(Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    assert_eq!(parts(&whole), parts(&stopped));
    let manifest = read_manifest(&stopped.join("_manifest-0000-of-0001.json"))
        .unwrap()
        .unwrap();
    assert!(manifest.complete);
}

#[test]
fn sigterm_on_a_single_file_leaves_nothing_that_looks_like_results() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p.arrow");
    let args: Vec<String> = [
        "run",
        &study("paper_csky_sweep.toml"),
        "-o",
        out.to_str().unwrap(),
        "--backend",
        "cpu",
        "--threads",
        "1",
        "--batch-runs",
        "1",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let child = spawn(&args);
    wait_for(&dir.path().join(".p.arrow.partial"));
    signal(&child, "TERM");
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(143), "{err}");
    assert!(err.contains("SIGTERM: stopped;"), "{err}");
    assert!(!out.exists());
    assert!(hidden(dir.path()).is_empty(), "{:?}", hidden(dir.path()));
    assert!(!dir.path().join("p.arrow.run.json").exists());
}

#[test]
fn a_second_ctrl_c_ends_the_run_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p.arrow");
    // One batch holds the whole study (about 10 s); the stop is seen between its lane groups.
    let args: Vec<String> = [
        "run",
        &study("precharge_robustness.toml"),
        "-o",
        out.to_str().unwrap(),
        "--backend",
        "cpu",
        "--batch-runs",
        "100000",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let child = spawn(&args);
    let partial = dir.path().join(".p.arrow.partial");
    wait_for(&partial);
    let start = Instant::now();
    // Two Ctrl-C in a row: whichever ends the run (the graceful stop or the second signal's
    // immediate exit), it ends with 130 at once and leaves nothing at the output's name.
    signal(&child, "INT");
    signal(&child, "INT");
    let o = child.wait_with_output().unwrap();
    let took = start.elapsed();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(!out.exists());
    assert!(
        took < Duration::from_secs(3),
        "ended {took:?} after the signals"
    );
    eprintln!("ended {took:?} after two Ctrl-C");
}

//! Dataset directories: parts and manifests, shards from scheduler variables, resume after a
//! kill or a damaged part, and clear failures for bad locations.

mod common;

use common::{hydrogas, parts, run_cpu, run_ok, study};
use std::path::Path;
use std::process::Command;

fn all_rows(path: &Path) -> arrow::record_batch::RecordBatch {
    hydrogas::output::reader::read_results(&[path.to_path_buf()], |_| true)
        .unwrap()
        .table
}

#[test]
fn slurm_array_shards_give_the_rows_of_one_process() {
    let dir = tempfile::tempdir().unwrap();
    let s = study("paper_csky_sweep.toml");
    let single = dir.path().join("single.arrow");
    run_cpu(&s, single.to_str().unwrap(), &[]);
    let one = dir.path().join("one");
    run_ok(&[
        "run",
        &s,
        "-o",
        &format!("{}/", one.display()),
        "--part-runs",
        "40",
        "--backend",
        "cpu",
        "-q",
    ]);
    // Three array tasks numbered from 5, as separate processes.
    let sharded = dir.path().join("sharded");
    for id in 5..8 {
        let out = Command::new(env!("CARGO_BIN_EXE_hydrogas"))
            .args([
                "run",
                &s,
                "-o",
                &format!("{}/", sharded.display()),
                "--part-runs",
                "40",
                "--backend",
                "cpu",
                "-q",
            ])
            .env("SLURM_ARRAY_TASK_ID", id.to_string())
            .env("SLURM_ARRAY_TASK_MIN", "5")
            .env("SLURM_ARRAY_TASK_COUNT", "3")
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    assert_eq!(
        parts(&one),
        parts(&sharded),
        "the same parts, byte for byte"
    );
    assert_eq!(parts(&one).len(), 5);
    for k in 0..3 {
        let m: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(sharded.join(format!("_manifest-{k:04}-of-0003.json")))
                .unwrap(),
        )
        .unwrap();
        assert_eq!(m["complete"], true);
    }
    // Read as a whole, the dataset is the single file's rows (run_id order, none missing).
    let (a, b) = (all_rows(&single), all_rows(&sharded));
    assert_eq!(a.num_rows(), 186);
    assert_eq!(a.columns(), b.columns());
}

#[test]
fn a_killed_run_resumes_to_the_same_dataset_and_damaged_parts_are_redone() {
    let dir = tempfile::tempdir().unwrap();
    let s = study("iso8608_classes.toml");
    let args = |out: &Path| {
        vec![
            "run".to_string(),
            s.clone(),
            "-o".into(),
            format!("{}/", out.display()),
            "--part-runs".into(),
            "4".into(),
            "--threads".into(),
            "1".into(),
            "--backend".into(),
            "cpu".into(),
            "-q".into(),
        ]
    };
    let whole = dir.path().join("whole");
    let start = std::time::Instant::now();
    let status = Command::new(env!("CARGO_BIN_EXE_hydrogas"))
        .args(args(&whole))
        .status()
        .unwrap();
    assert!(status.success());
    let full_time = start.elapsed();
    // Kill a second run with SIGKILL about halfway, then resume it.
    let killed = dir.path().join("killed");
    let mut child = Command::new(env!("CARGO_BIN_EXE_hydrogas"))
        .args(args(&killed))
        .spawn()
        .unwrap();
    std::thread::sleep(full_time / 2);
    child.kill().unwrap();
    child.wait().unwrap();
    let before = parts(&killed).len();
    let mut resume = args(&killed);
    resume.push("--resume".into());
    let status = Command::new(env!("CARGO_BIN_EXE_hydrogas"))
        .args(&resume)
        .status()
        .unwrap();
    assert!(status.success());
    eprintln!(
        "killed after {:?} of {full_time:?} with {before} of 24 parts; resumed",
        full_time / 2
    );
    assert_eq!(parts(&whole), parts(&killed));
    // A part truncated on disk is found and written again.
    let part = killed.join("part-000005.arrow");
    let len = std::fs::metadata(&part).unwrap().len();
    std::fs::OpenOptions::new()
        .write(true)
        .open(&part)
        .unwrap()
        .set_len(len / 2)
        .unwrap();
    let status = Command::new(env!("CARGO_BIN_EXE_hydrogas"))
        .args(&resume)
        .status()
        .unwrap();
    assert!(status.success());
    assert_eq!(parts(&whole), parts(&killed));
    // Without --resume an existing dataset is not overwritten.
    let o = hydrogas(&args(&killed).iter().map(|a| a.as_str()).collect::<Vec<_>>());
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--resume"));
}

#[test]
fn bad_locations_and_shards_fail_clearly_without_a_part() {
    let dir = tempfile::tempdir().unwrap();
    let s = study("paper_csky_sweep.toml");
    let file = dir.path().join("plain.txt");
    std::fs::write(&file, "x").unwrap();
    let o = hydrogas(&[
        "run",
        &s,
        "-o",
        &format!("{}/ds/", file.display()),
        "--backend",
        "cpu",
        "-q",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("cannot create the dataset directory"));
    for (shard, says) in [("3/3", "shard 3 of 3"), ("x", "expected K/N")] {
        let o = hydrogas(&[
            "run",
            &s,
            "-o",
            &format!("{}/d/", dir.path().display()),
            "--shard",
            shard,
            "-q",
        ]);
        assert_eq!(o.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&o.stderr).contains(says), "{shard}");
    }
    assert!(!dir.path().join("d").join("part-000000.arrow").exists());
    // A directory of another study is refused.
    let ds = format!("{}/other/", dir.path().display());
    run_cpu(&s, &ds, &[]);
    let o = hydrogas(&[
        "run",
        &study("passive_vs_semiactive.toml"),
        "-o",
        &ds,
        "--backend",
        "cpu",
        "-q",
        "--resume",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("another study"));
}

/// The `#SBATCH --array=A-B` range of the example script.
fn array_range(script: &str) -> (u32, u32) {
    let line = script
        .lines()
        .find_map(|l| l.strip_prefix("#SBATCH --array="))
        .expect("an --array line");
    let (a, b) = line.split_once('-').unwrap();
    (a.trim().parse().unwrap(), b.trim().parse().unwrap())
}

/// PATH with the built binary's directory first, as an installed `hydrogas` would be found.
fn path_with_hydrogas() -> String {
    let bin_dir = Path::new(env!("CARGO_BIN_EXE_hydrogas")).parent().unwrap();
    format!(
        "{}:{}",
        bin_dir.display(),
        std::env::var("PATH").unwrap_or_default()
    )
}

/// The dataset at `out` holds each of the paper sweep's 186 runs once, in order.
fn assert_every_paper_run_once(out: &str) {
    let rows = all_rows(Path::new(out));
    assert_eq!(rows.num_rows(), 186);
    let ids = common::u64_col(&rows, "run_id");
    assert!(
        (0..186).all(|i| ids.value(i) == i as u64),
        "every run once, in order"
    );
}

#[test]
fn the_sbatch_example_runs_as_a_slurm_array_would() {
    let dir = tempfile::tempdir().unwrap();
    let script_path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/slurm/precharge_robustness.sbatch");
    let script = std::fs::read_to_string(&script_path).unwrap();
    let (first, last) = array_range(&script);
    let path = path_with_hydrogas();
    let out = format!("{}/ds/", dir.path().display());
    // Each task as Slurm would start it (a small study in place of the full one).
    for id in first..=last {
        let o = Command::new("bash")
            .arg(&script_path)
            .env("PATH", &path)
            .env("HYDROGAS_STUDY", study("paper_csky_sweep.toml"))
            .env("HYDROGAS_OUT", &out)
            .env("SLURM_ARRAY_TASK_ID", id.to_string())
            .env("SLURM_ARRAY_TASK_MIN", first.to_string())
            .env("SLURM_ARRAY_TASK_COUNT", (last - first + 1).to_string())
            .env("SLURM_CPUS_PER_TASK", "1")
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "task {id}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    assert_every_paper_run_once(&out);
}

/// The Kubernetes example: its command, run once per completion index as the Indexed Job's pods
/// would run it (a small study in place of the full one), gives every run once; `--shards`
/// matches `completions`.
#[test]
fn the_kubernetes_indexed_job_example_runs_as_its_pods_would() {
    let dir = tempfile::tempdir().unwrap();
    let yaml = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/kubernetes/precharge_robustness.yaml"),
    )
    .unwrap();
    let field = |key: &str| -> String {
        yaml.lines()
            .find_map(|l| l.trim().strip_prefix(key))
            .unwrap_or_else(|| panic!("`{key}` in the example"))
            .trim()
            .to_string()
    };
    assert_eq!(field("completionMode:"), "Indexed");
    let completions: u32 = field("completions:").parse().unwrap();
    let command = field("- exec hydrogas");
    let command = format!("exec hydrogas {command}");
    assert!(
        command.contains(&format!("--shards {completions} ")),
        "{command}"
    );
    let path = path_with_hydrogas();
    let out = format!("{}/ds/", dir.path().display());
    for index in 0..completions {
        let o = Command::new("sh")
            .args(["-c", &command])
            .env("PATH", &path)
            .env("HYDROGAS_STUDY", study("paper_csky_sweep.toml"))
            .env("HYDROGAS_OUT", &out)
            .env("JOB_COMPLETION_INDEX", index.to_string())
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "index {index}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    assert_every_paper_run_once(&out);
    let o = run_ok(&["summarize", &out]);
    assert!(!String::from_utf8_lossy(&o.stderr).contains("incomplete"));
}

/// Whether python3 can import `module`; with HYDROGAS_REQUIRE_PYTHON_READERS=1 (set by CI) a
/// missing module fails the test instead of skipping it.
fn python_has(module: &str) -> bool {
    let have = Command::new("python3")
        .args(["-c", &format!("import {module}")])
        .status()
        .is_ok_and(|s| s.success());
    if !have {
        assert!(
            std::env::var("HYDROGAS_REQUIRE_PYTHON_READERS").as_deref() != Ok("1"),
            "HYDROGAS_REQUIRE_PYTHON_READERS=1 but python3 cannot import {module}"
        );
        eprintln!("skipped: python3 cannot import {module} (pip install {module})");
    }
    have
}

/// Runs a Python check on each result location, with its format as the second argument.
fn python_check(script: &str, locations: &[(&str, &str)]) {
    for (path, format) in locations {
        let o = Command::new("python3")
            .args(["-c", script, path, format])
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{path} ({format}): {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}

/// The passive-vs-semi-active study (18 runs) as Arrow and Parquet datasets of 7-run parts and
/// as a single Parquet file, under `dir`.
fn python_inputs(dir: &Path) -> Vec<(String, &'static str)> {
    let locations = vec![
        (format!("{}/ds/", dir.display()), "arrow"),
        (format!("{}/pq/", dir.display()), "parquet"),
        (format!("{}/one.parquet", dir.display()), "parquet"),
    ];
    let s = study("passive_vs_semiactive.toml");
    for (o, format) in &locations {
        let mut args = vec![
            "run",
            &s,
            "-o",
            o,
            "--format",
            format,
            "--backend",
            "cpu",
            "-q",
        ];
        if o.ends_with('/') {
            args.extend(["--part-runs", "7"]);
        }
        run_ok(&args);
    }
    locations
}

#[test]
fn pyarrow_and_polars_read_datasets_with_their_schema() {
    if !(python_has("pyarrow") && python_has("polars")) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let inputs = python_inputs(dir.path());
    let locations: Vec<(&str, &str)> = inputs.iter().map(|(p, f)| (p.as_str(), *f)).collect();
    let pyarrow = r#"
import sys, pyarrow as pa, pyarrow.dataset as ds
t = ds.dataset(sys.argv[1], format=sys.argv[2]).to_table()
s = t.schema
assert t.num_rows == 18, t.num_rows
assert s.field("run_id").type == pa.uint64()
assert s.field("status").type == pa.string()
assert s.field("accel_wk_rms_mps2").type == pa.float64()
assert s.field("variant").type == pa.string()
assert sorted(t.column("run_id").to_pylist()) == list(range(18))
assert b"hydrogas.study" in s.metadata
"#;
    python_check(pyarrow, &locations);
    let polars = r#"
import sys, polars as pl
path, fmt = sys.argv[1], sys.argv[2]
if path.endswith("/"):
    path += "part-*." + fmt
df = (pl.scan_ipc(path) if fmt == "arrow" else pl.scan_parquet(path)).collect()
assert df.height == 18, df.height
assert df.schema["run_id"] == pl.UInt64
assert df.schema["status"] == pl.String
assert df.schema["accel_wk_rms_mps2"] == pl.Float64
assert sorted(df["run_id"].to_list()) == list(range(18))
assert df.filter(pl.col("status") == "ok").height == 18
"#;
    python_check(polars, &locations);
}

#[test]
fn batch_logs_get_plain_progress_lines_and_quiet_gets_none() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p.arrow");
    let s = study("paper_csky_sweep.toml");
    let run = |extra: &[&str]| {
        let mut args = vec![
            "run",
            &s,
            "-o",
            out.to_str().unwrap(),
            "--backend",
            "cpu",
            "--batch-runs",
            "31",
            "--progress-every",
            "0",
        ];
        args.extend_from_slice(extra);
        hydrogas(&args)
    };
    let o = run(&[]);
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("progress: "))
        .collect();
    // A line after each batch of 31 runs, and lines while a batch runs (lane groups done).
    let written: std::collections::BTreeSet<u64> = lines
        .iter()
        .filter_map(|l| {
            let (_, after) = l.split_once("run-steps, ")?;
            after.split('/').next()?.parse().ok()
        })
        .collect();
    assert!(
        [31, 62, 93, 124, 155, 186]
            .iter()
            .all(|n| written.contains(n)),
        "{err}"
    );
    let shares: Vec<f64> = lines
        .iter()
        .map(|l| {
            l["progress: ".len()..]
                .split(' ')
                .next()
                .unwrap()
                .parse()
                .unwrap()
        })
        .collect();
    assert!(shares.windows(2).all(|w| w[0] <= w[1]), "{err}");
    assert!(
        lines
            .last()
            .unwrap()
            .starts_with("progress: 100.0 % of the run-steps, 186/186 runs done"),
        "{err}"
    );
    assert!(
        err.contains("186 runs (all ok)"),
        "the closing summary: {err}"
    );
    let o = run(&["-q"]);
    assert!(!String::from_utf8_lossy(&o.stderr).contains("progress:"));
}

/// A location that fills up while results are written (here a file-size limit, `ulimit -f`,
/// with SIGXFSZ ignored so that the write fails as on a full disk) ends the run with exit 1 and
/// a message naming the file, and leaves nothing that looks like results.
#[cfg(unix)]
#[test]
fn a_full_location_fails_clearly_and_leaves_no_part() {
    let dir = tempfile::tempdir().unwrap();
    let s = study("paper_csky_sweep.toml");
    let bin = env!("CARGO_BIN_EXE_hydrogas");
    for (out, extra) in [("p.arrow", ""), ("ds/", "--part-runs 100")] {
        let target = dir.path().join(out);
        let script = format!(
            "ulimit -f 40; trap '' XFSZ; exec '{bin}' run '{s}' -o '{}' --backend cpu -q {extra}",
            target.display()
        );
        let o = Command::new("sh").args(["-c", &script]).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{out}: {err}");
        assert!(
            err.contains("writing results") || err.contains("finishing results"),
            "{err}"
        );
        assert!(
            err.contains(".partial"),
            "the message names the file: {err}"
        );
        let left: Vec<String> = std::fs::read_dir(if out.ends_with('/') {
            target.clone()
        } else {
            dir.path().to_path_buf()
        })
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.') || n.starts_with("part-") || n.ends_with(".arrow"))
        .collect();
        assert!(left.is_empty(), "{out}: {left:?}");
    }
}

/// Analysing a dataset whose shards have not all finished warns, naming what is missing; the
/// warning goes once the last shard is written.
#[test]
fn an_incomplete_dataset_is_analysed_with_a_warning_naming_the_missing_parts() {
    let dir = tempfile::tempdir().unwrap();
    let s = study("paper_csky_sweep.toml");
    let ds = format!("{}/ds/", dir.path().display());
    let shard = |k: &str| run_cpu(&s, &ds, &["--part-runs", "20", "--shard", k]);
    shard("0/3");
    shard("2/3");
    let o = run_ok(&["summarize", &ds, "--by", "speed_kmh"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("incomplete dataset: 7 of 10 parts written (126 of 186 runs, 67.7 %)")
            && err.contains("missing parts 1, 4, 7 of shard 1/3"),
        "{err}"
    );
    shard("1/3");
    let o = run_ok(&["summarize", &ds, "--by", "speed_kmh"]);
    assert!(!String::from_utf8_lossy(&o.stderr).contains("incomplete"));
}

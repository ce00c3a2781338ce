//! Unattended runs: outputs never replace what is not theirs, a dataset holds one study under
//! one set of conditions and one split, analyses refuse mixed or duplicated rows, and a run
//! killed at any point resumes to the same bytes.

mod common;

use common::{hydrogas, run_cpu, study};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Exit status and stderr of a command expected to fail.
fn fails(args: &[&str]) -> (Option<i32>, String) {
    let o = hydrogas(args);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    (o.status.code(), err)
}

/// Every file of a directory (recursively) and its bytes, for before/after comparisons.
fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let t = std::fs::symlink_metadata(&p).unwrap().file_type();
            if t.is_dir() {
                stack.push(p);
            } else if t.is_file() {
                let bytes = std::fs::read(&p).unwrap();
                out.push((p, bytes));
            } else {
                out.push((p, Vec::new()));
            }
        }
    }
    out.sort();
    out
}

/// A dataset's parts and manifests (not its logs and lock files), by name.
fn dataset_files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter_map(|p| {
            let n = p.file_name()?.to_string_lossy().into_owned();
            (n.starts_with("part-") || n.starts_with("_manifest-"))
                .then(|| (n, std::fs::read(&p).unwrap()))
        })
        .collect();
    out.sort();
    out
}

#[cfg(unix)]
fn mkfifo(path: &Path) {
    let ok = Command::new("mkfifo").arg(path).status().unwrap().success();
    assert!(ok, "mkfifo {}", path.display());
}

/// Every command's `-o` and `--plot`: a FIFO, a directory, an input or a second output at the
/// same place is refused (exit 2) and left as it was; a symlink is followed and stays a symlink.
#[cfg(unix)]
#[test]
fn outputs_never_replace_special_files_symlinks_or_inputs() {
    use std::os::unix::fs::FileTypeExt;
    let dir = tempfile::tempdir().unwrap();
    let d = |n: &str| dir.path().join(n).display().to_string();
    std::fs::copy(study("paper_csky_sweep.toml"), d("s.toml")).unwrap();
    std::fs::copy(study("ride_limited_speed.toml"), d("ride.toml")).unwrap();
    let s = d("s.toml");
    let results = d("r.arrow");
    run_cpu(&s, &results, &[]);
    mkfifo(&dir.path().join("fifo"));
    std::fs::create_dir(dir.path().join("sub")).unwrap();
    let before = std::fs::read(&s).unwrap();
    let results_before = std::fs::read(&results).unwrap();
    // (command, its inputs' position, what `-o` is replaced with)
    let commands: Vec<Vec<String>> = vec![
        vec![
            "run".into(),
            s.clone(),
            "--backend".into(),
            "cpu".into(),
            "-q".into(),
        ],
        vec![
            "pareto".into(),
            results.clone(),
            "--minimize".into(),
            "accel_rms_mps2".into(),
            "--minimize".into(),
            "sws_range_m".into(),
        ],
        vec!["summarize".into(), results.clone()],
        vec![
            "plot".into(),
            "sweep".into(),
            results.clone(),
            "--x".into(),
            "control.csky_ns_per_m".into(),
            "--y".into(),
            "accel_rms_mps2".into(),
        ],
        vec!["report".into(), results.clone()],
        vec!["terrain".into(), s.clone(), "--terrain".into(), "0".into()],
        vec!["characteristics".into(), s.clone()],
        vec!["trace".into(), s.clone(), "--run".into(), "0".into()],
        vec!["ride-limit".into(), d("ride.toml")],
    ];
    let mut refused = 0;
    for c in &commands {
        let input = if c[0] == "plot" { &c[2] } else { &c[1] };
        for (out, why) in [
            (d("fifo"), "FIFO"),
            (d("sub"), "directory"),
            (input.clone(), "input"),
        ] {
            if c[0] == "run" && why == "directory" {
                // `run -o DIR` writes a dataset into an existing directory.
                continue;
            }
            let mut args: Vec<&str> = c.iter().map(String::as_str).collect();
            args.extend(["-o", &out]);
            let (code, err) = fails(&args);
            assert_eq!(code, Some(2), "{args:?} ({why}): {err}");
            assert!(err.contains("argument `-o`"), "{args:?}: {err}");
            refused += 1;
        }
    }
    // --plot at a FIFO, or at the same place as -o.
    for (cmd, plot) in [("terrain", d("fifo")), ("terrain", d("same.arrow"))] {
        let (code, err) = fails(&[
            cmd,
            &s,
            "--terrain",
            "0",
            "-o",
            &d("same.arrow"),
            "--plot",
            &plot,
        ]);
        assert_eq!(code, Some(2), "{err}");
        assert!(err.contains("argument `--plot`"), "{err}");
        refused += 1;
    }
    assert!(std::fs::symlink_metadata(d("fifo"))
        .unwrap()
        .file_type()
        .is_fifo());
    assert!(dir.path().join("sub").read_dir().unwrap().next().is_none());
    assert_eq!(std::fs::read(&s).unwrap(), before, "the study is kept");
    assert_eq!(std::fs::read(&results).unwrap(), results_before);
    // A run log that would land on a FIFO is refused before anything runs.
    mkfifo(&dir.path().join("x.arrow.run.json"));
    let (code, err) = fails(&["run", &s, "-o", &d("x.arrow"), "--backend", "cpu", "-q"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("the run log"), "{err}");
    assert!(!dir.path().join("x.arrow").exists());
    // An output inside an input dataset directory would become a stray file of the dataset.
    let ds = d("ds");
    run_cpu(&s, &format!("{ds}/"), &["--part-runs", "100"]);
    let (code, err) = fails(&["summarize", &ds, "-o", &format!("{ds}/summary.arrow")]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("inside the input dataset directory"), "{err}");
    // A symlinked output writes the file it names; the link stays a link.
    std::fs::write(d("target.arrow"), b"old").unwrap();
    std::os::unix::fs::symlink("target.arrow", d("link.arrow")).unwrap();
    run_cpu(&s, &d("link.arrow"), &[]);
    assert!(std::fs::symlink_metadata(d("link.arrow"))
        .unwrap()
        .file_type()
        .is_symlink());
    assert_eq!(
        std::fs::read(d("target.arrow")).unwrap(),
        results_before,
        "the link's target holds the results"
    );
    // /dev/null is written in place: a dry run that keeps nothing, /dev/null stays a device.
    run_cpu(&s, "/dev/null", &[]);
    let null = std::fs::symlink_metadata("/dev/null").unwrap();
    assert!(null.file_type().is_char_device());
    assert!(!Path::new("/dev/null.run.json").exists());
    let hidden: Vec<_> = snapshot(dir.path())
        .into_iter()
        .filter(|(p, _)| p.to_string_lossy().contains(".partial"))
        .collect();
    assert!(hidden.is_empty(), "{hidden:?}");
    eprintln!("{refused} outputs refused");
}

/// A second process on the same shard, or writing the same file, is told it is in use (exit 1)
/// and changes nothing of the first one's work.
#[test]
fn a_shard_or_file_in_use_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let s = study("precharge_robustness.toml");
    let bin = env!("CARGO_BIN_EXE_hydrogas");
    for (out, extra) in [("ds/", vec!["--part-runs", "4608"]), ("one.arrow", vec![])] {
        let target = dir.path().join(out);
        let mut args = vec![
            "run",
            &s,
            "-o",
            target.to_str().unwrap(),
            "--backend",
            "cpu",
            "--threads",
            "1",
            "-q",
        ];
        args.extend(&extra);
        let mut first = Command::new(bin).args(&args).spawn().unwrap();
        let busy = if out.ends_with('/') {
            target.join(".part-000000.arrow.partial")
        } else {
            dir.path().join(".one.arrow.partial")
        };
        let start = Instant::now();
        while !busy.exists() && start.elapsed() < Duration::from_secs(60) {
            std::thread::sleep(Duration::from_millis(20));
        }
        assert!(busy.exists(), "the first run started");
        let mut second = args.clone();
        if out.ends_with('/') {
            second.push("--resume");
        }
        let (code, err) = fails(&second);
        first.kill().unwrap();
        first.wait().unwrap();
        assert_eq!(code, Some(1), "{out}: {err}");
        assert!(
            err.contains("in use") || err.contains("another process"),
            "{err}"
        );
    }
}

/// The dataset identity: another study, split, part size, precision or profile is refused in a
/// dataset directory, before any part is touched; a directory that is not a dataset is not
/// written into; a damaged or foreign part is rewritten on resume; resuming a whole dataset
/// writes nothing.
#[test]
fn a_dataset_holds_one_study_one_split_one_set_of_conditions() {
    let dir = tempfile::tempdir().unwrap();
    let s = study("paper_csky_sweep.toml");
    let ds = format!("{}/ds/", dir.path().display());
    let ds_path = Path::new(&ds);
    run_cpu(&s, &ds, &["--part-runs", "50"]);
    let reference = dataset_files(ds_path);
    let whole = snapshot(ds_path);
    let cases: Vec<(Vec<String>, &str)> =
        vec![
        (
            vec![
                study("passive_vs_semiactive.toml"),
                "--part-runs".into(),
                "50".into(),
                "--shard".into(),
                "0/2".into(),
            ],
            "study: \"passive-vs-semiactive\" for this run, \"paper-csky-sweep\" in the dataset",
        ),
        (
            vec![s.clone(), "--part-runs".into(), "50".into(), "--shard".into(), "0/2".into()],
            "split into 1 shards",
        ),
        (
            vec![s.clone(), "--part-runs".into(), "40".into(), "--resume".into()],
            "part size: parts of 40 runs for this run, parts of 50 runs in the dataset",
        ),
        (
            vec![
                s.clone(),
                "--part-runs".into(),
                "50".into(),
                "--resume".into(),
                "--precision".into(),
                "f64".into(),
            ],
            "precision: f64 for this run, f32 in the dataset",
        ),
        (
            vec![
                s.clone(),
                "--part-runs".into(),
                "50".into(),
                "--resume".into(),
                "--format".into(),
                "parquet".into(),
            ],
            "holds arrow parts of this study; expected parquet (argument `--format`)",
        ),
    ];
    for (extra, says) in &cases {
        let mut args = vec!["run", &extra[0], "-o", &ds, "--backend", "cpu", "-q"];
        args.extend(extra[1..].iter().map(String::as_str));
        let (code, err) = fails(&args);
        assert_eq!(code, Some(2), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
    }
    assert_eq!(snapshot(ds_path), whole, "nothing was touched");
    // Resuming a whole dataset rewrites nothing (a read-only location can be resumed).
    let resume = |extra: &[&str]| {
        let mut e = vec!["--part-runs", "50", "--resume"];
        e.extend(extra);
        run_cpu(&s, &ds, &e)
    };
    resume(&[]);
    assert_eq!(snapshot(ds_path), whole, "a whole dataset is kept as it is");
    // Two flipped bytes in a part, and a part of another computation with the same run ids.
    let p1 = ds_path.join("part-000001.arrow");
    let mut bytes = std::fs::read(&p1).unwrap();
    let n = bytes.len();
    bytes[n / 2] ^= 0x01;
    bytes[n / 2 + 1] ^= 0x80;
    std::fs::write(&p1, &bytes).unwrap();
    let f64_ds = format!("{}/f64/", dir.path().display());
    run_cpu(&s, &f64_ds, &["--part-runs", "50", "--precision", "f64"]);
    std::fs::copy(
        Path::new(&f64_ds).join("part-000002.arrow"),
        ds_path.join("part-000002.arrow"),
    )
    .unwrap();
    resume(&[]);
    assert_eq!(dataset_files(ds_path), reference, "both parts rewritten");
    // A directory that holds other files is not a dataset to write into.
    let other = dir.path().join("notes");
    std::fs::create_dir(&other).unwrap();
    std::fs::write(other.join("notes.txt"), "mine").unwrap();
    let (code, err) = fails(&[
        "run",
        &s,
        "-o",
        &format!("{}/", other.display()),
        "--backend",
        "cpu",
        "-q",
    ]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("holds no hydrogas dataset"), "{err}");
    assert_eq!(std::fs::read_dir(&other).unwrap().count(), 1);
    // A manifest that is not one of ours, and one claiming parts of another shard.
    std::fs::write(ds_path.join("_manifest-0001-of-0002.json"), "{\"a\": 1}").unwrap();
    let (code, err) = fails(&["run", &s, "-o", &ds, "--part-runs", "50", "--resume", "-q"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("not a dataset manifest"), "{err}");
    let text = std::fs::read_to_string(ds_path.join("_manifest-0000-of-0001.json")).unwrap();
    let bad = text.replace("\"part_runs\": 50", "\"part_runs\": 0");
    std::fs::write(ds_path.join("_manifest-0001-of-0002.json"), bad).unwrap();
    let (code, err) = fails(&["summarize", &ds]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("`identity.part_runs`: expected at least 1, got 0"),
        "{err}"
    );
}

/// A measured profile edited between a stop and `--resume` is a different condition.
#[test]
fn a_profile_edited_before_resume_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let road = |amplitude_m: f64| {
        let mut csv = String::from("x_m,z_m\n");
        for i in 0..=400 {
            let x = i as f64 * 0.25;
            csv.push_str(&format!("{x},{}\n", amplitude_m * (x / 3.0).sin()));
        }
        std::fs::write(dir.path().join("road.csv"), csv).unwrap();
    };
    road(0.05);
    let s = dir.path().join("m.toml");
    std::fs::write(
        &s,
        "[study]\nname = \"measured\"\n[terrain]\nkind = \"measured\"\nfile = \"road.csv\"\n[sweep]\nspeed_kmh = [20, 30, 40, 50]\n",
    )
    .unwrap();
    let s = s.display().to_string();
    let ds = format!("{}/ds/", dir.path().display());
    run_cpu(&s, &ds, &["--part-runs", "2", "--shard", "0/2"]);
    road(0.06);
    let shard = |k: &str, extra: &[&str]| {
        let mut args = vec![
            "run",
            &s,
            "-o",
            &ds,
            "--part-runs",
            "2",
            "--shard",
            k,
            "-q",
            "--backend",
            "cpu",
        ];
        args.extend(extra);
        fails(&args)
    };
    let (code, err) = shard("0/2", &["--resume"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("measured profile \"road.csv\" (SHA-256)"),
        "{err}"
    );
    let (code, err) = shard("1/2", &[]);
    assert_eq!(code, Some(2), "the other shard is refused too: {err}");
}

/// Every analysis reads through one reader: mixed studies, a file given twice, a file with its
/// dataset, a stray file of the other format in a dataset, a foreign manifest and a file that
/// is not a result are errors naming the file (exit 2); a part no manifest records is left out
/// with a warning.
#[test]
fn analyses_refuse_mixed_or_duplicated_rows() {
    let dir = tempfile::tempdir().unwrap();
    let d = |n: &str| dir.path().join(n).display().to_string();
    let s = study("paper_csky_sweep.toml");
    run_cpu(&s, &d("a.arrow"), &[]);
    run_cpu(&study("passive_vs_semiactive.toml"), &d("b.arrow"), &[]);
    run_cpu(&s, &d("a64.arrow"), &["--precision", "f64"]);
    run_cpu(&s, &format!("{}/", d("ds")), &["--part-runs", "100"]);
    run_cpu(
        &s,
        &format!("{}/", d("pq")),
        &["--part-runs", "100", "--format", "parquet"],
    );
    std::fs::write(d("notes.txt"), "not results").unwrap();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec![d("a.arrow"), d("b.arrow")],
            "another study or conditions",
        ),
        (
            vec![d("a.arrow"), d("a64.arrow")],
            "precision: f32 in the first, f64 in this one",
        ),
        (vec![d("a.arrow"), d("a.arrow")], "is read twice"),
        (vec![d("a.arrow"), d("ds")], "is also in"),
        (vec![d("ds"), d("pq")], "is also in"),
        (vec![d("notes.txt")], "notes.txt"),
    ];
    let analyses: Vec<Vec<&str>> = vec![
        vec!["summarize"],
        vec![
            "pareto",
            "--minimize",
            "accel_rms_mps2",
            "--minimize",
            "sws_range_m",
            "-o",
        ],
        vec![
            "plot",
            "sweep",
            "--x",
            "control.csky_ns_per_m",
            "--y",
            "accel_rms_mps2",
            "-o",
        ],
    ];
    let out = d("out.x");
    let mut refused = 0;
    for (inputs, says) in &cases {
        for a in &analyses {
            let mut args: Vec<&str> = a.clone();
            if a.last() == Some(&"-o") {
                args.push(&out);
            }
            args.extend(inputs.iter().map(String::as_str));
            let (code, err) = fails(&args);
            assert_eq!(code, Some(2), "{args:?}: {err}");
            assert!(err.contains(says), "{args:?}: {err}");
            refused += 1;
        }
    }
    // Inside a dataset: a stray file of the other format, a foreign manifest.
    let ds = Path::new(&d("ds")).to_path_buf();
    std::fs::copy(d("pq/part-000000.parquet"), ds.join("part-000000.parquet")).unwrap();
    let (code, err) = fails(&["summarize", &d("ds")]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("part-000000.parquet") && err.contains("not one of its parts"),
        "{err}"
    );
    std::fs::remove_file(ds.join("part-000000.parquet")).unwrap();
    std::fs::write(ds.join("_manifest-0005-of-0009.json"), "[1, 2]").unwrap();
    let (code, err) = fails(&["report", &d("ds"), "-o", &d("r.html")]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("_manifest-0005-of-0009.json"), "{err}");
    std::fs::remove_file(ds.join("_manifest-0005-of-0009.json")).unwrap();
    // A part that no manifest records (a run stopped between the two) is left out, loudly.
    let manifest = ds.join("_manifest-0000-of-0001.json");
    let text = std::fs::read_to_string(&manifest).unwrap();
    let mut m: serde_json::Value = serde_json::from_str(&text).unwrap();
    m["parts"].as_object_mut().unwrap().remove("1");
    std::fs::write(&manifest, serde_json::to_string(&m).unwrap()).unwrap();
    let o = hydrogas(&["summarize", &d("ds"), "--by", "speed_kmh"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("part-000001.arrow: not recorded as finished by any manifest"),
        "{err}"
    );
    // A plain directory of result files (no manifests) is read whole, duplicates refused.
    let plain = dir.path().join("plain");
    std::fs::create_dir(&plain).unwrap();
    std::fs::copy(d("a.arrow"), plain.join("results.arrow")).unwrap();
    let o = hydrogas(&["summarize", plain.to_str().unwrap(), "--by", "speed_kmh"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::copy(d("a.arrow"), plain.join("copy.arrow")).unwrap();
    let (code, err) = fails(&["summarize", plain.to_str().unwrap()]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("is also in"), "{err}");
    eprintln!("{refused} mixed analyses refused");
}

/// SIGKILL at ten points of a run (chosen by a fixed generator across the run's time), each
/// followed by `--resume`: the dataset is byte-identical to an uninterrupted run every time.
#[cfg(unix)]
#[test]
fn killed_at_ten_points_then_resumed_gives_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let s = study("iso8608_classes.toml");
    let bin = env!("CARGO_BIN_EXE_hydrogas");
    let args = |out: &Path, resume: bool| {
        let mut a = vec![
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
        ];
        if resume {
            a.push("--resume".into());
        }
        a
    };
    let whole = dir.path().join("whole");
    let start = Instant::now();
    assert!(Command::new(bin)
        .args(args(&whole, false))
        .status()
        .unwrap()
        .success());
    let full = start.elapsed();
    let reference = dataset_files(&whole);
    // A fixed linear congruential sequence of kill times in (2 %, 98 %) of the full run.
    let mut state: u64 = 0x2545_f491_4f6c_dd1d;
    for k in 0..10 {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        let fraction = 0.02 + 0.96 * ((state >> 11) as f64 / (1u64 << 53) as f64);
        let killed = dir.path().join(format!("killed-{k}"));
        let mut child = Command::new(bin)
            .args(args(&killed, false))
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(full.mul_f64(fraction));
        child.kill().unwrap();
        child.wait().unwrap();
        let kept = dataset_files(&killed).len();
        if killed.exists() {
            let o = Command::new(bin)
                .args(args(&killed, true))
                .output()
                .unwrap();
            assert!(
                o.status.success(),
                "resume after kill {k}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
        } else {
            // Killed before the directory was made: a fresh run is the resume.
            assert!(Command::new(bin)
                .args(args(&killed, false))
                .status()
                .unwrap()
                .success());
        }
        eprintln!(
            "kill {k} at {:.0} % of {full:?}: {kept} files kept, resumed",
            100.0 * fraction
        );
        assert_eq!(dataset_files(&killed), reference, "kill {k}");
    }
}

/// A location that fills while a manifest is written leaves no hidden temporary behind.
#[cfg(unix)]
#[test]
fn a_full_location_while_writing_a_manifest_leaves_no_temporary() {
    let dir = tempfile::tempdir().unwrap();
    // A study named at length: its first manifest is over the 512 bytes the location takes.
    let text = std::fs::read_to_string(study("paper_csky_sweep.toml"))
        .unwrap()
        .replace(
            "name = \"paper-csky-sweep\"",
            &format!("name = \"{}\"", "n".repeat(600)),
        );
    let s = dir.path().join("long.toml");
    std::fs::write(&s, text).unwrap();
    let s = s.display().to_string();
    let bin = env!("CARGO_BIN_EXE_hydrogas");
    let target = dir.path().join("ds");
    let script = format!(
        "ulimit -f 1; trap '' XFSZ; exec '{bin}' run '{s}' -o '{}/' --backend cpu -q --part-runs 100",
        target.display()
    );
    let o = Command::new("sh").args(["-c", &script]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("writing the manifest"), "{err}");
    let left: Vec<String> = std::fs::read_dir(&target)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.') || n.starts_with("part-") || n.starts_with("_manifest"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

/// With `-q` a GPU run prints nothing, not even what the Vulkan loader or the driver say on a
/// headless machine (no XDG_RUNTIME_DIR).
#[test]
fn quiet_gpu_runs_print_nothing() {
    if let Err(e) = hydrogas::engine::gpu::GpuEngine::new(true) {
        if std::env::var("HYDROGAS_REQUIRE_GPU").as_deref() == Ok("1") {
            panic!("HYDROGAS_REQUIRE_GPU=1 but no GPU engine: {e}");
        }
        eprintln!("skipping GPU test: {e} (set HYDROGAS_REQUIRE_GPU=1 to make this a failure)");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("g.arrow");
    let o = Command::new(env!("CARGO_BIN_EXE_hydrogas"))
        .args([
            "run",
            &study("paper_csky_sweep.toml"),
            "-o",
            out.to_str().unwrap(),
            "--backend",
            "gpu",
            "-q",
        ])
        .env_remove("XDG_RUNTIME_DIR")
        .output()
        .unwrap();
    assert!(o.status.success());
    assert_eq!(String::from_utf8_lossy(&o.stderr), "", "nothing on stderr");
}

/// A FIFO among a dataset's files, or at a run log a report reads, is never opened: the dataset
/// is refused (a reader would wait on it, a resume would rename over it) and the report goes on
/// without the log; the report is not written over the log it reads.
#[cfg(unix)]
#[test]
fn fifos_among_the_inputs_are_never_opened() {
    let dir = tempfile::tempdir().unwrap();
    let d = |n: &str| dir.path().join(n).display().to_string();
    let s = study("paper_csky_sweep.toml");
    let ds = d("ds");
    run_cpu(&s, &format!("{ds}/"), &["--part-runs", "100"]);
    mkfifo(&dir.path().join("ds").join("part-000007.arrow"));
    for args in [
        vec!["summarize", ds.as_str()],
        vec![
            "run",
            &s,
            "-o",
            &ds,
            "--part-runs",
            "100",
            "--resume",
            "--backend",
            "cpu",
            "-q",
        ],
    ] {
        let (code, err) = fails(&args);
        assert_eq!(code, Some(2), "{args:?}: {err}");
        assert!(err.contains("is a special file"), "{err}");
    }
    let results = d("r.arrow");
    run_cpu(&s, &results, &[]);
    let (code, err) = fails(&["report", &results, "-o", &d("r.arrow.run.json")]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("is an input"), "{err}");
    std::fs::remove_file(d("r.arrow.run.json")).unwrap();
    mkfifo(&dir.path().join("r.arrow.run.json"));
    let o = hydrogas(&["report", &results, "-o", &d("report.html")]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

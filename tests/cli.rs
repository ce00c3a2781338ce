//! The command line end to end: bundled studies, determinism, exit codes and error messages.

mod common;

use arrow::array::{Array, Float64Array, UInt32Array};
use common::{f64_col, hydrogas, run_ok, str_col, study, table};
use std::path::PathBuf;
use std::process::Command;

fn tmp(dir: &tempfile::TempDir, name: &str) -> PathBuf {
    dir.path().join(name)
}

/// Metrics that count samples: where they are small, a threshold crossing moving across a sample
/// boundary changes them by one sample at entry and one at exit, more than 1e-3 of the value.
const SAMPLE_COUNT_METRICS: [&str; 4] = [
    "stop_time_fraction",
    "airborne_fraction",
    "valve_clipped_fraction",
    "valve_open_fraction",
];

#[test]
fn completions_man_pages_and_the_version_are_generated() {
    let text = |args: &[&str]| String::from_utf8(run_ok(args).stdout).unwrap();
    // Every shell's script completes the commands and their options.
    for (shell, marker) in [
        ("bash", "_hydrogas()"),
        ("zsh", "#compdef hydrogas"),
        ("fish", "complete -c hydrogas"),
        ("elvish", "edit:completion:arg-completer[hydrogas]"),
        ("powershell", "Register-ArgumentCompleter"),
    ] {
        let script = text(&["completions", shell]);
        assert!(script.contains(marker), "{shell}: {marker}");
        for word in ["sensitivity", "ride-limit", "report", "robust", "points"] {
            assert!(script.contains(word), "{shell} lacks {word}");
        }
    }
    // The tool's page lists the commands; a command's page is its own, options documented.
    let page = text(&["man"]);
    assert!(
        page.starts_with(".ie") || page.contains(".TH hydrogas 1"),
        "{page}"
    );
    assert!(page.contains("optimize") && page.contains("completions"));
    let sweep = text(&["man", "plot", "sweep"]);
    assert!(
        sweep.contains(".TH hydrogas\\-plot\\-sweep 1")
            || sweep.contains(".TH hydrogas-plot-sweep 1"),
        "{sweep}"
    );
    assert!(
        sweep.contains("One series per value of this column"),
        "{sweep}"
    );
    let o = hydrogas(&["man", "plot", "swep"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("`swep` is not a command of `hydrogas plot`; did you mean `sweep`?"),
        "{err}"
    );
    // --version names the commit, the processor's SIMD and wgpu; -V the version and commit.
    let long = text(&["--version"]);
    assert!(
        long.starts_with(&format!("hydrogas {} (commit ", env!("CARGO_PKG_VERSION"))),
        "{long}"
    );
    assert!(
        long.contains("SIMD: this processor runs ") && long.contains("wgpu 30."),
        "{long}"
    );
    let short = text(&["-V"]);
    assert!(
        short.contains("(commit ") && !short.contains("wgpu"),
        "{short}"
    );
}

#[test]
fn paper_sweep_runs_and_f32_agrees_with_f64() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (tmp(&dir, "f32.arrow"), tmp(&dir, "f64.arrow"));
    let s = study("paper_csky_sweep.toml");
    run_ok(&["run", &s, "-o", a.to_str().unwrap(), "--backend", "cpu"]);
    run_ok(&[
        "run",
        &s,
        "-o",
        b.to_str().unwrap(),
        "--backend",
        "cpu",
        "--precision",
        "f64",
    ]);
    let (ta, tb) = (table(&a), table(&b));
    assert_eq!(ta.num_rows(), 31 * 6);
    // One row per (Csky, speed).
    let csky = f64_col(&ta, "control.csky_ns_per_m");
    let speed = f64_col(&ta, "speed_kmh");
    let mut pairs: Vec<(i64, i64)> = (0..ta.num_rows())
        .map(|i| (csky.value(i) as i64, speed.value(i) as i64))
        .collect();
    pairs.sort();
    pairs.dedup();
    assert_eq!(pairs.len(), 186);
    assert_eq!(pairs.first(), Some(&(0, 10)));
    assert_eq!(pairs.last(), Some(&(30000, 60)));
    let status = str_col(&ta, "status");
    assert!((0..ta.num_rows()).all(|i| status.value(i) == "ok"));
    let steps = ta
        .column_by_name("steps")
        .unwrap()
        .as_any()
        .downcast_ref::<UInt32Array>()
        .unwrap()
        .clone();
    let comfort = hydrogas::metrics::comfort::COMFORT_METRICS;
    for name in hydrogas::metrics::FLOAT_METRICS
        .iter()
        .chain(&comfort)
        .copied()
    {
        let (x, y) = (f64_col(&ta, name), f64_col(&tb, name));
        assert_eq!(x.null_count(), 0, "{name} has nulls in ok rows");
        for i in 0..ta.num_rows() {
            let (u, v) = (x.value(i), y.value(i));
            assert!(u.is_finite(), "{name} row {i} is {u}");
            let relative = (u - v).abs() <= 1e-3 * v.abs().max(1e-9);
            let ok = if SAMPLE_COUNT_METRICS.contains(&name) {
                relative || (u - v).abs() <= 2.0 / steps.value(i) as f64 + 1e-12
            } else if name == "accel_peak_mps2" || name == "shock_peak_g" || name == "crest_factor"
            {
                // A stop impact lasts ~10 ms, 20 samples: a sub-step shift of its timing moves the
                // sampled peak by up to (π/40)²/2 ≈ 3e-3; 2e-3 is what f32 must hold.
                (u - v).abs() <= 2e-3 * v.abs()
            } else {
                relative
            };
            assert!(ok, "{name} row {i}: f32 {u} vs f64 {v}");
        }
    }
}

#[test]
fn output_bytes_do_not_depend_on_threads_or_batches() {
    let dir = tempfile::tempdir().unwrap();
    let s = study("passive_vs_semiactive.toml");
    let mut files = Vec::new();
    for (i, extra) in [
        vec!["--threads", "1"],
        vec!["--threads", "2"],
        vec!["--threads", "2", "--batch-runs", "5"],
    ]
    .iter()
    .enumerate()
    {
        let out = tmp(&dir, &format!("{i}.arrow"));
        let mut args = vec![
            "run",
            &s,
            "-o",
            out.to_str().unwrap(),
            "--backend",
            "cpu",
            "-q",
        ];
        args.extend(extra.iter());
        let args: Vec<&str> = args.iter().map(|x| &**x).collect();
        run_ok(&args);
        files.push(std::fs::read(&out).unwrap());
    }
    assert_eq!(files[0], files[1], "1 vs 2 threads");
    // The file's record batches have a fixed size, whatever the compute batch.
    assert_eq!(files[0], files[2], "batches of 5 runs");
}

#[test]
fn skyhook_beats_the_passive_unit_on_rms_acceleration() {
    let dir = tempfile::tempdir().unwrap();
    let out = tmp(&dir, "pvs.arrow");
    run_ok(&[
        "run",
        &study("passive_vs_semiactive.toml"),
        "-o",
        out.to_str().unwrap(),
        "-q",
    ]);
    let t = table(&out);
    let variant = str_col(&t, "variant");
    let speed = f64_col(&t, "speed_kmh");
    let rms = f64_col(&t, "accel_rms_mps2");
    let at = |v: &str, s: f64| {
        (0..t.num_rows())
            .find(|&i| variant.value(i) == v && speed.value(i) == s)
            .map(|i| rms.value(i))
            .unwrap()
    };
    for s in [10.0, 20.0, 30.0, 40.0, 50.0, 60.0] {
        let passive = at("passive", s);
        for v in ["skyhook-pid-valve", "skyhook-ideal-valve"] {
            assert!(
                at(v, s) < passive,
                "{v} at {s} km/h: {} vs passive {passive}",
                at(v, s)
            );
        }
    }
}

fn write_study(dir: &tempfile::TempDir, text: &str) -> PathBuf {
    let p = tmp(dir, "study.toml");
    std::fs::write(&p, text).unwrap();
    p
}

const MINIMAL: &str = "[study]\nname = \"t\"\n[terrain]\nkind = \"half-sine-bump\"\nlength_m = 1.0\nheight_m = 0.05\n";

fn expect_input_error(args: &[&str], needles: &[&str]) {
    let out = hydrogas(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: message lacks `{n}`: {err}");
    }
}

#[test]
fn misspelt_key_exits_2_naming_file_and_key() {
    let dir = tempfile::tempdir().unwrap();
    let p = write_study(
        &dir,
        &format!("{MINIMAL}[vehicle]\nsprung_mas_kg = 4100.0\n"),
    );
    let ps = p.to_str().unwrap();
    expect_input_error(
        &["check", ps],
        &[
            ps,
            "sprung_mas_kg",
            "expected",
            "line 8",
            "did you mean `sprung_mass_kg`?",
        ],
    );
}

#[test]
fn negative_mass_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let p = write_study(
        &dir,
        &format!("{MINIMAL}[vehicle]\nsprung_mass_kg = -4100.0\n"),
    );
    let ps = p.to_str().unwrap();
    let o = tmp(&dir, "o.arrow");
    expect_input_error(
        &["run", ps, "-o", o.to_str().unwrap()],
        &[ps, "vehicle.sprung_mass_kg", "expected a positive mass"],
    );
    assert!(!o.exists());
}

#[test]
fn dt_above_the_stability_bound_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let p = write_study(&dir, &format!("{MINIMAL}[simulation]\ndt_s = 0.05\n"));
    let ps = p.to_str().unwrap();
    expect_input_error(
        &["check", ps],
        &[ps, "simulation.dt_s", "expected a step of at most"],
    );
}

#[test]
fn missing_study_exits_2() {
    expect_input_error(
        &["check", "no/such/study.toml"],
        &["no/such/study.toml", "cannot read"],
    );
}

#[test]
fn unwritable_output_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let p = write_study(&dir, MINIMAL);
    let o = "/nonexistent-dir/out.arrow";
    expect_input_error(
        &["run", p.to_str().unwrap(), "-o", o],
        &[o, "-o", "expected a writable path"],
    );
}

#[test]
fn unknown_sweep_path_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let p = write_study(
        &dir,
        &format!("{MINIMAL}[sweep]\n\"control.csky\" = [1.0, 2.0]\n"),
    );
    let ps = p.to_str().unwrap();
    expect_input_error(&["check", ps], &[ps, "control.csky", "not a parameter"]);
}

#[test]
fn failed_designs_keep_their_rows_with_a_status() {
    let dir = tempfile::tempdir().unwrap();
    let p = write_study(
        &dir,
        &format!("{MINIMAL}[sweep]\n\"suspension.precharge_pa\" = [0.5e6, 7.0e6]\n\"vehicle.unsprung_mass_kg\" = [-1.0, 380.0]\n"),
    );
    let o = tmp(&dir, "o.arrow");
    run_ok(&["run", p.to_str().unwrap(), "-o", o.to_str().unwrap(), "-q"]);
    let t = table(&o);
    let status: Vec<String> = (0..t.num_rows())
        .map(|i| str_col(&t, "status").value(i).to_string())
        .collect();
    assert_eq!(status, ["invalid", "no_equilibrium", "invalid", "ok"]);
    let rms = f64_col(&t, "accel_rms_mps2");
    assert!(rms.is_null(0) && rms.is_null(1) && rms.is_null(2) && rms.is_valid(3));
}

#[test]
fn check_prints_the_plan() {
    let out = hydrogas(&["check", &study("paper_csky_sweep.toml")]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for needle in ["runs       186", "run-steps", "KiB of results", "estimate"] {
        assert!(text.contains(needle), "missing {needle}: {text}");
    }
}

#[test]
fn characteristics_writes_the_curves_and_the_table() {
    let dir = tempfile::tempdir().unwrap();
    let o = tmp(&dir, "ch.arrow");
    let out = hydrogas(&[
        "characteristics",
        &study("paper_csky_sweep.toml"),
        "-o",
        o.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    for needle in [
        "critical damping",
        "body natural frequency",
        "relief cracks",
        "20 000",
    ] {
        assert!(text.contains(needle), "missing {needle}: {text}");
    }
    let t = table(&o);
    let curve = str_col(&t, "curve");
    for c in ["force_deflection", "pressure_flow", "rig"] {
        assert!(
            (0..t.num_rows()).any(|i| curve.value(i) == c),
            "no {c} curve"
        );
    }
}

#[test]
fn gpu_backend_without_an_adapter_fails_with_exit_1() {
    let dir = tempfile::tempdir().unwrap();
    let p = write_study(&dir, MINIMAL);
    let o = tmp(&dir, "o.arrow");
    // No Metal adapter exists on Linux or Windows, so this asks for an adapter that is not there.
    let out = Command::new(env!("CARGO_BIN_EXE_hydrogas"))
        .args([
            "run",
            p.to_str().unwrap(),
            "-o",
            o.to_str().unwrap(),
            "--backend",
            "gpu",
        ])
        .env(
            "WGPU_BACKEND",
            if cfg!(target_os = "macos") {
                "dx12"
            } else {
                "metal"
            },
        )
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("no GPU adapter"));
    assert!(!o.exists());
}

#[test]
fn gpu_backend_rejects_f64() {
    let dir = tempfile::tempdir().unwrap();
    let p = write_study(&dir, MINIMAL);
    let o = tmp(&dir, "o.arrow");
    expect_input_error(
        &[
            "run",
            p.to_str().unwrap(),
            "-o",
            o.to_str().unwrap(),
            "--backend",
            "gpu",
            "--precision",
            "f64",
        ],
        &["--precision", "f32"],
    );
}

/// Each row of a per-station column of the seven-station in-plane model.
fn per_station(t: &arrow::record_batch::RecordBatch, name: &str) -> Vec<Vec<f64>> {
    let lists = t
        .column_by_name(name)
        .unwrap_or_else(|| panic!("column {name}"))
        .as_any()
        .downcast_ref::<arrow::array::FixedSizeListArray>()
        .unwrap()
        .clone();
    assert_eq!(lists.value_length(), 7, "{name}");
    (0..t.num_rows())
        .map(|i| {
            let v = lists.value(i);
            let v = v.as_any().downcast_ref::<Float64Array>().unwrap();
            v.iter().map(|x| x.unwrap()).collect()
        })
        .collect()
}

#[test]
fn in_plane_studies_run_with_per_station_columns() {
    let dir = tempfile::tempdir().unwrap();
    for (name, rows) in [("in_plane_bump.toml", 12), ("in_plane_sine.toml", 72)] {
        let out = tmp(&dir, "ip.arrow");
        run_ok(&["run", &study(name), "-o", out.to_str().unwrap(), "-q"]);
        let t = table(&out);
        assert_eq!(t.num_rows(), rows, "{name}");
        let status = str_col(&t, "status");
        assert!((0..t.num_rows()).all(|i| status.value(i) == "ok"), "{name}");
        // The row's column is the largest over its stations.
        let max = f64_col(&t, "sws_range_m");
        for (i, v) in per_station(&t, "sws_range_m_per_station")
            .iter()
            .enumerate()
        {
            let m = v.iter().copied().fold(f64::MIN, f64::max);
            assert_eq!(m, max.value(i));
        }
        for c in ["pitch_rate_rms_radps", "pitch_accel_peak_radps2"] {
            assert_eq!(f64_col(&t, c).null_count(), 0);
        }
        // Every station's static travel, front first; the row's scalar is the front station's
        // (the unit the design is linearised by), from the quarter-car solve at its load share.
        let front = f64_col(&t, "static_travel_m");
        for (i, v) in per_station(&t, "static_travel_m_per_station")
            .iter()
            .enumerate()
        {
            assert!(v.iter().all(|&d| d > 0.0), "{name} row {i}");
            let d0 = v[0];
            assert!(
                (d0 - front.value(i)).abs() <= 1e-9 * d0,
                "{name} row {i}: {d0} vs {}",
                front.value(i)
            );
        }
        std::fs::remove_file(&out).unwrap();
    }
}

#[test]
fn a_reader_closing_the_pipe_ends_the_output_quietly() {
    use std::process::Stdio;
    let mut child = Command::new(env!("CARGO_BIN_EXE_hydrogas"))
        .args(["check", &study("paper_csky_sweep.toml")])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert!(out.status.success(), "{:?} {err}", out.status);
}

/// Standard output of a successful command, as text.
fn stdout_of(args: &[&str]) -> String {
    String::from_utf8(run_ok(args).stdout).unwrap()
}

/// Standard output of a successful command, parsed as JSON.
fn json_of(args: &[&str]) -> serde_json::Value {
    let text = stdout_of(args);
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{args:?}: not JSON ({e}): {text}"))
}

/// The whitespace-separated words of the line that starts with `key`.
fn words_after(text: &str, key: &str) -> Vec<String> {
    let line = text
        .lines()
        .find(|l| l.starts_with(key))
        .unwrap_or_else(|| panic!("no line `{key}` in\n{text}"));
    line[key.len()..]
        .split_whitespace()
        .map(str::to_string)
        .collect()
}

fn close(a: f64, b: f64, relative: f64) -> bool {
    (a - b).abs() <= relative * a.abs().max(b.abs()) + 1e-12
}

#[test]
fn check_and_info_print_the_same_numbers_as_json() {
    let s = study("paper_csky_sweep.toml");
    let text = stdout_of(&["check", &s]);
    let json = json_of(&["check", &s, "--json"]);
    let first = |key: &str| words_after(&text, key)[0].parse::<u64>().unwrap();
    assert_eq!(json["designs"], first("designs"));
    assert_eq!(json["terrains"], first("terrains"));
    assert_eq!(json["runs"], first("runs"));
    assert_eq!(json["run_steps"], first("steps"));
    // "memory     12.9 MiB (13535232 B) estimated on the CPU engine in f32: ..."
    let memory = words_after(&text, "memory");
    let bytes: u64 = memory[2].trim_start_matches('(').parse().unwrap();
    assert_eq!(json["memory_bytes"]["cpu_f32"], bytes);
    let speeds = words_after(&text, "speeds");
    assert_eq!(
        json["speeds_kmh"].as_array().unwrap().len(),
        speeds[0].parse::<usize>().unwrap()
    );
    let estimate = &json["estimate"];
    assert!(estimate["seconds"].as_f64().unwrap() > 0.0, "{estimate}");
    assert_eq!(estimate["lower_bound"], false);
    assert_eq!(json["warnings"].as_array().unwrap().len(), 0);
    // -q: a valid study prints nothing at all.
    let quiet = hydrogas(&["check", &s, "-q"]);
    assert!(quiet.status.success() && quiet.stdout.is_empty() && quiet.stderr.is_empty());

    let text = stdout_of(&["info", "--threads", "2"]);
    let json = json_of(&["info", "--threads", "2", "--json"]);
    assert_eq!(json["cpu_threads"], 2);
    assert!(text.contains("cpu engine: 2 threads"), "{text}");
    let adapters = text
        .lines()
        .filter(|l| l.starts_with("gpu adapter "))
        .count();
    assert_eq!(json["gpu_adapters"].as_array().unwrap().len(), adapters);
    assert!(text.contains(&format!("f32 runs {} per lane group", json["cpu_lanes"])));
}

#[test]
fn bench_reports_its_measurements_as_json() {
    let json = json_of(&[
        "bench",
        "--cpu-only",
        "--sizes",
        "32,64",
        "--steps",
        "100",
        "--models",
        "quarter-car",
        "--json",
    ]);
    let m = json["measurements"].as_array().unwrap();
    assert_eq!(m.len(), 4, "{json}");
    for (row, (engine, runs)) in m.iter().zip([
        ("cpu f32", 32),
        ("cpu f64", 32),
        ("cpu f32", 64),
        ("cpu f64", 64),
    ]) {
        assert_eq!(row["engine"], engine);
        assert_eq!(row["runs"], runs);
        assert_eq!(row["run_steps"], runs * 100);
        let rate = row["run_steps_per_s"].as_f64().unwrap();
        let seconds = row["seconds"].as_f64().unwrap();
        assert!(close(rate * seconds, (runs * 100) as f64, 1e-9), "{row}");
    }
    assert_eq!(json["steps_per_run"], 100);
    // The text table has the same rows, runs and run-steps.
    let text = stdout_of(&[
        "bench",
        "--cpu-only",
        "--sizes",
        "32",
        "--steps",
        "100",
        "--models",
        "quarter-car",
    ]);
    for engine in ["cpu f32", "cpu f64"] {
        let w = words_after(&text, engine);
        assert_eq!((w[0].as_str(), w[1].as_str()), ("32", "3200"), "{text}");
    }
}

#[test]
fn pareto_and_summarize_print_the_same_numbers_as_json() {
    let dir = tempfile::tempdir().unwrap();
    let results = tmp(&dir, "sweep.arrow");
    let r = results.to_str().unwrap();
    common::run_cpu(&study("paper_csky_sweep.toml"), r, &[]);
    let args = [
        "pareto",
        r,
        "--minimize",
        "accel_rms_mps2",
        "--minimize",
        "sws_range_m",
        "--by",
        "speed_kmh",
        "--rows",
        "50",
    ];
    // Without -o the fronts are printed and nothing is written.
    let text = stdout_of(&args);
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2, "{text}");
    let json = json_of(&[&args[..], &["--json"]].concat());
    let groups = json["groups"].as_array().unwrap();
    let headers: Vec<&str> = text.lines().filter(|l| l.contains(": front of ")).collect();
    assert_eq!(groups.len(), headers.len());
    assert!(groups.len() >= 2, "{text}");
    let mut members_seen = 0;
    for (g, header) in groups.iter().zip(&headers) {
        // "speed_kmh = 10: front of 7 (167 ranked of 167 rows); hypervolume 1.2e-2 against ..."
        let front: u64 = header
            .split("front of ")
            .nth(1)
            .unwrap()
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert_eq!(g["front"], front);
        let hv: f64 = header
            .split("hypervolume ")
            .nth(1)
            .unwrap()
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!(
            close(g["hypervolume"].as_f64().unwrap(), hv, 1e-5),
            "{header}"
        );
        match header.split("knee at run_id ").nth(1) {
            Some(k) => assert_eq!(g["knee"], k.trim().parse::<u64>().unwrap()),
            None => assert_eq!(g["knee"], serde_json::Value::Null, "{header}"),
        }
        // The members in the printed order, with their objectives.
        let start = text.lines().position(|l| l == *header).unwrap() + 2;
        for (member, line) in g["members"]
            .as_array()
            .unwrap()
            .iter()
            .zip(text.lines().skip(start))
        {
            let cells: Vec<&str> = line.split_whitespace().collect();
            assert_eq!(member["id"], cells[0].parse::<u64>().unwrap(), "{line}");
            for (k, cell) in cells[1..3].iter().enumerate() {
                let v = member["objectives"][k].as_f64().unwrap();
                assert!(
                    (v - cell.parse::<f64>().unwrap()).abs() <= 5e-7,
                    "{line}: {v}"
                );
            }
            assert_eq!(member["knee"], cells.last() == Some(&"*"), "{line}");
            members_seen += 1;
        }
    }
    assert!(members_seen >= 4);
    assert_eq!(json["id_column"], "run_id");
    assert_eq!(json["output"], serde_json::Value::Null);
    // -q with -o: the file, and nothing printed.
    let ranked = tmp(&dir, "ranked.arrow");
    let quiet = hydrogas(&[&args[..], &["-o", ranked.to_str().unwrap(), "-q"]].concat());
    assert!(quiet.status.success() && quiet.stdout.is_empty() && quiet.stderr.is_empty());
    assert_eq!(table(&ranked).num_rows(), 186);

    // summarize: the groups, their design factor, runs and statistics.
    let args = ["summarize", r, "--rows", "5"];
    let text = stdout_of(&args);
    let json = json_of(&[&args[..], &["--json"]].concat());
    let lines: Vec<&str> = text.lines().collect();
    let header: Vec<&str> = lines[0].split_whitespace().collect();
    assert_eq!(
        &header[..3],
        &["design_id", "control.csky_ns_per_m", "ok/runs"],
        "{text}"
    );
    let groups = json["groups"].as_array().unwrap();
    assert_eq!(groups.len(), 5);
    assert_eq!(json["groups_total"], 31);
    for (g, line) in groups.iter().zip(&lines[1..]) {
        let cells: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(g["key"]["design_id"], cells[0].parse::<u64>().unwrap());
        let csky = g["factors"]["control.csky_ns_per_m"].as_f64().unwrap();
        assert!(close(csky, cells[1].parse().unwrap(), 1e-6), "{line}");
        assert_eq!(format!("{}/{}", g["runs_ok"], g["runs"]), cells[2]);
        let mut k = 3;
        for m in ["accel_rms_mps2", "sws_range_m"] {
            for s in ["mean", "std", "p95", "worst"] {
                let v = g["statistics"][m][s].as_f64().unwrap();
                assert!(
                    close(v, cells[k].parse().unwrap(), 1e-4),
                    "{m} {s}: {v} vs {}",
                    cells[k]
                );
                k += 1;
            }
        }
    }
    let quiet = hydrogas(&["summarize", r, "-q"]);
    assert!(quiet.status.success() && quiet.stdout.is_empty() && quiet.stderr.is_empty());
    // A mistyped column or metric is a bad argument that names what was meant.
    let svg = tmp(&dir, "sweep.svg");
    for (args, needles) in [
        (
            vec![
                "pareto",
                r,
                "--minimize",
                "accel_rms_mps",
                "--minimize",
                "sws_range_m",
            ],
            vec![
                "argument `--minimize`",
                "`accel_rms_mps`",
                "did you mean `accel_rms_mps2`?",
            ],
        ),
        (
            vec![
                "pareto",
                r,
                "--minimize",
                "accel_rms_mps2",
                "--maximize",
                "sws_range_m",
                "--where",
                "speed_kmhh > 10",
            ],
            vec!["argument `--where`", "did you mean `speed_kmh`?"],
        ),
        (
            vec!["summarize", r, "--metrics", "sws_rnage_m"],
            vec!["argument `--metrics`", "did you mean `sws_range_m`?"],
        ),
        (
            vec!["summarize", r, "--by", "csky_ns_per_m"],
            vec!["argument `--by`", "did you mean `control.csky_ns_per_m`?"],
        ),
        (
            vec![
                "plot",
                "sweep",
                r,
                "--x",
                "control.csyk_ns_per_m",
                "--y",
                "accel_rms_mps2",
                "-o",
                svg.to_str().unwrap(),
            ],
            vec!["argument `--x`", "did you mean `control.csky_ns_per_m`?"],
        ),
    ] {
        expect_input_error(&args, &needles);
    }
}

#[test]
fn index_axes_are_integer_columns_and_other_numbers_stay_floats() {
    use arrow::datatypes::DataType;
    let dir = tempfile::tempdir().unwrap();
    let s = write_study(
        &dir,
        "[study]\nname = \"t\"\n[terrain]\nkind = \"iso8608\"\nclass = \"C\"\nlength_m = 200.0\n\
         [sweep]\n\"terrain.realisation\" = { from = 0, to = 3, steps = 4 }\n\
         \"control.csky_ns_per_m\" = [0, 5000]\nspeed_kmh = [20]\n",
    );
    let out = tmp(&dir, "r.arrow");
    common::run_cpu(s.to_str().unwrap(), out.to_str().unwrap(), &[]);
    let t = table(&out);
    let schema = t.schema();
    assert_eq!(
        schema
            .field_with_name("terrain.realisation")
            .unwrap()
            .data_type(),
        &DataType::Int64
    );
    // A float parameter given whole numbers is still a float column.
    assert_eq!(
        schema
            .field_with_name("control.csky_ns_per_m")
            .unwrap()
            .data_type(),
        &DataType::Float64
    );
    let r = t
        .column_by_name("terrain.realisation")
        .unwrap()
        .as_any()
        .downcast_ref::<arrow::array::Int64Array>()
        .unwrap()
        .clone();
    let mut seen: Vec<i64> = r.iter().flatten().collect();
    seen.sort();
    seen.dedup();
    assert_eq!(seen, [0, 1, 2, 3]);
    // Grouped, filtered and printed as integers.
    let o = out.to_str().unwrap();
    let json = json_of(&["summarize", o, "--by", "terrain.realisation", "--json"]);
    let keys: Vec<_> = json["groups"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| g["key"]["terrain.realisation"].clone())
        .collect();
    assert_eq!(keys, [0, 1, 2, 3].map(serde_json::Value::from));
    let json = json_of(&[
        "pareto",
        o,
        "--minimize",
        "accel_rms_mps2",
        "--minimize",
        "sws_range_m",
        "--where",
        "terrain.realisation >= 2",
        "--by",
        "terrain.realisation",
        "--json",
    ]);
    assert_eq!(json["ranked"], 4, "{json}");
    let groups: Vec<_> = json["groups"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| g["group"]["value"].clone())
        .collect();
    assert_eq!(groups, [2, 3].map(serde_json::Value::from));
}

#[test]
fn an_in_plane_design_with_another_number_of_stations_is_refused_before_it_runs() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(study("in_plane_bump.toml")).unwrap()
        + "\n[[variant]]\nname = \"five\"\n\"in_plane.station_positions_m\" = [1.6, 0.8, 0.0, -0.8, -1.6]\n";
    let s = write_study(&dir, &text);
    let out = tmp(&dir, "r.arrow");
    expect_input_error(
        &[
            "run",
            s.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--backend",
            "cpu",
        ],
        &[
            "in_plane.station_positions_m",
            "one value per station",
            "expected 7 positions, got 5",
        ],
    );
    assert!(!out.exists());
}

#[test]
fn a_mistyped_metric_of_the_optimiser_or_a_robust_front_names_the_metric_meant() {
    let dir = tempfile::tempdir().unwrap();
    let results = tmp(&dir, "sweep.arrow");
    let r = results.to_str().unwrap();
    common::run_cpu(&study("paper_csky_sweep.toml"), r, &[]);
    expect_input_error(
        &[
            "pareto",
            r,
            "--minimize",
            "accel_rms_mps2",
            "--minimize",
            "sws_range_m",
            "--minimize",
            "speed_kmh",
            "--robust",
            "p95",
        ],
        &["`speed_kmh` is not a metric"],
    );
    let opt = format!("{}/opt/", dir.path().display());
    expect_input_error(
        &[
            "optimize",
            &study("optimize_skyhook.toml"),
            "-o",
            &opt,
            "--minimize",
            "accel_rms_mp2",
            "--minimize",
            "sws_range_m",
        ],
        &["`accel_rms_mp2` is not a metric; did you mean `accel_rms_mps2`?"],
    );
    expect_input_error(
        &[
            "sensitivity",
            &study("sensitivity_skyhook.toml"),
            "-o",
            &opt,
            "--metric",
            "sws_rnage_m",
            "--indices",
            tmp(&dir, "i.arrow").to_str().unwrap(),
        ],
        &["`sws_rnage_m` is not a metric; did you mean `sws_range_m`?"],
    );
}

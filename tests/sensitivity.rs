//! Global sensitivity: Saltelli's and Morris' designs, the Sobol' and Morris estimators against
//! analytic values, and `hydrogas sensitivity` (runs as a dataset, shards, determinism, errors).

mod common;

use arrow::array::Array;
use common::{hydrogas, run_ok, str_col, table};
use hydrogas::analysis::sensitivity::{morris_effects, sobol_indices, Bootstrap};
use hydrogas::study::sample::{self, SampleSpec, Sampler};
use std::f64::consts::PI;

fn spec(text: &str) -> SampleSpec {
    let t: toml::Table = toml::from_str(text).unwrap();
    sample::parse(t["sample"].as_table().unwrap()).unwrap()
}

fn spec_err(text: &str) -> String {
    let t: toml::Table = toml::from_str(text).unwrap();
    sample::parse(t["sample"].as_table().unwrap()).unwrap_err()
}

/// The factor values of every point of a design (through the distributions' quantiles).
fn design(spec: &SampleSpec, seed: u64) -> Vec<Vec<f64>> {
    let s = Sampler::new(spec, seed);
    (0..s.count())
        .map(|p| {
            spec.factors
                .iter()
                .enumerate()
                .map(|(d, f)| f.distribution.quantile(s.unit(p, d)).as_float().unwrap())
                .collect()
        })
        .collect()
}

const BOOT: Bootstrap = Bootstrap {
    resamples: 200,
    confidence: 0.95,
    seed: 11,
};

/// Ishigami & Homma (1990): f = sin x1 + a sin² x2 + b x3⁴ sin x1 on [−π, π]³, with
/// V1 = (1 + b π⁴/5)²/2, V2 = a²/8, V3 = 0, V13 = 8 b² π⁸/225 (Sobol' & Levitan 1999).
fn ishigami(x: &[f64]) -> f64 {
    let (a, b) = (7.0, 0.1);
    x[0].sin() + a * x[1].sin().powi(2) + b * x[2].powi(4) * x[0].sin()
}

/// (S1, ST, S13) of the Ishigami function, a = 7 and b = 0.1, from its partial variances.
fn ishigami_analytic() -> ([f64; 3], [f64; 3], f64) {
    let (a, b) = (7.0f64, 0.1f64);
    let v1 = 0.5 * (1.0 + b * PI.powi(4) / 5.0).powi(2);
    let v2 = a * a / 8.0;
    let v13 = 8.0 * b * b * PI.powi(8) / 225.0;
    let v = v1 + v2 + v13;
    (
        [v1 / v, v2 / v, 0.0],
        [(v1 + v13) / v, v2 / v, v13 / v],
        v13 / v,
    )
}

fn ishigami_spec(n: usize, second_order: bool) -> SampleSpec {
    let f = "{ distribution = \"uniform\", min = -3.141592653589793, max = 3.141592653589793 }";
    spec(&format!(
        "[sample]\nmethod = \"saltelli\"\ncount = {n}\nsecond_order = {second_order}\n[sample.factors]\nx1 = {f}\nx2 = {f}\nx3 = {f}\n"
    ))
}

#[test]
fn analytic_ishigami_indices_are_the_published_ones() {
    // The values (Saltelli et al. 2008, Table 4.4, to three places).
    let (s1, st, _) = ishigami_analytic();
    for (x, want) in s1
        .iter()
        .chain(&st)
        .zip([0.314, 0.442, 0.0, 0.558, 0.442, 0.244])
    {
        assert!((x - want).abs() < 6e-4, "{x} against {want}");
    }
}

#[test]
fn sobol_indices_of_ishigami_within_0_02_at_n_2_13() {
    // Tolerance 0.02: the issue's; at N = 2^13 the bootstrap standard errors are 0.005–0.01.
    let (s1, st, s13) = ishigami_analytic();
    for second_order in [false, true] {
        let spec = ishigami_spec(1 << 13, second_order);
        let y: Vec<f64> = design(&spec, 1990).iter().map(|x| ishigami(x)).collect();
        assert_eq!(y.len(), (1 << 13) * if second_order { 8 } else { 5 });
        let r = sobol_indices(&y, 3, second_order, &BOOT).unwrap();
        assert_eq!((r.rows, r.rows_left_out), (1 << 13, 0));
        for i in 0..3 {
            let (f, t) = (r.first[i], r.total[i]);
            eprintln!(
                "x{}: S1 {:.4} (analytic {:.4}, error {:+.4}) [{:.4}, {:.4}]; ST {:.4} (analytic {:.4}, error {:+.4}) [{:.4}, {:.4}]",
                i + 1, f.value, s1[i], f.value - s1[i], f.low, f.high, t.value, st[i], t.value - st[i], t.low, t.high
            );
            assert!((f.value - s1[i]).abs() < 0.02, "S1 of x{}", i + 1);
            assert!((t.value - st[i]).abs() < 0.02, "ST of x{}", i + 1);
            assert!(f.low <= f.value && f.value <= f.high && f.high - f.low < 0.1);
            assert!(t.low <= t.value && t.value <= t.high && t.high - t.low < 0.1);
        }
        if second_order {
            let pairs: Vec<(usize, usize)> = r.second.iter().map(|(p, _)| *p).collect();
            assert_eq!(pairs, [(0, 1), (0, 2), (1, 2)]);
            // The interaction of x1 and x3 only; second-order estimates are noisier.
            for ((_, e), want) in r.second.iter().zip([0.0, s13, 0.0]) {
                eprintln!(
                    "S2 {:.4} (analytic {want:.4}) [{:.4}, {:.4}]",
                    e.value, e.low, e.high
                );
                assert!((e.value - want).abs() < 0.03, "{} against {want}", e.value);
            }
        } else {
            assert!(r.second.is_empty());
        }
    }
}

#[test]
fn a_row_with_a_failed_point_is_left_out_and_the_rest_estimate_the_same() {
    let spec = ishigami_spec(256, false);
    let mut y: Vec<f64> = design(&spec, 3).iter().map(|x| ishigami(x)).collect();
    let whole = sobol_indices(&y, 3, false, &BOOT).unwrap();
    // Row 7's A_B^2 point failed: that row goes, and only that row.
    y[7 * 5 + 2] = f64::NAN;
    let r = sobol_indices(&y, 3, false, &BOOT).unwrap();
    assert_eq!((r.rows, r.rows_left_out), (255, 1));
    let mut kept = y.clone();
    kept.drain(7 * 5..8 * 5);
    let direct = sobol_indices(&kept, 3, false, &BOOT).unwrap();
    assert_eq!(r.first[1].value, direct.first[1].value);
    assert_ne!(r.first[1].value, whole.first[1].value);
    // Constant outputs have no variance to share out.
    assert!(sobol_indices(&vec![2.0; 40], 3, false, &BOOT).is_none());
    assert!(sobol_indices(&y[..5], 3, false, &BOOT).is_none());
}

#[test]
fn saltelli_points_are_a_b_and_a_with_one_column_of_b() {
    for second_order in [false, true] {
        let spec = ishigami_spec(16, second_order);
        let s = Sampler::new(&spec, 5);
        let block = if second_order { 8 } else { 5 };
        assert_eq!(s.count(), 16 * block);
        for j in 0..16 {
            let p = |b: usize, d: usize| s.unit(j * block + b, d);
            for d in 0..3 {
                assert_ne!(p(0, d), p(4, d), "A and B differ");
                for i in 0..3 {
                    let want = if d == i { p(4, d) } else { p(0, d) };
                    assert_eq!(p(1 + i, d), want, "A_B^{i}, column {d}");
                    if second_order {
                        let want = if d == i { p(0, d) } else { p(4, d) };
                        assert_eq!(p(5 + i, d), want, "B_A^{i}, column {d}");
                    }
                }
            }
        }
        // A's rows are the first three dimensions of a scrambled Sobol' sequence: each of the
        // 16 strata [k/16, (k+1)/16) of every column holds one point.
        for d in 0..3 {
            let mut strata: Vec<usize> = (0..16)
                .map(|j| (s.unit(j * block, d) * 16.0) as usize)
                .collect();
            strata.sort();
            assert_eq!(strata, (0..16).collect::<Vec<_>>());
        }
    }
}

fn morris_spec(r: usize, levels: usize, factors: &str) -> SampleSpec {
    spec(&format!(
        "[sample]\nmethod = \"morris\"\ntrajectories = {r}\nlevels = {levels}\n[sample.factors]\n{factors}"
    ))
}

#[test]
fn morris_trajectories_move_one_factor_by_delta_on_the_grid() {
    for levels in [2usize, 4, 6, 10] {
        let factors: String = (0..5)
            .map(|i| format!("x{i} = {{ distribution = \"uniform\", min = 0, max = 1 }}\n"))
            .collect();
        let spec = morris_spec(20, levels, &factors);
        let s = Sampler::new(&spec, 9);
        assert_eq!(s.count(), 20 * 6);
        let delta = levels as f64 / (2.0 * (levels - 1) as f64);
        for t in 0..20 {
            let mut moved = [false; 5];
            for step in 0..5 {
                let (a, b) = (t * 6 + step, t * 6 + step + 1);
                let changed: Vec<usize> =
                    (0..5).filter(|&d| s.unit(a, d) != s.unit(b, d)).collect();
                assert_eq!(changed.len(), 1, "one factor per step");
                let d = changed[0];
                assert!(!moved[d], "each factor moves once");
                moved[d] = true;
                assert!(((s.unit(b, d) - s.unit(a, d)).abs() - delta).abs() < 1e-12);
            }
            for p in t * 6..t * 6 + 6 {
                for d in 0..5 {
                    let level = s.unit(p, d) * (levels - 1) as f64;
                    assert!(
                        (level - level.round()).abs() < 1e-9 && (0.0..=1.0).contains(&s.unit(p, d))
                    );
                }
            }
        }
    }
}

#[test]
fn morris_mu_star_of_a_linear_function_is_its_coefficients_times_the_range() {
    let factors = "a = { distribution = \"uniform\", min = 0, max = 2 }\n\
                   b = { distribution = \"uniform\", min = -1, max = 4 }\n\
                   c = { distribution = \"uniform\", min = 100, max = 101 }\n\
                   d = { distribution = \"uniform\", min = 1e-3, max = 3e-3 }\n";
    let coefficients = [3.0, -0.5, 0.0, 2000.0];
    let ranges = [2.0, 5.0, 1.0, 2e-3];
    let spec = morris_spec(12, 4, factors);
    let sampler = Sampler::new(&spec, 1991);
    let y: Vec<f64> = design(&spec, 1991)
        .iter()
        .map(|x| x.iter().zip(&coefficients).map(|(x, c)| x * c).sum())
        .collect();
    let unit = |p: usize, d: usize| sampler.unit(p, d);
    let e = morris_effects(&y, 4, &unit, &BOOT).unwrap();
    assert_eq!((e.trajectories, e.trajectories_left_out), (12, 0));
    for i in 0..4 {
        let want = coefficients[i] * ranges[i];
        let tol = 1e-9 * (1.0 + want.abs()) + 1e-9 * 101.0;
        assert!(
            (e.mu_star[i].value - want.abs()).abs() < tol,
            "μ* {i}: {} against {}",
            e.mu_star[i].value,
            want.abs()
        );
        assert!((e.mu[i] - want).abs() < tol, "μ {i}");
        assert!(e.sigma[i] < tol, "σ {i}: {}", e.sigma[i]);
    }
    // A nonlinear factor spreads its effects: σ > 0, and μ* ≥ |μ|.
    let y2: Vec<f64> = design(&spec, 1991)
        .iter()
        .map(|x| x[0] * x[0] + x[1])
        .collect();
    let e2 = morris_effects(&y2, 4, &unit, &BOOT).unwrap();
    assert!(e2.sigma[0] > 0.1 && e2.mu_star[0].value >= e2.mu[0].abs());
    assert!(e2.mu_star[2].value == 0.0);
}

#[test]
fn sensitivity_designs_refuse_what_they_cannot_place() {
    let u = "[sample.factors]\nx = { distribution = \"uniform\", min = 0, max = 1 }\n";
    for (text, key) in [
        ("method = \"saltelli\"\n", "sample.count"),
        ("method = \"saltelli\"\ncount = 1\n", "sample.count"),
        (
            "method = \"saltelli\"\ncount = 8\nlevels = 4\n",
            "sample.levels",
        ),
        (
            "method = \"saltelli\"\ncount = 8\nsecond_order = 1\n",
            "sample.second_order",
        ),
        (
            "method = \"saltelli\"\ncount = 8\nsecond_order = true\n",
            "sample.second_order",
        ),
        ("method = \"morris\"\nlevels = 4\n", "sample.trajectories"),
        (
            "method = \"morris\"\ntrajectories = 4\nlevels = 5\n",
            "sample.levels",
        ),
        (
            "method = \"morris\"\ntrajectories = 4\ncount = 5\n",
            "sample.count",
        ),
        (
            "method = \"lhs\"\ncount = 4\ntrajectories = 5\n",
            "sample.trajectories",
        ),
        (
            "method = \"lhs\"\ncount = 4\nsecond_order = true\n",
            "sample.second_order",
        ),
    ] {
        let e = spec_err(&format!("[sample]\n{text}{u}"));
        assert!(e.contains(key), "{text}: {e}");
    }
    let normal = "[sample]\nmethod = \"morris\"\ntrajectories = 4\n[sample.factors]\nx = { distribution = \"normal\", mean = 0, std = 1 }\n";
    assert!(spec_err(normal).contains("sample.factors.\"x\""));
    let many: String = (0..51)
        .map(|i| format!("x{i} = {{ distribution = \"uniform\", min = 0, max = 1 }}\n"))
        .collect();
    let e = spec_err(&format!(
        "[sample]\nmethod = \"saltelli\"\ncount = 4\n[sample.factors]\n{many}"
    ));
    assert!(e.contains("at most 50"), "{e}");
    // The count of points is checked before anything is made.
    let e = spec_err(&format!(
        "[sample]\nmethod = \"saltelli\"\ncount = 2_000_000_000\n{u}"
    ));
    assert!(e.contains("sample.count"), "{e}");
}

/// A small study of the bundled problem: N = 8 rows over three factors, two terrain cases.
fn small_study(dir: &std::path::Path, method: &str) -> String {
    let text = std::fs::read_to_string(common::study("sensitivity_skyhook.toml")).unwrap();
    let sample_at = text.find("[sample]").unwrap();
    let sweep_at = text.find("[sweep]").unwrap();
    let sample = match method {
        "saltelli" => "[sample]\nmethod = \"saltelli\"\ncount = 8\nsecond_order = true\n",
        _ => "[sample]\nmethod = \"morris\"\ntrajectories = 6\nlevels = 4\n",
    };
    let small = format!(
        "{}{sample}\n[sample.factors]\n\"control.csky_ns_per_m\" = {{ distribution = \"uniform\", min = 2000.0, max = 40000.0 }}\n\"suspension.precharge_pa\" = {{ distribution = \"uniform\", min = 5.0e6, max = 9.0e6 }}\n\"suspension.damper.valve_area_max_m2\" = {{ distribution = \"uniform\", min = 20.0e-6, max = 80.0e-6 }}\n\n[sweep]\n\"terrain.class\" = [\"D\", \"F\"]\n",
        &text[..sample_at]
    )
    ;
    assert!(sweep_at > sample_at);
    let path = dir.join(format!("small_{method}.toml"));
    std::fs::write(&path, small).unwrap();
    path.display().to_string()
}

/// `hydrogas sensitivity` (not `-q`: the tests read the printed indices).
fn sensitivity(study: &str, out: &str, indices: &str, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "sensitivity",
        study,
        "-o",
        out,
        "--metric",
        "accel_rms_mps2",
        "--metric",
        "sws_range_m",
        "--indices",
        indices,
        "--bootstrap",
        "100",
    ];
    if !extra.contains(&"--backend") {
        args.extend(["--backend", "cpu"]);
    }
    args.extend_from_slice(extra);
    run_ok(&args)
}

#[test]
fn sensitivity_command_writes_runs_indices_and_chart_the_same_whatever_the_shards() {
    let dir = tempfile::tempdir().unwrap();
    let d = |n: &str| dir.path().join(n).display().to_string();
    let study = small_study(dir.path(), "saltelli");
    // One process, one result file.
    let out = sensitivity(
        &study,
        &d("one.arrow"),
        &d("one_indices.arrow"),
        &["--plot", &d("one.svg")],
    );
    let printed = String::from_utf8_lossy(&out.stdout);
    assert!(
        printed.contains("accel_rms_mps2 (mean over terrain cases and speeds), 8 rows used"),
        "{printed}"
    );
    let runs = table(std::path::Path::new(&d("one.arrow")));
    assert_eq!(runs.num_rows(), 8 * 8 * 2);
    let t = table(std::path::Path::new(&d("one_indices.arrow")));
    // Two metrics × (3 S1 + 3 ST + 3 S2).
    assert_eq!(t.num_rows(), 2 * 9);
    let index = str_col(&t, "index");
    assert_eq!(
        (0..t.num_rows())
            .filter(|&i| index.value(i) == "S2")
            .count(),
        6
    );
    let svg = std::fs::read_to_string(d("one.svg")).unwrap();
    roxmltree::Document::parse(&svg).expect("the chart is well-formed SVG");
    assert!(svg.contains("valve area max") && svg.contains("ST"));
    // Two shards of a dataset, one thread, small batches: the first shard alone computes no
    // indices; the second finds the runs whole and computes them, byte for byte the same.
    let runs_dir = format!("{}/", d("runs"));
    let shard0 = sensitivity(
        &study,
        &runs_dir,
        &d("shard.arrow"),
        &[
            "--shard",
            "0/2",
            "--part-runs",
            "16",
            "--threads",
            "1",
            "--batch-runs",
            "7",
        ],
    );
    assert!(String::from_utf8_lossy(&shard0.stderr).contains("the indices need them all"));
    assert!(!std::path::Path::new(&d("shard.arrow")).exists());
    sensitivity(
        &study,
        &runs_dir,
        &d("shard.arrow"),
        &["--shard", "1/2", "--part-runs", "16"],
    );
    assert_eq!(
        std::fs::read(d("one_indices.arrow")).unwrap(),
        std::fs::read(d("shard.arrow")).unwrap(),
        "shards give the indices of one process"
    );
    // A resume finds every part whole, runs nothing and writes the same indices again.
    sensitivity(
        &study,
        &runs_dir,
        &d("resumed.arrow"),
        &["--resume", "--shard", "0/2", "--part-runs", "16"],
    );
    assert_eq!(
        std::fs::read(d("one_indices.arrow")).unwrap(),
        std::fs::read(d("resumed.arrow")).unwrap()
    );
}

#[test]
fn morris_command_ranks_by_mu_star() {
    let dir = tempfile::tempdir().unwrap();
    let d = |n: &str| dir.path().join(n).display().to_string();
    let study = small_study(dir.path(), "morris");
    let out = sensitivity(
        &study,
        &d("m.arrow"),
        &d("m_indices.arrow"),
        &["--robust", "worst", "--plot", &d("m.svg")],
    );
    let printed = String::from_utf8_lossy(&out.stdout);
    assert!(
        printed.contains("(worst over terrain cases and speeds), 6 trajectories used"),
        "{printed}"
    );
    let t = table(std::path::Path::new(&d("m_indices.arrow")));
    assert_eq!(t.num_rows(), 2 * 3 * 3);
    let index = str_col(&t, "index");
    let value = common::f64_col(&t, "value");
    let low = common::f64_col(&t, "low");
    for i in 0..t.num_rows() {
        assert!(["mu_star", "mu", "sigma"].contains(&index.value(i)));
        if index.value(i) == "mu_star" {
            assert!(value.value(i) >= 0.0 && low.is_valid(i) && low.value(i) <= value.value(i));
        } else {
            assert!(low.is_null(i));
        }
    }
    roxmltree::Document::parse(&std::fs::read_to_string(d("m.svg")).unwrap()).unwrap();
}

#[test]
fn sensitivity_refuses_a_study_or_arguments_it_cannot_analyse() {
    let dir = tempfile::tempdir().unwrap();
    let d = |n: &str| dir.path().join(n).display().to_string();
    let study = small_study(dir.path(), "saltelli");
    let text = std::fs::read_to_string(&study).unwrap();
    let variants = [
        (
            "lhs.toml",
            text.replace(
                "method = \"saltelli\"\ncount = 8\nsecond_order = true",
                "method = \"lhs\"\ncount = 8",
            ),
            "sample.method",
        ),
        (
            "swept.toml",
            text.replace("[sweep]\n", "[sweep]\n\"control.pid.kp\" = [1.0, 2.0]\n"),
            "sweep.\"control.pid.kp\"",
        ),
    ];
    for (name, body, key) in variants {
        let path = d(name);
        std::fs::write(&path, body).unwrap();
        let out = hydrogas(&[
            "sensitivity",
            &path,
            "-o",
            &d("x.arrow"),
            "--metric",
            "accel_rms_mps2",
            "--indices",
            &d("i.arrow"),
        ]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains(key) && err.contains(name), "{err}");
        assert!(!std::path::Path::new(&d("x.arrow")).exists(), "nothing ran");
    }
    for (args, key) in [
        (vec!["--metric", "design_id"], "--metric"),
        (
            vec!["--metric", "accel_rms_mps2", "--confidence", "1.5"],
            "--confidence",
        ),
        (
            vec!["--metric", "accel_rms_mps2", "--bootstrap", "20000"],
            "--bootstrap",
        ),
        (
            vec!["--metric", "accel_rms_mps2", "--indices", &study],
            "--indices",
        ),
        (vec!["--metric", "accel_rms_mps2", "-o", "/dev/null"], "-o"),
    ] {
        let (indices, output) = (d("j.arrow"), d("y.arrow"));
        let mut all = vec!["sensitivity", &study];
        if !args.contains(&"-o") {
            all.extend(["-o", &output]);
        }
        if !args.contains(&"--indices") {
            all.extend(["--indices", &indices]);
        }
        all.extend(args);
        let out = hydrogas(&all);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains(key), "{err}");
    }
}

/// The GPU engine's indices of the small Saltelli study against the CPU engine's: the same
/// design, the metrics within f32 parity, so the indices agree to 1e-3 (their bootstrap
/// intervals are 0.1–0.5 wide at N = 8). Skips without an adapter unless HYDROGAS_REQUIRE_GPU=1.
#[test]
fn gpu_and_cpu_engines_give_the_same_indices() {
    if common::gpu_engine().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = |n: &str| dir.path().join(n).display().to_string();
    let study = small_study(dir.path(), "saltelli");
    sensitivity(&study, &d("cpu.arrow"), &d("cpu_indices.arrow"), &[]);
    let gpu_indices = d("gpu_indices.arrow");
    sensitivity(&study, &d("gpu.arrow"), &gpu_indices, &["--backend", "gpu"]);
    let (c, g) = (
        table(std::path::Path::new(&d("cpu_indices.arrow"))),
        table(std::path::Path::new(&gpu_indices)),
    );
    assert_eq!(c.num_rows(), g.num_rows());
    let (cv, gv) = (common::f64_col(&c, "value"), common::f64_col(&g, "value"));
    for i in 0..c.num_rows() {
        assert!(
            (cv.value(i) - gv.value(i)).abs() < 1e-3,
            "row {i}: cpu {} gpu {}",
            cv.value(i),
            gv.value(i)
        );
    }
}

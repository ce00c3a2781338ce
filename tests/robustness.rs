//! Robustness studies end to end: sampled designs over terrain realisations, the exported
//! terrain, and the statistics of `summarize`.

mod common;

use arrow::array::Array;
use common::{f64_col, hydrogas, run_cpu, run_ok, str_col, study, table, u64_col};
use hydrogas::study::plan::Plan;
use hydrogas::study::Study;
use std::path::Path;

#[test]
fn terrain_export_is_the_profile_the_engines_integrate() {
    let dir = tempfile::tempdir().unwrap();
    let (arrow, svg) = (dir.path().join("p.arrow"), dir.path().join("p.svg"));
    let s = study("iso8608_classes.toml");
    let out = run_ok(&[
        "terrain",
        &s,
        "--terrain",
        "9",
        "-o",
        arrow.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("terrain case 9 of 24"), "{text}");
    assert!(text.contains("NRMM detrended rms"), "{text}");
    let t = table(&arrow);
    let plan = Plan::new(Study::load(Path::new(&s)).unwrap()).unwrap();
    let p = plan.profile::<f64>(9);
    let b = p.bridged(plan.study.base.in_plane.track_contact_length_m);
    let (x, z, zb) = (
        f64_col(&t, "x_m"),
        f64_col(&t, "z_m"),
        f64_col(&t, "z_bridged_m"),
    );
    assert_eq!(z.len(), p.z_m.len());
    assert_eq!(z.values().to_vec(), p.z_m);
    assert_eq!(zb.values().to_vec(), b.z_m);
    assert!((x.value(1) - 0.02).abs() < 1e-15);
    assert!((x.value(x.len() - 1) - 0.02 * (x.len() - 1) as f64).abs() < 1e-9);
    // The realisation depends on the study seed and the case only: case 9 of another plan
    // of the same study is the same profile, and another case is not.
    assert_ne!(plan.profile::<f64>(10).z_m, p.z_m);
    // The plot is well-formed SVG with one line per column drawn.
    let svg_text = std::fs::read_to_string(&svg).unwrap();
    let doc = roxmltree::Document::parse(&svg_text).expect("valid XML");
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    let lines = doc
        .descendants()
        .filter(|n| n.tag_name().name() == "polyline")
        .filter(|n| {
            n.attribute("points")
                .is_some_and(|p| p.split(' ').count() > 1000)
        })
        .count();
    assert_eq!(lines, 2);
    // A case outside the study is bad input.
    let out = hydrogas(&[
        "terrain",
        &s,
        "--terrain",
        "24",
        "-o",
        arrow.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("from 0 to 23"));
}

/// Type-7 percentile written out independently of the library: rank h = q (n − 1).
fn p95(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let h = 0.95 * (v.len() as f64 - 1.0);
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    v[lo] + (h - lo as f64) * (v[hi] - v[lo])
}

#[test]
fn summarize_gives_each_designs_statistics_over_its_realisations() {
    let dir = tempfile::tempdir().unwrap();
    let study_path = dir.path().join("r.toml");
    // Three designs (one invalid) × D and E × five realisations × two speeds, short course.
    std::fs::write(
        &study_path,
        "[study]\nname = \"r\"\nseed = 4\n[terrain]\nkind = \"iso8608\"\nclass = \"D\"\nlength_m = 60.0\nlead_in_m = 2.0\nlead_out_m = 2.0\n\
         [sample]\nmethod = \"grid\"\n[sample.factors]\n\"suspension.precharge_pa\" = { distribution = \"choice\", values = [6.0e6, 8.0e6, 1.0e5] }\n\
         [sweep]\n\"terrain.class\" = [\"D\", \"E\"]\n\"terrain.realisation\" = { from = 0, to = 4, steps = 5 }\nspeed_kmh = [25, 45]\n",
    )
    .unwrap();
    let (runs, summary) = (dir.path().join("r.arrow"), dir.path().join("s.arrow"));
    run_cpu(study_path.to_str().unwrap(), runs.to_str().unwrap(), &[]);
    let out = run_ok(&[
        "summarize",
        runs.to_str().unwrap(),
        "-o",
        summary.to_str().unwrap(),
    ]);
    let printed = String::from_utf8_lossy(&out.stdout);
    assert!(printed.contains("accel_rms_mps2_p95"), "{printed}");
    let (r, s) = (table(&runs), table(&summary));
    assert_eq!(s.num_rows(), 3);
    assert_eq!(u64_col(&s, "design_id").values().to_vec(), vec![0, 1, 2]);
    assert_eq!(u64_col(&s, "runs").values().to_vec(), vec![20, 20, 20]);
    assert_eq!(u64_col(&s, "runs_ok").values().to_vec(), vec![20, 20, 0]);
    // The design's factor is carried; the terrain's and the speed are not (they vary).
    assert_eq!(f64_col(&s, "suspension.precharge_pa").value(1), 8.0e6);
    assert!(s.column_by_name("terrain.class").is_none());
    assert!(s.column_by_name("speed_kmh").is_none());
    let (design, accel) = (u64_col(&r, "design_id"), f64_col(&r, "accel_rms_mps2"));
    for d in 0..2u64 {
        let v: Vec<f64> = (0..r.num_rows())
            .filter(|&i| design.value(i) == d)
            .map(|i| accel.value(i))
            .collect();
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n;
        let std = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        let worst = v.iter().cloned().fold(f64::MIN, f64::max);
        let got = |stat: &str| f64_col(&s, &format!("accel_rms_mps2_{stat}")).value(d as usize);
        assert!((got("mean") - mean).abs() < 1e-12 * mean);
        assert!((got("std") - std).abs() < 1e-9 * std);
        assert!((got("p95") - p95(v.clone())).abs() < 1e-12 * mean);
        assert_eq!(got("worst"), worst);
        assert!(got("p95") <= worst && got("p95") >= mean);
    }
    // The invalid design has no statistics.
    assert!(f64_col(&s, "accel_rms_mps2_mean").is_null(2));
    // By several columns: one group per design, class and speed.
    let out = hydrogas(&[
        "summarize",
        runs.to_str().unwrap(),
        "--by",
        "design_id,terrain.class,speed_kmh",
        "-o",
        summary.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let s = table(&summary);
    assert_eq!(s.num_rows(), 12);
    assert_eq!(u64_col(&s, "runs").values().to_vec(), vec![5; 12]);
    assert_eq!(str_col(&s, "terrain.class").value(2), "E");
    // An unknown column is bad input.
    let out = hydrogas(&["summarize", runs.to_str().unwrap(), "--by", "design"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("argument `--by`"));
}

#[test]
fn sampled_studies_give_the_same_bytes_whatever_the_batches_and_threads() {
    let dir = tempfile::tempdir().unwrap();
    let study_path = dir.path().join("l.toml");
    std::fs::write(
        &study_path,
        "[study]\nname = \"l\"\nseed = 9\n[terrain]\nkind = \"rms-elevation\"\nrms_m = 0.03\nlength_m = 60.0\nlead_in_m = 2.0\nlead_out_m = 2.0\n\
         [sample]\nmethod = \"lhs\"\ncount = 7\n[sample.factors]\n\"suspension.precharge_pa\" = { distribution = \"normal\", mean = 7.0e6, std = 5.0e5, min = 6.0e6, max = 8.0e6 }\n\"control.csky_ns_per_m\" = { distribution = \"log_uniform\", min = 1000.0, max = 30000.0 }\n\
         [control]\nlaw = \"skyhook-on-off\"\n[sweep]\n\"terrain.realisation\" = [0, 1, 2]\nspeed_kmh = [30]\n",
    )
    .unwrap();
    let s = study_path.to_str().unwrap();
    let a = dir.path().join("a.arrow");
    let b = dir.path().join("b.arrow");
    run_cpu(s, a.to_str().unwrap(), &[]);
    run_cpu(
        s,
        b.to_str().unwrap(),
        &["--threads", "1", "--batch-runs", "4"],
    );
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    let t = table(&a);
    assert_eq!(t.num_rows(), 21);
    let pre = f64_col(&t, "suspension.precharge_pa");
    assert!((0..21).all(|i| (6.0e6..=8.0e6).contains(&pre.value(i))));
    assert!((0..21).all(|i| str_col(&t, "status").value(i) == "ok"));
}

#[test]
fn precharge_robustness_runs_end_to_end_on_the_cpu() {
    let dir = tempfile::tempdir().unwrap();
    let s = study("precharge_robustness.toml");
    let out = hydrogas(&["check", &s]);
    let text = String::from_utf8_lossy(&out.stdout);
    for line in [
        "sample     16 points by sobol",
        "suspension.precharge_pa",
        "(sobol: log_uniform [2000, 40000])",
        "terrain.realisation                    32 values",
        "runs       4608",
    ] {
        assert!(text.contains(line), "`{line}` missing from\n{text}");
    }
    let runs = dir.path().join("r.arrow");
    run_cpu(&s, runs.to_str().unwrap(), &[]);
    let t = table(&runs);
    assert_eq!(t.num_rows(), 4608);
    let status = str_col(&t, "status");
    assert!((0..4608).all(|i| status.value(i) == "ok"));
    // Rougher classes shake the body more, design by design, on average over realisations.
    let summary = dir.path().join("s.arrow");
    run_ok(&[
        "summarize",
        runs.to_str().unwrap(),
        "--by",
        "design_id,terrain.class",
        "-o",
        summary.to_str().unwrap(),
    ]);
    let s = table(&summary);
    assert_eq!(s.num_rows(), 48);
    let mean = f64_col(&s, "accel_rms_mps2_mean");
    for d in 0..16 {
        let (dd, e, f) = (
            mean.value(3 * d),
            mean.value(3 * d + 1),
            mean.value(3 * d + 2),
        );
        assert!(dd < e && e < f, "design {d}: D {dd} E {e} F {f}");
    }
}

#[test]
fn a_malformed_or_short_measured_profile_exits_2_from_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("road.csv"),
        "x_m,z_m\n0,0\n10,0.01\n20,oops\n",
    )
    .unwrap();
    std::fs::write(
        dir.path().join("short.csv"),
        "x_m,z_m\n0,0\n10,0.01\n20,0.0\n",
    )
    .unwrap();
    for (file, extra, says) in [
        (
            "road.csv",
            "",
            "road.csv: line 4: expected a number in column `z_m`, got `oops`",
        ),
        (
            "short.csv",
            "length_m = 100.0\n",
            "covers 20 m; the course needs at least 100 m",
        ),
    ] {
        let s = dir.path().join("m.toml");
        std::fs::write(
            &s,
            format!(
                "[study]\nname = \"m\"\n[terrain]\nkind = \"measured\"\nfile = \"{file}\"\n{extra}"
            ),
        )
        .unwrap();
        for cmd in ["check", "run"] {
            let mut args = vec![cmd, s.to_str().unwrap()];
            let out_path = dir.path().join("o.arrow");
            if cmd == "run" {
                args.extend(["-o", out_path.to_str().unwrap(), "--backend", "cpu"]);
            }
            let out = hydrogas(&args);
            assert_eq!(out.status.code(), Some(2), "{cmd} {file}");
            let err = String::from_utf8_lossy(&out.stderr);
            assert!(err.contains(says), "{cmd} {file}: {err}");
            assert!(!out_path.exists());
        }
    }
}

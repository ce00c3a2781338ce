//! Ride-limited speed: the crossing of the absorbed-power limit along speed, by interpolation
//! and by bisection.

mod common;

use common::{f64_col, hydrogas, run_ok, str_col, table};
use hydrogas::analysis::ride_limit::{
    bisect, interpolate, ride_limits, Criterion, Method, RideLimitStatus, Target,
    ABSORBED_POWER_LIMIT_W,
};
use hydrogas::study::plan::Plan;
use hydrogas::study::Study;
use std::path::Path;

#[test]
fn crossings_interpolate_between_the_bracketing_speeds() {
    let v = [10.0, 20.0, 30.0];
    let (s, st) = interpolate(&v, &[Some(2.0), Some(4.0), Some(10.0)], 6.0);
    assert_eq!(st, RideLimitStatus::Found);
    assert!((s.unwrap() - (20.0 + 10.0 * 2.0 / 6.0)).abs() < 1e-12);
    assert_eq!(
        interpolate(&v, &[Some(7.0), Some(8.0), Some(9.0)], 6.0).1,
        RideLimitStatus::BelowRange
    );
    assert_eq!(
        interpolate(&v, &[Some(1.0), Some(2.0), Some(3.0)], 6.0).1,
        RideLimitStatus::AboveRange
    );
    assert_eq!(
        interpolate(&v, &[Some(1.0), None, Some(9.0)], 6.0).1,
        RideLimitStatus::Failed
    );
    // Bisection of a known power law P = (v/10)² finds v = 10 √6 to its tolerance.
    let (s, runs, st) = bisect((20.0, 4.0), (30.0, 9.0), 6.0, 0.01, |v| {
        Some((v / 10.0f64).powi(2))
    });
    assert_eq!(st, RideLimitStatus::Found);
    assert!((s.unwrap() - 10.0 * 6f64.sqrt()).abs() < 0.01);
    assert_eq!(runs, 10);
    // A tolerance below f64's resolution ends once the bracket holds no speed between its
    // ends (it bisected forever before), at the crossing to the last bit.
    for tolerance_kmh in [0.0, 1e-300] {
        let (s, runs, st) = bisect((20.0, 4.0), (30.0, 9.0), 6.0, tolerance_kmh, |v| {
            Some((v / 10.0f64).powi(2))
        });
        assert_eq!(st, RideLimitStatus::Found);
        assert!((s.unwrap() - 10.0 * 6f64.sqrt()).abs() < 1e-12);
        assert!(runs <= 64, "{runs} halvings");
    }
}

fn plan(speeds: &str) -> Plan {
    plan_on(0.0254, speeds)
}

/// The passive quarter-car on a 60 m NRMM course of `rms_m` at `speeds`.
fn plan_on(rms_m: f64, speeds: &str) -> Plan {
    let text = format!(
        "[study]\nname = \"r\"\nseed = 3\n[control]\nlaw = \"passive\"\n[terrain]\nkind = \"rms-elevation\"\nrms_m = {rms_m}\nlength_m = 60.0\nlead_in_m = 2.0\nlead_out_m = 2.0\n[sweep]\nspeed_kmh = {speeds}\n"
    );
    Plan::new(Study::parse(Path::new("r.toml"), text).unwrap()).unwrap()
}

#[test]
fn bisection_agrees_with_a_dense_speed_sweep_within_its_spacing() {
    let dense: Vec<String> = (5..=55).map(|v| v.to_string()).collect();
    let dense = plan(&format!("[{}]", dense.join(", ")));
    let coarse = plan("[5, 15, 25, 35, 45, 55]");
    let from_sweep = ride_limits::<f32>(&dense, &POWER, Method::Interpolate, 0.1)[0];
    let by_bisection = ride_limits::<f32>(&coarse, &POWER, Method::Bisect, 0.05)[0];
    let (a, b) = (
        from_sweep.speed_kmh.unwrap(),
        by_bisection.speed_kmh.unwrap(),
    );
    eprintln!(
        "ride-limited speed: dense sweep {a:.3} km/h ({} runs), bisection {b:.3} km/h ({} runs)",
        from_sweep.runs, by_bisection.runs
    );
    assert!((a - b).abs() <= 1.0, "sweep {a} vs bisection {b}");
    assert!(a > 5.0 && a < 55.0);
}

#[test]
fn the_ride_limit_command_writes_one_row_per_design_and_terrain() {
    let dir = tempfile::tempdir().unwrap();
    let s = dir.path().join("r.toml");
    std::fs::write(
        &s,
        "[study]\nname = \"r\"\n[terrain]\nkind = \"rms-elevation\"\nrms_m = 0.0254\nlength_m = 60.0\nlead_in_m = 2.0\nlead_out_m = 2.0\n\
         [[variant]]\nname = \"passive\"\n\"control.law\" = \"passive\"\n[[variant]]\nname = \"skyhook\"\n\"control.law\" = \"skyhook-on-off\"\n\
         [sweep]\n\"terrain.rms_m\" = [0.002, 0.0254, 0.2]\nspeed_kmh = [5, 20, 40, 60]\n",
    )
    .unwrap();
    let out = dir.path().join("l.arrow");
    run_ok(&[
        "ride-limit",
        s.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    let t = table(&out);
    assert_eq!(t.num_rows(), 6);
    let status = str_col(&t, "ride_limit_status");
    let speed = f64_col(&t, "ride_limited_speed_kmh");
    // Smooth: never reached; rough: exceeded at once; 1 in: inside the axis.
    for d in 0..2 {
        assert_eq!(status.value(3 * d), "above_range");
        assert_eq!(status.value(3 * d + 1), "ok");
        assert_eq!(status.value(3 * d + 2), "below_range");
        assert!(speed.value(3 * d + 1) > 5.0 && speed.value(3 * d + 1) < 60.0);
    }
    assert_eq!(str_col(&t, "variant").value(3), "skyhook");
    // A study with one speed cannot bracket the limit.
    std::fs::write(&s, "[study]\nname = \"r\"\n").unwrap();
    let o = hydrogas(&[
        "ride-limit",
        s.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("at least two speeds"));
}

const POWER: Target = Target {
    criterion: Criterion::AbsorbedPower,
    limit_w: ABSORBED_POWER_LIMIT_W,
    day_h: 8.0,
};

#[test]
fn an_exposure_target_finds_the_speed_where_a_day_reaches_the_value() {
    // The speed at which a 4 h day reaches the A(8) action value is where a_w = 0.5 √(8/4):
    // interpolating a_w on a dense sweep gives it independently of the search.
    let speeds: Vec<String> = (5..=60).map(|v| v.to_string()).collect();
    let dense = plan_on(0.01, &format!("[{}]", speeds.join(", ")));
    let coarse = plan_on(0.01, "[5, 20, 35, 50, 60]");
    let day_h = 4.0;
    let a8 = Target {
        criterion: Criterion::A8Action,
        limit_w: ABSORBED_POWER_LIMIT_W,
        day_h,
    };
    let found = ride_limits::<f64>(&coarse, &a8, Method::Bisect, 0.05)[0];
    assert_eq!(found.status, RideLimitStatus::Found);
    let prepared = hydrogas::engine::cpu::Prepared::<f64>::new(&dense);
    let rows = hydrogas::engine::cpu::run_range(&dense, &prepared, 0..dense.runs());
    let aw: Vec<Option<f64>> = rows
        .iter()
        .map(|r| r.metrics.map(|m| m.comfort.accel_wk_rms_mps2))
        .collect();
    let threshold = 0.5 * (8.0f64 / day_h).sqrt();
    let (by_sweep, st) = interpolate(&dense.speeds_kmh, &aw, threshold);
    assert_eq!(st, RideLimitStatus::Found);
    let (a, b) = (by_sweep.unwrap(), found.speed_kmh.unwrap());
    eprintln!(
        "4 h at the A(8) action value: {b:.2} km/h by bisection, {a:.2} km/h on a 1 km/h sweep"
    );
    assert!((a - b).abs() <= 1.0, "{a} vs {b}");
    // At that speed the run's own column says 4 h.
    let at = hydrogas::engine::cpu::run_at_speed(
        &coarse,
        &hydrogas::engine::cpu::Prepared::<f64>::new(&coarse),
        0,
        0,
        b,
    );
    let hours = at.metrics.unwrap().comfort.exposure_action_h;
    assert!((hours / day_h - 1.0).abs() < 0.01, "{hours} h");
    // The dose target: at the speed found, the run's own VDV column says a 4 h day reaches
    // 9.1 m/s^1.75 (to the bisection's tolerance, which moves VDV⁴ by some 1 %).
    let vdv = Target {
        criterion: Criterion::VdvAction,
        ..a8
    };
    let found = ride_limits::<f64>(&coarse, &vdv, Method::Bisect, 0.05)[0];
    let v = found.speed_kmh.unwrap();
    let at = hydrogas::engine::cpu::run_at_speed(
        &coarse,
        &hydrogas::engine::cpu::Prepared::<f64>::new(&coarse),
        0,
        0,
        v,
    );
    let hours = at.metrics.unwrap().comfort.exposure_action_vdv_h;
    assert!((hours / day_h - 1.0).abs() < 0.02, "{hours} h at {v} km/h");
}

#[test]
fn ride_limit_arguments_belong_to_their_criterion() {
    let dir = tempfile::tempdir().unwrap();
    let s = dir.path().join("r.toml");
    std::fs::write(
        &s,
        "[study]\nname = \"r\"\n[terrain]\nkind = \"rms-elevation\"\nrms_m = 0.0254\nlength_m = 40.0\n[sweep]\nspeed_kmh = [5, 60]\n",
    )
    .unwrap();
    let out = dir.path().join("l.arrow");
    let (s, o) = (s.to_str().unwrap(), out.to_str().unwrap());
    for (args, expected) in [
        (vec!["--day-h", "4"], "argument `--day-h`"),
        (
            vec!["--criterion", "a8-limit", "--limit-w", "6"],
            "argument `--limit-w`",
        ),
        (
            vec!["--criterion", "a8-limit", "--day-h", "0"],
            "above 0 and at most 24",
        ),
        (
            vec!["--criterion", "vdv-limit", "--day-h", "25"],
            "above 0 and at most 24",
        ),
    ] {
        let mut a = vec!["ride-limit", s, "-o", o];
        a.extend(args);
        let r = hydrogas(&a);
        assert_eq!(r.status.code(), Some(2), "{a:?}");
        assert!(
            String::from_utf8_lossy(&r.stderr).contains(expected),
            "{a:?}"
        );
        assert!(!out.exists());
    }
    let r = run_ok(&[
        "ride-limit",
        s,
        "-o",
        o,
        "--criterion",
        "a8-action",
        "--day-h",
        "4",
    ]);
    assert!(
        String::from_utf8_lossy(&r.stderr).contains("A(8) action value 0.5 m/s² over 4 h a day")
    );
    assert_eq!(table(&out).num_rows(), 1);
}

//! Control laws (sign logic, dissipativity, the dead-band at rest), the PID valve actuator, and
//! what the valve counters count (clipped against open on purpose).

use hydrogas::engine::cpu::{run_setup, Prepared};
use hydrogas::metrics::Metrics;
use hydrogas::model::control::*;
use hydrogas::model::hsu::{damper_force_n, kinematics, HsuParams};
use hydrogas::model::in_plane::simulate_in_plane;
use hydrogas::model::quarter_car::simulate_quarter_car;
use hydrogas::real::Scalar;
use hydrogas::study::plan::{DesignState, Plan};
use hydrogas::study::spec::{Actuator, Control, Law, Suspension};
use hydrogas::study::Study;
use std::path::{Path, PathBuf};

fn params(law: Law) -> ControlParams<f64> {
    let c = Control {
        law,
        csky_ns_per_m: 15000.0,
        cground_ns_per_m: 8000.0,
        ..Control::default()
    };
    ControlParams::new(&c, 5e-4)
}

/// Hull velocities, wheel velocities and hull accelerations covering every sign combination.
fn cases() -> Vec<(f64, f64, f64)> {
    let mut v = Vec::new();
    for vs in [-0.4, -0.1, 0.1, 0.4] {
        for vu in [-0.5, -0.05, 0.05, 0.5] {
            for a in [-3.0, 3.0] {
                v.push((vs, vu, a));
            }
        }
    }
    v
}

#[test]
fn every_law_asks_for_a_dissipative_coefficient() {
    for law in [
        Law::SkyhookOnOff,
        Law::SkyhookContinuous,
        Law::Groundhook,
        Law::Hybrid,
        Law::Add,
        Law::ShAdd,
    ] {
        let c = params(law);
        for (vs, vu, a) in cases() {
            let k = desired_damping_ns_per_m(&c, vs, vu, a);
            assert!(
                k >= 0.0 && k.is_finite(),
                "{law:?} at v_s={vs}, v_u={vu}, a_s={a}: c = {k}"
            );
        }
    }
}

#[test]
fn skyhook_on_off_delivers_csky_times_hull_velocity_when_dissipative() {
    let c = params(Law::SkyhookOnOff);
    // v_s v_rel > 0: the hull force −c v_rel equals −Csky v_s.
    let (vs, vu) = (0.3, -0.2);
    let k = desired_damping_ns_per_m(&c, vs, vu, 0.0);
    assert!((k * (vs - vu) - 15000.0 * vs).abs() < 1e-9);
    // v_s v_rel < 0: minimum damping.
    assert_eq!(
        desired_damping_ns_per_m(&c, 0.3, 0.5, 0.0),
        c.c_min_ns_per_m
    );
}

#[test]
fn groundhook_damps_the_wheel_velocity() {
    let c = params(Law::Groundhook);
    // v_u v_rel < 0: the wheel force c v_rel equals −Cgnd v_u.
    let (vs, vu) = (0.1, 0.4);
    let k = desired_damping_ns_per_m(&c, vs, vu, 0.0);
    assert!((k * (vs - vu) + 8000.0 * vu).abs() < 1e-9);
    assert_eq!(desired_damping_ns_per_m(&c, 0.5, 0.1, 0.0), 0.0);
}

#[test]
fn hybrid_blends_sky_and_ground_hook() {
    let c = params(Law::Hybrid);
    let (vs, vu) = (0.3, -0.2);
    let expected =
        0.5 * skyhook_coefficient(&c, vs, vs - vu) + 0.5 * groundhook_coefficient(&c, vu, vs - vu);
    assert!((desired_damping_ns_per_m(&c, vs, vu, 0.0) - expected).abs() < 1e-9);
}

#[test]
fn add_and_sh_add_switch_between_c_min_and_c_max() {
    let add = params(Law::Add);
    assert_eq!(
        desired_damping_ns_per_m(&add, 0.0, -0.2, 2.0),
        add.c_max_ns_per_m
    );
    assert_eq!(
        desired_damping_ns_per_m(&add, 0.0, -0.2, -2.0),
        add.c_min_ns_per_m
    );
    let sh = params(Law::ShAdd);
    // Low frequency (|a_s| < α|v_s|): the sky-hook switch decides.
    assert_eq!(
        desired_damping_ns_per_m(&sh, 0.3, -0.2, -0.1),
        sh.c_max_ns_per_m
    );
    // High frequency: the ADD switch decides.
    assert_eq!(
        desired_damping_ns_per_m(&sh, 0.01, -0.2, -5.0),
        sh.c_min_ns_per_m
    );
}

#[test]
fn skyhook_continuous_is_clipped() {
    let mut ctl = Control {
        law: Law::SkyhookContinuous,
        csky_ns_per_m: 15000.0,
        ..Control::default()
    };
    ctl.c_max_ns_per_m = 20000.0;
    ctl.c_min_ns_per_m = 1000.0;
    let c = ControlParams::<f64>::new(&ctl, 5e-4);
    // Csky v_s / v_rel = 15000 · 0.3 / 0.01 far above c_max.
    assert_eq!(desired_damping_ns_per_m(&c, 0.3, 0.29, 0.0), 20000.0);
    assert_eq!(desired_damping_ns_per_m(&c, 0.3, 0.5, 0.0), 1000.0);
}

#[test]
fn pid_valve_drives_the_force_error_to_zero() {
    // Constant flow and a constant desired force: the integral removes the steady error, the
    // valve follows its command with the first-order lag (integrated here by explicit Euler at
    // a step far below τ_v).
    let hsu = HsuParams::<f64>::new(&Suspension::default());
    let ctl = Control {
        law: Law::SkyhookOnOff,
        actuator: Actuator::PidValve,
        csky_ns_per_m: 15000.0,
        ..Control::default()
    };
    let dt = 5e-4;
    let c = ControlParams::<f64>::new(&ctl, dt);
    let (vs, vu) = (0.3, -0.1);
    let travel = 0.2;
    let kin = kinematics(&hsu, travel);
    let target = 15000.0 * vs;
    let mut st = ControllerState {
        u_cmd: 0.5,
        ..Default::default()
    };
    let mut u = 0.5;
    for step in 0..4000 {
        control_update(&c, &hsu, &mut st, step, travel, u, vs, vu, 0.0);
        u += dt * (st.u_cmd - u) * c.inv_valve_time_constant_per_s;
    }
    let f = damper_force_n(&hsu, vu - vs, &kin, u).0.abs();
    assert!(
        (f / target - 1.0).abs() < 1e-3,
        "force {f} vs target {target}"
    );
    assert_eq!((st.clipped, st.open), (0, 0));
}

#[test]
fn pid_integral_does_not_wind_up_when_clipped() {
    // Ask for far more force than the valve can give: the command sits at u = 0 and the integral
    // stops growing instead of winding up.
    let hsu = HsuParams::<f64>::new(&Suspension::default());
    let ctl = Control {
        law: Law::SkyhookOnOff,
        actuator: Actuator::PidValve,
        csky_ns_per_m: 1e7,
        ..Control::default()
    };
    let c = ControlParams::<f64>::new(&ctl, 5e-4);
    let mut st = ControllerState {
        u_cmd: 0.5,
        ..Default::default()
    };
    let mut integrals = Vec::new();
    for step in 0..2000 {
        control_update(&c, &hsu, &mut st, step, 0.2, 0.0, 0.3, -0.1, 0.0);
        integrals.push(st.integral_s);
    }
    assert_eq!(st.u_cmd, 0.0);
    // The law wants a force the closed valve cannot give: clipped, not open.
    assert_eq!((st.clipped, st.open), (1, 0));
    assert_eq!(
        integrals[1000], integrals[1999],
        "integral kept growing while clipped"
    );
}

#[test]
fn passive_law_holds_the_passive_opening() {
    let hsu = HsuParams::<f64>::new(&Suspension::default());
    let c = params(Law::Passive);
    let mut st = ControllerState::default();
    control_update(&c, &hsu, &mut st, 0, 0.2, 0.5, 0.3, -0.3, 1.0);
    assert_eq!(st.u_cmd, 0.5);
}

#[test]
fn every_law_asks_for_no_force_inside_the_dead_band() {
    // Rounding noise at rest: velocities and accelerations far inside the dead-band, of every
    // sign, give c = 0 whatever the law and c_min (the valve's minimum-damping state).
    let noise = [-3e-6, -1e-13, 0.0, 1e-13, 3e-6];
    for law in SWITCHING_LAWS {
        for c_min in [0.0, 1000.0] {
            let c = ControlParams::<f64>::new(
                &Control {
                    c_min_ns_per_m: c_min,
                    ..control(law, Actuator::Ideal)
                },
                5e-4,
            );
            for vs in noise {
                for vu in noise {
                    for a in noise {
                        assert_eq!(
                            desired_damping_ns_per_m(&c, vs, vu, 100.0 * a),
                            0.0,
                            "{law:?}, c_min {c_min}, v_s {vs}, v_u {vu}, a_s {}",
                            100.0 * a
                        );
                    }
                }
            }
        }
    }
    // Beyond it the laws switch as before. A hull velocity, wheel velocity or hull acceleration
    // inside the band turns its law off; v_rel keeps its plain sign test (the vehicle moves).
    let sky = params(Law::SkyhookOnOff);
    assert!(desired_damping_ns_per_m(&sky, 2e-4, -1e-4, 0.0) > 0.0);
    assert_eq!(desired_damping_ns_per_m(&sky, 5e-5, -0.2, 0.0), 0.0);
    let k = desired_damping_ns_per_m(&sky, 0.3, 0.3 - 5e-5, 0.0);
    assert!((k * 5e-5 / (15000.0 * 0.3) - 1.0).abs() < 1e-9, "{k}");
    let ground = params(Law::Groundhook);
    assert_eq!(desired_damping_ns_per_m(&ground, 0.2, 5e-5, 0.0), 0.0);
    assert!(desired_damping_ns_per_m(&ground, 0.2, -2e-4, 0.0) > 0.0);
    let add = params(Law::Add);
    assert_eq!(
        desired_damping_ns_per_m(&add, 0.0, -0.2, 5e-4),
        add.c_min_ns_per_m
    );
    assert_eq!(
        desired_damping_ns_per_m(&add, 0.0, -0.2, 2e-3),
        add.c_max_ns_per_m
    );
    // The off state asks for c_min beyond |v_rel| = 1e-4 m/s, for nothing inside.
    let c_min = ControlParams::<f64>::new(
        &Control {
            c_min_ns_per_m: 1000.0,
            ..control(Law::SkyhookOnOff, Actuator::Ideal)
        },
        5e-4,
    );
    assert_eq!(desired_damping_ns_per_m(&c_min, 0.3, 0.5, 0.0), 1000.0);
    assert_eq!(desired_damping_ns_per_m(&c_min, 0.3, 0.3 + 5e-5, 0.0), 0.0);
    assert_eq!(off_damping_ns_per_m(&c_min, -2e-4), 1000.0);
    assert_eq!(off_damping_ns_per_m(&c_min, 1e-4), 0.0);
}

#[test]
fn ideal_valve_clipped_and_open_are_told_apart() {
    let hsu = HsuParams::<f64>::new(&Suspension::default());
    let travel = 0.2;
    let kin = kinematics(&hsu, travel);
    let update = |ctl: &Control, vs: f64, vu: f64| {
        let c = ControlParams::<f64>::new(ctl, 5e-4);
        let mut st = ControllerState::default();
        control_update(&c, &hsu, &mut st, 0, travel, 0.5, vs, vu, 0.0);
        st
    };
    // v_s = 0.1, v_u = −0.05: v_s v_rel > 0, the law asks for Csky |v_s|; at 0.15 m/s the
    // relief valve stays shut even with the valve closed (the inversion's assumption).
    let (vs, vu) = (0.1, -0.05);
    let closed_n = damper_force_n(&hsu, vu - vs, &kin, 0.0).0.abs();
    let open_n = damper_force_n(&hsu, vu - vs, &kin, 1.0).0.abs();
    let closed_dp = damper_force_n(&hsu, vu - vs, &kin, 0.0).1;
    assert!(
        closed_dp < Suspension::default().damper.relief_crack_pa,
        "{closed_dp}"
    );
    // Csky |v_s| above what the closed valve gives: the command clips at 0.
    let strong = control(Law::SkyhookOnOff, Actuator::Ideal);
    let strong = Control {
        csky_ns_per_m: 2.0 * closed_n / vs,
        ..strong
    };
    let st = update(&strong, vs, vu);
    assert_eq!((st.u_cmd, st.clipped, st.open), (0.0, 1, 0));
    // A force between the open and the closed valve's: delivered, neither clipped nor open.
    let mid = Control {
        csky_ns_per_m: 0.5 * (open_n + closed_n) / vs,
        ..strong.clone()
    };
    let st = update(&mid, vs, vu);
    assert!(st.u_cmd > 0.0 && st.u_cmd < 1.0);
    assert_eq!((st.clipped, st.open), (0, 0));
    let delivered = damper_force_n(&hsu, vu - vs, &kin, st.u_cmd).0.abs();
    assert!((delivered / (mid.csky_ns_per_m * vs) - 1.0).abs() < 1e-9);
    // Less force than the fully open valve gives: clipped at 1 (the law wanted a force).
    let weak = Control {
        csky_ns_per_m: 0.5 * open_n / vs,
        ..strong.clone()
    };
    let st = update(&weak, vs, vu);
    assert_eq!((st.u_cmd, st.clipped, st.open), (1.0, 1, 0));
    // The law's off state (v_s v_rel < 0, c_min = 0): no force asked, the valve fully open on
    // purpose — open, not clipped.
    let st = update(&strong, 0.3, 0.5);
    assert_eq!((st.u_cmd, st.clipped, st.open), (1.0, 0, 1));
    // The off state with c_min > 0 asks for c_min |v_rel|; below the open valve's force it is
    // clipped at 1, not open.
    let c_min = Control {
        c_min_ns_per_m: 1.0,
        ..strong.clone()
    };
    let st = update(&c_min, 0.3, 0.5);
    assert_eq!((st.u_cmd, st.clipped, st.open), (1.0, 1, 0));
    // At rest (inside the dead-band) every law is open, whatever c_min.
    let st = update(&c_min, 3e-6, -2e-6);
    assert_eq!((st.u_cmd, st.clipped, st.open), (1.0, 0, 1));
}

#[test]
fn passive_valve_is_never_clipped_and_open_only_at_u_passive_one() {
    let hsu = HsuParams::<f64>::new(&Suspension::default());
    for (u_passive, open) in [(0.0, 0), (0.5, 0), (1.0, 1)] {
        let c = ControlParams::<f64>::new(
            &Control {
                u_passive,
                ..Control::default()
            },
            5e-4,
        );
        let mut st = ControllerState::default();
        control_update(&c, &hsu, &mut st, 0, 0.2, u_passive, 0.3, -0.3, 1.0);
        assert_eq!((st.u_cmd, st.clipped, st.open), (u_passive, 0, open));
    }
}

#[test]
fn pid_valve_in_the_off_state_opens_fully_and_counts_as_open() {
    // v_s v_rel < 0: the law asks for no force, e = |F_d|/F_ref > 0 opens the valve until the
    // command reaches 1: open on purpose, not clipped.
    let hsu = HsuParams::<f64>::new(&Suspension::default());
    let dt = 5e-4;
    let c = ControlParams::<f64>::new(&control(Law::SkyhookOnOff, Actuator::PidValve), dt);
    let mut st = ControllerState {
        u_cmd: 0.5,
        ..Default::default()
    };
    let mut u = 0.5;
    for step in 0..4000 {
        control_update(&c, &hsu, &mut st, step, 0.2, u, 0.3, 0.5, 0.0);
        u += dt * (st.u_cmd - u) * c.inv_valve_time_constant_per_s;
    }
    assert_eq!((st.u_cmd, st.clipped, st.open), (1.0, 0, 1));
}

/// The laws that decide on a sign (every law but `passive`).
const SWITCHING_LAWS: [Law; 6] = [
    Law::SkyhookOnOff,
    Law::SkyhookContinuous,
    Law::Groundhook,
    Law::Hybrid,
    Law::Add,
    Law::ShAdd,
];

fn control(law: Law, actuator: Actuator) -> Control {
    Control {
        law,
        actuator,
        csky_ns_per_m: 15000.0,
        cground_ns_per_m: 8000.0,
        ..Control::default()
    }
}

/// The bundled studies (`studies/*.toml`), loaded.
fn bundled_studies() -> Vec<(String, Plan)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 5, "bundled studies in {}", dir.display());
    files
        .into_iter()
        .map(|f| {
            let name = f.file_name().unwrap().to_string_lossy().into_owned();
            (name, Plan::new(Study::load(&f).unwrap()).unwrap())
        })
        .collect()
}

/// The first and the last ready design of a plan.
fn ready_designs(plan: &Plan) -> Vec<u64> {
    let ready: Vec<u64> = (0..plan.designs.len() as u64)
        .filter(|&d| matches!(plan.designs[d as usize].state, DesignState::Ready(..)))
        .collect();
    let mut picked = vec![ready[0], *ready.last().unwrap()];
    picked.dedup();
    picked
}

/// What the controller of one station saw and did at one step.
#[derive(Clone, Copy, Debug, PartialEq)]
struct RestStep {
    /// The valve command (the opening for the ideal actuator, the valve state for the PID).
    command: f64,
    /// The law's desired damping at that step's inputs, N s/m.
    damping_ns_per_m: f64,
    hull_z_m: f64,
    wheel_z_m: f64,
    v_s: f64,
    v_u: f64,
    a_s: f64,
}

/// Steps 0..n whose controller sees a vehicle that has met only the flat lead-in: the road is
/// zero up to x = (i − 1) spacing, i the first non-zero sample of the (bridged) profile, and the
/// state at step k depends on the road up to t = k dt; one step is kept as margin.
fn lead_in_steps(plan: &Plan, speed_kmh: f64, dt_s: f64) -> u32 {
    let profile = &Prepared::<f64>::new(plan).profiles()[0].clone();
    let first = profile
        .z_m
        .iter()
        .position(|&z| z != 0.0)
        .expect("a course beyond the lead-in");
    let flat_m = (first as f64 - 1.0) / profile.cells_per_m;
    let n = (flat_m / (speed_kmh / 3.6 * dt_s)).floor() as u32;
    assert!(n > 100, "{n} lead-in steps at {speed_kmh} km/h");
    n - 1
}

/// Runs design `design_id` of `plan` (with `control` instead of its own, if given) over the
/// flat lead-in at `speed_kmh` in precision R: every step's record per station, and the
/// metrics of the lead-in per station.
fn lead_in<R: Scalar>(
    plan: &Plan,
    design_id: u64,
    speed_kmh: f64,
    control: Option<&Control>,
) -> (Vec<Vec<RestStep>>, Vec<Metrics>) {
    let DesignState::Ready(model, _) = &plan.designs[design_id as usize].state else {
        panic!("design {design_id} is not ready");
    };
    let dt = model.simulation.dt_s;
    let steps = lead_in_steps(plan, speed_kmh, dt);
    let prepared = Prepared::<R>::new(plan);
    let setup = run_setup(plan, &prepared, design_id, 0, speed_kmh).unwrap();
    let law_of = |c: &ControlParams<R>, v_s: R, v_u: R, a_s: R| {
        desired_damping_ns_per_m(c, v_s, v_u, a_s).lane(0)
    };
    let mut records = Vec::new();
    if let Some(p) = prepared.design(design_id) {
        let mut p = *p;
        if let Some(c) = control {
            p.control = ControlParams::new(c, dt);
            p.valve_is_state = valve_is_state(c);
        }
        let mut a_s = R::ZERO;
        let (_, m) = simulate_quarter_car(&p, &setup.road, setup.dt_s, steps, 0, |_, x, o, u| {
            let command = if p.valve_is_state == 0 {
                u
            } else {
                x.valve_opening
            };
            records.push(vec![RestStep {
                command: command.lane(0),
                damping_ns_per_m: law_of(&p.control, x.hull_v_mps, x.wheel_v_mps, a_s),
                hull_z_m: x.hull_z_m.lane(0),
                wheel_z_m: x.wheel_z_m.lane(0),
                v_s: x.hull_v_mps.lane(0),
                v_u: x.wheel_v_mps.lane(0),
                a_s: a_s.lane(0),
            }]);
            a_s = o.hull_accel_mps2;
        });
        (records, vec![m])
    } else {
        let mut p = *prepared.in_plane_design(design_id).unwrap();
        if let Some(c) = control {
            p.control = ControlParams::new(c, dt);
            p.valve_is_state = valve_is_state(c);
        }
        let n = p.stations as usize;
        let mut a_s = vec![R::ZERO; n];
        let (_, m) = simulate_in_plane(&p, &setup.road, setup.dt_s, steps, 0, |_, x, o| {
            let row = (0..n)
                .map(|i| {
                    let a = p.station_position_m[i];
                    let v_s = x.hull_v_mps + a * x.pitch_rate_radps;
                    RestStep {
                        command: x.valve_opening[i].lane(0),
                        damping_ns_per_m: law_of(&p.control, v_s, x.wheel_v_mps[i], a_s[i]),
                        hull_z_m: (x.hull_z_m + a * x.pitch_rad).lane(0),
                        wheel_z_m: x.wheel_z_m[i].lane(0),
                        v_s: v_s.lane(0),
                        v_u: x.wheel_v_mps[i].lane(0),
                        a_s: a_s[i].lane(0),
                    }
                })
                .collect();
            records.push(row);
            for (i, a) in a_s.iter_mut().enumerate() {
                *a = o.station[i].hull_accel_mps2;
            }
        });
        (records, m.stations)
    }
}

/// The lead-in of every bundled study at each of its speeds, for `check(name, design, speed)`.
fn for_each_lead_in(mut check: impl FnMut(&str, &Plan, u64, f64)) {
    for (name, plan) in bundled_studies() {
        for design in ready_designs(&plan) {
            for &speed in &plan.speeds_kmh {
                check(&name, &plan, design, speed);
            }
        }
    }
}

fn assert_one_state_at_rest<R: Scalar>(
    plan: &Plan,
    design: u64,
    speed: f64,
    c: &Control,
    case: &str,
) {
    let (records, metrics) = lead_in::<R>(plan, design, speed, Some(c));
    let u0 = records[0][0].command;
    for (k, row) in records.iter().enumerate() {
        for (i, r) in row.iter().enumerate() {
            assert_eq!(
                r.damping_ns_per_m, 0.0,
                "{case}: step {k}, station {i}: {r:?}"
            );
            match c.actuator {
                // The ideal valve at rest: fully open, every step.
                Actuator::Ideal => assert_eq!(r.command, 1.0, "{case}: step {k}, station {i}"),
                // The PID valve stays at its feed-forward opening (e = |F_d|/F_ref of rounding
                // noise, below 1e-9).
                Actuator::PidValve => assert!(
                    (r.command - u0).abs() <= 1e-9 && (u0 - c.pid.u_ff).abs() <= 1e-9,
                    "{case}: step {k}, station {i}: {} against {}",
                    r.command,
                    c.pid.u_ff
                ),
            }
        }
    }
    for m in &metrics {
        assert_eq!(m.valve_clipped_fraction, 0.0, "{case}");
        let open = if c.actuator == Actuator::Ideal {
            1.0
        } else {
            0.0
        };
        assert_eq!(m.valve_open_fraction, open, "{case}");
    }
}

#[test]
fn every_switching_law_commands_one_state_over_the_flat_lead_in() {
    for_each_lead_in(|name, plan, design, speed| {
        for law in SWITCHING_LAWS {
            for actuator in [Actuator::Ideal, Actuator::PidValve] {
                for c_min in [0.0, 1000.0] {
                    let c = Control {
                        c_min_ns_per_m: c_min,
                        ..control(law, actuator)
                    };
                    let case = format!(
                        "{name}, design {design}, {speed} km/h, {law:?}, {actuator:?}, c_min {c_min}"
                    );
                    assert_one_state_at_rest::<f32>(
                        plan,
                        design,
                        speed,
                        &c,
                        &format!("{case}, f32"),
                    );
                    assert_one_state_at_rest::<f64>(
                        plan,
                        design,
                        speed,
                        &c,
                        &format!("{case}, f64"),
                    );
                }
            }
        }
    });
}

#[test]
fn f32_and_f64_agree_step_for_step_over_the_flat_lead_in() {
    // At rest the two precisions differ only by where each one's rounding puts the static force
    // balance: the f64 equilibrium rounded to f32 leaves a few ulp of the ~40 kN unit force
    // (~1e-2 N) unbalanced, which over the ~2e5 N/m wheel rate and the contact stiffness moves
    // the masses by well under 1e-6 m at well under 1e-5 m/s (measured: ≤ 1.5e-6 m/s and
    // ≤ 7e-6 m/s² in f32, ≤ 1e-13 m/s in f64). Both lie inside the laws' dead-band, so the valve
    // command must be the same number every step, and the states agree to those bounds.
    let (dz, dv, da) = (1e-6, 1e-5, 1e-4);
    for_each_lead_in(|name, plan, design, speed| {
        let on_off = control(Law::SkyhookOnOff, Actuator::Ideal);
        for c in [None, Some(&on_off)] {
            let case = format!("{name}, design {design}, {speed} km/h, control {c:?}");
            let (a, ma) = lead_in::<f32>(plan, design, speed, c);
            let (b, mb) = lead_in::<f64>(plan, design, speed, c);
            assert_eq!(a.len(), b.len(), "{case}");
            for (k, (ra, rb)) in a.iter().zip(&b).enumerate() {
                for (i, (x, y)) in ra.iter().zip(rb).enumerate() {
                    let at = format!("{case}: step {k}, station {i}: {x:?} against {y:?}");
                    assert_eq!(x.command, y.command, "{at}");
                    assert_eq!(x.damping_ns_per_m, y.damping_ns_per_m, "{at}");
                    assert!((x.hull_z_m - y.hull_z_m).abs() <= dz, "{at}");
                    assert!((x.wheel_z_m - y.wheel_z_m).abs() <= dz, "{at}");
                    assert!((x.v_s - y.v_s).abs() <= dv, "{at}");
                    assert!((x.v_u - y.v_u).abs() <= dv, "{at}");
                    assert!((x.a_s - y.a_s).abs() <= da, "{at}");
                }
            }
            for (x, y) in ma.iter().zip(&mb) {
                assert_eq!(x.samples, y.samples, "{case}");
                assert_eq!(x.valve_clipped_fraction, y.valve_clipped_fraction, "{case}");
                assert_eq!(x.valve_open_fraction, y.valve_open_fraction, "{case}");
                assert_eq!(x.stop_contacts, y.stop_contacts, "{case}");
                assert!((x.sws_range_m - y.sws_range_m).abs() <= 2.0 * dz, "{case}");
                assert!((x.accel_rms_mps2 - y.accel_rms_mps2).abs() <= da, "{case}");
            }
        }
    });
}

//! Control laws (sign logic, dissipativity) and the PID valve actuator.

use hydrogas::model::control::*;
use hydrogas::model::hsu::{damper_force_n, kinematics, HsuParams};
use hydrogas::study::spec::{Actuator, Control, Law, Suspension};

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
    assert_eq!(st.saturated, 0);
}

#[test]
fn pid_integral_does_not_wind_up_when_saturated() {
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
    assert_eq!(st.saturated, 1);
    assert_eq!(
        integrals[1000], integrals[1999],
        "integral kept growing while saturated"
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

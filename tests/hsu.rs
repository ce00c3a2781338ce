//! The unit's equations against independent checks: finite differences, p V^n = const, the
//! Bernoulli orifice relation, the pressure-drop equation's residual.

use hydrogas::model::hsu::*;
use hydrogas::study::spec::Suspension;

fn unit() -> (Suspension, HsuParams<f64>) {
    let s = Suspension::default();
    let p = HsuParams::<f64>::new(&s);
    (s, p)
}

#[test]
fn motion_ratio_is_the_derivative_of_piston_compression() {
    // Central difference of x_p(δ) with h = 1e-6 m: truncation ~h² x_p''' ≈ 1e-12, so 1e-7
    // relative is far above the difference's error and far below any modelling slip.
    let (_, p) = unit();
    let h = 1e-6;
    for i in 1..50 {
        let d = p.travel_max_m * i as f64 / 50.0;
        let fd = (kinematics(&p, d + h).piston_compression_m
            - kinematics(&p, d - h).piston_compression_m)
            / (2.0 * h);
        let r = kinematics(&p, d).motion_ratio;
        assert!(
            (r - fd).abs() <= 1e-7 * fd.abs(),
            "δ = {d}: R = {r}, finite difference {fd}"
        );
    }
}

#[test]
fn piston_compression_starts_at_zero_and_rises() {
    let (_, p) = unit();
    assert!(kinematics(&p, 0.0).piston_compression_m.abs() < 1e-15);
    let stroke = kinematics(&p, p.travel_max_m).piston_compression_m;
    assert!(stroke > 0.05 && stroke < 0.3, "stroke {stroke}");
}

#[test]
fn gas_obeys_polytropic_law() {
    let (s, p) = unit();
    let c0 = s.precharge_pa * s.gas_volume_m3.powf(s.polytropic_index);
    for i in 0..=20 {
        let d = p.travel_max_m * i as f64 / 20.0;
        let x = kinematics(&p, d).piston_compression_m;
        let v = s.gas_volume_m3 - s.piston_area_m2 * x;
        let pv_n = gas_pressure_pa(&p, x) * v.powf(s.polytropic_index);
        assert!(
            (pv_n / c0 - 1.0).abs() < 1e-12,
            "p V^n drifts at δ = {d}: {pv_n} vs {c0}"
        );
    }
}

#[test]
fn spring_force_is_pressure_times_area_times_motion_ratio() {
    let (s, p) = unit();
    let d = 0.2;
    let kin = kinematics(&p, d);
    let (f, pr) = spring_force_n(&p, d, &kin);
    let expected = (pr - s.ambient_pressure_pa) * s.piston_area_m2 * kin.motion_ratio;
    assert!((f - expected).abs() < 1e-9 * expected);
}

#[test]
fn series_conductance_adds_pressure_drops() {
    // Two orifices in series carry the same flow; their pressure drops Q²/g_i² add.
    let (g1, g2, q): (f64, f64, f64) = (3.0e-6, 5.0e-6, 1.0e-3);
    let dp_sum = q * q / (g1 * g1) + q * q / (g2 * g2);
    let gs = series_conductance(g1, g2);
    assert!((q * q / (gs * gs) / dp_sum - 1.0).abs() < 1e-12);
}

#[test]
fn damper_network_is_parallel_passages_in_series_with_the_port() {
    // Flows through parallel passages at one Δp add: Q = Σ g_i sqrt(Δp); then the port's drop adds.
    let (s, p) = unit();
    let d = &s.damper;
    let g = |a: f64| orifice_conductance(d.discharge_coefficient, a, d.fluid_density_kg_per_m3);
    for (q, check_area) in [(1e-3, d.bump_area_m2), (-1e-3, d.rebound_area_m2)] {
        for u in [0.0, 0.3, 1.0] {
            let valve_area = d.valve_area_min_m2 + u * (d.valve_area_max_m2 - d.valve_area_min_m2);
            let g_par = g(d.bleed_area_m2) + g(check_area) + g(valve_area);
            let dp_expected =
                q * q / (g_par * g_par) + q * q / (g(d.port_area_m2) * g(d.port_area_m2));
            let dp = q * q / damper_conductance(&p, q, u).powi(2);
            assert!((dp / dp_expected - 1.0).abs() < 1e-12, "Q = {q}, u = {u}");
        }
    }
    // Bernoulli: Q = C_d A sqrt(2 Δp / ρ).
    let a = 1e-5;
    let dp: f64 = 2.0e6;
    let q = d.discharge_coefficient * a * (2.0 * dp / d.fluid_density_kg_per_m3).sqrt();
    assert!((g(a) * dp.sqrt() / q - 1.0).abs() < 1e-14);
}

#[test]
fn pressure_drop_solves_the_relief_equation() {
    let (_, p) = unit();
    for i in 1..400 {
        let q = 4e-3 * i as f64 / 400.0;
        for u in [0.0, 0.5, 1.0] {
            let g = damper_conductance(&p, q, u);
            let dp = damper_pressure_drop_pa(&p, q, g);
            let residual = (g + relief_conductance(&p, dp)) * dp.sqrt() - q;
            assert!(
                residual.abs() <= 1e-12 * q,
                "Q = {q}, u = {u}: residual {residual}"
            );
        }
    }
}

#[test]
fn pressure_drop_is_monotone_and_continuous_through_cracking() {
    let (_, p) = unit();
    let g = damper_conductance(&p, 1.0, 0.5);
    // Flows at which the relief valve cracks and is fully open.
    let q_crack = g * p.relief_crack_pa.sqrt();
    let q_full = (g + p.g_relief_max) * p.relief_full_pa.sqrt();
    let n = 20_000;
    let q_hi = 1.5 * q_full;
    let mut prev = 0.0;
    let mut max_jump: f64 = 0.0;
    for i in 1..=n {
        let q = q_hi * i as f64 / n as f64;
        let dp = damper_pressure_drop_pa(&p, q, g);
        assert!(dp > prev, "Δp not increasing at Q = {q}");
        max_jump = max_jump.max(dp - prev);
        prev = dp;
    }
    // Continuity: no step larger than the slope bound of the closed valve, 2 Q dQ / g².
    let dq = q_hi / n as f64;
    assert!(
        max_jump <= 2.0 * q_hi * dq / (g * g) * 1.0001,
        "jump {max_jump}"
    );
    // Both sides of the crack and the full-open point meet.
    for qc in [q_crack, q_full] {
        let below = damper_pressure_drop_pa(&p, qc * (1.0 - 1e-9), g);
        let above = damper_pressure_drop_pa(&p, qc * (1.0 + 1e-9), g);
        assert!(
            (above - below).abs() < 1e-6 * above,
            "discontinuity at Q = {qc}: {below} → {above}"
        );
    }
    // Cracking lowers the drop below the closed-valve law.
    let q = 0.5 * (q_crack + q_full);
    assert!(damper_pressure_drop_pa(&p, q, g) < q * q / (g * g));
}

#[test]
fn damper_force_opposes_travel_rate() {
    let (_, p) = unit();
    let kin = kinematics(&p, 0.2);
    for v in [-1.0, -0.1, 0.1, 1.0] {
        let (f, dp) = damper_force_n(&p, v, &kin, 0.5);
        assert!(
            f * v > 0.0 && dp > 0.0,
            "v = {v}: hull force {f} must be along δ̇ (resisting it on the wheel)"
        );
    }
}

#[test]
fn ideal_valve_inversion_delivers_the_requested_force() {
    let (_, p) = unit();
    let kin = kinematics(&p, 0.2);
    for v in [-0.8, -0.2, 0.2, 0.8] {
        let q = p.piston_area_m2 * kin.motion_ratio * v;
        // Forces the valve can deliver: between its u = 1 and u = 0 forces.
        let f_lo = damper_force_n(&p, v, &kin, 1.0).0.abs();
        let f_hi = damper_force_n(&p, v, &kin, 0.0).0.abs();
        for w in [0.1, 0.5, 0.9] {
            let target = f_lo + w * (f_hi - f_lo);
            let (u, u_raw) = valve_opening_for_force(&p, q, kin.motion_ratio, target);
            assert_eq!(u, u_raw);
            let (f, dp) = damper_force_n(&p, v, &kin, u);
            if dp < p.relief_crack_pa {
                assert!(
                    (f.abs() / target - 1.0).abs() < 1e-9,
                    "v = {v}: got {f}, wanted {target}"
                );
            }
        }
        // Beyond the valve's closed-relief range (u = 0: A_p R Q²/g²) the opening saturates.
        let f_closed =
            p.piston_area_m2 * kin.motion_ratio * q * q / damper_conductance(&p, q, 0.0).powi(2);
        let (u, raw) = valve_opening_for_force(&p, q, kin.motion_ratio, 1.01 * f_closed);
        assert!(u == 0.0 && raw < 0.0);
        let (u, raw) = valve_opening_for_force(&p, q, kin.motion_ratio, 0.5 * f_lo);
        assert!(u == 1.0 && raw > 1.0);
    }
}

#[test]
fn stops_engage_only_outside_the_travel() {
    let (_, p) = unit();
    assert_eq!(stop_force_n(&p, 0.2, 0.3), (0.0, false));
    let (f, c) = stop_force_n(&p, p.travel_max_m + 0.01, 0.0);
    assert!(c && (f - (2.0e6 * 0.01 + 2.0e9 * 1e-6)).abs() < 1e-6);
    let (f, c) = stop_force_n(&p, -0.01, 0.0);
    assert!(c && (f + (2.0e6 * 0.01 + 2.0e9 * 1e-6)).abs() < 1e-6);
    // A stop never pulls: separating fast, the contact force is zero, not negative.
    assert_eq!(stop_force_n(&p, p.travel_max_m + 1e-4, -10.0).0, 0.0);
}

#[test]
fn friction_is_smooth_coulomb() {
    let mut s = Suspension::default();
    s.friction.seal_force_n = 500.0;
    let p = HsuParams::<f64>::new(&s);
    assert!((friction_force_n(&p, 1.0) - 500.0).abs() < 1e-6);
    assert!((friction_force_n(&p, -1.0) + 500.0).abs() < 1e-6);
    assert_eq!(friction_force_n(&p, 0.0), 0.0);
}

#[test]
fn non_monotonic_geometry_is_rejected() {
    // A crank phase that passes the slider-crank's dead centre inside the travel.
    let s = Suspension {
        crank_phase_rad: -0.3,
        ..Default::default()
    };
    let e = validate_geometry(&s).unwrap_err();
    assert_eq!(e.key, "suspension.crank_phase_rad");
}

#[test]
fn default_linkage_is_progressive() {
    // The motion ratio grows from rebound to bump, stiffening the unit towards full bump.
    let (_, p) = unit();
    let r0 = kinematics(&p, 0.0).motion_ratio;
    let r1 = kinematics(&p, p.travel_max_m).motion_ratio;
    assert!(r1 > 2.0 * r0, "R(0) = {r0}, R(δ_max) = {r1}");
}

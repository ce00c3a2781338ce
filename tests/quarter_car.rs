//! The quarter-car against analytic results: static balance, the linear transmissibility,
//! RK4's convergence order, energy conservation, and `no_equilibrium`.

use hydrogas::model::hsu::{
    gas_pressure_pa, kinematics, spring_force_n, static_travel_m, HsuParams,
};
use hydrogas::model::quarter_car::*;
use hydrogas::model::road::Road;
use hydrogas::model::vehicle::RunEnd;
use hydrogas::study::spec::{DamperKind, Model, SpringKind, Terrain, G_MPS2};
use std::f64::consts::PI;

#[test]
fn static_force_balance_to_1e9() {
    let m = Model::default();
    let hsu = HsuParams::<f64>::new(&m.suspension);
    let load = m.vehicle.sprung_mass_kg * G_MPS2;
    let d = static_travel_m(&hsu, load).unwrap();
    let f = spring_force_n(&hsu, d, &kinematics(&hsu, d)).0;
    assert!((f / load - 1.0).abs() < 1e-9, "F(δ_s) = {f}, load {load}");
}

#[test]
fn vehicle_stays_at_rest_on_a_flat_road() {
    let m = Model {
        terrain: Terrain::Flat { length_m: 50.0 },
        ..Default::default()
    };
    let p = QuarterCarParams::<f64>::new(&m).unwrap();
    let prof = m.terrain.profile::<f64>(0.02, 0);
    let (end, metrics) = simulate_quarter_car(
        &p,
        &Road {
            z_m: &prof.z_m,
            cells_per_m: 50.0,
            speed_mps: 10.0,
        },
        5e-4,
        4000,
        0,
        |_, _, _, _| {},
    );
    assert_eq!(end, RunEnd::Ok);
    assert!(
        metrics.accel_peak_mps2 < 1e-8,
        "peak {}",
        metrics.accel_peak_mps2
    );
    assert!(metrics.sws_range_m < 1e-10);
}

#[test]
fn precharge_too_low_has_no_equilibrium() {
    let mut m = Model::default();
    m.suspension.precharge_pa = 0.5e6;
    assert!(QuarterCarParams::<f64>::new(&m).is_err());
    m.suspension.precharge_pa = 40e6;
    assert!(QuarterCarParams::<f64>::new(&m).is_err());
}

/// Minimal complex arithmetic for the analytic transfer function.
#[derive(Clone, Copy)]
struct C(f64, f64);
impl C {
    fn mul(self, o: C) -> C {
        C(self.0 * o.0 - self.1 * o.1, self.0 * o.1 + self.1 * o.0)
    }
    fn sub(self, o: C) -> C {
        C(self.0 - o.0, self.1 - o.1)
    }
    fn add(self, o: C) -> C {
        C(self.0 + o.0, self.1 + o.1)
    }
    fn abs(self) -> f64 {
        self.0.hypot(self.1)
    }
}

/// |Z_s/Z_r| of the linear quarter-car: A B / ((m_s s² + A)(m_u s² + A + B) − A²), A = k + c s,
/// B = k_t + c_t s, s = iω.
fn transmissibility(m: &Model, f_hz: f64) -> f64 {
    let w = 2.0 * PI * f_hz;
    let a = C(
        m.suspension.linear_stiffness_n_per_m,
        m.suspension.damper.linear_ns_per_m * w,
    );
    let b = C(
        m.vehicle.contact_stiffness_n_per_m,
        m.vehicle.contact_damping_ns_per_m * w,
    );
    let ms = C(-m.vehicle.sprung_mass_kg * w * w, 0.0);
    let mu = C(-m.vehicle.unsprung_mass_kg * w * w, 0.0);
    let num = a.mul(b);
    let den = ms.add(a).mul(mu.add(a).add(b)).sub(a.mul(a));
    num.abs() / den.abs()
}

fn linear_model() -> Model {
    let mut m = Model::default();
    m.suspension.spring = SpringKind::Linear;
    m.suspension.damper.model = DamperKind::Linear;
    m
}

#[test]
fn linear_limit_matches_analytic_transmissibility() {
    let m0 = linear_model();
    let wavelength_m = 4.0;
    let amplitude_m = 0.004;
    for f_hz in [0.5f64, 1.0, 2.0, 5.0] {
        let mut m = m0.clone();
        let waves = (20.0 * f_hz).max(20.0) as u32;
        m.terrain = Terrain::Sine {
            wavelength_m,
            amplitude_m,
            waves,
            lead_in_m: 0.0,
            lead_out_m: 0.0,
        };
        let p = QuarterCarParams::<f64>::new(&m).unwrap();
        let spacing = 0.02;
        let prof = m.terrain.profile::<f64>(spacing, 0);
        let speed = f_hz * wavelength_m;
        let dt = 5e-4;
        let period_steps = (1.0 / (f_hz * dt)).round() as u32;
        let steps = waves * period_steps;
        // Project the hull's motion on sin/cos over the last ten periods (transients decayed:
        // the body mode's time constant is under 1 s).
        let from = steps - 10 * period_steps;
        let (mut s, mut c) = (0.0f64, 0.0f64);
        let mut min_contact = f64::MAX;
        let road = Road {
            z_m: &prof.z_m,
            cells_per_m: 1.0 / spacing,
            speed_mps: speed,
        };
        let (end, _) = simulate_quarter_car(&p, &road, dt, steps, 0, |k, x, out, _| {
            if k >= from {
                let ph = 2.0 * PI * f_hz * k as f64 * dt;
                s += x.hull_z_m * ph.sin();
                c += x.hull_z_m * ph.cos();
                min_contact = min_contact.min(out.contact_force_n);
            }
        });
        assert_eq!(end, RunEnd::Ok);
        assert!(
            min_contact > 0.0,
            "the wheel must stay on the ground for the linear limit"
        );
        let n = (10 * period_steps) as f64;
        let measured = 2.0 * (s * s + c * c).sqrt() / n / amplitude_m;
        let expected = transmissibility(&m, f_hz);
        assert!(
            (measured / expected - 1.0).abs() < 0.01,
            "{f_hz} Hz: simulated {measured:.5}, analytic {expected:.5}"
        );
    }
}

/// One RK4 step on a flat road with the valve at 0.5.
fn flat_road_step(
    p: &QuarterCarParams<f64>,
    x: &QuarterCarState<f64>,
    k: u32,
    dt: f64,
) -> QuarterCarState<f64> {
    let flat = [0.0; 8];
    let road = Road {
        z_m: &flat,
        cells_per_m: 1.0,
        speed_mps: 0.0,
    };
    quarter_car_rk4_step(p, x, &road, road_at_step(&road, k, dt), k, dt, 0.5).0
}

/// A smooth configuration: gas spring, linear damper, contact kept, flat road, released from a
/// displaced state; returns the state after `t_s`.
fn free_response(m: &Model, dt: f64, t_s: f64) -> QuarterCarState<f64> {
    let p = QuarterCarParams::<f64>::new(m).unwrap();
    let mut x = QuarterCarState {
        hull_z_m: 0.04,
        wheel_z_m: -0.005,
        valve_opening: 0.5,
        ..Default::default()
    };
    let steps = (t_s / dt).round() as u32;
    for k in 0..steps {
        x = flat_road_step(&p, &x, k, dt);
    }
    x
}

#[test]
fn rk4_converges_with_fourth_order() {
    let mut m = Model::default();
    m.suspension.damper.model = DamperKind::Linear;
    let t = 0.5;
    let reference = free_response(&m, 1e-5, t);
    let err = |dt: f64| {
        let x = free_response(&m, dt, t);
        (x.hull_z_m - reference.hull_z_m).abs() + (x.wheel_z_m - reference.wheel_z_m).abs()
    };
    let (e1, e2) = (err(2e-3), err(1e-3));
    let order = (e1 / e2).log2();
    assert!(
        (3.5..=4.5).contains(&order),
        "observed order {order} (errors {e1:.3e}, {e2:.3e})"
    );
}

/// Total energy: kinetic + gas (closed form of ∫ p dV) + contact spring + gravity.
fn energy(m: &Model, p: &QuarterCarParams<f64>, x: &QuarterCarState<f64>) -> f64 {
    let s = &m.suspension;
    let d = p.static_travel_m + x.wheel_z_m - x.hull_z_m;
    let xp = kinematics(&p.hsu, d).piston_compression_m;
    let v = s.gas_volume_m3 - s.piston_area_m2 * xp;
    let n = s.polytropic_index;
    let c = s.precharge_pa * s.gas_volume_m3.powf(n);
    let gas = c * (v.powf(1.0 - n) - s.gas_volume_m3.powf(1.0 - n)) / (n - 1.0)
        - s.ambient_pressure_pa * s.piston_area_m2 * xp;
    assert!((gas_pressure_pa(&p.hsu, xp) * v.powf(n) / c - 1.0).abs() < 1e-12);
    let kt = m.vehicle.contact_stiffness_n_per_m;
    let contact = 0.5 * kt * (p.static_contact_deflection_m - x.wheel_z_m).powi(2);
    let kinetic = 0.5 * m.vehicle.sprung_mass_kg * x.hull_v_mps.powi(2)
        + 0.5 * m.vehicle.unsprung_mass_kg * x.wheel_v_mps.powi(2);
    let gravity =
        G_MPS2 * (m.vehicle.sprung_mass_kg * x.hull_z_m + m.vehicle.unsprung_mass_kg * x.wheel_z_m);
    kinetic + gas + contact + gravity
}

#[test]
fn undamped_free_vibration_conserves_energy() {
    let mut m = Model::default();
    m.suspension.damper.model = DamperKind::Linear;
    m.suspension.damper.linear_ns_per_m = 0.0;
    m.vehicle.contact_damping_ns_per_m = 0.0;
    let p = QuarterCarParams::<f64>::new(&m).unwrap();
    let mut x = QuarterCarState {
        hull_z_m: 0.05,
        valve_opening: 0.5,
        ..Default::default()
    };
    let e_static = energy(
        &m,
        &p,
        &QuarterCarState {
            valve_opening: 0.5,
            ..Default::default()
        },
    );
    let e0 = energy(&m, &p, &x) - e_static;
    let dt = 5e-4;
    // Ten periods of the body mode.
    let periods = 10.0
        / hydrogas::model::characteristics::linearise(&m)
            .unwrap()
            .body_frequency_hz;
    let mut worst: f64 = 0.0;
    for k in 0..(periods / dt) as u32 {
        x = flat_road_step(&p, &x, k, dt);
        let d = p.static_travel_m + x.wheel_z_m - x.hull_z_m;
        assert!(d > 0.0 && d < p.hsu.travel_max_m, "stops must stay free");
        worst = worst.max(((energy(&m, &p, &x) - e_static) / e0 - 1.0).abs());
    }
    assert!(
        worst < 1e-6,
        "energy drift {worst:.3e} of the vibration energy"
    );
}

//! The in-plane vehicle against independent results: its linearised modes, symmetry, the
//! wheelbase delay, and the quarter-car it must reduce to.

use hydrogas::model::in_plane::*;
use hydrogas::model::quarter_car::{simulate_quarter_car, QuarterCarParams};
use hydrogas::model::road::Road;
use hydrogas::model::vehicle::RunEnd;
use hydrogas::study::spec::{DamperKind, Law, Model, Terrain, MAX_STATIONS};
use std::f64::consts::PI;

fn flat_road(z: &[f64]) -> Road<'_, f64> {
    Road {
        z_m: z,
        cells_per_m: 1.0,
        speed_mps: 0.0,
    }
}

/// Free response from a displaced state on a flat road; returns the hull heave and pitch.
fn free_response(m: &Model, x0: InPlaneState<f64>, dt: f64, t_s: f64) -> (Vec<f64>, Vec<f64>) {
    let p = InPlaneParams::<f64>::new(m).unwrap();
    let flat = [0.0; 8];
    let road = flat_road(&flat);
    let cmd = [0.5; MAX_STATIONS];
    let mut x = x0;
    let (mut z, mut th) = (Vec::new(), Vec::new());
    for k in 0..(t_s / dt) as u32 {
        z.push(x.hull_z_m);
        th.push(x.pitch_rad);
        let roads = station_roads_at_step(&p, &road, k, dt);
        x = in_plane_rk4_step(&p, &x, &road, &roads, k, dt, &cmd).0;
    }
    (z, th)
}

/// Frequency of the largest spectral peak of `y` (sampled every `dt`) within [lo, hi] Hz: a
/// dense DFT scan refined by a parabola through the three best bins.
fn spectral_peak_hz(y: &[f64], dt: f64, lo: f64, hi: f64) -> f64 {
    let step = 0.0005;
    let n = ((hi - lo) / step) as usize;
    let power = |f: f64| {
        let (mut re, mut im) = (0.0, 0.0);
        for (k, v) in y.iter().enumerate().step_by(4) {
            let ph = 2.0 * PI * f * k as f64 * dt;
            re += v * ph.cos();
            im += v * ph.sin();
        }
        re * re + im * im
    };
    let p: Vec<f64> = (0..=n).map(|i| power(lo + i as f64 * step)).collect();
    let i = (1..n).max_by(|&a, &b| p[a].total_cmp(&p[b])).unwrap();
    let d = 0.5 * (p[i - 1] - p[i + 1]) / (p[i - 1] - 2.0 * p[i] + p[i + 1]);
    lo + (i as f64 + d) * step
}

fn undamped() -> Model {
    let mut m = Model::default();
    m.suspension.damper.model = DamperKind::Linear;
    m.suspension.damper.linear_ns_per_m = 0.0;
    m.vehicle.contact_damping_ns_per_m = 0.0;
    m
}

#[test]
fn symmetric_vehicle_loads_every_station_like_the_quarter_car() {
    let m = Model::default();
    let st = in_plane_static(&m).unwrap();
    let q = QuarterCarParams::<f64>::new(&m).unwrap();
    for d in &st.travel_m {
        assert!(
            (d / q.static_travel_m - 1.0).abs() < 1e-9,
            "δ {d} vs quarter-car {}",
            q.static_travel_m
        );
    }
    let total: f64 = st.station_force_n.iter().sum();
    assert!((total / (m.in_plane.hull_mass_kg * 9.80665) - 1.0).abs() < 1e-12);
}

#[test]
fn static_balance_holds_with_the_cg_off_centre() {
    let mut m = Model::default();
    m.in_plane.station_positions_m = vec![2.9, 2.1, 1.3, 0.5, -0.3, -1.1, -1.9];
    let st = in_plane_static(&m).unwrap();
    let weight = m.in_plane.hull_mass_kg * 9.80665;
    let total: f64 = st.station_force_n.iter().sum();
    let moment: f64 = st
        .station_force_n
        .iter()
        .zip(&m.in_plane.station_positions_m)
        .map(|(f, a)| f * a)
        .sum();
    assert!((total / weight - 1.0).abs() < 1e-9);
    assert!(moment.abs() < 1e-9 * weight);
    // The rear stations, nearer the CG's side of the load, sit deeper in bump.
    assert!(st.travel_m[6] > st.travel_m[0]);
}

#[test]
fn a_precharge_that_cannot_carry_the_hull_has_no_equilibrium() {
    let mut m = Model::default();
    m.suspension.precharge_pa = 0.5e6;
    assert!(in_plane_static(&m).is_err());
}

#[test]
fn linearised_bounce_and_pitch_are_the_free_responses_spectral_peaks() {
    let m = undamped();
    let (f_bounce, f_pitch) = bounce_pitch_frequencies_hz(&m).unwrap();
    let dt = 5e-4;
    let (z, _) = free_response(
        &m,
        InPlaneState {
            hull_z_m: 0.004,
            ..Default::default()
        },
        dt,
        60.0,
    );
    let (_, th) = free_response(
        &m,
        InPlaneState {
            pitch_rad: 0.001,
            ..Default::default()
        },
        dt,
        60.0,
    );
    let peak_z = spectral_peak_hz(&z, dt, 0.5, 2.0);
    let peak_th = spectral_peak_hz(&th, dt, 0.5, 2.0);
    eprintln!(
        "bounce {f_bounce:.4} Hz (peak {peak_z:.4}), pitch {f_pitch:.4} Hz (peak {peak_th:.4})"
    );
    assert!(
        (peak_z / f_bounce - 1.0).abs() < 0.02,
        "bounce: linear {f_bounce}, spectral {peak_z}"
    );
    assert!(
        (peak_th / f_pitch - 1.0).abs() < 0.02,
        "pitch: linear {f_pitch}, spectral {peak_th}"
    );
    assert!(
        (f_bounce - f_pitch).abs() > 0.02,
        "the test needs distinct modes"
    );
}

#[test]
fn symmetric_vehicle_in_pure_heave_does_not_pitch() {
    let m = undamped();
    let (_, th) = free_response(
        &m,
        InPlaneState {
            hull_z_m: 0.02,
            ..Default::default()
        },
        5e-4,
        10.0,
    );
    let worst = th.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    assert!(worst < 1e-9, "pitch {worst} rad");
}

#[test]
fn stations_follow_the_front_one_by_their_wheelbase_delay() {
    let mut m = Model::default();
    m.in_plane.track_contact_length_m = 0.0;
    m.terrain = Terrain::HalfSineBump {
        length_m: 0.5,
        height_m: 0.05,
        lead_in_m: 5.0,
        lead_out_m: 10.0,
    };
    let p = InPlaneParams::<f64>::new(&m).unwrap();
    let spacing = 0.02;
    let prof = m.terrain.profile::<f64>(spacing, 0);
    let speed = 20.0 / 3.6;
    let dt = 5e-4;
    let road = Road {
        z_m: &prof.z_m,
        cells_per_m: 1.0 / spacing,
        speed_mps: speed,
    };
    let mut wheel: Vec<Vec<f64>> = vec![Vec::new(); 7];
    let steps = (4.0 / dt) as u32;
    simulate_in_plane(&p, &road, dt, steps, 0, |_, x, _| {
        for (i, w) in wheel.iter_mut().enumerate() {
            w.push(x.wheel_z_m[i]);
        }
    });
    let a = &m.in_plane.station_positions_m;
    for i in 1..7 {
        let expected = (a[0] - a[i]) / speed / dt;
        let xcorr = |lag: usize| -> f64 {
            (0..wheel[0].len() - lag)
                .map(|k| wheel[0][k] * wheel[i][k + lag])
                .sum()
        };
        let lag = (0..(expected as usize * 2))
            .max_by(|&x, &y| xcorr(x).total_cmp(&xcorr(y)))
            .unwrap();
        assert!(
            (lag as f64 - expected).abs() <= 2.0,
            "station {}: lag {lag} steps, expected {expected:.1}",
            i + 1
        );
    }
}

#[test]
fn one_station_reduces_to_the_quarter_car() {
    for law in [Law::Passive, Law::SkyhookOnOff] {
        let mut m = Model::default();
        m.control.law = law;
        m.in_plane.station_positions_m = vec![0.0];
        m.in_plane.hull_mass_kg = 2.0 * m.vehicle.sprung_mass_kg;
        m.in_plane.track_contact_length_m = 0.0;
        let spacing = 0.02;
        let prof = m.terrain.profile::<f64>(spacing, 0);
        let speed = 30.0 / 3.6;
        let road = Road {
            z_m: &prof.z_m,
            cells_per_m: 1.0 / spacing,
            speed_mps: speed,
        };
        let steps = (m.terrain.length_m() / speed / 5e-4) as u32;
        let (qe, q) = simulate_quarter_car(
            &QuarterCarParams::<f64>::new(&m).unwrap(),
            &road,
            5e-4,
            steps,
            0,
            |_, _, _, _| {},
        );
        let (ie, i) = simulate_in_plane(
            &InPlaneParams::<f64>::new(&m).unwrap(),
            &road,
            5e-4,
            steps,
            0,
            |_, _, _| {},
        );
        assert_eq!((qe, ie), (RunEnd::Ok, RunEnd::Ok));
        let s = &i.stations[0];
        let close = |a: f64, b: f64, name: &str| {
            assert!(
                (a - b).abs() <= 1e-6 * b.abs().max(1e-12),
                "{law:?} {name}: in-plane {a} vs quarter-car {b}"
            );
        };
        close(i.seat.accel_rms_mps2, q.accel_rms_mps2, "accel_rms");
        close(i.seat.accel_peak_mps2, q.accel_peak_mps2, "accel_peak");
        for (k, (a, b)) in s.floats().iter().zip(q.floats()).enumerate() {
            if k > 1 {
                close(*a, b, hydrogas::metrics::FLOAT_METRICS[k]);
            }
        }
        assert_eq!(s.stop_contacts, q.stop_contacts);
        assert!(i.seat.pitch_rate_peak_radps == 0.0);
    }
}

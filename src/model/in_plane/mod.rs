//! The in-plane tracked vehicle (DESIGN §3.4): hull bounce z and pitch θ (positive nose up) on N
//! road-wheel stations, each lumping the left and right units. Station i sits a_i forward of the
//! CG; the hull above it moves by z + a_i θ (small angles):
//!
//! M z̈ = Σ F_u,i − M g,  I θ̈ = Σ a_i F_u,i,  m_u,i z̈_u,i = F_c,i − F_u,i − m_u,i g,
//!
//! with F_u,i twice the unit force and m_u,i, k_t,i, c_t,i twice a wheel's. Station i meets the
//! terrain at x(t) − (a_1 − a_i). Wheel motion is vertical (the arm's arc is neglected) and
//! track tension is neglected. The driver's seat at a_d sees z̈ + a_d θ̈.

use crate::kahan::KahanSum;
use crate::metrics::bands::{NoBands, SeatSpectrum};
use crate::metrics::comfort::{ComfortFilters, ComfortMetrics, ComfortState};
use crate::metrics::{Accumulator, Metrics, FLOAT_METRICS};
use crate::model::characteristics::{linearise, Linearised};
use crate::model::control::{
    control_update, initial_valve_opening, valve_is_state, ControlParams, ControllerState,
};
use crate::model::hsu::NoEquilibrium;
use crate::model::hsu::{kinematics, spring_force_n, unit_force, HsuParams};
use crate::model::quarter_car::unilateral_contact_n;
use crate::model::road::{Road, RoadInput};
use crate::model::vehicle::{
    DetailColumn, DetailKind, DetailValue, Finished, RunEnd, VehicleModel,
};
use crate::real::{Count, Mask, Real, Scalar};
use crate::study::spec::{Model, G_MPS2, MAX_STATIONS};

/// Units per station (left and right, lumped).
pub const UNITS_PER_STATION: f64 = 2.0;

crate::shared_struct! {
    /// In-plane parameters in the engine's precision (the shaders' `InPlaneParams`).
    #[repr(C)]
    #[derive(Clone, Copy, Debug)]
    pub struct InPlaneParams<R> {
        pub hsu: HsuParams<R>,
        pub control: ControlParams<R>,
        pub stations: u32,
        pub valve_is_state: u32,
        pub hull_mass_kg: R,
        pub inv_hull_mass_per_kg: R,
        pub inv_pitch_inertia_per_kgm2: R,
        /// Lumped (two-wheel) unsprung mass, contact stiffness and damping of a station.
        pub inv_station_unsprung_mass_per_kg: R,
        pub station_unsprung_mass_kg: R,
        pub station_contact_stiffness_n_per_m: R,
        pub station_contact_damping_ns_per_m: R,
        pub gravity_mps2: R,
        pub driver_position_m: R,
        /// a_i, m.
        pub station_position_m: [R; MAX_STATIONS],
        /// a_1 − a_i: how far behind the front station station i meets the terrain, m.
        pub front_offset_m: [R; MAX_STATIONS],
        /// δ at static equilibrium, m.
        pub static_travel_m: [R; MAX_STATIONS],
        /// Static contact deflection and force of the lumped station (m, N).
        pub static_contact_deflection_m: [R; MAX_STATIONS],
        pub static_contact_force_n: [R; MAX_STATIONS],
        /// The seat's comfort filters.
        pub comfort: ComfortFilters<R>,
    } gather
}

// SAFETY: `#[repr(C)]` of 4-byte fields only (f32, u32 and arrays of f32): no padding.
unsafe impl bytemuck::Zeroable for InPlaneParams<f32> {}
unsafe impl bytemuck::Pod for InPlaneParams<f32> {}

/// Static equilibrium of the in-plane vehicle (f64).
#[derive(Clone, Debug, PartialEq)]
pub struct InPlaneStatic {
    /// Travel of each station's units, m.
    pub travel_m: Vec<f64>,
    /// Hull force of each station (both units), N.
    pub station_force_n: Vec<f64>,
}

/// Solves Newton's method on (Z, Θ, δ_i): for each station δ_i + F_c,i/k_t,i + Z + a_i Θ = 0
/// (the rigid hull over wheels pressed into the ground by their contact load, with the origin
/// of Z absorbing the geometry), Σ F_u,i = M g and Σ a_i F_u,i = 0; F_u,i = 2 F_spring(δ_i).
/// Every δ_i must lie inside the travel.
pub fn in_plane_static(m: &Model) -> Result<InPlaneStatic, NoEquilibrium> {
    let hsu = HsuParams::<f64>::new(&m.suspension);
    let ip = &m.in_plane;
    let a = &ip.station_positions_m;
    let n = a.len();
    let kt = UNITS_PER_STATION * m.vehicle.contact_stiffness_n_per_m;
    let mu = UNITS_PER_STATION * m.vehicle.unsprung_mass_kg;
    let weight = ip.hull_mass_kg * G_MPS2;
    let force = |d: f64| UNITS_PER_STATION * spring_force_n(&hsu, d, &kinematics(&hsu, d)).0;
    // Start from the even share (δ from the quarter-car solve with a station's load per unit).
    let share = weight / n as f64 / UNITS_PER_STATION;
    let d0 = crate::model::hsu::static_travel_m(&hsu, share)?;
    let mut x: Vec<f64> = vec![d0; n];
    x.extend([
        -(d0 + (UNITS_PER_STATION * share * 1.0 + mu * G_MPS2) / kt),
        0.0,
    ]);
    let residual = |x: &[f64]| -> Vec<f64> {
        let (z, th) = (x[n], x[n + 1]);
        let mut r: Vec<f64> = (0..n)
            .map(|i| x[i] + (force(x[i]) + mu * G_MPS2) / kt + z + a[i] * th)
            .collect();
        r.push(((0..n).map(|i| force(x[i])).sum::<f64>() - weight) / weight);
        r.push((0..n).map(|i| a[i] * force(x[i])).sum::<f64>() / weight);
        r
    };
    for _ in 0..50 {
        let r = residual(&x);
        if r.iter().all(|v| v.abs() < 1e-13) {
            break;
        }
        let h = 1e-7;
        let mut jac = vec![vec![0.0; n + 2]; n + 2];
        for j in 0..n + 2 {
            let mut xp = x.clone();
            xp[j] += h;
            let rp = residual(&xp);
            for i in 0..n + 2 {
                jac[i][j] = (rp[i] - r[i]) / h;
            }
        }
        let dx = solve(jac, r.iter().map(|v| -v).collect())
            .ok_or_else(|| NoEquilibrium("the static equations are singular".into()))?;
        for (xi, d) in x.iter_mut().zip(dx) {
            *xi += d;
        }
    }
    let r = residual(&x);
    let travel_m: Vec<f64> = x[..n].to_vec();
    if r.iter().any(|v| v.is_nan() || v.abs() >= 1e-9) {
        return Err(NoEquilibrium(
            "Newton did not converge on the static position".into(),
        ));
    }
    if let Some(i) = travel_m
        .iter()
        .position(|&d| d <= 0.0 || d >= hsu.travel_max_m)
    {
        return Err(NoEquilibrium(format!(
            "station {} would sit at δ = {:.3} m, outside its travel [0, {:.3}] m",
            i + 1,
            travel_m[i],
            hsu.travel_max_m
        )));
    }
    let station_force_n = travel_m.iter().map(|&d| force(d)).collect();
    Ok(InPlaneStatic {
        travel_m,
        station_force_n,
    })
}

/// Gaussian elimination with partial pivoting; None if singular.
fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    for c in 0..n {
        let p = (c..n).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if a[p][c].abs() < 1e-300 {
            return None;
        }
        a.swap(c, p);
        b.swap(c, p);
        for r in c + 1..n {
            let f = a[r][c] / a[c][c];
            let pivot_row = a[c].clone();
            for (x, p) in a[r][c..].iter_mut().zip(&pivot_row[c..]) {
                *x -= f * p;
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = vec![0.0; n];
    for r in (0..n).rev() {
        x[r] = (b[r] - (r + 1..n).map(|k| a[r][k] * x[k]).sum::<f64>()) / a[r][r];
    }
    Some(x)
}

impl<R: Real> InPlaneParams<R> {
    /// Builds the run parameters, solving the static equilibrium in f64.
    pub fn new(m: &Model) -> Result<Self, NoEquilibrium> {
        let st = in_plane_static(m)?;
        let ip = &m.in_plane;
        let f = R::from_f64;
        let kt = UNITS_PER_STATION * m.vehicle.contact_stiffness_n_per_m;
        let mu = UNITS_PER_STATION * m.vehicle.unsprung_mass_kg;
        let n = ip.station_positions_m.len();
        let arr = |v: &dyn Fn(usize) -> f64| -> [R; MAX_STATIONS] {
            std::array::from_fn(|i| if i < n { f(v(i)) } else { R::ZERO })
        };
        let a1 = ip.station_positions_m[0];
        Ok(InPlaneParams {
            hsu: HsuParams::new(&m.suspension),
            control: ControlParams::new(&m.control, m.simulation.dt_s),
            stations: n as u32,
            valve_is_state: valve_is_state(&m.control),
            hull_mass_kg: f(ip.hull_mass_kg),
            inv_hull_mass_per_kg: f(1.0 / ip.hull_mass_kg),
            inv_pitch_inertia_per_kgm2: f(1.0 / ip.pitch_inertia_kgm2),
            inv_station_unsprung_mass_per_kg: f(1.0 / mu),
            station_unsprung_mass_kg: f(mu),
            station_contact_stiffness_n_per_m: f(kt),
            station_contact_damping_ns_per_m: f(
                UNITS_PER_STATION * m.vehicle.contact_damping_ns_per_m
            ),
            gravity_mps2: f(G_MPS2),
            driver_position_m: f(ip.driver_position_m),
            station_position_m: arr(&|i| ip.station_positions_m[i]),
            front_offset_m: arr(&|i| a1 - ip.station_positions_m[i]),
            static_travel_m: arr(&|i| st.travel_m[i]),
            static_contact_deflection_m: arr(&|i| (st.station_force_n[i] + mu * G_MPS2) / kt),
            static_contact_force_n: arr(&|i| st.station_force_n[i] + mu * G_MPS2),
            comfort: ComfortFilters::new(m.simulation.dt_s),
        })
    }
}

crate::shared_struct! {
    /// Dynamic state: hull heave and pitch from static, and per station the wheel and its valve.
    #[repr(C)]
    #[derive(Clone, Copy, Debug, Default, PartialEq)]
    pub struct InPlaneState<R> {
        pub hull_z_m: R,
        pub hull_v_mps: R,
        pub pitch_rad: R,
        pub pitch_rate_radps: R,
        pub wheel_z_m: [R; MAX_STATIONS],
        pub wheel_v_mps: [R; MAX_STATIONS],
        pub valve_opening: [R; MAX_STATIONS],
    }
}

/// What one station does at an instant: the quarter-car's outputs, with the hull above the
/// station, the lumped station's contact force and one unit's damper quantities.
pub type StationOutputs<R> = crate::model::quarter_car::QuarterCarOutputs<R>;

/// Outputs of the in-plane derivative.
#[derive(Clone, Copy, Debug)]
pub struct InPlaneOutputs<R: Real> {
    pub hull_accel_mps2: R,
    pub pitch_accel_radps2: R,
    /// z̈ + a_d θ̈ at the driver's seat, m/s².
    pub seat_accel_mps2: R,
    pub station: [StationOutputs<R>; MAX_STATIONS],
}

/// The roads under the stations at time t: station i reads x = V t − (a_1 − a_i).
#[inline(always)]
pub fn station_roads<R: Real>(
    p: &InPlaneParams<R>,
    road: &impl RoadInput<R>,
    t_s: R,
) -> [(R, R); MAX_STATIONS] {
    let mut roads = [(R::ZERO, R::ZERO); MAX_STATIONS];
    for (i, r) in roads.iter_mut().enumerate().take(p.stations as usize) {
        *r = road.road_behind(t_s, p.front_offset_m[i]);
    }
    roads
}

/// The roads under the stations at t_k = k dt (step k's start, step k − 1's end).
#[inline(always)]
pub fn station_roads_at_step<R: Real>(
    p: &InPlaneParams<R>,
    road: &impl RoadInput<R>,
    step: u32,
    dt_s: R,
) -> [(R, R); MAX_STATIONS] {
    station_roads(p, road, R::from_f64(step as f64) * dt_s)
}

/// State derivative of the in-plane vehicle; `valve_cmd` holds each station's command.
#[inline(always)]
pub fn in_plane_derivative<R: Real>(
    p: &InPlaneParams<R>,
    x: &InPlaneState<R>,
    roads: &[(R, R); MAX_STATIONS],
    valve_cmd: &[R; MAX_STATIONS],
) -> (InPlaneState<R>, InPlaneOutputs<R>) {
    let units = R::from_f64(UNITS_PER_STATION);
    let mut total_n = R::ZERO;
    let mut moment_nm = R::ZERO;
    // Each station's outputs; `hull_accel_mps2` holds the station's position until the hull's
    // accelerations are known.
    let mut station = [StationOutputs {
        hull_accel_mps2: R::ZERO,
        travel_m: R::ZERO,
        travel_rate_mps: R::ZERO,
        contact_force_n: R::ZERO,
        damper_n: R::ZERO,
        damper_dp_pa: R::ZERO,
        gas_pressure_pa: R::ZERO,
        stop_contact: R::Mask::splat(false),
    }; MAX_STATIONS];
    let mut dx = InPlaneState::default();
    for i in 0..p.stations as usize {
        let a = p.station_position_m[i];
        let hull_z = x.hull_z_m + a * x.pitch_rad;
        let hull_v = x.hull_v_mps + a * x.pitch_rate_radps;
        let travel_m = p.static_travel_m[i] + x.wheel_z_m[i] - hull_z;
        let travel_rate_mps = x.wheel_v_mps[i] - hull_v;
        let u = unit_force(&p.hsu, travel_m, travel_rate_mps, x.valve_opening[i]);
        let station_n = units * u.total_n;
        let (road_z, road_rate) = roads[i];
        let contact_n = unilateral_contact_n(
            p.station_contact_stiffness_n_per_m,
            p.station_contact_damping_ns_per_m,
            p.static_contact_deflection_m[i],
            road_z,
            road_rate,
            x.wheel_z_m[i],
            x.wheel_v_mps[i],
        );
        total_n = total_n + station_n;
        moment_nm = moment_nm + a * station_n;
        dx.wheel_z_m[i] = x.wheel_v_mps[i];
        dx.wheel_v_mps[i] =
            (contact_n - station_n) * p.inv_station_unsprung_mass_per_kg - p.gravity_mps2;
        dx.valve_opening[i] = if p.valve_is_state != 0 {
            (valve_cmd[i] - x.valve_opening[i]) * p.control.inv_valve_time_constant_per_s
        } else {
            R::ZERO
        };
        station[i] = StationOutputs {
            hull_accel_mps2: a,
            travel_m,
            travel_rate_mps,
            contact_force_n: contact_n,
            damper_n: u.damper_n,
            damper_dp_pa: u.damper_dp_pa,
            gas_pressure_pa: u.gas_pressure_pa,
            stop_contact: u.stop_contact,
        };
    }
    let hull_accel_mps2 = total_n * p.inv_hull_mass_per_kg - p.gravity_mps2;
    let pitch_accel_radps2 = moment_nm * p.inv_pitch_inertia_per_kgm2;
    dx.hull_z_m = x.hull_v_mps;
    dx.hull_v_mps = hull_accel_mps2;
    dx.pitch_rad = x.pitch_rate_radps;
    dx.pitch_rate_radps = pitch_accel_radps2;
    for s in station.iter_mut() {
        s.hull_accel_mps2 = hull_accel_mps2 + s.hull_accel_mps2 * pitch_accel_radps2;
    }
    (
        dx,
        InPlaneOutputs {
            hull_accel_mps2,
            pitch_accel_radps2,
            seat_accel_mps2: hull_accel_mps2 + p.driver_position_m * pitch_accel_radps2,
            station,
        },
    )
}

/// x + h k, component-wise.
#[inline(always)]
pub fn in_plane_axpy<R: Real>(x: &InPlaneState<R>, h: R, k: &InPlaneState<R>) -> InPlaneState<R> {
    let mut wheel_z_m = [R::ZERO; MAX_STATIONS];
    let mut wheel_v_mps = [R::ZERO; MAX_STATIONS];
    let mut valve_opening = [R::ZERO; MAX_STATIONS];
    for i in 0..MAX_STATIONS {
        wheel_z_m[i] = x.wheel_z_m[i] + h * k.wheel_z_m[i];
        wheel_v_mps[i] = x.wheel_v_mps[i] + h * k.wheel_v_mps[i];
        valve_opening[i] = x.valve_opening[i] + h * k.valve_opening[i];
    }
    InPlaneState {
        hull_z_m: x.hull_z_m + h * k.hull_z_m,
        hull_v_mps: x.hull_v_mps + h * k.hull_v_mps,
        pitch_rad: x.pitch_rad + h * k.pitch_rad,
        pitch_rate_radps: x.pitch_rate_radps + h * k.pitch_rate_radps,
        wheel_z_m,
        wheel_v_mps,
        valve_opening,
    }
}

/// x + dt/6 (k1 + 2 k2 + 2 k3 + k4), component-wise.
#[inline(always)]
fn in_plane_rk4_combine<R: Real>(
    x: &InPlaneState<R>,
    dt_s: R,
    k: [&InPlaneState<R>; 4],
) -> InPlaneState<R> {
    use crate::model::quarter_car::rk4_sum;
    let sixth = dt_s / R::from_f64(6.0);
    let [k1, k2, k3, k4] = k;
    let mut wheel_z_m = [R::ZERO; MAX_STATIONS];
    let mut wheel_v_mps = [R::ZERO; MAX_STATIONS];
    let mut valve_opening = [R::ZERO; MAX_STATIONS];
    for i in 0..MAX_STATIONS {
        wheel_z_m[i] = x.wheel_z_m[i]
            + sixth
                * rk4_sum(
                    k1.wheel_z_m[i],
                    k2.wheel_z_m[i],
                    k3.wheel_z_m[i],
                    k4.wheel_z_m[i],
                );
        wheel_v_mps[i] = x.wheel_v_mps[i]
            + sixth
                * rk4_sum(
                    k1.wheel_v_mps[i],
                    k2.wheel_v_mps[i],
                    k3.wheel_v_mps[i],
                    k4.wheel_v_mps[i],
                );
        valve_opening[i] = x.valve_opening[i]
            + sixth
                * rk4_sum(
                    k1.valve_opening[i],
                    k2.valve_opening[i],
                    k3.valve_opening[i],
                    k4.valve_opening[i],
                );
    }
    InPlaneState {
        hull_z_m: x.hull_z_m + sixth * rk4_sum(k1.hull_z_m, k2.hull_z_m, k3.hull_z_m, k4.hull_z_m),
        hull_v_mps: x.hull_v_mps
            + sixth * rk4_sum(k1.hull_v_mps, k2.hull_v_mps, k3.hull_v_mps, k4.hull_v_mps),
        pitch_rad: x.pitch_rad
            + sixth * rk4_sum(k1.pitch_rad, k2.pitch_rad, k3.pitch_rad, k4.pitch_rad),
        pitch_rate_radps: x.pitch_rate_radps
            + sixth
                * rk4_sum(
                    k1.pitch_rate_radps,
                    k2.pitch_rate_radps,
                    k3.pitch_rate_radps,
                    k4.pitch_rate_radps,
                ),
        wheel_z_m,
        wheel_v_mps,
        valve_opening,
    }
}

/// Classical RK4 over one step from t_k = k dt, given the station roads at t_k; returns the new
/// state, the outputs at the step's start (the k1 evaluation) and the station roads at t_k+1,
/// which are the next step's start (the quarter-car's order).
#[inline(always)]
pub fn in_plane_rk4_step<R: Real>(
    p: &InPlaneParams<R>,
    x: &InPlaneState<R>,
    road: &impl RoadInput<R>,
    roads_start: &[(R, R); MAX_STATIONS],
    step: u32,
    dt_s: R,
    valve_cmd: &[R; MAX_STATIONS],
) -> (InPlaneState<R>, InPlaneOutputs<R>, [(R, R); MAX_STATIONS]) {
    let half = R::from_f64(0.5);
    let rh = station_roads(p, road, (R::from_f64(step as f64) + half) * dt_s);
    let r1 = station_roads_at_step(p, road, step + 1, dt_s);
    let (k1, out) = in_plane_derivative(p, x, roads_start, valve_cmd);
    let (k2, _) = in_plane_derivative(p, &in_plane_axpy(x, half * dt_s, &k1), &rh, valve_cmd);
    let (k3, _) = in_plane_derivative(p, &in_plane_axpy(x, half * dt_s, &k2), &rh, valve_cmd);
    let (k4, _) = in_plane_derivative(p, &in_plane_axpy(x, dt_s, &k3), &r1, valve_cmd);
    (in_plane_rk4_combine(x, dt_s, [&k1, &k2, &k3, &k4]), out, r1)
}

crate::shared_struct! {
    /// Sums and peaks at the driver's seat and of the pitch motion.
    #[repr(C)]
    #[derive(Clone, Copy, Debug, Default)]
    pub struct SeatAccumulator<R: Real> {
        samples: R::Count,
        accel_sq: KahanSum<R>,
        accel_peak: R,
        pitch_rate_sq: KahanSum<R>,
        pitch_rate_peak: R,
        pitch_accel_sq: KahanSum<R>,
        pitch_accel_peak: R,
    }
}

impl<R: Real> SeatAccumulator<R> {
    #[inline(always)]
    pub fn sample(
        &mut self,
        seat_accel_mps2: R,
        pitch_rate_radps: R,
        pitch_accel_radps2: R,
        m: R::Mask,
    ) {
        self.samples = self.samples.increment(m);
        self.accel_sq
            .add_where(seat_accel_mps2 * seat_accel_mps2, m);
        self.accel_peak = R::select(
            m,
            self.accel_peak.max(seat_accel_mps2.abs()),
            self.accel_peak,
        );
        self.pitch_rate_sq
            .add_where(pitch_rate_radps * pitch_rate_radps, m);
        self.pitch_rate_peak = R::select(
            m,
            self.pitch_rate_peak.max(pitch_rate_radps.abs()),
            self.pitch_rate_peak,
        );
        self.pitch_accel_sq
            .add_where(pitch_accel_radps2 * pitch_accel_radps2, m);
        self.pitch_accel_peak = R::select(
            m,
            self.pitch_accel_peak.max(pitch_accel_radps2.abs()),
            self.pitch_accel_peak,
        );
    }

    pub fn finish(&self, lane: usize) -> SeatMetrics {
        let n = self.samples.lane(lane).max(1) as f64;
        SeatMetrics {
            accel_rms_mps2: (self.accel_sq.value().lane(lane) / n).sqrt(),
            accel_peak_mps2: self.accel_peak.lane(lane),
            pitch_rate_rms_radps: (self.pitch_rate_sq.value().lane(lane) / n).sqrt(),
            pitch_rate_peak_radps: self.pitch_rate_peak.lane(lane),
            pitch_accel_rms_radps2: (self.pitch_accel_sq.value().lane(lane) / n).sqrt(),
            pitch_accel_peak_radps2: self.pitch_accel_peak.lane(lane),
        }
    }
}

/// Seat and pitch metrics of an in-plane run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SeatMetrics {
    pub accel_rms_mps2: f64,
    pub accel_peak_mps2: f64,
    pub pitch_rate_rms_radps: f64,
    pub pitch_rate_peak_radps: f64,
    pub pitch_accel_rms_radps2: f64,
    pub pitch_accel_peak_radps2: f64,
}

/// Pitch columns of in-plane runs, in output order ([`SeatMetrics::pitch`]).
pub const PITCH_METRICS: [&str; 4] = [
    "pitch_rate_rms_radps",
    "pitch_rate_peak_radps",
    "pitch_accel_rms_radps2",
    "pitch_accel_peak_radps2",
];

impl SeatMetrics {
    /// The pitch figures in the order of [`PITCH_METRICS`].
    pub fn pitch(&self) -> [f64; 4] {
        [
            self.pitch_rate_rms_radps,
            self.pitch_rate_peak_radps,
            self.pitch_accel_rms_radps2,
            self.pitch_accel_peak_radps2,
        ]
    }
}

crate::shared_struct! {
    /// Everything an in-plane run carries between steps.
    #[repr(C)]
    #[derive(Clone, Copy, Debug, Default)]
    pub struct InPlaneRunState<R: Real> {
        pub x: InPlaneState<R>,
        pub ctrl: [ControllerState<R>; MAX_STATIONS],
        pub station: [Accumulator<R>; MAX_STATIONS],
        pub seat: SeatAccumulator<R>,
        /// Hull acceleration above each station at the previous step (the controllers' sensors).
        pub hull_accel_mps2: [R; MAX_STATIONS],
        pub step: R::Count,
        pub diverged: R::Count,
        pub comfort: ComfortState<R>,
    }
}

/// Metrics of a finished in-plane run: the seat and pitch, and each station's unit.
#[derive(Clone, Debug, PartialEq)]
pub struct InPlaneMetrics {
    pub seat: SeatMetrics,
    pub comfort: ComfortMetrics,
    pub stations: Vec<Metrics>,
}

// SAFETY: `#[repr(C)]`, 4-byte fields only (f32 and u32, nested and in arrays): no padding.
unsafe impl bytemuck::Zeroable for InPlaneRunState<f32> {}
unsafe impl bytemuck::Pod for InPlaneRunState<f32> {}

/// The state an in-plane run starts from: static equilibrium, valves at u_passive (u_ff for
/// the PID valve).
pub fn in_plane_initial_state<R: Real>(p: &InPlaneParams<R>) -> InPlaneRunState<R> {
    let valve0 = initial_valve_opening(&p.control, p.valve_is_state);
    InPlaneRunState {
        x: InPlaneState {
            valve_opening: [valve0; MAX_STATIONS],
            ..Default::default()
        },
        ctrl: [ControllerState {
            u_cmd: valve0,
            ..Default::default()
        }; MAX_STATIONS],
        ..Default::default()
    }
}

/// `a` where `m` is set, else `b`, component-wise.
#[inline(always)]
fn in_plane_select<R: Real>(
    m: R::Mask,
    a: &InPlaneState<R>,
    b: &InPlaneState<R>,
) -> InPlaneState<R> {
    let mut wheel_z_m = [R::ZERO; MAX_STATIONS];
    let mut wheel_v_mps = [R::ZERO; MAX_STATIONS];
    let mut valve_opening = [R::ZERO; MAX_STATIONS];
    for i in 0..MAX_STATIONS {
        wheel_z_m[i] = R::select(m, a.wheel_z_m[i], b.wheel_z_m[i]);
        wheel_v_mps[i] = R::select(m, a.wheel_v_mps[i], b.wheel_v_mps[i]);
        valve_opening[i] = R::select(m, a.valve_opening[i], b.valve_opening[i]);
    }
    InPlaneState {
        hull_z_m: R::select(m, a.hull_z_m, b.hull_z_m),
        hull_v_mps: R::select(m, a.hull_v_mps, b.hull_v_mps),
        pitch_rad: R::select(m, a.pitch_rad, b.pitch_rad),
        pitch_rate_radps: R::select(m, a.pitch_rate_radps, b.pitch_rate_radps),
        wheel_z_m,
        wheel_v_mps,
        valve_opening,
    }
}

/// Advances an in-plane run over steps `steps` (the counter shared by all lanes), lane by lane
/// up to its `step_end` or until it diverges, in the quarter-car's order per step: every
/// station's controller, the RK4 step, the metrics samples from `metrics_from_step` on, and
/// `observe(step, state, outputs)` for traces. A lane that has ended keeps its integrated state
/// and metrics (its controller memory, which nothing reads again, goes on updating). Every
/// running lane starts at `steps.start`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn in_plane_advance<R: Real>(
    p: &InPlaneParams<R>,
    road: &impl RoadInput<R>,
    dt_s: R,
    run: &mut InPlaneRunState<R>,
    steps: std::ops::Range<u32>,
    step_end: R::Count,
    metrics_from_step: R::Count,
    bands: &mut impl SeatSpectrum<R>,
    mut observe: impl FnMut(u32, &InPlaneState<R>, &InPlaneOutputs<R>),
) {
    let n = p.stations as usize;
    let mut roads_start = station_roads_at_step(p, road, steps.start, dt_s);
    for step in steps {
        let active = step_end.above(step) & !run.diverged.nonzero();
        if !active.any() {
            break;
        }
        let x = run.x;
        let mut x_step = x;
        let mut cmd = [R::ZERO; MAX_STATIONS];
        for (i, cmd_i) in cmd.iter_mut().enumerate().take(n) {
            let a = p.station_position_m[i];
            let travel_m = p.static_travel_m[i] + x.wheel_z_m[i] - (x.hull_z_m + a * x.pitch_rad);
            control_update(
                &p.control,
                &p.hsu,
                &mut run.ctrl[i],
                step,
                travel_m,
                x.valve_opening[i],
                x.hull_v_mps + a * x.pitch_rate_radps,
                x.wheel_v_mps[i],
                run.hull_accel_mps2[i],
            );
            *cmd_i = run.ctrl[i].u_cmd;
            if p.valve_is_state == 0 {
                x_step.valve_opening[i] = *cmd_i;
            }
        }
        let (next, out, roads_end) =
            in_plane_rk4_step(p, &x_step, road, &roads_start, step, dt_s, &cmd);
        roads_start = roads_end;
        observe(step, &x_step, &out);
        let sampled = active & !metrics_from_step.above(step);
        let aw = run
            .comfort
            .comfort_sample(&p.comfort, out.seat_accel_mps2, active, sampled);
        bands.sample(out.seat_accel_mps2, aw, active, sampled);
        run.seat.sample(
            out.seat_accel_mps2,
            x_step.pitch_rate_radps,
            out.pitch_accel_radps2,
            sampled,
        );
        for i in 0..n {
            let s = &out.station[i];
            run.station[i].sample(
                &s.sample(p.static_travel_m[i], &run.ctrl[i]),
                p.static_contact_force_n[i],
                sampled,
            );
        }
        for i in 0..n {
            run.hull_accel_mps2[i] = out.station[i].hull_accel_mps2;
        }
        let mut finite = next.hull_z_m.is_finite()
            & next.hull_v_mps.is_finite()
            & next.pitch_rad.is_finite()
            & next.pitch_rate_radps.is_finite();
        for i in 0..n {
            finite = finite
                & next.wheel_z_m[i].is_finite()
                & next.wheel_v_mps[i].is_finite()
                & next.valve_opening[i].is_finite();
        }
        let advanced = active & finite;
        run.x = in_plane_select(advanced, &next, &x);
        run.step = R::Count::select(advanced, R::Count::splat(step + 1), run.step);
        run.diverged = R::Count::select(active & !finite, R::Count::splat(1), run.diverged);
    }
}

/// How lane `lane` of a finished in-plane run state ended, and its metrics.
pub fn in_plane_finish<R: Real>(
    p: &InPlaneParams<R>,
    run: &InPlaneRunState<R>,
    lane: usize,
) -> (RunEnd, InPlaneMetrics) {
    let end = if run.diverged.lane(lane) != 0 {
        RunEnd::Diverged(run.step.lane(lane))
    } else {
        RunEnd::Ok
    };
    let travel_max_m = p.hsu.travel_max_m.lane(lane);
    let stations = (0..p.stations as usize)
        .map(|i| {
            run.station[i].finish(
                lane,
                p.static_travel_m[i].lane(lane),
                travel_max_m,
                p.static_contact_force_n[i].lane(lane),
            )
        })
        .collect();
    (
        end,
        InPlaneMetrics {
            seat: run.seat.finish(lane),
            comfort: run.comfort.finish(&p.comfort, lane),
            stations,
        },
    )
}

/// Integrates one in-plane run from static equilibrium for `steps` steps (see
/// [`in_plane_advance`]).
pub fn simulate_in_plane<R: Scalar>(
    p: &InPlaneParams<R>,
    road: &Road<R>,
    dt_s: R,
    steps: u32,
    metrics_from_step: u32,
    observe: impl FnMut(u32, &InPlaneState<R>, &InPlaneOutputs<R>),
) -> (RunEnd, InPlaneMetrics) {
    let mut run = in_plane_initial_state(p);
    in_plane_advance(
        p,
        road,
        dt_s,
        &mut run,
        0..steps,
        steps,
        metrics_from_step,
        &mut NoBands,
        observe,
    );
    in_plane_finish(p, &run, 0)
}

/// Natural frequencies (Hz) and mode shapes of the in-plane vehicle linearised at static, from
/// K φ = ω² M φ over (z, θ, z_u,1..N): each station adds its units' rate k_s = 2 dF/dδ between
/// hull point z + a_i θ and wheel, and its contact 2 k_t between wheel and ground. Modes come
/// sorted by frequency; shapes are mass-normalised.
pub fn in_plane_modes(m: &Model) -> Result<Vec<(f64, Vec<f64>)>, NoEquilibrium> {
    let st = in_plane_static(m)?;
    let hsu = HsuParams::<f64>::new(&m.suspension);
    let force = |d: f64| spring_force_n(&hsu, d, &kinematics(&hsu, d)).0;
    let ip = &m.in_plane;
    let n = ip.station_positions_m.len();
    let dof = n + 2;
    let mut k = vec![vec![0.0; dof]; dof];
    let kc = UNITS_PER_STATION * m.vehicle.contact_stiffness_n_per_m;
    for (i, (&a, &d)) in ip.station_positions_m.iter().zip(&st.travel_m).enumerate() {
        let h = 1e-6;
        let ks = UNITS_PER_STATION * (force(d + h) - force(d - h)) / (2.0 * h);
        // Relative coordinate e = z_u,i − z − a θ with gradient g over (z, θ, z_u,i).
        let g = [(0, -1.0), (1, -a), (2 + i, 1.0)];
        for &(r, gr) in &g {
            for &(c, gc) in &g {
                k[r][c] += ks * gr * gc;
            }
        }
        k[2 + i][2 + i] += kc;
    }
    let mut mass = vec![ip.hull_mass_kg, ip.pitch_inertia_kgm2];
    mass.extend(std::iter::repeat_n(
        UNITS_PER_STATION * m.vehicle.unsprung_mass_kg,
        n,
    ));
    let a: Vec<Vec<f64>> = (0..dof)
        .map(|r| {
            (0..dof)
                .map(|c| k[r][c] / (mass[r] * mass[c]).sqrt())
                .collect()
        })
        .collect();
    let (values, vectors) = jacobi_eigen(a);
    let mut modes: Vec<(f64, Vec<f64>)> = values
        .iter()
        .enumerate()
        .map(|(j, &w2)| {
            let shape = (0..dof).map(|r| vectors[r][j] / mass[r].sqrt()).collect();
            (w2.max(0.0).sqrt() / (2.0 * std::f64::consts::PI), shape)
        })
        .collect();
    modes.sort_by(|x, y| x.0.total_cmp(&y.0));
    Ok(modes)
}

/// (bounce, pitch) frequencies, Hz: the modes whose shapes move the hull's heave, resp. pitch,
/// most (in kinetic-energy share).
pub fn bounce_pitch_frequencies_hz(m: &Model) -> Result<(f64, f64), NoEquilibrium> {
    let modes = in_plane_modes(m)?;
    let share = |shape: &[f64], dofi: usize, inertia: f64| {
        let total: f64 = shape
            .iter()
            .enumerate()
            .map(|(r, v)| v * v * dof_mass(m, r))
            .sum();
        shape[dofi] * shape[dofi] * inertia / total
    };
    let pick = |dofi: usize, inertia: f64| {
        modes
            .iter()
            .max_by(|x, y| share(&x.1, dofi, inertia).total_cmp(&share(&y.1, dofi, inertia)))
            .map(|x| x.0)
            .unwrap_or(f64::NAN)
    };
    Ok((
        pick(0, m.in_plane.hull_mass_kg),
        pick(1, m.in_plane.pitch_inertia_kgm2),
    ))
}

fn dof_mass(m: &Model, r: usize) -> f64 {
    match r {
        0 => m.in_plane.hull_mass_kg,
        1 => m.in_plane.pitch_inertia_kgm2,
        _ => UNITS_PER_STATION * m.vehicle.unsprung_mass_kg,
    }
}

/// Eigenvalues and eigenvectors (columns) of a symmetric matrix by cyclic Jacobi rotations.
fn jacobi_eigen(mut a: Vec<Vec<f64>>) -> (Vec<f64>, Vec<Vec<f64>>) {
    let n = a.len();
    let mut v: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| if i == j { 1.0 } else { 0.0 }).collect())
        .collect();
    for _ in 0..100 {
        let off: f64 = (0..n)
            .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i][j] * a[i][j])
            .sum();
        if off < 1e-22 * (0..n).map(|i| a[i][i] * a[i][i]).sum::<f64>() {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                if a[p][q] == 0.0 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                rotate_columns(&mut a, p, q, c, s);
                rotate_rows(&mut a, p, q, c, s);
                rotate_columns(&mut v, p, q, c, s);
            }
        }
    }
    ((0..n).map(|i| a[i][i]).collect(), v)
}

/// The station metrics of the output, as (index into [`Metrics::floats`], column name): a
/// station's hull acceleration rms, then every metric after the two seat accelerations.
fn station_float_columns() -> impl Iterator<Item = (usize, String)> {
    std::iter::once((0, "station_accel_rms_mps2".to_string())).chain(
        FLOAT_METRICS
            .iter()
            .enumerate()
            .skip(2)
            .map(|(k, name)| (k, format!("{name}_per_station"))),
    )
}

impl InPlaneMetrics {
    /// The run's row: the seat's accelerations, and for every station metric the largest over
    /// the stations (the station closest to its limit decides). The seat bands are the
    /// caller's.
    pub fn summary(&self) -> Metrics {
        let max = |f: &dyn Fn(&Metrics) -> f64| {
            self.stations
                .iter()
                .map(f)
                .fold(f64::NEG_INFINITY, f64::max)
        };
        Metrics {
            accel_rms_mps2: self.seat.accel_rms_mps2,
            accel_peak_mps2: self.seat.accel_peak_mps2,
            sws_bump_max_m: max(&|m| m.sws_bump_max_m),
            sws_rebound_max_m: max(&|m| m.sws_rebound_max_m),
            sws_range_m: max(&|m| m.sws_range_m),
            sws_rms_m: max(&|m| m.sws_rms_m),
            sws_used_fraction: max(&|m| m.sws_used_fraction),
            stop_contacts: self
                .stations
                .iter()
                .map(|m| m.stop_contacts)
                .max()
                .unwrap_or(0),
            stop_time_fraction: max(&|m| m.stop_time_fraction),
            contact_force_rms_ratio: max(&|m| m.contact_force_rms_ratio),
            airborne_fraction: max(&|m| m.airborne_fraction),
            damper_power_mean_w: max(&|m| m.damper_power_mean_w),
            damper_dp_max_pa: max(&|m| m.damper_dp_max_pa),
            gas_pressure_max_pa: max(&|m| m.gas_pressure_max_pa),
            valve_clipped_fraction: max(&|m| m.valve_clipped_fraction),
            valve_open_fraction: max(&|m| m.valve_open_fraction),
            samples: self.stations.first().map_or(0, |m| m.samples),
            comfort: self.comfort,
            bands: None,
            boundary: None,
        }
    }

    /// The values of [`InPlane`]'s detail columns: the pitch figures, each station metric as a
    /// list over the stations (front first), and the stations' stop contacts.
    pub fn detail(&self) -> Vec<DetailValue> {
        let per_station = |k: usize| {
            DetailValue::FloatPerUnit(self.stations.iter().map(|m| m.floats()[k]).collect())
        };
        self.seat
            .pitch()
            .map(DetailValue::Float)
            .into_iter()
            .chain(station_float_columns().map(|(k, _)| per_station(k)))
            .chain(std::iter::once(DetailValue::CountPerUnit(
                self.stations.iter().map(|m| m.stop_contacts).collect(),
            )))
            .collect()
    }
}

/// Columns p and q of `m` turned by the rotation (c, s).
fn rotate_columns(m: &mut [Vec<f64>], p: usize, q: usize, c: f64, s: f64) {
    for row in m.iter_mut() {
        let (x, y) = (row[p], row[q]);
        row[p] = c * x - s * y;
        row[q] = s * x + c * y;
    }
}

/// Rows p and q of `m` turned by the rotation (c, s).
fn rotate_rows(m: &mut [Vec<f64>], p: usize, q: usize, c: f64, s: f64) {
    let (rp, rq) = (m[p].clone(), m[q].clone());
    for (k, (x, y)) in rp.iter().zip(&rq).enumerate() {
        m[p][k] = c * x - s * y;
        m[q][k] = s * x + c * y;
    }
}

/// The in-plane vehicle as the engines run it.
pub struct InPlane;

impl VehicleModel for InPlane {
    const NAME: &'static str = "in_plane";
    const WGSL: &'static [(&'static str, &'static str)] = &[
        (
            "quarter_car.wgsl",
            include_str!("../quarter_car/quarter_car.wgsl"),
        ),
        ("in_plane.wgsl", include_str!("in_plane.wgsl")),
    ];
    const WGSL_ADVANCE: &'static str = "in_plane_advance";
    const FIXED_KEYS: &'static [(&'static str, &'static str)] = &[(
        "in_plane.track_contact_length_m",
        "the track-bridged profiles are shared by every design; expected it set once in [in_plane], not varied",
    )];
    crate::vehicle_model_structs!(InPlaneParams, InPlaneRunState);

    fn prepare<R: Scalar>(m: &Model) -> Result<InPlaneParams<R>, NoEquilibrium> {
        InPlaneParams::new(m)
    }
    #[inline(always)]
    fn initial<R: Real>(p: &InPlaneParams<R>) -> InPlaneRunState<R> {
        in_plane_initial_state(p)
    }
    #[inline(always)]
    fn advance<R: Real>(
        p: &InPlaneParams<R>,
        road: &impl RoadInput<R>,
        dt_s: R,
        run: &mut InPlaneRunState<R>,
        steps: std::ops::Range<u32>,
        step_end: R::Count,
        metrics_from_step: R::Count,
        bands: &mut impl SeatSpectrum<R>,
    ) {
        in_plane_advance(
            p,
            road,
            dt_s,
            run,
            steps,
            step_end,
            metrics_from_step,
            bands,
            |_, _, _| {},
        )
    }
    fn finish<R: Real>(p: &InPlaneParams<R>, run: &InPlaneRunState<R>, lane: usize) -> Finished {
        let (end, m) = in_plane_finish(p, run, lane);
        Finished {
            end,
            metrics: m.summary(),
            detail: Some(Box::new(m.detail())),
        }
    }
    fn progress(run: &InPlaneRunState<f32>) -> (u32, bool) {
        (run.step, run.diverged != 0)
    }
    fn step_cost(m: &Model) -> u64 {
        1 + m.in_plane.station_positions_m.len() as u64
    }
    fn bridge_m(m: &Model) -> Option<f64> {
        Some(m.in_plane.track_contact_length_m)
    }
    /// The unit linearised carries the front station's share of the hull, from the in-plane
    /// static solve: m_s = F_u,1 / (2 g); every station's static travel comes with it.
    fn linearise(m: &Model) -> Result<Linearised, NoEquilibrium> {
        let st = in_plane_static(m)?;
        let mut unit = m.clone();
        unit.vehicle.sprung_mass_kg = st.station_force_n[0] / UNITS_PER_STATION / G_MPS2;
        Ok(Linearised {
            station_static_travel_m: st.travel_m,
            ..linearise(&unit)?
        })
    }
    /// The pitch figures ([`PITCH_METRICS`]), each station metric as a list over the stations,
    /// then the stations' stop contacts ([`InPlaneMetrics::detail`]).
    fn detail_columns(m: &Model) -> Vec<DetailColumn> {
        let n = m.in_plane.station_positions_m.len();
        let column = |name: String, kind| DetailColumn { name, kind };
        PITCH_METRICS
            .iter()
            .map(|name| column(name.to_string(), DetailKind::Float))
            .chain(
                station_float_columns().map(|(_, name)| column(name, DetailKind::FloatPerUnit(n))),
            )
            .chain(std::iter::once(column(
                "stop_contacts_per_station".into(),
                DetailKind::CountPerUnit(n),
            )))
            .collect()
    }
}

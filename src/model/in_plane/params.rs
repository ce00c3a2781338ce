//! The in-plane vehicle's parameters in the engine's precision (the shaders' `InPlaneParams`),
//! built from the study's model with the static equilibrium (DESIGN §3.4) solved in f64.

use crate::metrics::comfort::ComfortFilters;
use crate::model::control::{valve_is_state, ControlParams};
use crate::model::hsu::{kinematics, prepared_spring_force_n, HsuParams, NoEquilibrium};
use crate::real::Real;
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
    let force =
        |d: f64| UNITS_PER_STATION * prepared_spring_force_n(&hsu, d, &kinematics(&hsu, d)).0;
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

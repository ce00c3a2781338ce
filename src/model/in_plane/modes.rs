//! The in-plane vehicle's natural frequencies and mode shapes, linearised at static (K φ = ω² M φ,
//! by Jacobi rotations), and the bounce and pitch frequencies among them.

use super::params::{in_plane_static, UNITS_PER_STATION};
use crate::model::hsu::{kinematics, prepared_spring_force_n, HsuParams, NoEquilibrium};
use crate::study::spec::Model;

/// Natural frequencies (Hz) and mode shapes of the in-plane vehicle linearised at static, from
/// K φ = ω² M φ over (z, θ, z_u,1..N): each station adds its units' rate k_s = 2 dF/dδ between
/// hull point z + a_i θ and wheel, and its contact 2 k_t between wheel and ground. Modes come
/// sorted by frequency; shapes are mass-normalised.
pub fn in_plane_modes(m: &Model) -> Result<Vec<(f64, Vec<f64>)>, NoEquilibrium> {
    let st = in_plane_static(m)?;
    let hsu = HsuParams::<f64>::new(&m.suspension);
    let force = |d: f64| prepared_spring_force_n(&hsu, d, &kinematics(&hsu, d)).0;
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

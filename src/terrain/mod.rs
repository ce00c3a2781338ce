//! Terrain profiles (DESIGN §3.5): deterministic courses and obstacles, stored at a fixed
//! spacing and read by linear interpolation; the road's vertical rate is speed × local slope.

use crate::real::{Real, Scalar};
use crate::study::spec::Terrain;
use std::f64::consts::PI;

/// A profile z(x) sampled at x = i·spacing from x = 0; flat at its last value beyond the end.
#[derive(Clone, Debug)]
pub struct Profile<R> {
    pub spacing_m: R,
    /// 1/spacing, 1/m.
    pub cells_per_m: R,
    pub z_m: Vec<R>,
}

impl Terrain {
    /// Length of the whole course (lead-in, feature, lead-out), m.
    pub fn length_m(&self) -> f64 {
        match *self {
            Terrain::Flat { length_m } => length_m,
            Terrain::Sine {
                wavelength_m,
                waves,
                lead_in_m,
                lead_out_m,
                ..
            }
            | Terrain::Haversine {
                wavelength_m,
                waves,
                lead_in_m,
                lead_out_m,
                ..
            } => lead_in_m + wavelength_m * waves as f64 + lead_out_m,
            Terrain::HalfSineBump {
                length_m,
                lead_in_m,
                lead_out_m,
                ..
            }
            | Terrain::Pothole {
                length_m,
                lead_in_m,
                lead_out_m,
                ..
            } => lead_in_m + length_m + lead_out_m,
            Terrain::Trapezoid {
                ramp_m,
                top_m,
                lead_in_m,
                lead_out_m,
                ..
            } => lead_in_m + 2.0 * ramp_m + top_m + lead_out_m,
            Terrain::Step {
                lead_in_m,
                lead_out_m,
                ..
            } => lead_in_m + lead_out_m,
        }
    }

    /// Exact elevation of the course at x, m (x from the start of the lead-in).
    pub fn elevation_m(&self, x_m: f64) -> f64 {
        match *self {
            Terrain::Flat { .. } => 0.0,
            Terrain::Sine {
                wavelength_m,
                amplitude_m,
                waves,
                lead_in_m,
                ..
            } => periodic(x_m - lead_in_m, wavelength_m, waves, |ph| {
                amplitude_m * ph.sin()
            }),
            Terrain::Haversine {
                wavelength_m,
                height_m,
                waves,
                lead_in_m,
                ..
            } => periodic(x_m - lead_in_m, wavelength_m, waves, |ph| {
                0.5 * height_m * (1.0 - ph.cos())
            }),
            Terrain::HalfSineBump {
                length_m,
                height_m,
                lead_in_m,
                ..
            } => {
                let s = x_m - lead_in_m;
                if s <= 0.0 || s >= length_m {
                    0.0
                } else {
                    height_m * (PI * s / length_m).sin()
                }
            }
            Terrain::Trapezoid {
                ramp_m,
                top_m,
                height_m,
                lead_in_m,
                ..
            } => {
                let s = x_m - lead_in_m;
                let rise = (s / ramp_m).clamp(0.0, 1.0);
                let fall = ((2.0 * ramp_m + top_m - s) / ramp_m).clamp(0.0, 1.0);
                height_m * rise.min(fall)
            }
            Terrain::Step {
                height_m,
                lead_in_m,
                ..
            } => {
                if x_m >= lead_in_m {
                    height_m
                } else {
                    0.0
                }
            }
            Terrain::Pothole {
                length_m,
                depth_m,
                lead_in_m,
                ..
            } => {
                let s = x_m - lead_in_m;
                if (0.0..length_m).contains(&s) {
                    -depth_m
                } else {
                    0.0
                }
            }
        }
    }

    /// Samples the course at `spacing_m` over its length (plus one spacing so the end is covered).
    pub fn profile<R: Real>(&self, spacing_m: f64) -> Profile<R> {
        let n = (self.length_m() / spacing_m).ceil() as usize + 2;
        Profile {
            spacing_m: R::from_f64(spacing_m),
            cells_per_m: R::from_f64(1.0 / spacing_m),
            z_m: (0..n)
                .map(|i| R::from_f64(self.elevation_m(i as f64 * spacing_m)))
                .collect(),
        }
    }
}

impl<R: Real> Profile<R> {
    /// The track's bridging: each sample replaced by the mean of the samples within
    /// ±length/2 (a moving average over one contact length; the ends use the samples there are).
    pub fn bridged(&self, length_m: f64) -> Profile<R> {
        let half = (0.5 * length_m * self.cells_per_m.lane(0)).round() as usize;
        if half == 0 {
            return self.clone();
        }
        let z: Vec<f64> = self.z_m.iter().map(|v| v.lane(0)).collect();
        let n = z.len();
        let z_m = (0..n)
            .map(|i| {
                let (lo, hi) = (i.saturating_sub(half), (i + half).min(n - 1));
                R::from_f64(z[lo..=hi].iter().sum::<f64>() / (hi - lo + 1) as f64)
            })
            .collect();
        Profile {
            spacing_m: self.spacing_m,
            cells_per_m: self.cells_per_m,
            z_m,
        }
    }
}

/// `shape(2π s/λ)` over `waves` periods starting at s = 0, flat (0) outside them.
fn periodic(s: f64, wavelength_m: f64, waves: u32, shape: impl Fn(f64) -> f64) -> f64 {
    if s <= 0.0 || s >= wavelength_m * waves as f64 {
        0.0
    } else {
        shape(2.0 * PI * s / wavelength_m)
    }
}

/// Elevation and slope at x by linear interpolation of the stored samples: (z m, dz/dx),
/// with cell = x / spacing computed as x · `cells_per_m`. Twin of `terrain_sample` in
/// `shaders/terrain.wgsl` (which reads the profile from the bank).
#[inline(always)]
pub fn terrain_sample<R: Scalar>(z_m: &[R], cells_per_m: R, x_m: R) -> (R, R) {
    let last = z_m.len() - 1;
    let cell = (x_m * cells_per_m).max(R::ZERO);
    if cell.ge(R::from_f64(last as f64)) {
        return (z_m[last], R::ZERO);
    }
    let i = (cell.lane(0) as usize).min(last - 1);
    let frac = (cell - R::from_f64(i as f64)).min(R::ONE);
    let slope = (z_m[i + 1] - z_m[i]) * cells_per_m;
    (z_m[i] + frac * (z_m[i + 1] - z_m[i]), slope)
}

//! The road as a model reads it: a stored profile driven over at constant speed, for one run
//! ([`Road`]) or for a lane group of N runs ([`LaneRoads`]), each lane on its own profile.

use crate::real::{F32xN, Real, Scalar};
use crate::terrain::terrain_sample;

/// A stored profile driven over at constant speed from x = 0.
#[derive(Clone, Copy, Debug)]
pub struct Road<'a, R> {
    pub z_m: &'a [R],
    /// 1/spacing of the stored samples, 1/m.
    pub cells_per_m: R,
    pub speed_mps: R,
}

/// The road a model's wheels meet.
pub trait RoadInput<R: Real> {
    /// The profile at distance x: (z m, dz/dx).
    fn terrain(&self, x_m: R) -> (R, R);
    fn speed_mps(&self) -> R;
    /// The road under a wheel `behind_m` behind the front one at time t:
    /// (z m, ż = V dz/dx m/s) at x = V t − behind.
    #[inline(always)]
    fn road_behind(&self, t_s: R, behind_m: R) -> (R, R) {
        let (z, slope) = self.terrain(self.speed_mps() * t_s - behind_m);
        (z, self.speed_mps() * slope)
    }
    /// The road under the front wheel at time t: (z m, ż = V dz/dx m/s) at x = V t.
    #[inline(always)]
    fn road_input(&self, t_s: R) -> (R, R) {
        let (z, slope) = self.terrain(self.speed_mps() * t_s);
        (z, self.speed_mps() * slope)
    }
}

impl<R: Scalar> RoadInput<R> for Road<'_, R> {
    #[inline(always)]
    fn terrain(&self, x_m: R) -> (R, R) {
        terrain_sample(self.z_m, self.cells_per_m, x_m)
    }
    #[inline(always)]
    fn speed_mps(&self) -> R {
        self.speed_mps
    }
}

/// N roads, one per lane of [`F32xN`]: the arithmetic of [`terrain_sample`] done for all lanes
/// at once, with each lane's two samples loaded from its own profile.
#[derive(Clone, Copy, Debug)]
pub struct LaneRoads<'a, const N: usize> {
    pub z_m: [&'a [f32]; N],
    pub cells_per_m: F32xN<N>,
    pub speed_mps: F32xN<N>,
    /// Index of each profile's last sample, as f32.
    pub last: F32xN<N>,
    /// Each profile's last sample, m: the road beyond the profile's end.
    pub z_last_m: F32xN<N>,
}

impl<'a, const N: usize> LaneRoads<'a, N> {
    pub fn new(roads: [Road<'a, f32>; N]) -> Self {
        LaneRoads {
            z_m: roads.map(|r| r.z_m),
            cells_per_m: F32xN(roads.map(|r| r.cells_per_m)),
            speed_mps: F32xN(roads.map(|r| r.speed_mps)),
            last: F32xN(roads.map(|r| (r.z_m.len() - 1) as f32)),
            z_last_m: F32xN(roads.map(|r| r.z_m[r.z_m.len() - 1])),
        }
    }
}

impl<const N: usize> RoadInput<F32xN<N>> for LaneRoads<'_, N> {
    #[inline(always)]
    fn terrain(&self, x_m: F32xN<N>) -> (F32xN<N>, F32xN<N>) {
        let cell = (x_m * self.cells_per_m).max(F32xN::ZERO);
        let beyond = cell.ge(self.last);
        let (mut z0, mut z1, mut base) = (F32xN::ZERO, F32xN::ZERO, F32xN::ZERO);
        for i in 0..N {
            let z = self.z_m[i];
            let k = (cell.0[i] as usize).min(z.len() - 2);
            (z0.0[i], z1.0[i], base.0[i]) = (z[k], z[k + 1], k as f32);
        }
        let frac = (cell - base).min(F32xN::ONE);
        let slope = (z1 - z0) * self.cells_per_m;
        let z = F32xN::select(beyond, self.z_last_m, z0 + frac * (z1 - z0));
        let slope = F32xN::select(beyond, F32xN::ZERO, slope);
        (z, slope)
    }
    #[inline(always)]
    fn speed_mps(&self) -> F32xN<N> {
        self.speed_mps
    }
}

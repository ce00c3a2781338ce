//! The road as a model reads it: a stored profile driven over at constant speed, for one run
//! ([`Road`]) or for a lane group of N runs ([`LaneRoads`]), each lane on its own profile.

use crate::real::{Element, Lanes, Real, Scalar};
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

/// N roads, one per lane of a lane group (f32 or f64): the arithmetic of [`terrain_sample`]
/// done for all lanes at once, with each lane's two samples loaded from its own profile.
#[derive(Clone, Copy, Debug)]
pub struct LaneRoads<'a, S, const N: usize> {
    pub z_m: [&'a [S]; N],
    pub cells_per_m: Lanes<S, N>,
    pub speed_mps: Lanes<S, N>,
    /// Index of each profile's last sample, as a number.
    pub last: Lanes<S, N>,
    /// Index of each profile's last interval's first sample (the last sample's index − 1).
    pub last_interval: [u32; N],
    /// Each profile's last sample, m: the road beyond the profile's end.
    pub z_last_m: Lanes<S, N>,
}

impl<'a, S: Element, const N: usize> LaneRoads<'a, S, N> {
    pub fn new(roads: [Road<'a, S>; N]) -> Self {
        LaneRoads {
            z_m: roads.map(|r| r.z_m),
            cells_per_m: Lanes(roads.map(|r| r.cells_per_m)),
            speed_mps: Lanes(roads.map(|r| r.speed_mps)),
            last: Lanes(roads.map(|r| S::from_f64((r.z_m.len() - 1) as f64))),
            last_interval: roads.map(|r| profile_index(r.z_m.len() - 2)),
            z_last_m: Lanes(roads.map(|r| r.z_m[r.z_m.len() - 1])),
        }
    }
}

impl<S: Element, const N: usize> RoadInput<Lanes<S, N>> for LaneRoads<'_, S, N> {
    #[inline(always)]
    fn terrain(&self, x_m: Lanes<S, N>) -> (Lanes<S, N>, Lanes<S, N>) {
        let cell = (x_m * self.cells_per_m).max(Lanes::ZERO);
        let beyond = cell.ge(self.last);
        // The interval's index, trunc(cell) capped at the last interval, and that index as a
        // number: the scalar lookup's `(cell as usize).min(last − 1)` and `i as f32` (or f64),
        // computed as i32 so that the conversions stay vector instructions (cell is capped at
        // `last` first, which keeps it in i32's range: `[limits] max_terrain_samples` is below
        // 2^31). Only the two loads per lane are lane by lane.
        let capped = cell.min(self.last);
        let mut k = [0u32; N];
        let mut base = Lanes::ZERO;
        for (i, k) in k.iter_mut().enumerate() {
            *k = (capped.0[i].trunc_i32() as u32).min(self.last_interval[i]);
            base.0[i] = S::from_i32(*k as i32);
        }
        let (mut z0, mut z1) = (Lanes::ZERO, Lanes::ZERO);
        for i in 0..N {
            let z = self.z_m[i];
            let k = k[i] as usize;
            (z0.0[i], z1.0[i]) = (z[k], z[k + 1]);
        }
        let frac = (cell - base).min(Lanes::ONE);
        let slope = (z1 - z0) * self.cells_per_m;
        let z = Lanes::select(beyond, self.z_last_m, z0 + frac * (z1 - z0));
        let slope = Lanes::select(beyond, Lanes::ZERO, slope);
        (z, slope)
    }
    #[inline(always)]
    fn speed_mps(&self) -> Lanes<S, N> {
        self.speed_mps
    }
}

/// A sample index as u32: the plan holds a profile to `[limits] max_terrain_samples`, at most
/// 2^31 − 1.
fn profile_index(i: usize) -> u32 {
    u32::try_from(i).expect("profiles hold fewer than 2^32 samples")
}

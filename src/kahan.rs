//! The Kahan compensated sum of the metrics, shared with the shaders (its twin is `KahanSum`
//! in `shaders/real.wgsl`).

use crate::real::Real;

crate::shared_struct! {
    /// Kahan compensated sum, so f32 sums over 10^5–10^6 steps keep f32 accuracy: `compensation`
    /// carries the rounding error of the last addition into the next one (Kahan 1965). The terms
    /// summed by the metrics are non-negative, where its error bound is 2ε independent of n.
    /// (The shader twin multiplies the new sum by a 1.0 the GPU compiler cannot see, which changes
    /// no bits but keeps it from folding (t − sum) − y to zero.)
    #[repr(C)]
    #[derive(Clone, Copy, Debug, Default)]
    pub struct KahanSum<R> {
        sum: R,
        compensation: R,
    }
}

impl<R: Real> KahanSum<R> {
    /// Adds `x`; `compensation` becomes the error of this addition, (t − sum) − y.
    #[inline(always)]
    pub fn add(&mut self, x: R) {
        let y = x - self.compensation;
        let t = self.sum + y;
        self.compensation = (t - self.sum) - y;
        self.sum = t;
    }
    /// Adds `x` in the lanes where `m` is set.
    #[inline(always)]
    pub fn add_where(&mut self, x: R, m: R::Mask) {
        let y = x - self.compensation;
        let t = self.sum + y;
        self.compensation = R::select(m, (t - self.sum) - y, self.compensation);
        self.sum = R::select(m, t, self.sum);
    }
    /// The sum, corrected by the last addition's error.
    pub fn value(&self) -> R {
        self.sum - self.compensation
    }
}

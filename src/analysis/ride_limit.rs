//! Ride-limited speed (NRMM): the speed at which the absorbed power at the seat reaches a limit
//! (the US Army's 6 W), per design and terrain case — or, by Directive 2002/44/EC, the speed at
//! which a day of given hours of driving reaches the daily exposure action or limit value
//! (A(8) or VDV). Found on the study's speed axis by linear interpolation between the speeds
//! that bracket the first crossing, or refined inside that bracket by bisection over extra runs.

use crate::engine::cpu::{run_at_speed, run_range_until, CpuPrecision, Prepared};
use crate::model::vehicle::Status;
use crate::study::plan::Plan;
use rayon::prelude::*;

/// The US Army ride limit on absorbed power, W.
pub const ABSORBED_POWER_LIMIT_W: f64 = 6.0;

/// Which daily exposure value of Directive 2002/44/EC Art. 3(2) a day's driving must reach.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Criterion {
    /// Mean absorbed power at the seat reaches `--limit-w` (default 6 W).
    AbsorbedPower,
    /// A(8) of a day of `--day-h` hours reaches the action value, 0.5 m/s².
    A8Action,
    /// A(8) reaches the limit value, 1.15 m/s².
    A8Limit,
    /// The day's vibration dose value reaches the action value, 9.1 m/s^1.75.
    VdvAction,
    /// The day's vibration dose value reaches the limit value, 21 m/s^1.75.
    VdvLimit,
}

/// What a ride-limited speed is the speed of: a quantity that grows with speed reaching a
/// threshold.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Target {
    pub criterion: Criterion,
    /// The absorbed-power limit, W (for [`Criterion::AbsorbedPower`]).
    pub limit_w: f64,
    /// Hours of driving a day (for the exposure criteria).
    pub day_h: f64,
}

impl Target {
    /// The threshold the run's [`severity`](Self::severity) is compared with: W, m/s² or
    /// m/s^1.75.
    pub fn threshold(&self) -> f64 {
        use crate::metrics::exposure::*;
        match self.criterion {
            Criterion::AbsorbedPower => self.limit_w,
            Criterion::A8Action => A8_ACTION_MPS2,
            Criterion::A8Limit => A8_LIMIT_MPS2,
            Criterion::VdvAction => VDV_ACTION_MPS1_75,
            Criterion::VdvLimit => VDV_LIMIT_MPS1_75,
        }
    }

    /// The quantity of a run that reaches the threshold: the absorbed power, the day's
    /// A(8) = a_w √(T/8 h), or the day's dose VDV (T/t)^¼ with t the run's sampled time.
    pub fn severity(&self, m: &crate::metrics::Metrics, dt_s: f64) -> f64 {
        use crate::metrics::exposure::{a8_mps2, daily_vdv_mps1_75};
        let c = &m.comfort;
        match self.criterion {
            Criterion::AbsorbedPower => c.absorbed_power_w,
            Criterion::A8Action | Criterion::A8Limit => a8_mps2(c.accel_wk_rms_mps2, self.day_h),
            Criterion::VdvAction | Criterion::VdvLimit => {
                daily_vdv_mps1_75(c.vdv_mps1_75, m.samples as f64 * dt_s, self.day_h)
            }
        }
    }

    /// The target in words: `absorbed power 6 W`, `A(8) action value 0.5 m/s² over 4 h a day`.
    pub fn label(&self) -> String {
        let day = crate::text::number(self.day_h);
        match self.criterion {
            Criterion::AbsorbedPower => {
                format!("absorbed power {} W", crate::text::number(self.limit_w))
            }
            Criterion::A8Action => format!("A(8) action value 0.5 m/s² over {day} h a day"),
            Criterion::A8Limit => format!("A(8) limit value 1.15 m/s² over {day} h a day"),
            Criterion::VdvAction => format!("VDV action value 9.1 m/s^1.75 over {day} h a day"),
            Criterion::VdvLimit => format!("VDV limit value 21 m/s^1.75 over {day} h a day"),
        }
    }
}

/// How a search for the ride-limited speed ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RideLimitStatus {
    /// The limit is crossed inside the speed axis.
    Found,
    /// Already at or above the limit at the lowest speed of the axis.
    BelowRange,
    /// Below the limit up to the highest speed of the axis.
    AboveRange,
    /// A run the search needed did not end `ok`.
    Failed,
}

impl RideLimitStatus {
    pub fn as_str(self) -> &'static str {
        match self {
            RideLimitStatus::Found => "ok",
            RideLimitStatus::BelowRange => "below_range",
            RideLimitStatus::AboveRange => "above_range",
            RideLimitStatus::Failed => "failed",
        }
    }
}

/// The ride-limited speed of one design on one terrain case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RideLimit {
    pub design_id: u64,
    pub terrain_id: u64,
    /// km/h; None unless the status is `Found`.
    pub speed_kmh: Option<f64>,
    pub status: RideLimitStatus,
    /// Runs integrated for this pair (the axis' speeds and the bisection's).
    pub runs: u32,
}

/// How the crossing is located.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Method {
    /// Linear interpolation on the study's speed axis.
    Interpolate,
    /// Bisection inside the bracketing pair of axis speeds, to a tolerance.
    Bisect,
}

/// Speed where the line through (v0, p0) and (v1, p1) reaches `limit`.
fn crossing(v0: f64, p0: f64, v1: f64, p1: f64, limit: f64) -> f64 {
    if p1 == p0 {
        return v1;
    }
    v0 + (limit - p0) / (p1 - p0) * (v1 - v0)
}

/// The first crossing of `limit` along ascending `speeds` with their powers (None: a failed
/// run): the bracketing index k (power(k − 1) < limit ≤ power(k)) or why there is none.
pub fn first_crossing(powers: &[Option<f64>], limit: f64) -> Result<usize, RideLimitStatus> {
    let mut k = None;
    for (i, p) in powers.iter().enumerate() {
        match p {
            None => return Err(RideLimitStatus::Failed),
            Some(p) if *p >= limit && k.is_none() => k = Some(i),
            _ => {}
        }
    }
    match k {
        None => Err(RideLimitStatus::AboveRange),
        Some(0) => Err(RideLimitStatus::BelowRange),
        Some(k) => Ok(k),
    }
}

/// Ride-limited speed by linear interpolation along ascending `speeds`.
pub fn interpolate(
    speeds: &[f64],
    powers: &[Option<f64>],
    limit: f64,
) -> (Option<f64>, RideLimitStatus) {
    match first_crossing(powers, limit) {
        Ok(k) => {
            let (p0, p1) = (powers[k - 1].unwrap_or(0.0), powers[k].unwrap_or(0.0));
            (
                Some(crossing(speeds[k - 1], p0, speeds[k], p1, limit)),
                RideLimitStatus::Found,
            )
        }
        Err(s) => (None, s),
    }
}

/// Bisection of [lo, hi] (power(lo) < limit ≤ power(hi)) until it is narrower than
/// `tolerance_kmh` or holds no speed between its ends (a tolerance below f64's resolution ends
/// after some 50 halvings instead of never), then linear interpolation inside it: (speed, runs,
/// status).
pub fn bisect(
    lo: (f64, f64),
    hi: (f64, f64),
    limit: f64,
    tolerance_kmh: f64,
    power_at: impl Fn(f64) -> Option<f64>,
) -> (Option<f64>, u32, RideLimitStatus) {
    let (mut lo, mut hi) = (lo, hi);
    let mut runs = 0;
    while hi.0 - lo.0 > tolerance_kmh {
        let mid = 0.5 * (lo.0 + hi.0);
        if mid <= lo.0 || mid >= hi.0 {
            break;
        }
        runs += 1;
        match power_at(mid) {
            None => return (None, runs, RideLimitStatus::Failed),
            Some(p) if p >= limit => hi = (mid, p),
            Some(p) => lo = (mid, p),
        }
    }
    (
        Some(crossing(lo.0, lo.1, hi.0, hi.1, limit)),
        runs,
        RideLimitStatus::Found,
    )
}

/// The ride-limited speed of every (design, terrain case) of the plan, on the CPU engine: the
/// plan's runs give the target's severity (absorbed power, A(8) or daily VDV) along its speed
/// axis, and `Bisect` refines the first bracketing interval with runs at intermediate speeds.
pub fn ride_limits<R: CpuPrecision>(
    plan: &Plan,
    target: &Target,
    method: Method,
    tolerance_kmh: f64,
) -> Vec<RideLimit> {
    ride_limits_reporting::<R>(plan, target, method, tolerance_kmh, &|_| {})
}

/// Where a ride-limit search stands, as [`ride_limits_reporting`] reports it (from any of the
/// pool's threads).
#[derive(Clone, Copy, Debug)]
pub enum SearchProgress {
    /// Run-steps done of the plan's runs along the speed axis.
    Runs { run_steps: u64, total: u64 },
    /// (design, terrain case) pairs whose bisection is done.
    Bisect { pairs: u64, total: u64 },
}

/// [`ride_limits`], telling `progress` how far it is: as the engine finishes lane groups of the
/// speed-axis runs, then after each pair's bisection.
pub fn ride_limits_reporting<R: CpuPrecision>(
    plan: &Plan,
    target: &Target,
    method: Method,
    tolerance_kmh: f64,
    progress: &(dyn Fn(SearchProgress) + Sync),
) -> Vec<RideLimit> {
    use std::sync::atomic::{AtomicU64, Ordering};
    let threshold = target.threshold();
    // The search reads no spectrum: its runs go without the seat bands.
    let prepared = Prepared::<R>::with_bands(plan, false);
    let (done, total) = (AtomicU64::new(0), plan.size.run_steps);
    let results = run_range_until(plan, &prepared, 0..plan.runs(), &|n| {
        if n > 0 {
            let run_steps = done.fetch_add(n, Ordering::Relaxed) + n;
            progress(SearchProgress::Runs { run_steps, total });
        }
        false
    })
    .expect("never stops");
    progress(SearchProgress::Runs {
        run_steps: total,
        total,
    });
    let pairs_done = AtomicU64::new(0);
    let mut order: Vec<usize> = (0..plan.speeds_kmh.len()).collect();
    order.sort_by(|&a, &b| plan.speeds_kmh[a].total_cmp(&plan.speeds_kmh[b]));
    let speeds: Vec<f64> = order.iter().map(|&i| plan.speeds_kmh[i]).collect();
    let n_speeds = speeds.len() as u64;
    let n_terrains = plan.terrains.len() as u64;
    let dt_s = |design_id: u64| match &plan.designs[design_id as usize].state {
        crate::study::plan::DesignState::Ready(model, _) => model.simulation.dt_s,
        _ => f64::NAN,
    };
    let severity = |r: &crate::model::vehicle::RunResult, design_id: u64| {
        (r.status == Status::Ok)
            .then(|| {
                r.metrics
                    .as_ref()
                    .map(|m| target.severity(m, dt_s(design_id)))
            })
            .flatten()
    };
    let pairs = plan.designs.len() as u64 * n_terrains;
    (0..pairs)
        .into_par_iter()
        .map(|pair| {
            let (design_id, terrain_id) = (pair / n_terrains, pair % n_terrains);
            let first = pair * n_speeds;
            let severities: Vec<Option<f64>> = order
                .iter()
                .map(|&i| severity(&results[(first + i as u64) as usize], design_id))
                .collect();
            let mut runs = n_speeds as u32;
            let (speed_kmh, status) = match method {
                Method::Interpolate => interpolate(&speeds, &severities, threshold),
                Method::Bisect => match first_crossing(&severities, threshold) {
                    Err(s) => (None, s),
                    Ok(k) => {
                        let at = |i: usize| (speeds[i], severities[i].unwrap_or(0.0));
                        let (v, extra, s) =
                            bisect(at(k - 1), at(k), threshold, tolerance_kmh, |v| {
                                severity(
                                    &run_at_speed(plan, &prepared, design_id, terrain_id, v),
                                    design_id,
                                )
                            });
                        runs += extra;
                        (v, s)
                    }
                },
            };
            if method == Method::Bisect {
                let done = pairs_done.fetch_add(1, Ordering::Relaxed) + 1;
                progress(SearchProgress::Bisect {
                    pairs: done,
                    total: pairs,
                });
            }
            RideLimit {
                design_id,
                terrain_id,
                speed_kmh,
                status,
                runs,
            }
        })
        .collect()
}

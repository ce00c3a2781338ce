//! Global sensitivity analysis (`hydrogas sensitivity`): Sobol' indices from Saltelli's design
//! and Morris' elementary effects, each with bootstrap confidence intervals. The outputs `y`
//! are one value per point of the design, in the order of [`crate::study::sample::Sampler`];
//! a NaN marks a point whose runs did not all finish (its row or trajectory is left out).
//!
//! Sobol' (Saltelli et al. 2010, Comput. Phys. Commun. 181, Table 2), with f_A, f_B and
//! f_AB^i the outputs of matrices A, B and A_B^i over N rows, less f0, the mean of the 2N
//! outputs of A and B, and V their variance:
//! - first order (Saltelli 2010, (b)): S_i = (1/N) Σ_j f_B,j (f_AB^i,j − f_A,j) / V;
//! - total (Jansen 1999, (f)): ST_i = (1/2N) Σ_j (f_A,j − f_AB^i,j)² / V;
//! - second order (Saltelli 2002, Comput. Phys. Commun. 145, eq. 12 as in SALib):
//!   S_il = (1/N) Σ_j (f_BA^i,j f_AB^l,j − f_A,j f_B,j) / V − S_i − S_l.
//!
//! Morris (Morris 1991, Technometrics 33; μ* from Campolongo, Cariboni & Saltelli 2007): the
//! elementary effect of factor i on a trajectory is EE_i = (f(x + Δ e_i) − f(x)) / Δ with Δ
//! on the unit scale of the factor's quantile (so a linear output c x_i over a range R has
//! EE_i = c R); μ = mean EE, μ* = mean |EE|, σ = the sample standard deviation of EE.
//!
//! Intervals are percentile bootstrap intervals (Efron & Tibshirani 1993, §13.3): the estimate
//! recomputed on `resamples` sets of rows (trajectories) drawn with replacement, and the
//! (1 − c)/2 and (1 + c)/2 quantiles of those estimates. The draws come from SplitMix64 seeded
//! by the caller, so the intervals are the same for the same seed.

use crate::analysis::summary::percentile_sorted;
use crate::terrain::SplitMix64;

/// Settings of the bootstrap.
#[derive(Clone, Copy, Debug)]
pub struct Bootstrap {
    /// Resamples (0: no intervals).
    pub resamples: usize,
    /// Confidence level of the intervals, in (0, 1).
    pub confidence: f64,
    pub seed: u64,
}

/// An estimate and its bootstrap interval (NaN ends without resamples).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    pub value: f64,
    pub low: f64,
    pub high: f64,
}

/// Sobol' indices of every factor.
#[derive(Clone, Debug)]
pub struct SobolIndices {
    pub first: Vec<Estimate>,
    pub total: Vec<Estimate>,
    /// S_il for i < l, in the order (0,1), (0,2) … (1,2) …; empty without second order.
    pub second: Vec<((usize, usize), Estimate)>,
    /// Rows N used, and rows left out for a NaN output.
    pub rows: usize,
    pub rows_left_out: usize,
    /// Variance V of the outputs of A and B.
    pub variance: f64,
}

/// The point estimates of one set of rows: (S1, ST, S2).
type SobolPoint = (Vec<f64>, Vec<f64>, Vec<f64>);

/// The outputs of one row of Saltelli's design, by matrix.
struct Row<'a> {
    a: f64,
    b: f64,
    ab: &'a [f64],
    ba: &'a [f64],
}

/// The rows of a Saltelli design whose outputs are all finite.
fn saltelli_rows(y: &[f64], k: usize, second_order: bool) -> (Vec<Row<'_>>, usize) {
    let block = if second_order { 2 * k + 2 } else { k + 2 };
    let mut rows = Vec::new();
    let mut left_out = 0;
    for r in y.chunks_exact(block) {
        if r.iter().all(|v| v.is_finite()) {
            rows.push(Row {
                a: r[0],
                ab: &r[1..=k],
                b: r[k + 1],
                ba: if second_order { &r[k + 2..] } else { &[] },
            });
        } else {
            left_out += 1;
        }
    }
    (rows, left_out)
}

/// (f0, V) over the rows `pick` selects: the mean and the population variance of their 2N
/// outputs of A and B, summed in a fixed order.
fn mean_variance(rows: &[Row], pick: &[usize]) -> (f64, f64) {
    let n = pick.len() as f64;
    let mean = pick.iter().map(|&j| rows[j].a + rows[j].b).sum::<f64>() / (2.0 * n);
    let variance = pick
        .iter()
        .map(|&j| (rows[j].a - mean).powi(2) + (rows[j].b - mean).powi(2))
        .sum::<f64>()
        / (2.0 * n);
    (mean, variance)
}

/// S1, ST and S2 over the rows `pick` selects (the bootstrap's draws, or every row). The
/// products take the outputs less f0 (Sobol' 2001): that leaves every estimator's expectation
/// as it is (E f_AB^i = E f_A) and keeps a large mean from swamping the variance of S1.
fn sobol_point(rows: &[Row], pick: &[usize], k: usize) -> SobolPoint {
    let n = pick.len() as f64;
    let (f0, variance) = mean_variance(rows, pick);
    let first: Vec<f64> = (0..k)
        .map(|i| {
            pick.iter()
                .map(|&j| (rows[j].b - f0) * (rows[j].ab[i] - rows[j].a))
                .sum::<f64>()
                / n
                / variance
        })
        .collect();
    let total: Vec<f64> = (0..k)
        .map(|i| {
            pick.iter()
                .map(|&j| (rows[j].a - rows[j].ab[i]).powi(2))
                .sum::<f64>()
                / (2.0 * n)
                / variance
        })
        .collect();
    let mut second = Vec::new();
    if !rows.is_empty() && !rows[0].ba.is_empty() {
        for i in 0..k {
            for l in i + 1..k {
                let v = pick
                    .iter()
                    .map(|&j| {
                        (rows[j].ba[i] - f0) * (rows[j].ab[l] - f0)
                            - (rows[j].a - f0) * (rows[j].b - f0)
                    })
                    .sum::<f64>()
                    / n
                    / variance;
                second.push(v - first[i] - first[l]);
            }
        }
    }
    (first, total, second)
}

/// `estimate` of each of the bootstrap's resamples of `n` items drawn with replacement, all
/// from one stream (one resample's indices held at a time).
fn bootstrap_estimates<T>(n: usize, b: &Bootstrap, estimate: impl Fn(&[usize]) -> T) -> Vec<T> {
    let mut rng = SplitMix64(b.seed);
    let mut pick = vec![0; n];
    (0..b.resamples)
        .map(|_| {
            for p in pick.iter_mut() {
                *p = (rng.next_u64() % n as u64) as usize;
            }
            estimate(&pick)
        })
        .collect()
}

/// The percentile interval of `values` (the bootstrap's estimates) at `confidence`, NaN ends
/// when there are none; non-finite estimates (a resample of constant outputs) are left out.
fn interval(mut values: Vec<f64>, confidence: f64) -> (f64, f64) {
    values.retain(|v| v.is_finite());
    if values.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    values.sort_by(f64::total_cmp);
    let tail = (1.0 - confidence) / 2.0;
    (
        percentile_sorted(&values, tail),
        percentile_sorted(&values, 1.0 - tail),
    )
}

/// The estimates with intervals from the bootstrap's point estimates (`draws[b][i]`).
fn with_intervals(values: &[f64], draws: &[Vec<f64>], confidence: f64) -> Vec<Estimate> {
    values
        .iter()
        .enumerate()
        .map(|(i, &value)| {
            let (low, high) = interval(draws.iter().map(|d| d[i]).collect(), confidence);
            Estimate { value, low, high }
        })
        .collect()
}

/// Sobol' indices of `k` factors from the outputs `y` of a Saltelli design (N (k + 2) values,
/// or N (2k + 2) with `second_order`), with bootstrap intervals. Rows with a non-finite output
/// are left out; None when fewer than two rows remain or the outputs do not vary.
pub fn sobol_indices(
    y: &[f64],
    k: usize,
    second_order: bool,
    bootstrap: &Bootstrap,
) -> Option<SobolIndices> {
    let (rows, rows_left_out) = saltelli_rows(y, k, second_order);
    if rows.len() < 2 {
        return None;
    }
    let all: Vec<usize> = (0..rows.len()).collect();
    let (_, variance) = mean_variance(&rows, &all);
    if variance.is_nan() || variance <= 0.0 {
        return None;
    }
    let (first, total, second) = sobol_point(&rows, &all, k);
    let draws: Vec<SobolPoint> =
        bootstrap_estimates(rows.len(), bootstrap, |pick| sobol_point(&rows, pick, k));
    let part = |f: fn(&SobolPoint) -> &Vec<f64>| -> Vec<Vec<f64>> {
        draws.iter().map(|d| f(d).clone()).collect()
    };
    let pairs: Vec<(usize, usize)> = (0..k)
        .flat_map(|i| (i + 1..k).map(move |l| (i, l)))
        .filter(|_| second_order)
        .collect();
    Some(SobolIndices {
        first: with_intervals(&first, &part(|d| &d.0), bootstrap.confidence),
        total: with_intervals(&total, &part(|d| &d.1), bootstrap.confidence),
        second: pairs
            .into_iter()
            .zip(with_intervals(
                &second,
                &part(|d| &d.2),
                bootstrap.confidence,
            ))
            .collect(),
        rows: rows.len(),
        rows_left_out,
        variance,
    })
}

/// Morris' measures of every factor.
#[derive(Clone, Debug)]
pub struct MorrisEffects {
    /// μ*, the mean of |EE| (with its bootstrap interval).
    pub mu_star: Vec<Estimate>,
    /// μ, the mean of EE.
    pub mu: Vec<f64>,
    /// σ, the sample standard deviation of EE (n − 1).
    pub sigma: Vec<f64>,
    /// Trajectories used, and left out for a non-finite output.
    pub trajectories: usize,
    pub trajectories_left_out: usize,
}

/// The elementary effects of one trajectory, per factor.
fn trajectory_effects(
    y: &[f64],
    t: usize,
    k: usize,
    unit: &dyn Fn(usize, usize) -> f64,
) -> Option<Vec<f64>> {
    let first = t * (k + 1);
    let ys = &y[first..first + k + 1];
    if !ys.iter().all(|v| v.is_finite()) {
        return None;
    }
    let mut ee = vec![f64::NAN; k];
    for s in 0..k {
        // The one factor whose unit coordinate changes between points s and s + 1.
        let (i, delta) = (0..k)
            .map(|i| (i, unit(first + s + 1, i) - unit(first + s, i)))
            .find(|&(_, d)| d != 0.0)?;
        ee[i] = (ys[s + 1] - ys[s]) / delta;
    }
    Some(ee)
}

/// Morris' μ*, μ and σ of `k` factors from the outputs `y` of `r` trajectories (r (k + 1)
/// values); `unit(point, factor)` is the design's unit coordinate, from which each step's factor
/// and Δ are read. Trajectories with a non-finite output are left out; None when fewer than
/// two remain.
pub fn morris_effects(
    y: &[f64],
    k: usize,
    unit: &dyn Fn(usize, usize) -> f64,
    bootstrap: &Bootstrap,
) -> Option<MorrisEffects> {
    let r = y.len() / (k + 1);
    let effects: Vec<Vec<f64>> = (0..r)
        .filter_map(|t| trajectory_effects(y, t, k, unit))
        .collect();
    if effects.len() < 2 {
        return None;
    }
    let n = effects.len() as f64;
    let mu_star_of = |pick: &[usize]| -> Vec<f64> {
        (0..k)
            .map(|i| pick.iter().map(|&t| effects[t][i].abs()).sum::<f64>() / pick.len() as f64)
            .collect()
    };
    let all: Vec<usize> = (0..effects.len()).collect();
    let mu: Vec<f64> = (0..k)
        .map(|i| effects.iter().map(|e| e[i]).sum::<f64>() / n)
        .collect();
    let sigma = (0..k)
        .map(|i| (effects.iter().map(|e| (e[i] - mu[i]).powi(2)).sum::<f64>() / (n - 1.0)).sqrt())
        .collect();
    let draws: Vec<Vec<f64>> = bootstrap_estimates(effects.len(), bootstrap, mu_star_of);
    Some(MorrisEffects {
        mu_star: with_intervals(&mu_star_of(&all), &draws, bootstrap.confidence),
        mu,
        sigma,
        trajectories: effects.len(),
        trajectories_left_out: r - effects.len(),
    })
}

//! The `[sample]` block (DESIGN §4): design factors drawn by `grid`, `random`, `lhs` or scrambled
//! `sobol` from `uniform`, `log_uniform`, `normal` (optionally truncated) or `choice`
//! distributions, or placed for a sensitivity analysis by `saltelli` (Sobol' indices) or
//! `morris` (elementary effects). Every sampler is a fixed map from a point's index to its
//! coordinates, seeded by the study seed alone, so shards and batches see the same points.

use crate::terrain::SplitMix64;
use crate::text::hint;
use std::f64::consts::SQRT_2;
use toml::Value;

/// Whether every value is a number (integer or float).
pub(crate) fn all_numbers(values: &[Value]) -> bool {
    values
        .iter()
        .all(|v| v.as_float().is_some() || v.as_integer().is_some())
}

/// Whether the values can form one column: all numbers or all strings.
pub(crate) fn numbers_or_strings(values: &[Value]) -> bool {
    all_numbers(values) || values.iter().all(|x| x.as_str().is_some())
}

/// How points are placed in the unit cube.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Full factorial over `levels` levels per factor (each choice factor: all its values).
    Grid,
    /// Independent uniform points.
    Random,
    /// Latin hypercube: in each factor, exactly one point per stratum [k/N, (k+1)/N).
    Lhs,
    /// Sobol' points (Joe & Kuo 2008 direction numbers) with Owen's nested uniform scrambling.
    Sobol,
    /// Saltelli's design for Sobol' indices (Saltelli et al. 2010, §3): two independent
    /// matrices A and B of `count` rows (the first and last k coordinates of one scrambled
    /// Sobol' sequence in 2k dimensions), and for each factor i the matrix A_B^i, A with column
    /// i from B (and B_A^i for second-order indices). Points are grouped by row j:
    /// A_j, A_B^1_j … A_B^k_j, B_j (then B_A^1_j … B_A^k_j), k + 2 (or 2k + 2) points each.
    Saltelli,
    /// Morris' one-at-a-time trajectories (Morris 1991; Saltelli et al. 2008, §3.3): each of
    /// `trajectories` starts at a random point of a `levels`-level grid and moves every factor
    /// once, in random order and direction, by Δ = p / (2 (p − 1)); k + 1 points each.
    Morris,
    /// Points given by a program rather than a study (the optimiser's generations): each
    /// point's unit coordinates, from [`SampleSpec::given`]. No study file names it.
    Given,
}

impl Method {
    pub fn as_str(self) -> &'static str {
        match self {
            Method::Grid => "grid",
            Method::Random => "random",
            Method::Lhs => "lhs",
            Method::Sobol => "sobol",
            Method::Saltelli => "saltelli",
            Method::Morris => "morris",
            Method::Given => "given",
        }
    }
}

/// A factor's distribution: the map from u in [0, 1) to the factor's value (its quantile).
#[derive(Clone, Debug, PartialEq)]
pub enum Distribution {
    Uniform {
        min: f64,
        max: f64,
    },
    /// ln x uniform on [ln min, ln max].
    LogUniform {
        min: f64,
        max: f64,
    },
    /// N(mean, std²), truncated to [min, max] where given.
    Normal {
        mean: f64,
        std: f64,
        min: Option<f64>,
        max: Option<f64>,
    },
    /// One of the values, equally likely.
    Choice {
        values: Vec<Value>,
    },
}

/// One sampled design parameter, named by its dotted path.
#[derive(Clone, Debug)]
pub struct Factor {
    pub path: String,
    pub distribution: Distribution,
}

/// The parsed `[sample]` block.
#[derive(Clone, Debug)]
pub struct SampleSpec {
    pub method: Method,
    /// Points (random, lhs, sobol), rows N of A and B (saltelli), trajectories r (morris).
    pub count: usize,
    /// Levels per continuous factor (grid), levels p of the grid (morris).
    pub levels: usize,
    /// Saltelli: also the B_A^i matrices that second-order indices need.
    pub second_order: bool,
    pub factors: Vec<Factor>,
    /// Given: every point's coordinates in [0, 1], one per factor.
    pub given: Vec<Vec<f64>>,
}

impl SampleSpec {
    /// Number of points of the sample: the grid's product of levels, N (k + 2) or N (2k + 2)
    /// for Saltelli's design, r (k + 1) for Morris'; None above [`MAX_POINTS`].
    pub fn points(&self) -> Option<usize> {
        let k = self.factors.len();
        match self.method {
            Method::Grid => self.factors.iter().try_fold(1usize, |acc, f| {
                acc.checked_mul(f.distribution.grid_levels(self.levels))
            }),
            Method::Random | Method::Lhs | Method::Sobol => Some(self.count),
            Method::Saltelli => self.count.checked_mul(self.saltelli_block()),
            Method::Morris => self.count.checked_mul(k + 1),
            Method::Given => Some(self.given.len()),
        }
        .filter(|&n| n <= MAX_POINTS)
    }

    /// Points per row of Saltelli's design: k + 2, or 2k + 2 with second order.
    pub fn saltelli_block(&self) -> usize {
        let k = self.factors.len();
        if self.second_order {
            2 * k + 2
        } else {
            k + 2
        }
    }

    /// The key whose value sets the number of points (for errors and `check`).
    pub fn count_key(&self) -> &'static str {
        match self.method {
            Method::Grid => "sample.levels",
            Method::Morris => "sample.trajectories",
            _ => "sample.count",
        }
    }
}

/// Largest number of sampled factors (the direction numbers shipped for Sobol').
pub const MAX_FACTORS: usize = 100;
/// Largest number of factors of Saltelli's design: its base sequence has 2k dimensions.
pub const MAX_SALTELLI_FACTORS: usize = MAX_FACTORS / 2;
/// Largest number of points of one sample (32-bit Sobol' indices).
pub const MAX_POINTS: usize = 1 << 32;

impl Distribution {
    /// The value at u ∈ [0, 1]: the inverse of the distribution function.
    pub fn quantile(&self, u: f64) -> Value {
        match self {
            Distribution::Uniform { min, max } => Value::Float(min + u * (max - min)),
            // The ends exactly, so that a grid's first and last levels are the stated bounds.
            Distribution::LogUniform { min, .. } if u <= 0.0 => Value::Float(*min),
            Distribution::LogUniform { max, .. } if u >= 1.0 => Value::Float(*max),
            Distribution::LogUniform { min, max } => {
                Value::Float((min.ln() + u * (max.ln() - min.ln())).exp())
            }
            Distribution::Normal {
                mean,
                std,
                min,
                max,
            } => {
                let a = min.map_or(f64::NEG_INFINITY, |m| (m - mean) / std);
                let b = max.map_or(f64::INFINITY, |m| (m - mean) / std);
                let x = truncated_normal_quantile(a, b, u);
                Value::Float((mean + std * x).clamp(
                    min.unwrap_or(f64::NEG_INFINITY),
                    max.unwrap_or(f64::INFINITY),
                ))
            }
            Distribution::Choice { values } => {
                let n = values.len();
                values[((u * n as f64) as usize).min(n - 1)].clone()
            }
        }
    }

    /// Whether values are drawn log-uniformly (a plot's log axis).
    pub fn is_log(&self) -> bool {
        matches!(self, Distribution::LogUniform { .. })
    }

    /// Whether the distribution has two finite ends (a grid then includes both).
    fn bounded(&self) -> bool {
        match self {
            Distribution::Normal { min, max, .. } => min.is_some() && max.is_some(),
            _ => true,
        }
    }

    /// A one-line description for `hydrogas check`.
    pub fn describe(&self) -> String {
        match self {
            Distribution::Uniform { min, max } => format!("uniform [{min}, {max}]"),
            Distribution::LogUniform { min, max } => format!("log_uniform [{min}, {max}]"),
            Distribution::Normal {
                mean,
                std,
                min,
                max,
            } => {
                let mut s = format!("normal mean {mean} std {std}");
                if min.is_some() || max.is_some() {
                    let end =
                        |v: &Option<f64>, inf: &str| v.map_or(inf.to_string(), |x| x.to_string());
                    s += &format!(" truncated to [{}, {}]", end(min, "-inf"), end(max, "inf"));
                }
                s
            }
            Distribution::Choice { values } => format!(
                "choice of {}",
                values
                    .iter()
                    .map(|v| v.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }
    }

    /// Number of grid levels of this factor.
    fn grid_levels(&self, levels: usize) -> usize {
        match self {
            Distribution::Choice { values } => values.len(),
            _ => levels,
        }
    }
}

/// Standard normal distribution function Φ(x) = erfc(−x/√2)/2.
pub fn normal_cdf(x: f64) -> f64 {
    0.5 * libm::erfc(-x / SQRT_2)
}

/// Inverse of Φ: Acklam's rational approximation (relative error 1.15e-9) refined by one
/// Halley step on Φ(x) − p, which brings it to double precision.
pub fn normal_quantile(p: f64) -> f64 {
    if p <= 0.0 {
        return f64::NEG_INFINITY;
    }
    if p >= 1.0 {
        return f64::INFINITY;
    }
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    let p_low = 0.02425;
    let x = if p < p_low {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - p_low {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    };
    // Halley: e = Φ(x) − p, u = e √(2π) e^{x²/2}, x ← x − u/(1 + x u/2).
    let e = normal_cdf(x) - p;
    let u = e * (2.0 * std::f64::consts::PI).sqrt() * (0.5 * x * x).exp();
    x - u / (1.0 + 0.5 * x * u)
}

/// Quantile of the standard normal truncated to [a, b]: Φ⁻¹(Φ(a) + u (Φ(b) − Φ(a))), computed
/// in the lower tail (by symmetry) so that truncation far in the upper tail keeps its digits.
fn truncated_normal_quantile(a: f64, b: f64, u: f64) -> f64 {
    if a > 0.0 {
        return -truncated_normal_quantile(-b, -a, 1.0 - u);
    }
    let (pa, pb) = (normal_cdf(a), normal_cdf(b));
    normal_quantile(pa + u * (pb - pa)).clamp(a, b)
}

/// A well-mixed 64-bit hash of (seed, a, b): SplitMix64 of their combination.
fn mix(seed: u64, a: u64, b: u64) -> u64 {
    let mut s = SplitMix64(
        seed ^ a.wrapping_mul(0xd1b5_4a32_d192_ed03) ^ b.wrapping_mul(0xabc9_8388_fb8a_ac03),
    );
    s.next_u64()
}

/// Uniform in [0, 1) from a hash.
fn unit_from(h: u64) -> f64 {
    (h >> 11) as f64 / (1u64 << 53) as f64
}

/// Owen's nested uniform scramble of a 32-bit fraction: bit k (from the top) is flipped by a
/// hash of the seed and the k bits above it, so every dyadic interval keeps its count of points.
fn owen_scramble(x: u32, seed: u64) -> u32 {
    let mut out = 0u32;
    for k in 0..32u32 {
        let prefix = (x as u64) >> (32 - k);
        let flip = (mix(seed, k as u64, prefix) >> 63) as u32;
        out |= (((x >> (31 - k)) & 1) ^ flip) << (31 - k);
    }
    out
}

/// The unit-cube coordinates of a sample's points.
#[derive(Clone, Debug)]
pub struct Sampler {
    method: Method,
    count: usize,
    seed: u64,
    /// Grid: levels per factor; other methods leave it empty.
    grid_levels: Vec<usize>,
    bounded: Vec<bool>,
    /// LHS: a permutation of 0..count per factor (Fisher–Yates from the seed).
    strata: Vec<Vec<u32>>,
    /// Sobol' (and Saltelli's base sequence): 32 direction numbers per dimension.
    directions: Vec<Vec<u32>>,
    /// Factors k.
    dims: usize,
    /// Saltelli: points per row; Morris: levels p.
    block: usize,
    /// Given: the points.
    given: Vec<Vec<f64>>,
    /// Morris: every trajectory's random choices, drawn once.
    trajectories: Vec<MorrisTrajectory>,
}

impl Sampler {
    /// The sampler of a spec; `study_seed` seeds every random choice.
    pub fn new(spec: &SampleSpec, study_seed: u64) -> Sampler {
        let seed = mix(study_seed, 0x5a3d_1e5a_3b1e_0001, spec.method as u64);
        let dims = spec.factors.len();
        let grid_levels = match spec.method {
            Method::Grid => spec
                .factors
                .iter()
                .map(|f| f.distribution.grid_levels(spec.levels))
                .collect(),
            _ => Vec::new(),
        };
        let count = spec
            .points()
            .expect("a sample's size is checked when it is parsed");
        let strata = match spec.method {
            Method::Lhs => (0..dims)
                .map(|d| {
                    let mut p: Vec<u32> = (0..count as u32).collect();
                    let mut rng = SplitMix64(mix(seed, 1, d as u64));
                    for i in (1..p.len()).rev() {
                        let j = (rng.next_u64() % (i as u64 + 1)) as usize;
                        p.swap(i, j);
                    }
                    p
                })
                .collect(),
            _ => Vec::new(),
        };
        let sobol_dims = match spec.method {
            Method::Sobol => dims,
            Method::Saltelli => 2 * dims,
            _ => 0,
        };
        let directions = match sobol_dims {
            0 => Vec::new(),
            n => sobol::Sobol::<u32>::init_direction_vals::<u32>(
                n,
                32,
                &sobol::params::JoeKuoD6::minimal(),
            ),
        };
        let mut sampler = Sampler {
            method: spec.method,
            count,
            seed,
            grid_levels,
            bounded: spec
                .factors
                .iter()
                .map(|f| f.distribution.bounded())
                .collect(),
            strata,
            directions,
            dims,
            block: match spec.method {
                Method::Saltelli => spec.saltelli_block(),
                Method::Morris => spec.levels,
                _ => 0,
            },
            given: spec.given.clone(),
            trajectories: Vec::new(),
        };
        if spec.method == Method::Morris {
            sampler.trajectories = (0..spec.count)
                .map(|t| sampler.morris_trajectory(t))
                .collect();
        }
        sampler
    }

    /// Number of points.
    pub fn count(&self) -> usize {
        self.count
    }

    /// Coordinate `d` of point `i`, in [0, 1] (grid ends included) or [0, 1) (other methods).
    pub fn unit(&self, i: usize, d: usize) -> f64 {
        match self.method {
            Method::Grid => {
                let mut index = i;
                let mut digit = 0;
                for (k, &n) in self.grid_levels.iter().enumerate().rev() {
                    if k == d {
                        digit = index % n;
                    }
                    index /= n;
                }
                let n = self.grid_levels[d];
                if self.bounded[d] {
                    if n == 1 {
                        0.5
                    } else {
                        digit as f64 / (n - 1) as f64
                    }
                } else {
                    (digit as f64 + 0.5) / n as f64
                }
            }
            Method::Random => unit_from(mix(self.seed, i as u64, d as u64)),
            Method::Lhs => {
                let jitter = unit_from(mix(self.seed, i as u64, d as u64));
                (self.strata[d][i] as f64 + jitter) / self.count as f64
            }
            Method::Sobol => self.sobol(i, d),
            Method::Given => self.given[i][d],
            Method::Saltelli => {
                let (row, b) = (i / self.block, i % self.block);
                let k = self.dims;
                // Which matrix coordinate d of this point comes from: A (dimension d of the
                // base sequence) or B (dimension k + d).
                let from_b = match b {
                    0 => false,
                    b if b <= k => d == b - 1,
                    b if b == k + 1 => true,
                    b => d != b - k - 2,
                };
                self.sobol(row, if from_b { k + d } else { d })
            }
            Method::Morris => {
                let t = &self.trajectories[i / (self.dims + 1)];
                let step = i % (self.dims + 1);
                // Level indices: the start, then Δ = p/2 levels up or down once moved.
                let half = self.block / 2;
                let (base, up, order) = (t.base[d], t.up[d], t.order[d]);
                let start = if up { base } else { base + half };
                let level = match (order < step, up) {
                    (false, _) => start,
                    (true, true) => start + half,
                    (true, false) => start - half,
                };
                level as f64 / (self.block - 1) as f64
            }
        }
    }

    /// Coordinate `d` of point `i` of the scrambled Sobol' sequence.
    fn sobol(&self, i: usize, d: usize) -> f64 {
        let v = &self.directions[d];
        let mut x = 0u32;
        let mut bits = i as u64;
        let mut j = 0;
        while bits != 0 {
            if bits & 1 == 1 {
                x ^= v[j];
            }
            bits >>= 1;
            j += 1;
        }
        let x = owen_scramble(x, mix(self.seed, 2, d as u64));
        // The bits below the 32 the points resolve: uniform, as Owen's scramble makes them.
        let low = unit_from(mix(self.seed, 3 + i as u64, d as u64));
        (x as f64 + low) / 4_294_967_296.0
    }

    /// Trajectory `t` of a Morris design: each factor's base level (from the p/2 lowest, so
    /// that a move of p/2 levels stays on the grid), whether it moves up, and its place in
    /// the order of moves (a Fisher–Yates permutation), all from the seed and t alone.
    fn morris_trajectory(&self, t: usize) -> MorrisTrajectory {
        let k = self.dims;
        let mut rng = SplitMix64(mix(self.seed, 4, t as u64));
        let half = (self.block / 2) as u64;
        let base = (0..k).map(|_| (rng.next_u64() % half) as usize).collect();
        let up = (0..k).map(|_| rng.next_u64() >> 63 == 0).collect();
        let mut moves: Vec<usize> = (0..k).collect();
        for i in (1..k).rev() {
            let j = (rng.next_u64() % (i as u64 + 1)) as usize;
            moves.swap(i, j);
        }
        // order[f]: the step at which factor f moves.
        let mut order = vec![0; k];
        for (step, &f) in moves.iter().enumerate() {
            order[f] = step;
        }
        MorrisTrajectory { base, up, order }
    }
}

/// One Morris trajectory's random choices, per factor.
#[derive(Clone, Debug)]
struct MorrisTrajectory {
    base: Vec<usize>,
    up: Vec<bool>,
    order: Vec<usize>,
}

/// Parses `[sample]`: `method`, `count` (points; rows N of Saltelli's design), `levels` (grid;
/// Morris, 4 by default), `trajectories` (Morris), `second_order` (Saltelli) and
/// `[sample.factors]` whose keys are dotted parameter paths. Errors name the key.
pub fn parse(table: &toml::Table) -> Result<SampleSpec, String> {
    const KEYS: [&str; 6] = [
        "method",
        "count",
        "levels",
        "trajectories",
        "second_order",
        "factors",
    ];
    if let Some(k) = table.keys().find(|k| !KEYS.contains(&k.as_str())) {
        return Err(format!(
            "key `sample.{k}`: expected only `method`, `count`, `levels`, `trajectories`, `second_order` and `factors`{}",
            hint(k, KEYS)
        ));
    }
    let method = match table.get("method").and_then(|m| m.as_str()) {
        Some("grid") => Method::Grid,
        Some("random") => Method::Random,
        Some("lhs") => Method::Lhs,
        Some("sobol") => Method::Sobol,
        Some("saltelli") => Method::Saltelli,
        Some("morris") => Method::Morris,
        _ => {
            return Err(
                "key `sample.method`: expected \"grid\", \"random\", \"lhs\", \"sobol\", \"saltelli\" or \"morris\"".into(),
            )
        }
    };
    let name = method.as_str();
    // The keys each method takes besides `method` and `factors`.
    let takes: &[&str] = match method {
        Method::Grid => &["levels"],
        Method::Random | Method::Lhs | Method::Sobol => &["count"],
        Method::Saltelli => &["count", "second_order"],
        Method::Morris => &["trajectories", "levels"],
        Method::Given => unreachable!("no study names method \"given\""),
    };
    for k in ["count", "levels", "trajectories", "second_order"] {
        if table.contains_key(k) && !takes.contains(&k) {
            return Err(format!(
                "key `sample.{k}`: not a key of method \"{name}\" (it takes {})",
                takes
                    .iter()
                    .map(|t| format!("`sample.{t}`"))
                    .collect::<Vec<_>>()
                    .join(" and ")
            ));
        }
    }
    let int = |key: &str, min: i64| -> Result<Option<usize>, String> {
        match table.get(key) {
            None => Ok(None),
            Some(v) => v
                .as_integer()
                .filter(|&n| n >= min && (n as u64) <= MAX_POINTS as u64)
                .map(|n| Some(n as usize))
                .ok_or_else(|| {
                    format!("key `sample.{key}`: expected an integer from {min} to {MAX_POINTS}")
                }),
        }
    };
    let second_order = match table.get("second_order") {
        None => false,
        Some(v) => v
            .as_bool()
            .ok_or("key `sample.second_order`: expected true or false")?,
    };
    let need = |key: &str, what: &str, n: Option<usize>| {
        n.ok_or_else(|| format!("key `sample.{key}`: expected {what} (an integer)"))
    };
    let (count, levels) = match method {
        Method::Grid => (0, int("levels", 1)?.unwrap_or(0)),
        Method::Random | Method::Lhs | Method::Sobol => {
            (need("count", "the number of points", int("count", 1)?)?, 0)
        }
        // The estimators' variances and the bootstrap need at least two rows.
        Method::Saltelli => (
            need("count", "the rows N of matrices A and B", int("count", 2)?)?,
            0,
        ),
        Method::Morris => {
            let levels = int("levels", 2)?.unwrap_or(4);
            if levels % 2 != 0 || levels > 1 << 16 {
                return Err(format!(
                    "key `sample.levels`: a Morris grid needs an even number of levels p (from 2 to 65536), so that a move of Δ = p/(2(p−1)) lands on a level; got {levels}"
                ));
            }
            (
                need(
                    "trajectories",
                    "the number of trajectories r",
                    int("trajectories", 2)?,
                )?,
                levels,
            )
        }
        Method::Given => unreachable!("no study names method \"given\""),
    };
    let factors_table = table
        .get("factors")
        .and_then(|f| f.as_table())
        .filter(|f| !f.is_empty())
        .ok_or("key `sample.factors`: expected a table of at least one factor, keyed by parameter path")?;
    let max_factors = match method {
        Method::Saltelli => MAX_SALTELLI_FACTORS,
        _ => MAX_FACTORS,
    };
    if factors_table.len() > max_factors {
        return Err(format!(
            "key `sample.factors`: expected at most {max_factors} factors{}, got {}",
            if method == Method::Saltelli {
                " for Saltelli's design (its base sequence has twice as many dimensions)"
            } else {
                ""
            },
            factors_table.len()
        ));
    }
    if second_order && factors_table.len() < 2 {
        return Err(
            "key `sample.second_order`: second-order indices need at least two factors".into(),
        );
    }
    let mut factors = Vec::new();
    for (path, v) in factors_table {
        let distribution = parse_distribution(path, v)?;
        if method == Method::Grid
            && levels == 0
            && !matches!(distribution, Distribution::Choice { .. })
        {
            return Err(format!(
                "key `sample.levels`: expected the number of grid levels of `{path}` (an integer)"
            ));
        }
        if method == Method::Morris && !distribution.bounded() {
            return Err(format!(
                "key `sample.factors.\"{path}\"`: a Morris design places points on the ends of each factor's range; give a normal factor both `min` and `max`"
            ));
        }
        factors.push(Factor {
            path: path.clone(),
            distribution,
        });
    }
    let spec = SampleSpec {
        method,
        count,
        levels,
        second_order,
        factors,
        given: Vec::new(),
    };
    if spec.points().is_none() {
        return Err(format!(
            "key `{}`: the sample has more than {MAX_POINTS} points",
            spec.count_key()
        ));
    }
    Ok(spec)
}

fn parse_distribution(path: &str, v: &Value) -> Result<Distribution, String> {
    let key = |k: &str| format!("key `sample.factors.\"{path}\".{k}`");
    let t = v.as_table().ok_or_else(|| {
        format!("key `sample.factors.\"{path}\"`: expected {{ distribution = \"uniform\", min = .., max = .. }} or another distribution")
    })?;
    let name = t
        .get("distribution")
        .and_then(|d| d.as_str())
        .ok_or_else(|| {
            format!(
                "{}: expected \"uniform\", \"log_uniform\", \"normal\" or \"choice\"",
                key("distribution")
            )
        })?;
    let allowed: &[&str] = match name {
        "uniform" | "log_uniform" => &["distribution", "min", "max"],
        "normal" => &["distribution", "mean", "std", "min", "max"],
        "choice" => &["distribution", "values"],
        _ => {
            return Err(format!(
            "{}: expected \"uniform\", \"log_uniform\", \"normal\" or \"choice\", got \"{name}\"",
            key("distribution")
        ))
        }
    };
    if let Some(k) = t.keys().find(|k| !allowed.contains(&k.as_str())) {
        return Err(format!(
            "{}: not a key of a `{name}` distribution (expected {}){}",
            key(k),
            allowed[1..].join(", "),
            hint(k, allowed.iter().copied())
        ));
    }
    let num = |k: &str| -> Result<Option<f64>, String> {
        match t.get(k) {
            None => Ok(None),
            Some(x) => x
                .as_float()
                .or(x.as_integer().map(|i| i as f64))
                .filter(|f| f.is_finite())
                .map(Some)
                .ok_or_else(|| format!("{}: expected a finite number", key(k))),
        }
    };
    let need = |k: &str| -> Result<f64, String> {
        num(k)?.ok_or_else(|| format!("{}: expected a number", key(k)))
    };
    Ok(match name {
        "uniform" | "log_uniform" => {
            let (min, max) = (need("min")?, need("max")?);
            if max <= min {
                return Err(format!(
                    "{}: expected a number above min = {min}, got {max}",
                    key("max")
                ));
            }
            if name == "uniform" {
                Distribution::Uniform { min, max }
            } else {
                if min <= 0.0 {
                    return Err(format!(
                        "{}: a log-uniform factor needs a positive min, got {min}",
                        key("min")
                    ));
                }
                Distribution::LogUniform { min, max }
            }
        }
        "normal" => {
            let (mean, std) = (need("mean")?, need("std")?);
            if std <= 0.0 {
                return Err(format!(
                    "{}: expected a positive standard deviation, got {std}",
                    key("std")
                ));
            }
            let (min, max) = (num("min")?, num("max")?);
            if let (Some(lo), Some(hi)) = (min, max) {
                if hi <= lo {
                    return Err(format!(
                        "{}: expected a number above min = {lo}, got {hi}",
                        key("max")
                    ));
                }
            }
            Distribution::Normal {
                mean,
                std,
                min,
                max,
            }
        }
        _ => {
            let values = t
                .get("values")
                .and_then(|v| v.as_array())
                .filter(|a| !a.is_empty())
                .ok_or_else(|| format!("{}: expected a non-empty list", key("values")))?
                .clone();
            if !numbers_or_strings(&values) {
                return Err(format!(
                    "{}: expected all numbers or all strings",
                    key("values")
                ));
            }
            Distribution::Choice { values }
        }
    })
}

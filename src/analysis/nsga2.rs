//! NSGA-II (Deb, Pratap, Agarwal & Meyarivan 2002, "A fast and elitist multiobjective genetic
//! algorithm: NSGA-II", IEEE Trans. Evol. Comput. 6(2), 182–197): the operators of one
//! generation, with evaluation left to the caller. Every objective is minimised.
//!
//! One generation: `rank_and_crowding` of the parents → `offspring` → evaluate the children →
//! `survivors` of parents + children. Every random number comes from the caller's
//! [`SplitMix64`] in a fixed order, so the result depends only on the inputs and the
//! generator's state (its public `u64`, which is how a caller checkpoints a run).

use crate::analysis::pareto::{crowding_distance, dominates, fronts_by, hypervolume};
use crate::terrain::SplitMix64;

/// A design variable.
#[derive(Clone, Debug, PartialEq)]
pub enum Variable {
    /// A real value in [min, max] (min ≤ max).
    Continuous { min: f64, max: f64 },
    /// One of `count` options; its value is the index as f64, 0 ≤ index < count (count ≥ 1).
    Choice { count: usize },
}

/// Parameters of the variation operators.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Children made per generation (and, by the usual convention, parents kept).
    pub population: usize,
    /// Probability that a selected pair is recombined at all (else the children copy the
    /// parents before mutation); 0.9 in Deb et al. 2002.
    pub crossover_probability: f64,
    /// Distribution index η_c of SBX crossover: larger keeps children nearer their parents;
    /// 15 is the textbook value (Deb & Agrawal 1995 suggest 2–20).
    pub crossover_eta: f64,
    /// Distribution index η_m of polynomial mutation: larger makes smaller steps; 20 is the
    /// textbook value.
    pub mutation_eta: f64,
    /// Per-variable probability of mutation; None means 1/n for n variables (Deb et al. 2002).
    pub mutation_probability: Option<f64>,
}

impl Settings {
    /// The textbook settings of Deb et al. 2002 for a population of `population`:
    /// p_c = 0.9, η_c = 15, η_m = 20, p_m = 1/n_variables.
    pub fn new(population: usize) -> Settings {
        Settings {
            population,
            crossover_probability: 0.9,
            crossover_eta: 15.0,
            mutation_eta: 20.0,
            mutation_probability: None,
        }
    }

    fn mutation_probability_for(&self, n_variables: usize) -> f64 {
        self.mutation_probability
            .unwrap_or(1.0 / n_variables.max(1) as f64)
    }
}

/// An evaluated design.
#[derive(Clone, Debug, PartialEq)]
pub struct Individual {
    /// One value per variable (a choice variable's index as f64).
    pub x: Vec<f64>,
    /// Objective values, all minimised.
    pub objectives: Vec<f64>,
    /// Total constraint violation: 0 (or less) feasible, > 0 infeasible, f64::INFINITY for an
    /// evaluation that failed.
    pub violation: f64,
}

impl Individual {
    /// The violation that constrained domination uses: 0 for a feasible individual with every
    /// objective finite; infinity for a NaN violation or for a "feasible" individual with a
    /// non-finite objective (such a result cannot be compared on objectives, so it ranks with
    /// failed evaluations); otherwise `violation`.
    pub fn effective_violation(&self) -> f64 {
        if self.violation > 0.0 {
            self.violation
        } else if self.violation.is_nan() || !self.objectives.iter().all(|v| v.is_finite()) {
            f64::INFINITY
        } else {
            0.0
        }
    }
}

/// Deb's constrained domination (Deb et al. 2002, §VI; Deb 2000): a dominates b if a is
/// feasible and b is not; or both are infeasible and a violates less; or both are feasible and
/// a Pareto-dominates b. Violations are [`Individual::effective_violation`], so a non-finite
/// objective makes an individual infeasible with infinite violation, and two such individuals
/// dominate neither way.
pub fn constrained_dominates(a: &Individual, b: &Individual) -> bool {
    let (va, vb) = (a.effective_violation(), b.effective_violation());
    match (va == 0.0, vb == 0.0) {
        (true, true) => dominates(&a.objectives, &b.objectives),
        (true, false) => true,
        (false, true) => false,
        (false, false) => va < vb,
    }
}

/// Rank (1 = best) and crowding distance of every member of `pop`: Deb's fast non-dominated
/// sort under [`constrained_dominates`] (Deb et al. 2002, §III-A, O(M N²)), then the crowding
/// distance of each front (§III-B: per objective, the normalised gap between a member's
/// neighbours, summed; each objective's extremes get infinity).
///
/// Feasible members always fill the first fronts; an infeasible front holds members of equal
/// violation, whose objectives may be non-finite, so its crowding is set to 0 (selection among
/// them then falls to the tournament's coin and to index order in [`survivors`]).
pub fn rank_and_crowding(pop: &[Individual]) -> (Vec<u32>, Vec<f64>) {
    let rank = fronts_by(pop.len(), |i, j| constrained_dominates(&pop[i], &pop[j]));
    let mut crowding = vec![0.0; pop.len()];
    let mut fronts: Vec<Vec<usize>> =
        vec![Vec::new(); rank.iter().copied().max().unwrap_or(0) as usize];
    // Members of each front in index order, so that crowding ties resolve the same way.
    for (i, &r) in rank.iter().enumerate() {
        fronts[r as usize - 1].push(i);
    }
    for front in fronts
        .iter()
        .filter(|f| pop[f[0]].effective_violation() == 0.0)
    {
        let objectives: Vec<&[f64]> = front
            .iter()
            .map(|&i| pop[i].objectives.as_slice())
            .collect();
        for (&i, d) in front.iter().zip(crowding_distance(&objectives)) {
            crowding[i] = d;
        }
    }
    (rank, crowding)
}

/// `n` starting designs: a Latin hypercube in the continuous variables (McKay, Beckman &
/// Conover 1979: each variable's range cut into n equal strata, one point in each, at a uniform
/// position within it, strata paired across variables by independent random permutations) and a
/// uniform index for each choice variable. Returns one `Vec` per design.
pub fn initial_population(vars: &[Variable], n: usize, rng: &mut SplitMix64) -> Vec<Vec<f64>> {
    let mut designs: Vec<Vec<f64>> = (0..n).map(|_| Vec::with_capacity(vars.len())).collect();
    for var in vars {
        match *var {
            Variable::Continuous { min, max } => {
                // Fisher–Yates shuffle of the strata.
                let mut strata: Vec<usize> = (0..n).collect();
                for i in (1..n).rev() {
                    strata.swap(i, index_below(rng, i + 1));
                }
                for (design, &stratum) in designs.iter_mut().zip(&strata) {
                    let u = (stratum as f64 + rng.next_f64()) / n as f64;
                    design.push(bounded(min + u * (max - min), min, max));
                }
            }
            Variable::Choice { count } => {
                for design in designs.iter_mut() {
                    design.push(index_below(rng, count) as f64);
                }
            }
        }
    }
    designs
}

/// `s.population` children of `parents` (whose `rank` and `crowding` come from
/// [`rank_and_crowding`]). Each pair of parents is chosen by two binary tournaments (Deb et al.
/// 2002, crowded-comparison operator: lower rank wins, then larger crowding distance, then a
/// coin), and makes two children: with probability p_c they are recombined — SBX on each
/// continuous variable and uniform crossover (the children take the parents' indices in either
/// order, with probability 1/2 each) on each choice variable — then each child is mutated
/// ([`polynomial_mutation`] on continuous variables; a choice variable moves to a different
/// index, drawn uniformly, with probability p_m). An odd population drops the last pair's second
/// child. No parents, no children.
///
/// Random numbers are drawn in this order, pair by pair: the two tournaments (two indices, and
/// a coin on a tie), the crossover decision, each variable's crossover, then each child's
/// mutation variable by variable.
///
/// Every parent's `x` must hold one value per variable of `vars`, and `rank` and `crowding` one
/// entry per parent.
pub fn offspring(
    parents: &[Individual],
    rank: &[u32],
    crowding: &[f64],
    vars: &[Variable],
    s: &Settings,
    rng: &mut SplitMix64,
) -> Vec<Vec<f64>> {
    let mut children = Vec::with_capacity(s.population + 1);
    if parents.is_empty() {
        return children;
    }
    let p_m = s.mutation_probability_for(vars.len());
    while children.len() < s.population {
        let a = &parents[tournament(parents.len(), rank, crowding, rng)].x;
        let b = &parents[tournament(parents.len(), rank, crowding, rng)].x;
        let (mut c1, mut c2) = (a.clone(), b.clone());
        if rng.next_f64() < s.crossover_probability {
            for (j, var) in vars.iter().enumerate() {
                match *var {
                    Variable::Continuous { min, max } => {
                        (c1[j], c2[j]) = sbx_variable(a[j], b[j], min, max, s.crossover_eta, rng);
                    }
                    Variable::Choice { .. } => {
                        if rng.next_f64() < 0.5 {
                            (c1[j], c2[j]) = (b[j], a[j]);
                        }
                    }
                }
            }
        }
        for child in [&mut c1, &mut c2] {
            for (value, var) in child.iter_mut().zip(vars) {
                if rng.next_f64() >= p_m {
                    continue;
                }
                match *var {
                    Variable::Continuous { min, max } => {
                        *value = polynomial_mutation(*value, min, max, s.mutation_eta, rng);
                    }
                    Variable::Choice { count } if count > 1 => {
                        // Uniform over the other count − 1 indices.
                        let current = *value as usize;
                        let other = index_below(rng, count - 1);
                        *value = (if other >= current { other + 1 } else { other }) as f64;
                    }
                    Variable::Choice { .. } => {}
                }
            }
        }
        children.push(c1);
        children.push(c2);
    }
    children.truncate(s.population);
    children
}

/// NSGA-II environmental selection (Deb et al. 2002, §III-C): the indices of the `n` members of
/// `combined` (parents + children) that survive — whole fronts in rank order, the front that
/// does not fit whole cut by descending crowding distance, ties going to the lower index.
/// Returned best first (by rank, then crowding, then index).
pub fn survivors(combined: &[Individual], n: usize) -> Vec<usize> {
    let (rank, crowding) = rank_and_crowding(combined);
    let mut order: Vec<usize> = (0..combined.len()).collect();
    order.sort_by(|&a, &b| {
        rank[a]
            .cmp(&rank[b])
            .then(crowding[b].total_cmp(&crowding[a]))
            .then(a.cmp(&b))
    });
    order.truncate(n);
    order
}

/// Hypervolume (pareto::hypervolume: 2 or 3 objectives, else None) dominated by the feasible
/// rank-1 members of `pop` and bounded by `reference`; Some(0) when no member is feasible.
pub fn front_hypervolume(pop: &[Individual], reference: &[f64]) -> Option<f64> {
    front_summary(pop, Some(reference)).0
}

/// The hypervolume of the feasible first front of `pop` against `reference` (None without a
/// reference, or for more than three objectives), the size of that front and the number of
/// feasible members.
pub fn front_summary(pop: &[Individual], reference: Option<&[f64]>) -> (Option<f64>, usize, usize) {
    let (rank, _) = rank_and_crowding(pop);
    let front: Vec<&[f64]> = pop
        .iter()
        .zip(&rank)
        .filter(|(p, &r)| r == 1 && p.effective_violation() == 0.0)
        .map(|(p, _)| p.objectives.as_slice())
        .collect();
    let feasible = pop
        .iter()
        .filter(|p| p.effective_violation() == 0.0)
        .count();
    (
        reference.and_then(|r| hypervolume(&front, r)),
        front.len(),
        feasible,
    )
}

/// Binary tournament under the crowded-comparison operator (Deb et al. 2002, §III-B): two
/// members drawn uniformly (with replacement); the lower rank wins, then the larger crowding
/// distance, then a fair coin.
fn tournament(n: usize, rank: &[u32], crowding: &[f64], rng: &mut SplitMix64) -> usize {
    let (a, b) = (index_below(rng, n), index_below(rng, n));
    match rank[a]
        .cmp(&rank[b])
        .then(crowding[b].total_cmp(&crowding[a]))
    {
        std::cmp::Ordering::Less => a,
        std::cmp::Ordering::Greater => b,
        std::cmp::Ordering::Equal => {
            if rng.next_f64() < 0.5 {
                a
            } else {
                b
            }
        }
    }
}

/// Simulated binary crossover of one variable (Deb & Agrawal 1995, "Simulated binary crossover
/// for continuous search space", Complex Systems 9), in the bounded form of Deb's NSGA-II C code
/// (and pymoo): with probability 1/2 the variable is left alone; otherwise, for parents
/// y1 < y2 in [lo, hi] and u uniform,
///   β = 1 + 2 (y1 − lo)/(y2 − y1) (resp. 1 + 2 (hi − y2)/(y2 − y1)), α = 2 − β^−(η+1),
///   β_q = (u α)^(1/(η+1)) if u ≤ 1/α, else (1/(2 − u α))^(1/(η+1)),
///   c1 = ½((y1 + y2) − β_q (y2 − y1)), c2 = ½((y1 + y2) + β_q (y2 − y1)),
/// each clamped to [lo, hi], and handed out in either order with probability 1/2.
fn sbx_variable(a: f64, b: f64, lo: f64, hi: f64, eta: f64, rng: &mut SplitMix64) -> (f64, f64) {
    if rng.next_f64() >= 0.5 {
        return (a, b);
    }
    let (a, b) = (bounded(a, lo, hi), bounded(b, lo, hi));
    let (y1, y2) = if a <= b { (a, b) } else { (b, a) };
    let spread = y2 - y1;
    if spread <= 1e-14 {
        return (a, b);
    }
    let u = rng.next_f64();
    let spread_factor = |beta: f64| {
        let alpha = 2.0 - beta.powf(-(eta + 1.0));
        if u <= 1.0 / alpha {
            (u * alpha).powf(1.0 / (eta + 1.0))
        } else {
            (1.0 / (2.0 - u * alpha)).powf(1.0 / (eta + 1.0))
        }
    };
    let mean = 0.5 * (y1 + y2);
    let c1 = mean - 0.5 * spread_factor(1.0 + 2.0 * (y1 - lo) / spread) * spread;
    let c2 = mean + 0.5 * spread_factor(1.0 + 2.0 * (hi - y2) / spread) * spread;
    let (c1, c2) = (bounded(c1, lo, hi), bounded(c2, lo, hi));
    if rng.next_f64() < 0.5 {
        (c2, c1)
    } else {
        (c1, c2)
    }
}

/// Polynomial mutation of one variable (Deb & Goyal 1996, "A combined genetic adaptive search
/// (GeneAS) for engineering design", Comput. Sci. Informatics 26), bounded form of Deb's
/// NSGA-II C code: with δ1 = (y − lo)/(hi − lo), δ2 = (hi − y)/(hi − lo), u uniform,
///   δ_q = (2u + (1 − 2u)(1 − δ1)^(η+1))^(1/(η+1)) − 1                   if u ≤ ½,
///   δ_q = 1 − (2(1 − u) + 2(u − ½)(1 − δ2)^(η+1))^(1/(η+1))             otherwise;
/// y' = y + δ_q (hi − lo), clamped to [lo, hi].
fn polynomial_mutation(y: f64, lo: f64, hi: f64, eta: f64, rng: &mut SplitMix64) -> f64 {
    let range = hi - lo;
    let u = rng.next_f64();
    if range <= 0.0 {
        return bounded(y, lo, hi);
    }
    let y = bounded(y, lo, hi);
    let power = 1.0 / (eta + 1.0);
    let delta_q = if u <= 0.5 {
        let delta1 = (y - lo) / range;
        (2.0 * u + (1.0 - 2.0 * u) * (1.0 - delta1).powf(eta + 1.0)).powf(power) - 1.0
    } else {
        let delta2 = (hi - y) / range;
        1.0 - (2.0 * (1.0 - u) + 2.0 * (u - 0.5) * (1.0 - delta2).powf(eta + 1.0)).powf(power)
    };
    bounded(y + delta_q * range, lo, hi)
}

/// x limited to [lo, hi]; unlike f64::clamp, never panics (lo > hi or NaN bounds give lo or x).
fn bounded(x: f64, lo: f64, hi: f64) -> f64 {
    x.min(hi).max(lo)
}

/// A uniform index in 0..k (Lemire's multiply-shift, bias below 2^−64 · k); 0 when k is 0.
fn index_below(rng: &mut SplitMix64, k: usize) -> usize {
    ((u128::from(rng.next_u64()) * k as u128) >> 64) as usize
}

#[cfg(test)]
mod tests {
    use super::*;

    fn individual(objectives: &[f64], violation: f64) -> Individual {
        Individual {
            x: Vec::new(),
            objectives: objectives.to_vec(),
            violation,
        }
    }

    #[test]
    fn constrained_domination_cases() {
        let good = individual(&[1.0, 1.0], 0.0);
        let worse = individual(&[2.0, 1.0], 0.0);
        let trade = individual(&[0.5, 2.0], 0.0);
        let slightly_infeasible = individual(&[0.0, 0.0], 0.1);
        let very_infeasible = individual(&[0.0, 0.0], 5.0);
        let failed = individual(&[f64::NAN, 0.0], f64::INFINITY);
        let nan_feasible = individual(&[f64::NAN, 0.0], 0.0);
        let inf_feasible = individual(&[f64::INFINITY, 0.0], 0.0);
        // Both feasible: Pareto dominance.
        assert!(constrained_dominates(&good, &worse));
        assert!(!constrained_dominates(&worse, &good));
        assert!(!constrained_dominates(&good, &trade) && !constrained_dominates(&trade, &good));
        assert!(!constrained_dominates(&good, &good));
        // Feasible beats infeasible, whatever the objectives.
        assert!(constrained_dominates(&worse, &slightly_infeasible));
        assert!(!constrained_dominates(&slightly_infeasible, &worse));
        // Both infeasible: smaller violation wins.
        assert!(constrained_dominates(
            &slightly_infeasible,
            &very_infeasible
        ));
        assert!(!constrained_dominates(
            &very_infeasible,
            &slightly_infeasible
        ));
        assert!(constrained_dominates(&very_infeasible, &failed));
        // Non-finite objectives on a "feasible" individual: infinite violation.
        assert_eq!(nan_feasible.effective_violation(), f64::INFINITY);
        assert!(constrained_dominates(&very_infeasible, &nan_feasible));
        assert!(constrained_dominates(&worse, &inf_feasible));
        assert!(!constrained_dominates(&nan_feasible, &failed));
        assert!(!constrained_dominates(&failed, &nan_feasible));
    }

    #[test]
    fn ranks_and_crowding_under_constraints() {
        let pop = vec![
            individual(&[1.0, 3.0], 0.0),
            individual(&[2.0, 2.0], 0.0),
            individual(&[3.0, 1.0], 0.0),
            individual(&[3.0, 3.0], 0.0),
            individual(&[0.0, 0.0], 1.0),
            individual(&[f64::NAN, 0.0], 0.0),
        ];
        let (rank, crowding) = rank_and_crowding(&pop);
        assert_eq!(rank, vec![1, 1, 1, 2, 3, 4]);
        assert_eq!(crowding[0], f64::INFINITY);
        assert_eq!(crowding[1], 2.0);
        assert_eq!(crowding[2], f64::INFINITY);
        assert_eq!(crowding[3], f64::INFINITY);
        assert_eq!(crowding[4], 0.0);
        assert_eq!(crowding[5], 0.0);
    }

    #[test]
    fn sbx_children_stay_in_bounds() {
        let mut rng = SplitMix64(7);
        for _ in 0..20_000 {
            let (lo, hi) = (-2.0, 3.0);
            let a = lo + (hi - lo) * rng.next_f64();
            let b = if rng.next_f64() < 0.1 {
                lo
            } else {
                lo + (hi - lo) * rng.next_f64()
            };
            let eta = [0.5, 2.0, 15.0, 100.0][index_below(&mut rng, 4)];
            let (c1, c2) = sbx_variable(a, b, lo, hi, eta, &mut rng);
            assert!(
                (lo..=hi).contains(&c1) && (lo..=hi).contains(&c2),
                "{c1} {c2}"
            );
        }
    }

    #[test]
    fn sbx_is_symmetric_about_the_parents_mean_when_eta_is_large() {
        // Far from the bounds β is large on both sides, α → 2 and both children share one β_q.
        let mut rng = SplitMix64(11);
        let (a, b) = (0.4, 0.6);
        let mut crossed = 0;
        for _ in 0..2_000 {
            let (c1, c2) = sbx_variable(a, b, -100.0, 100.0, 1e4, &mut rng);
            assert!((0.5 * (c1 + c2) - 0.5).abs() < 1e-12, "{c1} {c2}");
            // η large: children hug the parents.
            let (lo, hi) = (c1.min(c2), c1.max(c2));
            assert!(
                (lo - 0.4).abs() < 1e-3 && (hi - 0.6).abs() < 1e-3,
                "{c1} {c2}"
            );
            crossed += usize::from(c1 != a);
        }
        // Crossed (in either order) about half the time.
        assert!((800..1200).contains(&crossed), "{crossed}");
    }

    #[test]
    fn polynomial_mutation_stays_in_bounds() {
        let mut rng = SplitMix64(3);
        let (lo, hi) = (1.0, 2.0);
        let mut moved_inside = 0;
        for k in 0..30_000 {
            let eta = [0.0, 1.0, 20.0, 200.0][k % 4];
            let y = match k % 3 {
                0 => lo,
                1 => hi,
                _ => lo + (hi - lo) * rng.next_f64(),
            };
            let m = polynomial_mutation(y, lo, hi, eta, &mut rng);
            assert!((lo..=hi).contains(&m), "{y} → {m}");
            match k % 3 {
                // At a bound, a draw that pushes outwards leaves y there.
                0 => assert!(m >= y),
                1 => assert!(m <= y),
                _ => moved_inside += usize::from(m != y),
            }
        }
        assert_eq!(moved_inside, 10_000);
        // A degenerate range stays put.
        assert_eq!(polynomial_mutation(5.0, 5.0, 5.0, 20.0, &mut rng), 5.0);
    }

    #[test]
    fn survivors_keep_the_first_front_whole() {
        // Front 1: five points on x + y = 4; front 2: three points; plus two infeasible.
        let mut pop: Vec<Individual> = (0..5)
            .map(|i| individual(&[i as f64, 4.0 - i as f64], 0.0))
            .collect();
        pop.extend((0..3).map(|i| individual(&[1.0 + i as f64, 5.0 - i as f64], 0.0)));
        pop.push(individual(&[0.0, 0.0], 2.0));
        pop.push(individual(&[0.0, 0.0], 1.0));
        let keep = survivors(&pop, 7);
        assert_eq!(keep.len(), 7);
        for i in 0..5 {
            assert!(keep.contains(&i), "front member {i} dropped: {keep:?}");
        }
        // The cut front keeps its two extremes (infinite crowding) and drops the middle one.
        assert!(keep.contains(&5) && keep.contains(&7) && !keep.contains(&6));
        // All of them, infeasible ones last by violation.
        assert_eq!(&survivors(&pop, 10)[8..], &[9, 8]);
    }

    #[test]
    fn latin_hypercube_fills_every_stratum() {
        let vars = [
            Variable::Continuous {
                min: 0.0,
                max: 10.0,
            },
            Variable::Choice { count: 3 },
            Variable::Continuous {
                min: -1.0,
                max: 1.0,
            },
        ];
        let n = 50;
        let designs = initial_population(&vars, n, &mut SplitMix64(5));
        assert_eq!(designs.len(), n);
        for (j, (min, max)) in [(0, (0.0, 10.0)), (2, (-1.0, 1.0))] {
            let mut strata: Vec<usize> = designs
                .iter()
                .map(|d| ((d[j] - min) / (max - min) * n as f64) as usize)
                .collect();
            strata.sort_unstable();
            assert_eq!(strata, (0..n).collect::<Vec<_>>());
        }
        assert!(designs.iter().all(|d| [0.0, 1.0, 2.0].contains(&d[1])));
    }

    fn evaluated(designs: Vec<Vec<f64>>) -> Vec<Individual> {
        designs
            .into_iter()
            .map(|x| Individual {
                objectives: vec![x[0], (1.0 - x[0]).powi(2) + x[1]],
                violation: if x[2] == 0.0 { 0.5 } else { 0.0 },
                x,
            })
            .collect()
    }

    #[test]
    fn offspring_are_valid_and_deterministic() {
        let vars = [
            Variable::Continuous { min: 0.0, max: 1.0 },
            Variable::Continuous { min: 0.0, max: 2.0 },
            Variable::Choice { count: 4 },
        ];
        let s = Settings::new(21);
        let run = |seed: u64| {
            let mut rng = SplitMix64(seed);
            let parents = evaluated(initial_population(&vars, 20, &mut rng));
            let (rank, crowding) = rank_and_crowding(&parents);
            let children = offspring(&parents, &rank, &crowding, &vars, &s, &mut rng);
            (children, rng.0)
        };
        let (children, state) = run(42);
        assert_eq!(children.len(), 21);
        for c in &children {
            assert!((0.0..=1.0).contains(&c[0]) && (0.0..=2.0).contains(&c[1]));
            assert!([0.0, 1.0, 2.0, 3.0].contains(&c[2]));
        }
        let (again, state_again) = run(42);
        let bits =
            |v: &[Vec<f64>]| -> Vec<u64> { v.iter().flatten().map(|x| x.to_bits()).collect() };
        assert_eq!(bits(&children), bits(&again));
        assert_eq!(state, state_again);
        assert_ne!(bits(&children), bits(&run(43).0));
    }

    #[test]
    fn choice_mutation_always_changes_the_index() {
        let vars = [Variable::Choice { count: 3 }];
        let s = Settings {
            crossover_probability: 0.0,
            mutation_probability: Some(1.0),
            ..Settings::new(200)
        };
        let parents = [Individual {
            x: vec![1.0],
            objectives: vec![0.0],
            violation: 0.0,
        }];
        let children = offspring(&parents, &[1], &[0.0], &vars, &s, &mut SplitMix64(9));
        assert!(children.iter().all(|c| c[0] == 0.0 || c[0] == 2.0));
        assert!(children.iter().any(|c| c[0] == 0.0) && children.iter().any(|c| c[0] == 2.0));
    }

    #[test]
    fn front_hypervolume_counts_feasible_rank_one_only() {
        let pop = vec![
            individual(&[0.0, 1.0], 0.0),
            individual(&[1.0, 0.0], 0.0),
            individual(&[1.0, 1.0], 0.0),
            individual(&[-5.0, -5.0], 1.0),
        ];
        assert_eq!(front_hypervolume(&pop, &[2.0, 2.0]), Some(3.0));
        assert_eq!(front_hypervolume(&pop[3..], &[2.0, 2.0]), Some(0.0));
    }
}

//! NSGA-II (analysis::nsga2) on the ZDT1 and ZDT2 benchmarks of Zitzler, Deb & Thiele 2000
//! ("Comparison of multiobjective evolutionary algorithms: empirical results", Evol. Comput.
//! 8(2)), driven only through the module's operators, as `hydrogas optimize` drives them.

use hydrogas::analysis::nsga2::*;
use hydrogas::terrain::SplitMix64;

const VARIABLES: usize = 30;
const POPULATION: usize = 100;
const GENERATIONS: usize = 250;
const REFERENCE: [f64; 2] = [1.1, 1.1];
const SEED: u64 = 2002;

/// A ZDT problem of 30 variables in [0, 1]: f1 = x1, g = 1 + 9 Σ_{i≥2} x_i / 29, f2 = g h(f1/g).
struct Zdt {
    name: &'static str,
    h: fn(f64) -> f64,
    /// Hypervolume of the true front (g = 1, f2 = h(f1), f1 ∈ [0, 1]) against REFERENCE:
    /// ∫0^1 (1.1 − h(f)) df over the front, plus the strip 1 < f1 < 1.1 of height 1.1.
    true_hypervolume: f64,
}

/// ZDT1: h = 1 − √(f1/g), convex front; ∫0^1 (1.1 − 1 + √f) df = 0.1 + 2/3.
const ZDT1: Zdt = Zdt {
    name: "ZDT1",
    h: |r| 1.0 - r.sqrt(),
    true_hypervolume: 0.1 + 2.0 / 3.0 + 0.1 * 1.1,
};

/// ZDT2: h = 1 − (f1/g)², concave front; ∫0^1 (1.1 − 1 + f²) df = 0.1 + 1/3.
const ZDT2: Zdt = Zdt {
    name: "ZDT2",
    h: |r| 1.0 - r * r,
    true_hypervolume: 0.1 + 1.0 / 3.0 + 0.1 * 1.1,
};

fn evaluate(problem: &Zdt, designs: Vec<Vec<f64>>) -> Vec<Individual> {
    designs
        .into_iter()
        .map(|x| {
            let f1 = x[0];
            let g = 1.0 + 9.0 * x[1..].iter().sum::<f64>() / (VARIABLES - 1) as f64;
            Individual {
                objectives: vec![f1, g * (problem.h)(f1 / g)],
                violation: 0.0,
                x,
            }
        })
        .collect()
}

/// The final population of NSGA-II: initial_population → evaluate, then per generation
/// rank_and_crowding → offspring → evaluate → survivors of parents + children.
fn run(problem: &Zdt, seed: u64) -> Vec<Individual> {
    let vars = vec![Variable::Continuous { min: 0.0, max: 1.0 }; VARIABLES];
    let settings = Settings::new(POPULATION);
    let mut rng = SplitMix64(seed);
    let mut population = evaluate(problem, initial_population(&vars, POPULATION, &mut rng));
    for _ in 0..GENERATIONS {
        let (rank, crowding) = rank_and_crowding(&population);
        let children = offspring(&population, &rank, &crowding, &vars, &settings, &mut rng);
        let mut combined = population;
        combined.extend(evaluate(problem, children));
        population = survivors(&combined, POPULATION)
            .into_iter()
            .map(|i| combined[i].clone())
            .collect();
    }
    population
}

/// The true front as a population of 100 can hold it: 100 points of the true front (g = 1)
/// evenly spaced in f1 over [0, 1] (the front pymoo's `pareto_front()` gives, n = 100).
fn true_front_hypervolume(problem: &Zdt) -> f64 {
    let points: Vec<Vec<f64>> = (0..POPULATION)
        .map(|i| {
            let f1 = i as f64 / (POPULATION - 1) as f64;
            vec![f1, (problem.h)(f1)]
        })
        .collect();
    let front: Vec<&[f64]> = points.iter().map(|p| p.as_slice()).collect();
    hydrogas::analysis::pareto::hypervolume(&front, &REFERENCE).expect("two objectives")
}

/// Tolerance: the 1 % of the true front's hypervolume, the true front taken as a
/// population of 100 can hold it ([`true_front_hypervolume`]). Against the continuous front
/// (which no finite population reaches: even the hypervolume-optimal 100 points fall 0.52 %
/// short on ZDT1 and 0.82 % on ZDT2) the errors are printed too.
const TOLERANCE: f64 = 0.01;

fn check(problem: &Zdt) {
    let population = run(problem, SEED);
    let measured = front_hypervolume(&population, &REFERENCE).expect("two objectives");
    let sampled = true_front_hypervolume(problem);
    let relative_error = (sampled - measured) / sampled;
    eprintln!(
        "{}: seed {SEED}, hypervolume {measured:.6}; true front of 100 points {sampled:.6} (error {:.3} %), continuous front {:.6} (error {:.3} %)",
        problem.name,
        100.0 * relative_error,
        problem.true_hypervolume,
        100.0 * (problem.true_hypervolume - measured) / problem.true_hypervolume
    );
    assert!(
        relative_error.abs() <= TOLERANCE,
        "{}: hypervolume {measured} is {:.3} % off the true front's {sampled}",
        problem.name,
        100.0 * relative_error,
    );
    // A finite population cannot beat the continuous front.
    assert!(
        measured < problem.true_hypervolume,
        "{}: {measured}",
        problem.name
    );
}

#[test]
fn nsga2_reaches_the_zdt1_front() {
    check(&ZDT1);
}

#[test]
fn nsga2_reaches_the_zdt2_front() {
    check(&ZDT2);
}

#[test]
fn nsga2_runs_are_bit_identical_for_one_seed() {
    let bits = |population: &[Individual]| -> Vec<u64> {
        population
            .iter()
            .flat_map(|p| p.x.iter().chain(&p.objectives))
            .map(|v| v.to_bits())
            .collect()
    };
    let first = run(&ZDT1, 7);
    assert_eq!(bits(&first), bits(&run(&ZDT1, 7)));
    assert_ne!(bits(&first), bits(&run(&ZDT1, 8)));
}

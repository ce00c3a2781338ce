//! `hydrogas optimize`: NSGA-II over a study's factors ([`hydrogas::optimize::optimize`]), a
//! line per generation, the final front printed, and its plots beside it in the directory:
//! `front.svg` (two objectives: every evaluated design and the front) and `hypervolume.svg`
//! (hypervolume against evaluations).

use super::common::{print_table, read_results};
use super::run::{EngineArgs, Printer};
use hydrogas::analysis::nsga2::{front_summary, Individual};
use hydrogas::analysis::pareto::Objective;
use hydrogas::analysis::summary::{cell, is_factor, Robust};
use hydrogas::error::Result;
use hydrogas::labels::label;
use hydrogas::optimize::{judge, minimised, optimize as run_optimizer, Generation, Problem};
use hydrogas::output::file::Format;
use hydrogas::output::target::Target;
use hydrogas::plot::{render, write_svg, Axis, Colour, Figure, Layer, Mark, Panel};
use hydrogas::study::Study;
use hydrogas::text::terminal_safe;
use std::path::{Path, PathBuf};

/// What `hydrogas optimize` is asked.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The study file (TOML; see `studies/`).
    study: PathBuf,
    /// The optimisation's directory (generations, checkpoint, front, plots).
    #[arg(short, long)]
    output: PathBuf,
    /// A metric to minimise (repeat for each).
    #[arg(long)]
    minimize: Vec<String>,
    /// A metric to maximise (repeat for each).
    #[arg(long)]
    maximize: Vec<String>,
    /// A constraint, e.g. 'sws_used_fraction < 1' (repeat for each; metrics by name, as
    /// their robust value); a design with a run not ok is infeasible.
    #[arg(long = "where")]
    constraints: Vec<String>,
    /// Each design's objectives: this statistic over its terrain cases and speeds.
    #[arg(long, value_enum, default_value_t = Robust::Mean)]
    robust: Robust,
    /// Designs per generation (even).
    #[arg(long, default_value_t = 100)]
    population: usize,
    /// Generations after the initial population.
    #[arg(long, default_value_t = 50)]
    generations: usize,
    /// Hypervolume reference point, one value per objective in its own units (default: each
    /// objective's worst over generation 0's feasible designs plus a tenth of its range).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    reference: Option<Vec<f64>>,
    /// Continue the optimisation in the directory from its last checkpoint.
    #[arg(long)]
    resume: bool,
    /// Results of a design of experiments of the same problem (`hydrogas run` of the study):
    /// its front's hypervolume against the same reference, beside the optimiser's.
    #[arg(long)]
    compare: Option<PathBuf>,
    #[command(flatten)]
    pub engine: EngineArgs,
}

fn hv_label(hv: Option<f64>) -> String {
    hv.map_or("-".into(), |h| format!("{h:.6e}"))
}

pub fn optimize(a: &Args) -> Result<()> {
    let objectives: Vec<Objective> = Objective::from_args(&a.minimize, &a.maximize);
    let problem = Problem {
        objectives: objectives.clone(),
        constraints: a.constraints.clone(),
        robust: a.robust,
        population: a.population,
        generations: a.generations,
        reference: a.reference.clone(),
    };
    let study = Study::load(&a.study)?;
    // The runs of a generation report nothing of their own; warnings and stop signals still
    // reach the printer.
    let printer = Printer::new(true)?;
    let options = a.engine.options(Format::Arrow, false)?;
    let quiet = a.engine.quiet;
    let mut report = |g: &Generation| {
        if quiet {
            return;
        }
        eprintln!(
            "generation {}/{}: {} evaluations, front {}, feasible {}/{}, hypervolume {}{}",
            g.generation,
            a.generations,
            g.evaluations,
            g.front,
            g.feasible,
            a.population,
            hv_label(g.hypervolume),
            if g.resumed {
                " (from the checkpoint)".to_string()
            } else {
                format!(", {:.2} s", g.wall_s)
            }
        );
    };
    let outcome = run_optimizer(
        &study,
        &problem,
        &options,
        &a.output,
        a.resume,
        &printer,
        &mut report,
    )?;
    let dir = outcome
        .front_path
        .parent()
        .unwrap_or(Path::new("."))
        .to_path_buf();
    // The front, by its first objective.
    let front = &outcome.front;
    let stat = a.robust.stat();
    let names: Vec<String> = front
        .schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .filter(|n| is_factor(n))
        .chain(objectives.iter().map(|o| format!("{}_{stat}", o.column)))
        .collect();
    let mut lines = vec![names.clone()];
    let first = front.column_by_name(&format!("{}_{stat}", objectives[0].column));
    let mut order: Vec<usize> = (0..front.num_rows()).collect();
    if let Some(c) = first {
        let c = c.as_any().downcast_ref::<arrow::array::Float64Array>();
        if let Some(c) = c {
            order.sort_by(|&x, &y| c.value(x).total_cmp(&c.value(y)));
        }
    }
    for &i in &order {
        lines.push(
            names
                .iter()
                .map(|n| {
                    front
                        .column_by_name(n)
                        .map_or("-".into(), |c| terminal_safe(&cell(c, i)).into_owned())
                })
                .collect(),
        );
    }
    say!(
        "front: {} designs after {} evaluations (hypervolume {} against {}):",
        front.num_rows(),
        outcome.history.last().map_or(0, |g| g.evaluations),
        hv_label(outcome.history.last().and_then(|g| g.hypervolume)),
        outcome.reference.as_ref().map_or("-".into(), |r| format!(
            "({})",
            r.iter()
                .map(|x| format!("{x:.6e}"))
                .collect::<Vec<_>>()
                .join(", ")
        ))
    );
    print_table(&lines, "  ");
    let points: Vec<(f64, f64)> = outcome
        .history
        .iter()
        .filter_map(|g| g.hypervolume.map(|h| (g.evaluations as f64, h)))
        .collect();
    let objective_labels: Vec<_> = objectives.iter().map(|o| label(&o.column)).collect();
    let hv_axis = Axis::titled(
        "hypervolume",
        &objective_labels
            .iter()
            .map(|l| l.unit.as_str())
            .collect::<Vec<_>>()
            .join(" · "),
        objective_labels.iter().map(|l| l.scale).product(),
    );
    let hv_svg = render(&Figure::new(
        format!("{}: hypervolume of the front", study.info.name),
        vec![Panel::new(
            Axis::titled("designs evaluated", "–", 1.0),
            hv_axis,
            vec![Layer::line("NSGA-II", points, 0)
                .with_mark(Mark::DotsJoined(3.0))
                .unnamed()],
        )],
    ));
    write_svg(&Target::File(dir.join("hypervolume.svg")), &hv_svg)?;
    if objectives.len() == 2 {
        let (x, y) = (
            format!("{}_{stat}", objectives[0].column),
            format!("{}_{stat}", objectives[1].column),
        );
        let cloud = evaluated_points(&dir, outcome.history.len(), &x, &y)?;
        let mut line = xy(front, &x, &y);
        line.sort_by(|p, q| p.0.total_cmp(&q.0));
        let layers = vec![
            Layer::dots(format!("{} designs evaluated", cloud.len()), cloud, 0)
                .with_mark(Mark::Dots(1.8)),
            Layer::dots("final front", line, 1).with_mark(Mark::DotsJoined(4.0)),
        ];
        let mut layers = layers;
        layers[0].colour = Colour(190, 190, 190);
        let svg = render(
            &Figure::new(
                format!(
                    "{}: NSGA-II front, {} against {}",
                    study.info.name,
                    label(&y).text,
                    label(&x).text
                ),
                vec![Panel::new(Axis::of(&x), Axis::of(&y), layers)],
            )
            .with_subtitle(format!("each design reduced by {stat} over its runs")),
        );
        write_svg(&Target::File(dir.join("front.svg")), &svg)?;
    }
    if let Some(doe) = &a.compare {
        compare(doe, &problem, &outcome)?;
    }
    if !quiet {
        eprintln!(
            "{} generations on {}; front, generations and plots in {}",
            outcome.history.len(),
            outcome.adapter,
            dir.display()
        );
    }
    Ok(())
}

/// The (x, y) of every row of `t` where both columns hold a number.
fn xy(t: &arrow::record_batch::RecordBatch, x: &str, y: &str) -> Vec<(f64, f64)> {
    use arrow::array::Array;
    let col = |n: &str| {
        t.column_by_name(n).and_then(|c| {
            c.as_any()
                .downcast_ref::<arrow::array::Float64Array>()
                .cloned()
        })
    };
    match (col(x), col(y)) {
        (Some(a), Some(b)) => (0..t.num_rows())
            .filter(|&i| a.is_valid(i) && b.is_valid(i))
            .map(|i| (a.value(i), b.value(i)))
            .collect(),
        _ => Vec::new(),
    }
}

/// Every evaluated design's (x, y), from the tables of generations 0 to `generations` − 1.
fn evaluated_points(dir: &Path, generations: usize, x: &str, y: &str) -> Result<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    for g in 0..generations {
        for b in
            hydrogas::output::file::read_batches(&dir.join(format!("generation-{g:04}.arrow")))?
        {
            out.extend(xy(&b, x, y));
        }
    }
    Ok(out)
}

/// The design of experiments `doe` judged as the optimiser judges its designs, its front's
/// hypervolume against the optimiser's reference, both printed with their evaluations and time.
fn compare(doe: &Path, problem: &Problem, outcome: &hydrogas::optimize::Outcome) -> Result<()> {
    let (table, _) = read_results(&[doe.to_path_buf()], &[], |_| true)?;
    let (_, judged) = judge(&table, problem)?;
    let designs: Vec<Individual> = judged
        .into_iter()
        .map(|(objectives, violation)| Individual {
            x: Vec::new(),
            objectives,
            violation,
        })
        .collect();
    let reference = outcome
        .reference
        .as_ref()
        .map(|r| minimised(&problem.objectives, r));
    let (doe_hv, doe_front, _) = front_summary(&designs, reference.as_deref());
    let last = outcome.history.last();
    let evaluations = last.map_or(0, |g| g.evaluations);
    let hv = last.and_then(|g| g.hypervolume);
    // The design of experiments' wall time from its run log, when it is beside it.
    let log = hydrogas::run::run_log_path(doe);
    let doe_s = std::fs::read(&log)
        .ok()
        .and_then(|b| serde_json::from_slice::<serde_json::Value>(&b).ok())
        .and_then(|v| v["wall_s"].as_f64());
    let optimiser_s: f64 = outcome.history.iter().map(|g| g.wall_s).sum();
    let ratio = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(a), Some(b)) if b > 0.0 => format!(" ({:.2} %)", 100.0 * a / b),
        _ => String::new(),
    };
    let lines = vec![
        vec![
            "".into(),
            "designs evaluated".into(),
            "hypervolume".into(),
            "front".into(),
            "time".into(),
        ],
        vec![
            "design of experiments".into(),
            designs.len().to_string(),
            hv_label(doe_hv),
            doe_front.to_string(),
            doe_s.map_or("-".into(), |s| format!("{s:.2} s")),
        ],
        vec![
            "NSGA-II".into(),
            format!(
                "{evaluations}{}",
                ratio(Some(evaluations as f64), Some(designs.len() as f64))
            ),
            format!("{}{}", hv_label(hv), ratio(hv, doe_hv)),
            last.map_or(0, |g| g.front).to_string(),
            if outcome.history.iter().any(|g| g.resumed) {
                format!("{optimiser_s:.2} s (this process; part resumed)")
            } else {
                format!("{optimiser_s:.2} s")
            },
        ],
    ];
    say!("against the design of experiments {}:", doe.display());
    print_table(&lines, "  ");
    Ok(())
}

//! Subcommands, one file each.

/// `println!` unless `-q`: what a command reports on standard output.
macro_rules! say {
    ($($t:tt)*) => {
        if !$crate::cli::quiet::on() {
            println!($($t)*)
        }
    };
}

mod bench;
mod characteristics;
mod check;
mod info;
mod interrupt;
mod optimize;
mod pareto;
mod plot;
mod quiet;
mod report;
mod ride_limit;
mod run;
mod sensitivity;
mod summarize;
mod terrain;
mod trace;

use clap::{Parser, Subcommand};
use hydrogas::engine::Precision;
use hydrogas::error::{Error, Result};
use std::path::PathBuf;

#[derive(Parser, Debug)]
#[command(
    name = "hydrogas",
    version,
    about = "Design-space explorer for semi-active hydro-gas suspensions"
)]
pub struct Cli {
    /// Print nothing but warnings, errors and what `--json` asks for (files are written as
    /// usual; `completions` and `man` still print what they make).
    #[arg(short, long, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run a study and write one row per run to an Arrow IPC or Parquet file or dataset.
    Run {
        /// The study file (TOML; see `studies/`).
        study: PathBuf,
        /// Design points: a CSV, Parquet or Arrow table of one row per design and one column
        /// per dotted parameter path (for a study without `[points]` or `[sample]`).
        #[arg(long)]
        points: Option<PathBuf>,
        #[command(flatten)]
        run: run::RunArgs,
    },
    /// Global sensitivity of metrics to the study's `[sample.factors]`: runs the Saltelli
    /// (`sample.method = "saltelli"`) or Morris (`"morris"`) design as an ordinary result file
    /// or dataset, then Sobol' first-order, total (and second-order) indices or Morris' μ*, μ
    /// and σ, with bootstrap intervals, of each metric's robust statistic per design.
    Sensitivity {
        /// The study file (TOML; see `studies/`).
        study: PathBuf,
        #[command(flatten)]
        run: run::RunArgs,
        /// A metric to analyse (repeat for each).
        #[arg(long = "metric", required = true)]
        metrics: Vec<String>,
        /// Each design's value: this statistic of the metric over its terrain cases and speeds.
        #[arg(long, value_enum, default_value_t = pareto::Robust::Mean)]
        robust: pareto::Robust,
        /// Bootstrap resamples for the intervals.
        #[arg(long, default_value_t = 1000)]
        bootstrap: usize,
        /// Confidence level of the intervals.
        #[arg(long, default_value_t = 0.95)]
        confidence: f64,
        /// Output file of the indices (Arrow IPC, or Parquet for `.parquet`).
        #[arg(long)]
        indices: PathBuf,
        /// Also draw the indices as bars with their intervals to this SVG file.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
    /// Multi-objective optimisation (NSGA-II) of the study's `[sample.factors]` within their
    /// bounds: objectives robust over the study's terrain cases and speeds, constraints as
    /// `--where` expressions, one engine batch per generation; every design and a checkpoint per
    /// generation in the output directory, which `--resume` continues.
    Optimize {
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
        #[arg(long, value_enum, default_value_t = pareto::Robust::Mean)]
        robust: pareto::Robust,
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
        engine: run::EngineArgs,
    },
    /// Validate a study and print its plan: runs, steps, memory and a time estimate.
    Check {
        /// The study file (TOML; see `studies/`).
        study: PathBuf,
        /// Design points, as `run --points` takes them.
        #[arg(long)]
        points: Option<PathBuf>,
        /// Number type of the CPU engine: f32 (as the GPU computes) or f64.
        #[arg(long, value_enum, default_value_t = Precision::F32)]
        precision: Precision,
        /// Worker threads (default: all cores; at most four per core).
        #[arg(long)]
        threads: Option<usize>,
        /// Print the plan as one JSON object (what the Python package's `check` returns, with
        /// the warnings and the time estimate).
        #[arg(long)]
        json: bool,
    },
    /// GPU adapters (name, type, backend, SHADER_F64, limits) and the CPU engine's threads.
    Info {
        /// Worker threads (default: all cores; at most four per core).
        #[arg(long)]
        threads: Option<usize>,
        /// Print the adapters and the CPU engine as one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Run-steps per second of the CPU engine (f32, f64) and of each GPU adapter.
    Bench {
        /// Numbers of runs to time, comma-separated.
        #[arg(long, value_delimiter = ',', default_values_t = [1000u64, 10000, 100000])]
        sizes: Vec<u64>,
        /// RK4 steps per run (0.5 ms each).
        #[arg(long, default_value_t = 2000)]
        steps: u32,
        /// Worker threads (default: all cores; at most four per core).
        #[arg(long)]
        threads: Option<usize>,
        /// Time the CPU engine only.
        #[arg(long)]
        cpu_only: bool,
        /// Time each engine without and with the seat's 1/3-octave bands, and their cost.
        #[arg(long)]
        bands: bool,
        /// Vehicle models to time, comma-separated.
        #[arg(long, value_delimiter = ',', default_values = ["quarter-car", "in-plane"])]
        models: Vec<hydrogas::study::spec::ModelKind>,
        /// The CPU engine's f32 lane groups (default: eight AVX2 lanes where the processor has AVX2).
        #[arg(long)]
        lane_width: Option<hydrogas::engine::lanes::LaneWidth>,
        /// Print every measurement and ratio as one JSON object once all are measured.
        #[arg(long)]
        json: bool,
    },
    /// Pareto fronts: non-dominated sorting of the rows (or of designs aggregated over terrain
    /// realisations with --robust) into ranked fronts, crowding distance, hypervolume against a
    /// reference point and the knee; one front per value of --by.
    Pareto {
        /// Result files of one study, or directories of them.
        #[arg(required = true)]
        datasets: Vec<PathBuf>,
        /// A column to minimise (repeat for each).
        #[arg(long)]
        minimize: Vec<String>,
        /// A column to maximise (repeat for each).
        #[arg(long)]
        maximize: Vec<String>,
        /// Keep the rows where this holds, e.g. 'status == "ok" and speed_kmh >= 20'.
        #[arg(long = "where")]
        filter: Option<String>,
        /// One front per value of this column.
        #[arg(long)]
        by: Option<String>,
        /// Rank designs by this statistic of each objective over their runs.
        #[arg(long, value_enum)]
        robust: Option<pareto::Robust>,
        /// Hypervolume reference point, one value per objective in its own units
        /// (default: each objective's worst plus a tenth of its range).
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
        reference: Option<Vec<f64>>,
        /// Also write every row with its `pareto_rank`, `crowding_distance` and `knee` (Arrow
        /// IPC, or Parquet for a name ending in `.parquet`).
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Also draw the front (two objectives) to this SVG file.
        #[arg(long)]
        plot: Option<PathBuf>,
        /// Largest number of front members printed per group.
        #[arg(long, default_value_t = 20)]
        rows: usize,
        /// Print the fronts (what the text shows, at full precision) as one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// One self-contained HTML page of a result file: the study, its size and run time, the
    /// fronts of comfort against working space per group, the best designs of each group, the
    /// sweep figures and an explorer (parallel coordinates with brushing, the front scatter, a
    /// sortable table, the trace command of a chosen run). Designs with several runs per group
    /// (terrain realisations) are reduced by a robust statistic first.
    Report {
        /// A result file of `hydrogas run` (its run log, `FILE.run.json`, is read when there).
        dataset: PathBuf,
        /// The HTML file to write.
        #[arg(short, long)]
        output: PathBuf,
        /// The column the fronts and best designs are per (default: `speed_kmh` when the
        /// results have several speeds).
        #[arg(long)]
        by: Option<String>,
        /// The statistic designs are reduced by over their runs in a group (default: `p95`
        /// when a design has several runs in a group, else each run stands alone).
        #[arg(long, value_enum)]
        robust: Option<pareto::Robust>,
    },
    /// Plots of a dataset.
    Plot {
        #[command(subcommand)]
        kind: PlotKind,
    },
    /// Robustness statistics: mean, standard deviation, p95 and worst of every metric over the
    /// runs of each group (by default each design, over its terrain realisations and speeds);
    /// for the exposure hours, worst is the least and p95 the 5th percentile.
    Summarize {
        /// Result files of one study.
        #[arg(required = true)]
        datasets: Vec<PathBuf>,
        /// Columns to group by, comma-separated.
        #[arg(long, value_delimiter = ',', default_value = "design_id")]
        by: Vec<String>,
        /// Output file of every group and every metric's statistics (Arrow IPC, or Parquet for
        /// `.parquet`).
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Metrics shown in the printed table, comma-separated.
        #[arg(
            long,
            value_delimiter = ',',
            default_value = "accel_rms_mps2,sws_range_m"
        )]
        metrics: Vec<String>,
        /// Largest number of groups printed.
        #[arg(long, default_value_t = 40)]
        rows: usize,
        /// Print the groups shown (keys, design factors, runs, the chosen metrics' statistics
        /// at full precision) as one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Ride-limited speed: per design and terrain case, the speed at which the absorbed power
    /// at the seat reaches the limit (or a day's driving reaches a daily exposure value), on
    /// the study's speed axis (interpolated) or refined by bisection over extra runs (CPU
    /// engine).
    RideLimit {
        /// The study file (TOML; see `studies/`).
        study: PathBuf,
        /// The ride-limited speed of every design and terrain case (Arrow IPC, or Parquet for a
        /// name ending in `.parquet`).
        #[arg(short, long)]
        output: PathBuf,
        /// What the speed reaches: the absorbed-power limit (NRMM), or a daily exposure value
        /// of Directive 2002/44/EC for a day of --day-h hours (A(8) or VDV, action or limit).
        #[arg(long, value_enum, default_value_t = hydrogas::analysis::ride_limit::Criterion::AbsorbedPower)]
        criterion: hydrogas::analysis::ride_limit::Criterion,
        /// Absorbed-power limit, W (the US Army ride limit is 6 W; absorbed-power only).
        #[arg(long)]
        limit_w: Option<f64>,
        /// Hours of driving a day for the exposure criteria (e.g. 4: the speed at which a 4 h
        /// day reaches the value); 8 when not given.
        #[arg(long)]
        day_h: Option<f64>,
        /// How the crossing speed is found: interpolated on the study's speed axis, or by bisection with extra runs.
        #[arg(long, value_enum, default_value_t = hydrogas::analysis::ride_limit::Method::Bisect)]
        method: hydrogas::analysis::ride_limit::Method,
        /// Width of the bisection's final bracket, km/h.
        #[arg(long, default_value_t = 0.1)]
        tolerance_kmh: f64,
        /// Number type of the CPU engine: f32 (as the GPU computes) or f64.
        #[arg(long, value_enum, default_value_t = Precision::F32)]
        precision: Precision,
        /// Worker threads (default: all cores; at most four per core).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Time histories of one run (f64): road, hull, accelerations, travel, damper force, valve,
    /// gas pressure, contact force; in-plane runs add pitch and every station.
    Trace {
        /// The study file (TOML; see `studies/`).
        study: PathBuf,
        /// Design points, as `run --points` takes them (the run's design is one of their rows).
        #[arg(long)]
        points: Option<PathBuf>,
        /// The run (the output's `run_id`).
        #[arg(long)]
        run: u64,
        /// Keep every N-th step.
        #[arg(long, default_value_t = 1)]
        every: u32,
        /// The time histories, one row per kept step (Arrow IPC, or Parquet for a name ending in
        /// `.parquet`).
        #[arg(short, long)]
        output: PathBuf,
        /// Also draw the histories to this SVG file.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
    /// Export one terrain case as the engines see it: a file (Arrow IPC, or Parquet for
    /// `.parquet`) of x_m, z_m and
    /// z_bridged_m (the track-bridged profile of the in-plane model), optionally an SVG plot.
    Terrain {
        /// The study file (TOML; see `studies/`).
        study: PathBuf,
        /// The terrain case (the output's `terrain_id`).
        #[arg(long)]
        terrain: u64,
        /// The profile: x_m, z_m and z_bridged_m (Arrow IPC, or Parquet for a name ending in
        /// `.parquet`).
        #[arg(short, long)]
        output: PathBuf,
        /// Also draw the profile to this SVG file.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
    /// The unit's static force–deflection, damper pressure–flow and rig-test curves, and its
    /// linearised stiffness, natural frequency and critical damping at static.
    Characteristics {
        /// The study file (TOML; see `studies/`).
        study: PathBuf,
        /// Output file of the curves (Arrow IPC, or Parquet for `.parquet`).
        #[arg(short, long)]
        output: PathBuf,
        /// Also draw the curves to this SVG file.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
    /// Shell completions on standard output, e.g. `hydrogas completions bash >
    /// ~/.local/share/bash-completion/completions/hydrogas`.
    Completions {
        /// The shell to complete for.
        #[arg(value_enum)]
        shell: clap_complete::Shell,
    },
    /// The manual page (roff) of hydrogas or of one of its commands on standard output, e.g.
    /// `hydrogas man > hydrogas.1`, `hydrogas man plot sweep > hydrogas-plot-sweep.1`.
    Man {
        /// The command whose page to print (none: the tool's own page).
        command: Vec<String>,
    },
}

#[derive(Subcommand, Debug)]
enum PlotKind {
    /// A metric against a varied parameter, one curve per value of --by (the mean where several
    /// rows share an x), e.g. `--x control.csky_ns_per_m --y accel_rms_mps2 --by speed_kmh`.
    Sweep {
        /// Result files of one study, or directories of them.
        #[arg(required = true)]
        datasets: Vec<PathBuf>,
        /// The column along x (a design factor, e.g. `control.csky_ns_per_m`).
        #[arg(long)]
        x: String,
        /// The column along y (a metric).
        #[arg(long)]
        y: String,
        /// One series per value of this column.
        #[arg(long)]
        by: Option<String>,
        /// Keep the rows where this holds, e.g. 'status == "ok" and speed_kmh >= 20'.
        #[arg(long = "where")]
        filter: Option<String>,
        /// Output SVG file.
        #[arg(short, long)]
        output: PathBuf,
    },
    /// The seat's 1/3-octave spectra of chosen runs over the exposure boundaries they were
    /// judged against (the paper's Fig. 10); needs results of a study with `[exposure] bands`.
    Exposure {
        /// Result files of one study, or directories of them.
        #[arg(required = true)]
        datasets: Vec<PathBuf>,
        /// Run ids to draw, comma-separated (or every run --where keeps, at most 11).
        #[arg(long, value_delimiter = ',')]
        runs: Vec<u64>,
        /// Keep the runs where this holds, e.g. 'variant == "passive"'.
        #[arg(long = "where")]
        filter: Option<String>,
        /// A boundary table (CSV or Arrow: frequency_hz, exposure_h, a_rms_mps2) to draw
        /// instead of the one recorded in the results.
        #[arg(long)]
        boundaries: Option<PathBuf>,
        /// Draw the Wk-weighted band rms instead of the unweighted (the 1985 boundaries are
        /// for unweighted bands).
        #[arg(long)]
        weighted: bool,
        /// Output SVG file.
        #[arg(short, long)]
        output: PathBuf,
    },
}

/// Prints rows of cells right-aligned in columns, each line after `indent`.
fn print_table(lines: &[Vec<String>], indent: &str) {
    let widths: Vec<usize> = (0..lines.first().map_or(0, |l| l.len()))
        .map(|c| lines.iter().map(|l| l[c].len()).max().unwrap_or(0))
        .collect();
    for l in lines {
        let cells: Vec<String> = l
            .iter()
            .zip(&widths)
            .map(|(c, w)| format!("{c:>w$}"))
            .collect();
        say!("{indent}{}", cells.join("  "));
    }
}

/// [`hydrogas::run::thread_pool`], its warning on stderr.
fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    hydrogas::run::thread_pool(threads, &|w| eprintln!("warning: {w}"))
}

/// The command line as clap sees it, its long version naming the commit, the processor's
/// SIMD and the wgpu the binary is built with.
pub fn command() -> clap::Command {
    use clap::CommandFactory;
    let widest = hydrogas::engine::lanes::LaneWidth::widest();
    let default = hydrogas::engine::lanes::LaneWidth::detect();
    let version = format!(
        "{} (commit {})",
        env!("CARGO_PKG_VERSION"),
        env!("HYDROGAS_GIT_COMMIT")
    );
    let long = format!(
        "{version}\nSIMD: this processor runs {} (the CPU engine uses {})\nwgpu {}",
        widest.as_str(),
        default.as_str(),
        env!("HYDROGAS_WGPU_VERSION")
    );
    Cli::command().version(version).long_version(long)
}

/// `hydrogas man [COMMAND…]`: the roff page of the tool or of a (nested) command.
fn man(path: &[String]) -> Result<()> {
    let mut cmd = command();
    cmd.build();
    let mut name = "hydrogas".to_string();
    for part in path {
        let sub = cmd
            .find_subcommand(part)
            .cloned()
            .ok_or_else(|| Error::Input {
                file: "command line".into(),
                message: format!(
                    "argument `man`: `{part}` is not a command of `{}`{}; expected one of {}",
                    name.replace('-', " "),
                    hydrogas::text::hint(part, cmd.get_subcommands().map(|c| c.get_name())),
                    cmd.get_subcommands()
                        .map(|c| format!("`{}`", c.get_name()))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            })?;
        name = format!("{name}-{part}");
        cmd = sub.name(name.clone());
    }
    let mut out = Vec::new();
    clap_mangen::Man::new(cmd)
        .render(&mut out)
        .map_err(|e| Error::Run(format!("writing the manual page: {e}")))?;
    use std::io::Write;
    std::io::stdout()
        .write_all(&out)
        .map_err(|e| Error::Run(format!("writing the manual page: {e}")))
}

pub fn dispatch(cli: Cli) -> Result<()> {
    let quiet = cli.quiet;
    quiet::set(quiet);
    match cli.command {
        Command::Completions { shell } => {
            clap_complete::generate(shell, &mut command(), "hydrogas", &mut std::io::stdout());
            Ok(())
        }
        Command::Man { command: path } => man(&path),
        Command::Run {
            study,
            points,
            run: mut args,
        } => {
            args.engine.quiet = quiet;
            run::run(&study, points.as_deref(), &args)
        }
        Command::Sensitivity {
            study,
            run: mut args,
            metrics,
            robust,
            bootstrap,
            confidence,
            indices,
            plot,
        } => sensitivity::sensitivity(&sensitivity::Args {
            run: &{
                args.engine.quiet = quiet;
                args
            },
            study: &study,
            metrics: &metrics,
            robust,
            bootstrap,
            confidence,
            indices: &indices,
            plot: plot.as_deref(),
        }),
        Command::Optimize {
            study,
            output,
            minimize,
            maximize,
            constraints,
            robust,
            population,
            generations,
            reference,
            resume,
            compare,
            mut engine,
        } => optimize::optimize(&optimize::Args {
            engine: &{
                engine.quiet = quiet;
                engine
            },
            study: &study,
            output: &output,
            minimize: &minimize,
            maximize: &maximize,
            constraints: &constraints,
            robust,
            population,
            generations,
            reference,
            resume,
            compare: compare.as_deref(),
        }),
        Command::Check {
            study,
            points,
            precision,
            threads,
            json,
        } => check::check(&study, points.as_deref(), precision, threads, json),
        Command::Info { threads, json } => info::info(threads, json),
        Command::Bench {
            sizes,
            steps,
            threads,
            cpu_only,
            bands,
            models,
            lane_width,
            json,
        } => bench::bench(&bench::BenchOptions {
            models,
            sizes,
            steps,
            threads,
            cpu_only,
            bands,
            lane_width,
            json,
        }),
        Command::Pareto {
            datasets,
            minimize,
            maximize,
            filter,
            by,
            robust,
            reference,
            output,
            plot,
            rows,
            json,
        } => pareto::pareto(pareto::Args {
            datasets: &datasets,
            minimize: &minimize,
            maximize: &maximize,
            filter: filter.as_deref(),
            by: by.as_deref(),
            robust,
            reference: reference.as_deref(),
            output: output.as_deref(),
            plot: plot.as_deref(),
            rows,
            json,
        }),
        Command::Report {
            dataset,
            output,
            by,
            robust,
        } => report::report(&dataset, &output, by, robust),
        Command::Plot {
            kind:
                PlotKind::Sweep {
                    datasets,
                    x,
                    y,
                    by,
                    filter,
                    output,
                },
        } => plot::sweep(&datasets, &x, &y, by.as_deref(), filter.as_deref(), &output),
        Command::Plot {
            kind:
                PlotKind::Exposure {
                    datasets,
                    runs,
                    filter,
                    boundaries,
                    weighted,
                    output,
                },
        } => plot::exposure(
            &datasets,
            &runs,
            filter.as_deref(),
            boundaries.as_deref(),
            weighted,
            &output,
        ),
        Command::Summarize {
            datasets,
            by,
            output,
            metrics,
            rows,
            json,
        } => summarize::summarize(&summarize::Args {
            datasets: &datasets,
            by: &by,
            output: output.as_deref(),
            metrics: &metrics,
            rows,
            json,
        }),
        Command::RideLimit {
            study,
            output,
            criterion,
            limit_w,
            day_h,
            method,
            tolerance_kmh,
            precision,
            threads,
        } => ride_limit::ride_limit(
            &study,
            &output,
            criterion,
            limit_w,
            day_h,
            method,
            tolerance_kmh,
            precision,
            threads,
        ),
        Command::Trace {
            study,
            points,
            run,
            every,
            output,
            plot,
        } => trace::trace(
            &study,
            points.as_deref(),
            run,
            every,
            &output,
            plot.as_deref(),
        ),
        Command::Terrain {
            study,
            terrain,
            output,
            plot,
        } => terrain::terrain(&study, terrain, &output, plot.as_deref()),
        Command::Characteristics {
            study,
            output,
            plot,
        } => characteristics::characteristics(&study, &output, plot.as_deref()),
    }
}

/// Prints `value` as pretty JSON on standard output (`--json`), whatever `-q` says.
fn print_json(value: &impl serde::Serialize) -> Result<()> {
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| Error::Run(format!("writing JSON: {e}")))?;
    println!("{text}");
    Ok(())
}

/// A number for JSON: a finite value as itself, ±infinity as the strings `"inf"` / `"-inf"`,
/// NaN and none as null.
fn json_number(v: Option<f64>) -> serde_json::Value {
    match v {
        Some(x) if x.is_finite() => x.into(),
        Some(x) if x.is_infinite() => (if x > 0.0 { "inf" } else { "-inf" }).into(),
        _ => serde_json::Value::Null,
    }
}

/// The rows of result files and dataset directories for an analysis
/// ([`hydrogas::output::reader::read_results`]), with its warnings (also printed on stderr).
/// `needed` names the columns arguments ask for, as (the argument's bare name, column): each
/// is read, and one the results lack is a bad argument naming the columns it may have meant.
pub fn read_results(
    paths: &[PathBuf],
    needed: &[(&'static str, String)],
    keep: impl Fn(&str) -> bool,
) -> Result<(arrow::record_batch::RecordBatch, Vec<String>)> {
    let r = hydrogas::output::reader::read_results(paths, |n| {
        keep(n) || needed.iter().any(|(_, c)| c == n)
    })?;
    for w in &r.warnings {
        eprintln!("warning: {}", hydrogas::text::terminal_safe(w));
    }
    for (arg, c) in needed {
        if !r.columns.iter().any(|n| n == c) {
            let of: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
            return Err(Error::Argument {
                name: arg,
                message: hydrogas::text::not_a_column(
                    c,
                    r.columns.iter().map(String::as_str),
                    &of.join(", "),
                ),
            });
        }
    }
    Ok((r.table, r.warnings))
}

#[cfg(test)]
mod tests {
    use super::Cli;
    use clap::CommandFactory;

    /// Every subcommand and every argument says what it is in `--help`.
    #[test]
    fn every_command_and_option_is_documented() {
        fn walk(c: &clap::Command, path: &str, missing: &mut Vec<String>) {
            for a in c.get_arguments().filter(|a| !a.is_hide_set()) {
                if a.get_help().is_none() && a.get_long_help().is_none() {
                    missing.push(format!("{path} {}", a.get_id()));
                }
            }
            for s in c.get_subcommands() {
                if s.get_about().is_none() && s.get_long_about().is_none() {
                    missing.push(format!("{path} {} (the command)", s.get_name()));
                }
                walk(s, &format!("{path} {}", s.get_name()), missing);
            }
        }
        let mut missing = Vec::new();
        walk(&Cli::command(), "hydrogas", &mut missing);
        assert!(missing.is_empty(), "without help: {missing:#?}");
    }
}

//! Subcommands, one file each: its arguments and its handler; what they share is in `common`.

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
mod common;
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
use hydrogas::error::{Error, Result};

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
    Run(run::Args),
    /// Global sensitivity of metrics to the study's `[sample.factors]`: runs the Saltelli
    /// (`sample.method = "saltelli"`) or Morris (`"morris"`) design as an ordinary result file
    /// or dataset, then Sobol' first-order, total (and second-order) indices or Morris' μ*, μ
    /// and σ, with bootstrap intervals, of each metric's robust statistic per design.
    Sensitivity(sensitivity::Args),
    /// Multi-objective optimisation (NSGA-II) of the study's `[sample.factors]` within their
    /// bounds: objectives robust over the study's terrain cases and speeds, constraints as
    /// `--where` expressions, one engine batch per generation; every design and a checkpoint per
    /// generation in the output directory, which `--resume` continues.
    Optimize(optimize::Args),
    /// Validate a study and print its plan: runs, steps, memory and a time estimate.
    Check(check::Args),
    /// GPU adapters (name, type, backend, SHADER_F64, limits) and the CPU engine's threads.
    Info(info::Args),
    /// Run-steps per second of the CPU engine (f32, f64) and of each GPU adapter.
    Bench(bench::Args),
    /// Pareto fronts: non-dominated sorting of the rows (or of designs aggregated over terrain
    /// realisations with --robust) into ranked fronts, crowding distance, hypervolume against a
    /// reference point and the knee; one front per value of --by.
    Pareto(pareto::Args),
    /// One self-contained HTML page of a result file: the study, its size and run time, the
    /// fronts of comfort against working space per group, the best designs of each group, the
    /// sweep figures and an explorer (parallel coordinates with brushing, the front scatter, a
    /// sortable table, the trace command of a chosen run). Designs with several runs per group
    /// (terrain realisations) are reduced by a robust statistic first.
    Report(report::Args),
    /// Plots of a dataset.
    Plot(plot::Args),
    /// Robustness statistics: mean, standard deviation, p95 and worst of every metric over the
    /// runs of each group (by default each design, over its terrain realisations and speeds);
    /// for the exposure hours, worst is the least and p95 the 5th percentile.
    Summarize(summarize::Args),
    /// Ride-limited speed: per design and terrain case, the speed at which the absorbed power
    /// at the seat reaches the limit (or a day's driving reaches a daily exposure value), on
    /// the study's speed axis (interpolated) or refined by bisection over extra runs (CPU
    /// engine).
    RideLimit(ride_limit::Args),
    /// Time histories of one run (f64): road, hull, accelerations, travel, damper force, valve,
    /// gas pressure, contact force; in-plane runs add pitch and every station.
    Trace(trace::Args),
    /// Export one terrain case as the engines see it: a file (Arrow IPC, or Parquet for
    /// `.parquet`) of x_m, z_m and
    /// z_bridged_m (the track-bridged profile of the in-plane model), optionally an SVG plot.
    Terrain(terrain::Args),
    /// The unit's static force–deflection, damper pressure–flow and rig-test curves, and its
    /// linearised stiffness, natural frequency and critical damping at static.
    Characteristics(characteristics::Args),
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
        widest.describe(),
        default.describe(),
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
        Command::Run(mut a) => {
            a.run.engine.quiet = quiet;
            run::run(&a)
        }
        Command::Sensitivity(mut a) => {
            a.run.engine.quiet = quiet;
            sensitivity::sensitivity(&a)
        }
        Command::Optimize(mut a) => {
            a.engine.quiet = quiet;
            optimize::optimize(&a)
        }
        Command::Check(a) => check::check(&a),
        Command::Info(a) => info::info(&a),
        Command::Bench(a) => bench::bench(&a),
        Command::Pareto(a) => pareto::pareto(&a),
        Command::Report(a) => report::report(&a),
        Command::Plot(a) => plot::plot(&a),
        Command::Summarize(a) => summarize::summarize(&a),
        Command::RideLimit(a) => ride_limit::ride_limit(&a),
        Command::Trace(a) => trace::trace(&a),
        Command::Terrain(a) => terrain::terrain(&a),
        Command::Characteristics(a) => characteristics::characteristics(&a),
    }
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

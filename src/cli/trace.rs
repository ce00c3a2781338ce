//! `hydrogas trace`: the time histories of one run (every `--every`-th step), as Arrow columns
//! and optionally stacked SVG plots; the histories are [`hydrogas::trace::trace`].

use arrow::array::{Array, Float64Array};
use hydrogas::error::Result;
use hydrogas::output::file::ResultFile;
use hydrogas::output::target::Outputs;
use hydrogas::plot::{render, write_svg, Axis, Figure, Layer, Panel};
use std::path::PathBuf;

/// What `hydrogas trace` is asked.
#[derive(clap::Args, Debug)]
pub struct Args {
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
}

pub fn trace(a: &Args) -> Result<()> {
    let (run_id, every, output) = (a.run, a.every, a.output.as_path());
    let plan = super::run::plan_with_points(&a.study, a.points.as_deref())?;
    let mut outputs = Outputs::of_plan(&plan);
    let target = outputs.file(output, "argument `-o`")?;
    let plot = a
        .plot
        .as_deref()
        .map(|p| outputs.file(p, "argument `--plot`"))
        .transpose()?;
    let tr = hydrogas::trace::trace(&plan, run_id, every)?;
    let (batch, ix, speed_kmh) = (&tr.batch, tr.run, tr.speed_kmh);
    let mut f = ResultFile::create(&target, &batch.schema())?;
    f.write(batch)?;
    f.finish()?;
    say!(
        "run {run_id}: design {}, terrain case {}, {speed_kmh} km/h; {} of {} steps ({} s) -> {}",
        ix.design_id,
        ix.terrain_id,
        batch.num_rows(),
        tr.steps,
        tr.steps as f64 * tr.dt_s,
        output.display()
    );
    if let Some(svg) = plot {
        let column = |name: &str| {
            batch
                .column_by_name(name)
                .and_then(|c| c.as_any().downcast_ref::<Float64Array>())
                .map(|c| c.values().to_vec())
        };
        let t = column("t_s").expect("a trace has t_s");
        // A quarter-car column, or the in-plane front station's (`_s1`).
        let pick = |name: &'static str| -> String {
            if column(name).is_some() {
                name.into()
            } else {
                format!("{name}_s1")
            }
        };
        let xy = |name: &str| -> Vec<(f64, f64)> {
            t.iter()
                .copied()
                .zip(column(name).unwrap_or_default())
                .collect()
        };
        let time = || Axis::titled("time", "s", 1.0);
        let mut panels = vec![Panel::new(
            time(),
            Axis::titled("elevation", "mm", 1e3),
            vec![
                Layer::line("road", xy("road_z_m"), 0),
                Layer::line("hull", xy("hull_z_m"), 1),
            ],
        )];
        for (k, name) in [
            "seat_accel_mps2".to_string(),
            pick("travel_m"),
            pick("damper_force_n"),
            pick("valve_opening"),
            pick("gas_pressure_pa"),
        ]
        .iter()
        .enumerate()
        {
            let curve = Layer::line(name.as_str(), xy(name), k + 2).unnamed();
            panels.push(Panel::new(time(), Axis::of(name), vec![curve]));
        }
        let text = render(&Figure::new(
            format!(
                "{}: run {run_id} at {speed_kmh} km/h{}",
                plan.study.info.name,
                if tr.quarter_car {
                    ""
                } else {
                    " (unit curves: front station)"
                }
            ),
            panels,
        ));
        write_svg(&svg, &text)?;
        say!("plot       {}", svg.path().display());
    }
    Ok(())
}

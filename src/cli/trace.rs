//! `hydrogas trace`: the time histories of one run (every `--every`-th step), as Arrow columns
//! and optionally stacked SVG plots; the histories are [`hydrogas::trace::trace`].

use arrow::array::{Array, Float64Array};
use hydrogas::error::Result;
use hydrogas::output::file::ResultFile;
use hydrogas::output::target::Outputs;
use hydrogas::plot::{render, write_svg, Axis, Figure, Layer, Panel};
use std::path::Path;

pub fn trace(
    study_path: &Path,
    points: Option<&Path>,
    run_id: u64,
    every: u32,
    output: &Path,
    plot: Option<&Path>,
) -> Result<()> {
    let plan = super::run::plan_with_points(study_path, points)?;
    let mut outputs = Outputs::of_plan(&plan);
    let target = outputs.file(output, "argument `-o`")?;
    let plot = plot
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

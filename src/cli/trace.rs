//! `hydrogas trace`: the time histories of one run (every `--every`-th step), as Arrow columns
//! and optionally stacked SVG plots.

use arrow::array::{ArrayRef, Float64Array};
use arrow::datatypes::{DataType, Field, Schema};
use arrow::record_batch::RecordBatch;
use hydrogas::engine::cpu::{run_setup, Prepared};
use hydrogas::error::{Error, Result};
use hydrogas::model::in_plane::simulate_in_plane;
use hydrogas::model::quarter_car::simulate_quarter_car;
use hydrogas::output::file::ResultFile;
use hydrogas::output::target::Outputs;
use hydrogas::plot::{stacked_chart, write_svg, Panel, Series};
use hydrogas::study::plan::{DesignState, Plan};
use hydrogas::study::Study;
use hydrogas::terrain::terrain_sample;
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

/// Named columns filled step by step.
struct Columns {
    names: Vec<String>,
    values: Vec<Vec<f64>>,
}

impl Columns {
    fn new(names: Vec<String>) -> Columns {
        let values = vec![Vec::new(); names.len()];
        Columns { names, values }
    }
    fn push(&mut self, row: &[f64]) {
        for (c, v) in self.values.iter_mut().zip(row) {
            c.push(*v);
        }
    }
    fn get(&self, name: &str) -> &[f64] {
        let i = self
            .names
            .iter()
            .position(|n| n == name)
            .expect("a trace column");
        &self.values[i]
    }
}

pub fn trace(
    study_path: &Path,
    run_id: u64,
    every: u32,
    output: &Path,
    plot: Option<&Path>,
) -> Result<()> {
    let cli = |m: String| Error::Input {
        file: "command line".into(),
        message: m,
    };
    if every == 0 {
        return Err(cli("argument `--every`: expected at least 1 step".into()));
    }
    let plan = Plan::new(Study::load(study_path)?)?;
    let mut outputs = Outputs::of_plan(&plan);
    let target = outputs.file(output, "argument `-o`")?;
    let plot = plot
        .map(|p| outputs.file(p, "argument `--plot`"))
        .transpose()?;
    if run_id >= plan.runs() {
        return Err(cli(format!(
            "argument `--run`: expected a run from 0 to {} (the study has {}), got {run_id}",
            plan.runs() - 1,
            plan.runs()
        )));
    }
    let ix = plan.run_index(run_id);
    let speed_kmh = plan.speeds_kmh[ix.speed_index];
    if let DesignState::Invalid(m) | DesignState::NoEquilibrium(m) =
        &plan.designs[ix.design_id as usize].state
    {
        return Err(cli(format!(
            "argument `--run`: run {run_id} is design {}, which does not run: {m}",
            ix.design_id
        )));
    }
    let prepared = Prepared::<f64>::new(&plan);
    let s = run_setup(&plan, &prepared, ix.design_id, ix.terrain_id, speed_kmh)
        .expect("a ready design has a setup");
    let dt = s.dt_s;
    let road_at = |t: f64, behind_m: f64| {
        terrain_sample(
            s.road.z_m,
            s.road.cells_per_m,
            s.road.speed_mps * t - behind_m,
        )
        .0
    };
    let keep = |step: u32| step.is_multiple_of(every);
    let mut cols;
    if let Some(p) = prepared.design(ix.design_id) {
        cols = Columns::new(
            [
                "t_s",
                "road_z_m",
                "hull_z_m",
                "hull_accel_mps2",
                "seat_accel_mps2",
                "travel_m",
                "damper_force_n",
                "valve_opening",
                "valve_command",
                "gas_pressure_pa",
                "contact_force_n",
            ]
            .map(String::from)
            .to_vec(),
        );
        simulate_quarter_car(
            p,
            &s.road,
            dt,
            s.steps,
            s.metrics_from_step,
            |step, x, o, u| {
                if keep(step) {
                    let t = step as f64 * dt;
                    cols.push(&[
                        t,
                        road_at(t, 0.0),
                        x.hull_z_m,
                        o.hull_accel_mps2,
                        o.hull_accel_mps2,
                        o.travel_m,
                        o.damper_n,
                        x.valve_opening,
                        u,
                        o.gas_pressure_pa,
                        o.contact_force_n,
                    ]);
                }
            },
        );
    } else {
        let p = prepared
            .in_plane_design(ix.design_id)
            .expect("a ready in-plane design");
        let n = p.stations as usize;
        let mut names: Vec<String> = [
            "t_s",
            "road_z_m",
            "hull_z_m",
            "pitch_rad",
            "hull_accel_mps2",
            "pitch_accel_radps2",
            "seat_accel_mps2",
        ]
        .map(String::from)
        .to_vec();
        for i in 1..=n {
            for q in [
                "road_z_m",
                "travel_m",
                "damper_force_n",
                "valve_opening",
                "gas_pressure_pa",
                "contact_force_n",
            ] {
                names.push(format!("{q}_s{i}"));
            }
        }
        cols = Columns::new(names);
        simulate_in_plane(
            p,
            &s.road,
            dt,
            s.steps,
            s.metrics_from_step,
            |step, x, o| {
                if keep(step) {
                    let t = step as f64 * dt;
                    let mut row = vec![
                        t,
                        road_at(t, 0.0),
                        x.hull_z_m,
                        x.pitch_rad,
                        o.hull_accel_mps2,
                        o.pitch_accel_radps2,
                        o.seat_accel_mps2,
                    ];
                    for i in 0..n {
                        let st = &o.station[i];
                        row.extend([
                            road_at(t, p.front_offset_m[i]),
                            st.travel_m,
                            st.damper_n,
                            x.valve_opening[i],
                            st.gas_pressure_pa,
                            st.contact_force_n,
                        ]);
                    }
                    cols.push(&row);
                }
            },
        );
    }
    let fields: Vec<Field> = cols
        .names
        .iter()
        .map(|n| Field::new(n, DataType::Float64, false))
        .collect();
    let arrays: Vec<ArrayRef> = cols
        .values
        .iter()
        .map(|v| Arc::new(Float64Array::from(v.clone())) as ArrayRef)
        .collect();
    let metadata = HashMap::from([
        ("hydrogas.study".to_string(), plan.study.text.clone()),
        ("hydrogas.run_id".to_string(), run_id.to_string()),
        ("hydrogas.design_id".to_string(), ix.design_id.to_string()),
        ("hydrogas.terrain_id".to_string(), ix.terrain_id.to_string()),
        ("hydrogas.speed_kmh".to_string(), speed_kmh.to_string()),
        ("hydrogas.precision".to_string(), "f64".to_string()),
    ]);
    let batch = RecordBatch::try_new(
        Arc::new(Schema::new(fields).with_metadata(metadata)),
        arrays,
    )
    .map_err(|e| Error::Run(format!("building the trace: {e}")))?;
    let mut f = ResultFile::create(&target, &batch.schema())?;
    f.write(&batch)?;
    f.finish()?;
    println!(
        "run {run_id}: design {}, terrain case {}, {speed_kmh} km/h; {} of {} steps ({} s) -> {}",
        ix.design_id,
        ix.terrain_id,
        batch.num_rows(),
        s.steps,
        s.steps as f64 * dt,
        output.display()
    );
    if let Some(svg) = plot {
        let t = cols.get("t_s");
        let xy = |name: &str| -> Vec<(f64, f64)> {
            t.iter()
                .copied()
                .zip(cols.get(name).iter().copied())
                .collect()
        };
        let (road, hull, acc, travel, force, valve, pressure) = (
            xy("road_z_m"),
            xy("hull_z_m"),
            xy("seat_accel_mps2"),
            xy(if cols.names.iter().any(|n| n == "travel_m") {
                "travel_m"
            } else {
                "travel_m_s1"
            }),
            xy(if cols.names.iter().any(|n| n == "damper_force_n") {
                "damper_force_n"
            } else {
                "damper_force_n_s1"
            }),
            xy(if cols.names.iter().any(|n| n == "valve_opening") {
                "valve_opening"
            } else {
                "valve_opening_s1"
            }),
            xy(if cols.names.iter().any(|n| n == "gas_pressure_pa") {
                "gas_pressure_pa"
            } else {
                "gas_pressure_pa_s1"
            }),
        );
        let panels = [
            Panel {
                x_label: "time t (s)",
                y_label: "z (m)",
                series: vec![
                    Series {
                        name: "road_z_m",
                        points: &road,
                    },
                    Series {
                        name: "hull_z_m",
                        points: &hull,
                    },
                ],
            },
            Panel {
                x_label: "time t (s)",
                y_label: "seat acceleration (m/s²)",
                series: vec![Series {
                    name: "seat_accel_mps2",
                    points: &acc,
                }],
            },
            Panel {
                x_label: "time t (s)",
                y_label: "travel from full rebound (m)",
                series: vec![Series {
                    name: "travel_m",
                    points: &travel,
                }],
            },
            Panel {
                x_label: "time t (s)",
                y_label: "damper force (N)",
                series: vec![Series {
                    name: "damper_force_n",
                    points: &force,
                }],
            },
            Panel {
                x_label: "time t (s)",
                y_label: "valve opening (–)",
                series: vec![Series {
                    name: "valve_opening",
                    points: &valve,
                }],
            },
            Panel {
                x_label: "time t (s)",
                y_label: "gas pressure (Pa)",
                series: vec![Series {
                    name: "gas_pressure_pa",
                    points: &pressure,
                }],
            },
        ];
        let text = stacked_chart(
            &format!(
                "{}: run {run_id} at {speed_kmh} km/h{}",
                plan.study.info.name,
                if prepared.design(ix.design_id).is_some() {
                    ""
                } else {
                    " (unit curves: front station)"
                }
            ),
            &panels,
        )?;
        write_svg(&svg, &text)?;
        println!("plot       {}", svg.path().display());
    }
    Ok(())
}

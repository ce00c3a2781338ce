//! `hydrogas characteristics`: the unit's curves (paper Figs. 3, 5, 6) to Arrow, and its
//! linearised figures at static printed as a table.

use arrow::array::{ArrayRef, Float64Array, StringArray};
use arrow::datatypes::{DataType, Field, Schema};
use arrow::record_batch::RecordBatch;
use hydrogas::error::{Error, Result};
use hydrogas::model::characteristics::{linearise, relief_crack_travel_m, rig_test};
use hydrogas::model::hsu::{
    damper_conductance, damper_pressure_drop_pa, kinematics, prepared_spring_force_n, HsuParams,
};
use hydrogas::output::file::ResultFile;
use hydrogas::output::target::Outputs;
use hydrogas::plot::{render, write_svg, Axis, Figure, Layer, Panel};
use hydrogas::study::Study;
use hydrogas::text::terminal_safe;
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;

/// Columns of the long-format curve table; each curve fills the ones it uses, others are null.
const COLUMNS: [&str; 9] = [
    "travel_m",
    "travel_rate_mps",
    "t_s",
    "force_n",
    "gas_pressure_pa",
    "motion_ratio",
    "flow_m3ps",
    "dp_pa",
    "valve_opening",
];

struct Curves {
    curve: Vec<&'static str>,
    case: Vec<String>,
    values: Vec<[Option<f64>; 9]>,
}

impl Curves {
    fn push(&mut self, curve: &'static str, case: String, values: [Option<f64>; 9]) {
        self.curve.push(curve);
        self.case.push(case);
        self.values.push(values);
    }
}

/// Paper rig case: imposed wheel travel about a 300 mm mean (Fig. 6).
const RIG_MEAN_M: f64 = 0.3;
const RIG_AMPLITUDES_M: [f64; 2] = [0.10, 0.15];
const RIG_FREQUENCIES_HZ: [f64; 4] = [0.1, 0.2, 0.4, 0.8];
const VALVE_OPENINGS: [f64; 5] = [0.0, 0.25, 0.5, 0.75, 1.0];

/// What `hydrogas characteristics` is asked.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The study file (TOML; see `studies/`).
    study: PathBuf,
    /// Output file of the curves (Arrow IPC, or Parquet for `.parquet`).
    #[arg(short, long)]
    output: PathBuf,
    /// Also draw the curves to this SVG file.
    #[arg(long)]
    plot: Option<PathBuf>,
}

pub fn characteristics(a: &Args) -> Result<()> {
    let (study_path, output) = (a.study.as_path(), a.output.as_path());
    let study = Study::load(study_path)?;
    let mut outputs = Outputs::new(&[study_path]);
    let target = outputs.file(output, "argument `-o`")?;
    let plot = a
        .plot
        .as_deref()
        .map(|p| outputs.file(p, "argument `--plot`"))
        .transpose()?;
    let m = &study.base;
    let lin = linearise(m)
        .map_err(|e| Error::input(study_path, format!("no static equilibrium: {}", e.0)))?;
    let hsu = HsuParams::<f64>::new(&m.suspension);
    let mut c = Curves {
        curve: Vec::new(),
        case: Vec::new(),
        values: Vec::new(),
    };
    const N: usize = 200;
    for i in 0..=N {
        let d = hsu.travel_max_m * i as f64 / N as f64;
        let kin = kinematics(&hsu, d);
        let (f, p) = prepared_spring_force_n(&hsu, d, &kin);
        c.push(
            "force_deflection",
            "static".into(),
            [
                Some(d),
                None,
                None,
                Some(f),
                Some(p),
                Some(kin.motion_ratio),
                None,
                None,
                None,
            ],
        );
    }
    let kin0 = kinematics(&hsu, lin.static_travel_m);
    let q_max = hsu.piston_area_m2 * kin0.motion_ratio * 1.5;
    for (dir, sign) in [("bump", 1.0), ("rebound", -1.0)] {
        for u in VALVE_OPENINGS {
            for i in 0..=N {
                let q = sign * q_max * i as f64 / N as f64;
                let dp = damper_pressure_drop_pa(&hsu, q, damper_conductance(&hsu, q, u));
                c.push(
                    "pressure_flow",
                    format!("{dir} u={u:.2}"),
                    [
                        None,
                        None,
                        None,
                        None,
                        None,
                        None,
                        Some(q),
                        Some(dp),
                        Some(u),
                    ],
                );
            }
        }
    }
    for a in RIG_AMPLITUDES_M {
        for f in RIG_FREQUENCIES_HZ {
            for r in rig_test(m, RIG_MEAN_M, a, f, N) {
                c.push(
                    "rig",
                    format!("A={:.0}mm f={f:.1}Hz", a * 1000.0),
                    [
                        Some(r[1]),
                        Some(r[2]),
                        Some(r[0]),
                        Some(r[3]),
                        None,
                        None,
                        None,
                        Some(r[4]),
                        Some(m.control.u_passive),
                    ],
                );
            }
        }
    }
    let crack = relief_crack_travel_m(m, RIG_MEAN_M, 0.15, 0.8);
    let mut fields = vec![
        Field::new("curve", DataType::Utf8, false),
        Field::new("case", DataType::Utf8, false),
    ];
    fields.extend(
        COLUMNS
            .iter()
            .map(|n| Field::new(*n, DataType::Float64, true)),
    );
    let table = serde_json::to_string(&lin).map_err(|e| Error::Run(e.to_string()))?;
    let schema = Arc::new(Schema::new(fields).with_metadata(HashMap::from([
        (
            "hydrogas.version".to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        ),
        ("hydrogas.study".to_string(), study.text.clone()),
        ("hydrogas.linearised".to_string(), table),
    ])));
    let mut cols: Vec<ArrayRef> = vec![
        Arc::new(StringArray::from_iter_values(c.curve.iter())),
        Arc::new(StringArray::from_iter_values(c.case.iter())),
    ];
    for k in 0..COLUMNS.len() {
        cols.push(Arc::new(Float64Array::from_iter(
            c.values.iter().map(|v| v[k]),
        )));
    }
    let batch =
        RecordBatch::try_new(schema.clone(), cols).map_err(|e| Error::Run(e.to_string()))?;
    let mut file = ResultFile::create(&target, &schema)?;
    file.write(&batch)?;
    file.finish()?;
    if let Some(svg) = plot {
        write_svg(&svg, &curves_svg(&study.info.name, &c))?;
    }

    say!(
        "characteristics of `{}` at static (f64)",
        terminal_safe(&study.info.name)
    );
    let row = |name: &str, value: String, note: &str| say!("  {name:<34} {value:>14}  {note}");
    row(
        "travel, full rebound to full bump",
        format!("{:.3} m", lin.travel_max_m),
        "",
    );
    row(
        "static travel",
        format!("{:.3} m", lin.static_travel_m),
        &format!("{:.1} % of the travel", 100.0 * lin.static_travel_fraction),
    );
    row(
        "static gas pressure",
        format!("{:.2} MPa", lin.static_gas_pressure_pa / 1e6),
        "",
    );
    row(
        "motion ratio at static",
        format!("{:.3}", lin.static_motion_ratio),
        "piston m per wheel m",
    );
    row(
        "wheel rate k at static",
        format!("{:.0} N/m", lin.wheel_rate_n_per_m),
        "",
    );
    row(
        "body natural frequency",
        format!("{:.3} Hz", lin.body_frequency_hz),
        "linearised quarter-car",
    );
    row(
        "wheel-hop frequency",
        format!("{:.2} Hz", lin.wheel_hop_frequency_hz),
        "",
    );
    row(
        "critical damping 2 sqrt(k m_s)",
        format!("{:.0} N s/m", lin.critical_damping_ns_per_m),
        "the paper quotes about 20 000 N s/m",
    );
    row(
        "passive damping, bump @ 0.3 m/s",
        format!("{:.0} N s/m", lin.bump_damping_ns_per_m),
        "",
    );
    row(
        "passive damping, rebound @ 0.3 m/s",
        format!("{:.0} N s/m", lin.rebound_damping_ns_per_m),
        "",
    );
    row(
        "damping ratio ζ (mean)",
        format!("{:.3}", lin.damping_ratio),
        "",
    );
    row(
        "force at full bump / static",
        format!("{:.2}", lin.full_bump_force_ratio),
        "",
    );
    row(
        "gas volume at full bump / V_0",
        format!("{:.3}", lin.bump_volume_fraction),
        "",
    );
    row(
        "relief cracks, 0.8 Hz ±150 mm rig",
        crack.map_or("never".to_string(), |d| format!("{:.3} m", d)),
        "paper: 0.220–0.250 m",
    );
    row(
        "largest stable dt",
        format!("{:.2e} s", lin.max_stable_dt_s),
        "",
    );
    if study.info.model == hydrogas::study::spec::ModelKind::InPlane {
        let (bounce, pitch) =
            hydrogas::model::in_plane::bounce_pitch_frequencies_hz(m).map_err(|e| {
                Error::input(
                    study_path,
                    format!("no static equilibrium of the vehicle: {}", e.0),
                )
            })?;
        row(
            "vehicle bounce frequency",
            format!("{bounce:.3} Hz"),
            "linearised in-plane model",
        );
        row(
            "vehicle pitch frequency",
            format!("{pitch:.3} Hz"),
            "linearised in-plane model",
        );
    }
    say!("curves -> {}", output.display());
    Ok(())
}

/// The curves as three panels: static force against travel (paper Fig. 3), damper pressure
/// drop against flow for each valve opening (Fig. 5) and the rig's force–travel loops (Fig. 6).
fn curves_svg(name: &str, c: &Curves) -> String {
    let col = |n: &str| {
        COLUMNS
            .iter()
            .position(|&k| k == n)
            .expect("a curve column")
    };
    // (curve, case) pairs in order of appearance, each with its (x, y) points.
    let series_of = |curve: &str, x: &str, y: &str| -> Vec<(String, Vec<(f64, f64)>)> {
        let (ix, iy) = (col(x), col(y));
        let mut out: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
        for ((k, case), v) in c.curve.iter().zip(&c.case).zip(&c.values) {
            if *k != curve {
                continue;
            }
            if let (Some(a), Some(b)) = (v[ix], v[iy]) {
                match out.iter_mut().find(|(n, _)| n == case) {
                    Some((_, pts)) => pts.push((a, b)),
                    None => out.push((case.clone(), vec![(a, b)])),
                }
            }
        }
        out
    };
    let spring = series_of("force_deflection", "travel_m", "force_n");
    let flow = series_of("pressure_flow", "flow_m3ps", "dp_pa");
    let rig = series_of("rig", "travel_m", "force_n");
    let specs = [
        ("travel_m", "static spring force", &spring),
        ("flow_m3ps", "pressure drop", &flow),
        ("travel_m", "rig force", &rig),
    ];
    let y_units = [("kN", 1e-3), ("MPa", 1e-6), ("kN", 1e-3)];
    let panels: Vec<Panel> = specs
        .iter()
        .zip(y_units)
        .map(|((x, y, s), (unit, scale))| {
            Panel::new(
                Axis::of(x),
                Axis::titled(y, unit, scale),
                s.iter()
                    .enumerate()
                    .map(|(i, (n, p))| Layer::line(n.as_str(), p.clone(), i))
                    .collect(),
            )
        })
        .collect();
    render(&Figure::new(
        format!("{name}: unit characteristics"),
        panels,
    ))
}

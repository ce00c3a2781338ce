//! `hydrogas plot sweep`: a metric against a varied parameter, one curve per value of a column
//! (the paper's Figs. 8 and 9: rms acceleration and working space against Csky per speed);
//! `hydrogas plot exposure`: seat spectra over exposure boundaries (its Fig. 10).

use super::common::read_results;
use hydrogas::analysis::filter::Expr;
use hydrogas::analysis::summary::cell;
use hydrogas::error::{Error, Result};
use hydrogas::output::target::Outputs;
use hydrogas::plot::figures::{sweep as sweep_figure, Sweep};
use hydrogas::plot::{render, write_svg, Axis, Figure, Layer, Mark, Panel, GREY};
use std::path::{Path, PathBuf};

/// What `hydrogas plot` is asked: which plot.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    kind: PlotKind,
}

#[derive(clap::Subcommand, Debug)]
enum PlotKind {
    /// A metric against a varied parameter, one curve per value of --by (the mean where several
    /// rows share an x), e.g. `--x control.csky_ns_per_m --y accel_rms_mps2 --by speed_kmh`.
    Sweep(SweepArgs),
    /// The seat's 1/3-octave spectra of chosen runs over the exposure boundaries they were
    /// judged against (the paper's Fig. 10); needs results of a study with `[exposure] bands`.
    Exposure(ExposureArgs),
}

/// What `hydrogas plot sweep` is asked.
#[derive(clap::Args, Debug)]
struct SweepArgs {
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
}

/// What `hydrogas plot exposure` is asked.
#[derive(clap::Args, Debug)]
struct ExposureArgs {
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
}

/// `hydrogas plot sweep` or `hydrogas plot exposure`.
pub fn plot(a: &Args) -> Result<()> {
    match &a.kind {
        PlotKind::Sweep(s) => sweep(s),
        PlotKind::Exposure(e) => exposure(e),
    }
}

fn sweep(a: &SweepArgs) -> Result<()> {
    let (datasets, x, y, output) = (&a.datasets, a.x.as_str(), a.y.as_str(), a.output.as_path());
    let (by, filter) = (a.by.as_deref(), a.filter.as_deref());
    let cli = |m: String| Error::Input {
        file: "command line".into(),
        message: m,
    };
    let target = Outputs::new(datasets).file(output, "argument `-o`")?;
    let filter = filter
        .map(Expr::parse)
        .transpose()
        .map_err(|m| cli(format!("argument `--where`: {m}")))?;
    let mut needed = vec![("x", x.to_string()), ("y", y.to_string())];
    needed.extend(by.map(|b| ("by", b.to_string())));
    needed.extend(
        filter
            .iter()
            .flat_map(|f| f.columns())
            .map(|c| ("where", c)),
    );
    let (table, _) = read_results(datasets, &needed, |n| n == "status")?;
    for (arg, c) in [("x", x), ("y", y)] {
        let t = table.column_by_name(c).map(|a| a.data_type().clone());
        if !t.as_ref().is_some_and(|t| t.is_numeric()) {
            return Err(cli(format!(
                "argument `--{arg}`: `{c}` is not a numeric column; expected a parameter or a metric"
            )));
        }
    }
    let table = match &filter {
        None => table,
        Some(f) => f
            .apply(&table)
            .map_err(|m| cli(format!("argument `--where`: {m}")))?,
    };
    let Sweep {
        svg,
        curves,
        points,
    } = sweep_figure(&table, x, y, by)?;
    write_svg(&target, &svg)?;
    say!(
        "plot       {} ({curves} series, {points} points)",
        target.path().display()
    );
    Ok(())
}

/// Most runs one exposure chart draws: more spectra than colours are unreadable.
pub const MAX_EXPOSURE_RUNS: usize = 11;

/// `hydrogas plot exposure`: the seat's 1/3-octave spectra of chosen runs (unweighted, or
/// `Wk`-weighted with `weighted`) over the exposure boundaries the runs were judged against
/// (recorded in the results) or those of `boundaries` (the paper's Fig. 10).
fn exposure(a: &ExposureArgs) -> Result<()> {
    use arrow::array::{Array, AsArray};
    use arrow::datatypes::{Float64Type, UInt64Type};
    use hydrogas::metrics::bands::{band_centre_hz, BANDS};
    use hydrogas::metrics::boundaries::BoundaryTable;
    use hydrogas::output::arrow::{BAND_COLUMNS, BOUNDARIES_KEY};
    let (datasets, runs, filter) = (&a.datasets, &a.runs, a.filter.as_deref());
    let (boundaries, weighted, output) = (a.boundaries.as_deref(), a.weighted, a.output.as_path());
    let cli = |m: String| Error::Input {
        file: "command line".into(),
        message: m,
    };
    let mut inputs = datasets.to_vec();
    inputs.extend(boundaries.map(Path::to_path_buf));
    let target = Outputs::new(&inputs).file(output, "argument `-o`")?;
    let filter = filter
        .map(Expr::parse)
        .transpose()
        .map_err(|m| cli(format!("argument `--where`: {m}")))?;
    if runs.is_empty() && filter.is_none() {
        return Err(cli(
            "expected the runs to draw: `--runs 3,17` (run ids) or `--where EXPR`".into(),
        ));
    }
    let column = BAND_COLUMNS[usize::from(weighted)];
    let needed: Vec<String> = [
        "run_id",
        "design_id",
        "status",
        "speed_kmh",
        "variant",
        column,
    ]
    .map(str::to_string)
    .into();
    let asked: Vec<(&str, String)> = filter
        .iter()
        .flat_map(|f| f.columns())
        .map(|c| ("where", c))
        .collect();
    let (table, _) = read_results(datasets, &asked, |n| needed.iter().any(|c| c == n))?;
    if table.column_by_name(column).is_none() {
        return Err(cli(format!(
            "the results have no `{column}` column: run the study with `[exposure] bands = true`"
        )));
    }
    // The 1985 boundaries are for unweighted bands: a Wk-weighted chart draws none unless
    // asked to with --boundaries.
    let recorded = if weighted {
        None
    } else {
        table.schema().metadata().get(BOUNDARIES_KEY).cloned()
    };
    let table_of = match (boundaries, recorded) {
        (Some(path), _) => Some(
            BoundaryTable::read(path)
                .map_err(|e| cli(format!("argument `--boundaries`: {e}")))?
                .0,
        ),
        (None, Some(json)) => Some(serde_json::from_str::<BoundaryTable>(&json).map_err(|e| {
            cli(format!(
                "the results' metadata `{BOUNDARIES_KEY}`: expected a boundary table: {e}"
            ))
        })?),
        (None, None) => None,
    };
    let table = match &filter {
        None => table,
        Some(f) => f
            .apply(&table)
            .map_err(|m| cli(format!("argument `--where`: {m}")))?,
    };
    let bands = table.column_by_name(column).expect("checked").clone();
    let ids = table
        .column_by_name("run_id")
        .expect("kept")
        .as_primitive::<UInt64Type>()
        .clone();
    let rows: Vec<usize> = if runs.is_empty() {
        (0..table.num_rows()).collect()
    } else {
        let mut rows = Vec::new();
        for (k, &id) in runs.iter().enumerate() {
            if runs[..k].contains(&id) {
                return Err(cli(format!("argument `--runs`: run {id} is given twice")));
            }
            let row = (0..table.num_rows())
                .find(|&i| ids.value(i) == id)
                .ok_or_else(|| {
                    cli(format!(
                        "argument `--runs`: run {id} is not among the results{}",
                        if filter.is_some() {
                            " that --where keeps"
                        } else {
                            ""
                        }
                    ))
                })?;
            rows.push(row);
        }
        rows
    };
    if rows.is_empty() {
        return Err(cli("argument `--where`: no run matches".into()));
    }
    if rows.len() > MAX_EXPOSURE_RUNS {
        return Err(cli(format!(
            "{} runs selected; expected at most {MAX_EXPOSURE_RUNS} spectra on one chart (narrow --where or give --runs)",
            rows.len()
        )));
    }
    let lists = bands.as_fixed_size_list();
    let speed = table.column_by_name("speed_kmh").cloned();
    let variant = table.column_by_name("variant").cloned();
    let design = table.column_by_name("design_id").cloned();
    let mut curves: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    for &i in &rows {
        if lists.is_null(i) {
            return Err(cli(format!(
                "run {} has no spectrum (its status is not ok)",
                ids.value(i)
            )));
        }
        let values = lists.value(i);
        let values = values.as_primitive::<Float64Type>();
        let mut label = format!("run {}", ids.value(i));
        if let Some(d) = &design {
            label.push_str(&format!(", design {}", cell(d, i)));
        }
        if let Some(v) = &variant {
            label.push_str(&format!(", {}", cell(v, i)));
        }
        if let Some(s) = &speed {
            label.push_str(&format!(", {} km/h", cell(s, i)));
        }
        let points = (0..BANDS)
            .map(|k| (band_centre_hz(k), values.value(k)))
            .collect();
        curves.push((label, points));
    }
    let boundary_curves: Vec<(String, Vec<(f64, f64)>)> = table_of
        .iter()
        .flat_map(|t| &t.curves)
        .map(|c| {
            (
                format!("{} h", hydrogas::text::number(c.exposure_h)),
                c.frequency_hz
                    .iter()
                    .copied()
                    .zip(c.a_rms_mps2.iter().copied())
                    .collect(),
            )
        })
        .collect();
    let title = match (table_of.is_some(), weighted) {
        (true, false) => {
            "Seat 1/3-octave spectra over the exposure boundaries (ISO 2631:1985 view)"
        }
        (false, false) => "Seat 1/3-octave spectra",
        (true, true) => "Seat Wk-weighted 1/3-octave spectra over the boundaries given",
        (false, true) => "Seat Wk-weighted 1/3-octave spectra",
    };
    let y_axis = Axis::titled(
        if weighted {
            "Wk-weighted band rms acceleration"
        } else {
            "band rms acceleration"
        },
        "m/s²",
        1.0,
    )
    .log();
    let n_boundaries = boundary_curves.len();
    let mut layers: Vec<Layer> = boundary_curves
        .into_iter()
        .enumerate()
        .map(|(k, (name, points))| Layer {
            name: (k == 0).then(|| "exposure boundaries".to_string()),
            points,
            mark: Mark::Line(1.0),
            colour: GREY,
            dash: Some((6.0, 4.0)),
            end_label: Some(name),
        })
        .collect();
    let n_curves = curves.len();
    layers.extend(
        curves.into_iter().enumerate().map(|(i, (name, points))| {
            Layer::line(name, points, i).with_mark(Mark::DotsJoined(3.0))
        }),
    );
    let svg = render(&Figure::new(
        title,
        vec![Panel::new(
            Axis::titled("1/3-octave band centre frequency", "Hz", 1.0).log(),
            y_axis,
            layers,
        )],
    ));
    write_svg(&target, &svg)?;
    say!(
        "plot       {} ({} spectra, {} boundary curves)",
        target.path().display(),
        n_curves,
        n_boundaries
    );
    Ok(())
}

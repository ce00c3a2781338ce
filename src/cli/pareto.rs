//! `hydrogas pareto`: ranked fronts over chosen objectives, optionally per group and over
//! designs aggregated across terrain realisations.

use super::common::{json_number, print_json, print_table, read_results};
pub use hydrogas::analysis::fronts::Fronts;
use hydrogas::analysis::fronts::{carried, fronts, Query};
use hydrogas::analysis::pareto::Objective;
use hydrogas::analysis::summary::{json_cell, value, Robust};
use hydrogas::error::{Error, Result};
use hydrogas::output::file::ResultFile;
use hydrogas::output::target::Outputs;
use hydrogas::plot::write_svg;
use hydrogas::text::{scientific, terminal_safe};
use std::path::PathBuf;

/// What `hydrogas pareto` is asked.
#[derive(clap::Args, Debug)]
pub struct Args {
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
    robust: Option<Robust>,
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
}

fn cli(message: String) -> Error {
    Error::Input {
        file: "command line".into(),
        message,
    }
}

pub fn pareto(a: &Args) -> Result<()> {
    let query = Query {
        objectives: Objective::from_args(&a.minimize, &a.maximize),
        filter: a.filter.clone(),
        by: a.by.clone(),
        robust: a.robust,
        reference: a.reference.clone(),
    };
    if a.plot.is_some() && query.objectives.len() != 2 {
        return Err(cli(
            "argument `--plot`: a front is drawn for two objectives".into(),
        ));
    }
    let mut outputs = Outputs::new(&a.datasets);
    let target = a
        .output
        .as_deref()
        .map(|o| outputs.file(o, "argument `-o`"))
        .transpose()?;
    let plot = a
        .plot
        .as_deref()
        .map(|p| outputs.file(p, "argument `--plot`"))
        .transpose()?;
    let (table, _) = read_results(&a.datasets, &query.arguments()?, carried)?;
    let fronts = fronts(table, &query)?;
    if let Some(target) = &target {
        let out = fronts.ranked()?;
        let mut file = ResultFile::create(target, &out.schema())?;
        file.write(&out)?;
        file.finish()?;
    }
    if let Some(svg) = &plot {
        write_svg(svg, &hydrogas::plot::figures::front(&fronts)?)?;
    }
    if a.json {
        let mut out = fronts_json(&fronts, a.rows);
        out["output"] = target
            .as_ref()
            .map(|t| t.path().display().to_string())
            .into();
        out["plot"] = plot.as_ref().map(|t| t.path().display().to_string()).into();
        return print_json(&out);
    }
    if super::quiet::on() {
        return Ok(());
    }
    print_fronts(&fronts, a.rows);
    if let Some(svg) = &plot {
        println!("plot       {}", svg.path().display());
    }
    if let Some(target) = &target {
        println!("wrote      {}", target.path().display());
    }
    Ok(())
}

/// The column that names a ranked row: `run_id`, or `design_id` for aggregated designs.
fn id_column(table: &arrow::record_batch::RecordBatch) -> &'static str {
    if table.column_by_name("run_id").is_some() {
        "run_id"
    } else {
        "design_id"
    }
}

/// The members of a group's first front, in the order of the first objective.
fn front_members(f: &Fronts, members: &[usize]) -> Vec<usize> {
    let mut front: Vec<usize> = members
        .iter()
        .copied()
        .filter(|&i| f.analysis.rank[i] == 1)
        .collect();
    front.sort_by(|&x, &y| f.points[x][0].total_cmp(&f.points[y][0]));
    front
}

/// What [`print_fronts`] prints, as JSON: the objectives, and per group its front's size,
/// hypervolume, reference, knee and its first `rows` members with their objectives (in their
/// own units and senses), crowding distance (`"inf"` at a front's ends) and knee.
fn fronts_json(f: &Fronts, rows: usize) -> serde_json::Value {
    use serde_json::json;
    let id = id_column(&f.table);
    let groups: Vec<_> = f
        .analysis
        .groups
        .iter()
        .zip(&f.groups)
        .map(|(g, members)| {
            let front = front_members(f, members);
            let shown: Vec<_> = front
                .iter()
                .take(rows)
                .map(|&i| {
                    json!({
                        "id": json_cell(&f.table, id, i),
                        "objectives": f.objectives.iter().map(|o| json_cell(&f.table, &o.column, i)).collect::<Vec<_>>(),
                        "crowding_distance": json_number(f.analysis.crowding[i]),
                        "knee": f.analysis.knee[i],
                    })
                })
                .collect();
            json!({
                "group": f.by.first().map(|b| json!({ "column": b, "value": json_cell(&f.table, b, g.first_row) })),
                "rows": g.rows,
                "ranked": g.ranked,
                "front": g.front,
                "hypervolume": json_number(g.hypervolume),
                "reference": g.reference.iter().map(|&r| json_number(Some(r))).collect::<Vec<_>>(),
                "knee": g.knee_row.map(|k| json_cell(&f.table, id, k)),
                "members": shown,
                "more_on_the_front": front.len().saturating_sub(rows),
            })
        })
        .collect();
    json!({
        "objectives": f.objectives.iter().map(|o| json!({
            "column": o.column,
            "sense": if o.maximize { "max" } else { "min" },
        })).collect::<Vec<_>>(),
        "id_column": id,
        "ranked": f.table.num_rows(),
        "ranked_are": if id == "run_id" { "rows selected" } else { "aggregated designs" },
        "from_rows": f.all_rows,
        "robust": f.robust.map(|r| r.stat()),
        "groups": groups,
    })
}

fn print_fronts(f: &Fronts, rows: usize) {
    let Fronts {
        table,
        objectives,
        groups,
        analysis: a,
        all_rows,
        ..
    } = f;
    let senses: Vec<String> = objectives
        .iter()
        .map(|o| format!("{} {}", if o.maximize { "max" } else { "min" }, o.column))
        .collect();
    println!(
        "objectives {}  ({} {} from {all_rows} rows)",
        senses.join(", "),
        table.num_rows(),
        if id_column(table) == "run_id" {
            "rows selected"
        } else {
            "aggregated designs"
        }
    );
    let id = id_column(table);
    for (g, members) in a.groups.iter().zip(groups) {
        let label = f
            .group_label(g)
            .map_or(String::new(), |l| format!("{}: ", terminal_safe(&l)));
        println!(
            "{label}front of {} ({} ranked of {} rows); hypervolume {} against reference ({}){}",
            g.front,
            g.ranked,
            g.rows,
            scientific(g.hypervolume.as_slice(), 6),
            scientific(&g.reference, 6),
            g.knee_row.map_or(String::new(), |k| format!(
                "; knee at {id} {}",
                value(table, id, k)
            ))
        );
        let front = front_members(f, members);
        let mut header = vec![id.to_string()];
        header.extend(objectives.iter().map(|o| o.column.clone()));
        header.push("crowding".into());
        header.push("knee".into());
        let mut lines = vec![header];
        for &i in front.iter().take(rows) {
            let mut l = vec![value(table, id, i)];
            l.extend(objectives.iter().map(|o| value(table, &o.column, i)));
            l.push(a.crowding[i].map_or("-".into(), |c| {
                if c.is_infinite() {
                    "inf".into()
                } else {
                    format!("{c:.4}")
                }
            }));
            l.push(if a.knee[i] { "*".into() } else { String::new() });
            lines.push(l);
        }
        print_table(&lines, "  ");
        if front.len() > rows {
            println!("  ... {} more on the front", front.len() - rows);
        }
    }
}

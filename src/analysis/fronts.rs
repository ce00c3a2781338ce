//! Pareto fronts of a result table, as `hydrogas pareto` and the Python package's `pareto`
//! compute them: the rows a condition keeps, optionally each design reduced over its runs by a
//! robust statistic, then ranks (Deb et al. 2002), crowding, hypervolume and knee per group
//! ([`super::pareto::analyse`]).

use super::filter::{not_a_column, Expr};
use super::pareto::{analyse, minimisation_values, Analysis, Objective};
use super::summary::{group_rows, is_factor, is_metric, summarize_as, value, Robust};
use crate::error::{Error, Result};
use arrow::array::{Array, ArrayRef, BooleanArray, Float64Array, UInt32Array};
use arrow::datatypes::{DataType, Field, Schema};
use arrow::record_batch::RecordBatch;
use std::sync::Arc;

/// What to rank: the objectives, the rows kept (`where`), the groups (`by`), a robust
/// statistic per design, and the hypervolume's reference point (the objectives' own units).
#[derive(Clone, Debug, Default)]
pub struct Query {
    pub objectives: Vec<Objective>,
    pub filter: Option<String>,
    pub by: Option<String>,
    pub robust: Option<Robust>,
    pub reference: Option<Vec<f64>>,
}

/// The ranked rows and what they were ranked by.
pub struct Fronts {
    /// The rows ranked: those the condition kept, or (robust) one per design and group.
    pub table: RecordBatch,
    /// The objectives as ranked (`{metric}_{stat}` columns under a robust statistic).
    pub objectives: Vec<Objective>,
    pub by: Vec<String>,
    /// Row indices of each group.
    pub groups: Vec<Vec<usize>>,
    pub analysis: Analysis,
    /// Each row's objectives in minimisation form.
    pub points: Vec<Vec<f64>>,
    /// Rows of the table before the condition.
    pub all_rows: usize,
    /// The statistic each design was reduced by over its runs, if any.
    pub robust: Option<Robust>,
}

fn argument(name: &'static str, message: impl Into<String>) -> Error {
    Error::Argument {
        name,
        message: message.into(),
    }
}

/// Columns that identify a run or a design, carried into a front table.
pub fn carried(name: &str) -> bool {
    ["run_id", "design_id", "terrain_id", "speed_kmh", "status"].contains(&name) || is_factor(name)
}

impl Query {
    /// Checks the objectives (at least two) and the reference point (finite, one value per
    /// objective), and parses the condition.
    fn checked(&self) -> Result<Option<Expr>> {
        if self.objectives.len() < 2 {
            return Err(argument(
                "minimize",
                "expected at least two objectives (columns to minimize or maximize)",
            ));
        }
        if let Some(r) = &self.reference {
            if let Some(x) = r.iter().find(|x| !x.is_finite()) {
                return Err(argument(
                    "reference",
                    format!("expected finite values, got {x}"),
                ));
            }
            if r.len() != self.objectives.len() {
                return Err(argument(
                    "reference",
                    format!(
                        "expected {} values, one per objective, got {}",
                        self.objectives.len(),
                        r.len()
                    ),
                ));
            }
        }
        self.filter
            .as_deref()
            .map(Expr::parse)
            .transpose()
            .map_err(|m| argument("where", m))
    }

    /// The columns the query reads besides the [`carried`] ones, each with the argument that
    /// names it (`minimize`, `maximize`, `by`, `where`).
    pub fn arguments(&self) -> Result<Vec<(&'static str, String)>> {
        let filter = self.checked()?;
        let mut out: Vec<(&'static str, String)> = self
            .objectives
            .iter()
            .map(|o| {
                let name = if o.maximize { "maximize" } else { "minimize" };
                (name, o.column.clone())
            })
            .collect();
        out.extend(self.by.iter().map(|b| ("by", b.clone())));
        out.extend(
            filter
                .iter()
                .flat_map(|f| f.columns())
                .map(|c| ("where", c)),
        );
        Ok(out)
    }

    /// The columns the query reads besides the [`carried`] ones.
    pub fn columns(&self) -> Result<Vec<String>> {
        Ok(self.arguments()?.into_iter().map(|(_, c)| c).collect())
    }
}

/// The fronts of `table` under `q`.
pub fn fronts(table: RecordBatch, q: &Query) -> Result<Fronts> {
    let filter = q.checked()?;
    for (name, c) in q.arguments()? {
        if table.column_by_name(&c).is_none() {
            return Err(argument(name, not_a_column(&table, &c, "the results")));
        }
    }
    let all_rows = table.num_rows();
    let table = match &filter {
        None => table,
        Some(f) => f.apply(&table).map_err(|m| argument("where", m))?,
    };
    let by: Vec<String> = q.by.iter().cloned().collect();
    let (table, objectives) = match q.robust {
        None => (table, q.objectives.clone()),
        Some(robust) => {
            let objectives = robust_objectives(&q.objectives, robust)?;
            (robust_table(&table, &objectives, &by, robust)?, objectives)
        }
    };
    let points = minimisation_values(&table, &objectives).map_err(|m| argument("minimize", m))?;
    let groups = group_rows(&table, &by)?;
    let analysis = analyse(&points, &objectives, &groups, q.reference.as_deref());
    Ok(Fronts {
        table,
        objectives,
        by,
        groups,
        analysis,
        points,
        all_rows,
        robust: q.robust,
    })
}

impl Fronts {
    /// A group's name, `COLUMN = value` of its first `by` column; `None` when ungrouped.
    pub fn group_label(&self, g: &super::pareto::FrontSummary) -> Option<String> {
        self.by
            .first()
            .map(|b| format!("{b} = {}", value(&self.table, b, g.first_row)))
    }

    /// What one ranked row is: a run, or a design reduced over its runs.
    pub fn row_noun(&self) -> String {
        match self.robust {
            None => "runs".into(),
            Some(r) => format!("designs ({} over their runs)", r.stat()),
        }
    }

    /// The ranked rows with `pareto_rank` (0: not ranked, an objective missing),
    /// `crowding_distance` and `knee` appended.
    pub fn ranked(&self) -> Result<RecordBatch> {
        let a = &self.analysis;
        let after: Vec<(Field, ArrayRef)> = vec![
            (
                Field::new("pareto_rank", DataType::UInt32, false),
                Arc::new(UInt32Array::from(a.rank.clone())),
            ),
            (
                Field::new("crowding_distance", DataType::Float64, true),
                Arc::new(Float64Array::from(a.crowding.clone())),
            ),
            (
                Field::new("knee", DataType::Boolean, false),
                Arc::new(BooleanArray::from(a.knee.clone())),
            ),
        ];
        crate::output::arrow::with_columns(&self.table, Vec::new(), after, "the front table")
    }
}

/// The objectives' robust columns: `{column}_{stat}` of the summary.
fn robust_objectives(objectives: &[Objective], robust: Robust) -> Result<Vec<Objective>> {
    objectives
        .iter()
        .map(|o| {
            if !is_metric(&o.column) {
                return Err(argument(
                    "robust",
                    format!(
                        "aggregates metrics over realisations; {}",
                        super::summary::not_a_metric(&o.column)
                    ),
                ));
            }
            Ok(Objective {
                column: format!("{}_{}", o.column, robust.stat()),
                maximize: o.maximize,
            })
        })
        .collect()
}

/// Each design (and `by` value) over its runs: the summary of `summarize`, computed on the
/// objectives in minimisation form so that `worst` and `p95` of a maximised column mean its
/// lowest and its 5th percentile; the result is turned back to the column's sense.
fn robust_table(
    table: &RecordBatch,
    objectives: &[Objective],
    by: &[String],
    robust: Robust,
) -> Result<RecordBatch> {
    let original = |o: &Objective| {
        o.column
            .strip_suffix(&format!("_{}", robust.stat()))
            .unwrap_or(&o.column)
            .to_string()
    };
    let mut cols: Vec<ArrayRef> = table.columns().to_vec();
    let schema = table.schema();
    for o in objectives.iter().filter(|o| o.maximize) {
        let name = original(o);
        let i = schema
            .index_of(&name)
            .map_err(|_| argument("maximize", not_a_column(table, &name, "the results")))?;
        let v = arrow::compute::cast(&cols[i], &DataType::Float64)
            .map_err(|e| Error::Run(e.to_string()))?;
        let v = v
            .as_any()
            .downcast_ref::<Float64Array>()
            .expect("cast to Float64");
        cols[i] = Arc::new(Float64Array::from_iter(v.iter().map(|x| x.map(|x| -x))));
    }
    let fields: Vec<Field> = schema
        .fields()
        .iter()
        .zip(&cols)
        .map(|(f, c)| f.as_ref().clone().with_data_type(c.data_type().clone()))
        .collect();
    let negated = RecordBatch::try_new(Arc::new(Schema::new(fields)), cols)
        .map_err(|e| Error::Run(e.to_string()))?;
    let mut keys = vec!["design_id".to_string()];
    keys.extend(by.iter().cloned());
    if negated.column_by_name("design_id").is_none() {
        return Err(argument(
            "robust",
            "the results have no `design_id` column to aggregate by",
        ));
    }
    // After the negation every objective is a cost, whatever its column's own sense.
    let summary = summarize_as(&negated, &keys, |_| false)?;
    let mut cols: Vec<ArrayRef> = summary.columns().to_vec();
    let schema = summary.schema();
    for o in objectives.iter().filter(|o| o.maximize) {
        for stat in ["mean", "p95", "worst"] {
            let name = format!("{}_{stat}", original(o));
            if let Ok(i) = schema.index_of(&name) {
                let v = cols[i]
                    .as_any()
                    .downcast_ref::<Float64Array>()
                    .expect("statistics are Float64");
                cols[i] = Arc::new(Float64Array::from_iter(v.iter().map(|x| x.map(|x| -x))));
            }
        }
    }
    RecordBatch::try_new(schema, cols).map_err(|e| Error::Run(e.to_string()))
}

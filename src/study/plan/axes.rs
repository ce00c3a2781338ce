//! The axes a study varies: sweep ranges and lists, sampled factors, design points and the
//! variants' columns, each checked to name a parameter a design may vary; and the mixed-radix
//! digits of an index over them.

use super::paths::{get_path, resolve};
use super::runs::{Axis, AxisKind};
use crate::study::limits::over;
use crate::study::points::Points;
use crate::study::sample::{numbers_or_strings, Method, SampleSpec, Sampler};
use crate::study::Study;
use crate::text::hint;
use toml::Value;

/// Values of one sweep entry: a list, or `{ from, to, steps }` evenly spaced (both ends
/// included), at most `max` of them (the ceiling `[limits] limit`), counted before they are made.
pub(super) fn axis_values(
    key: &str,
    v: &Value,
    limit: &str,
    max: u64,
) -> std::result::Result<Vec<Value>, String> {
    let values = match v {
        Value::Array(a) => a.clone(),
        Value::Table(t) => {
            const RANGE: [&str; 3] = ["from", "to", "steps"];
            if let Some(k) = t.keys().find(|k| !RANGE.contains(&k.as_str())) {
                return Err(format!(
                    "key `sweep.\"{key}\".{k}`: expected only `from`, `to` and `steps`{}",
                    hint(k, RANGE)
                ));
            }
            let num = |k: &str| {
                t.get(k)
                    .and_then(|x| x.as_float().or(x.as_integer().map(|i| i as f64)))
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| format!("key `sweep.\"{key}\".{k}`: expected a finite number"))
            };
            let (from, to) = (num("from")?, num("to")?);
            let steps = t
                .get("steps")
                .and_then(|x| x.as_integer())
                .filter(|&n| n >= 1)
                .ok_or_else(|| {
                    format!("key `sweep.\"{key}\".steps`: expected an integer of at least 1")
                })?;
            if steps as u64 > max {
                return Err(over(
                    &format!("key `sweep.\"{key}\".steps`"),
                    "the number of values",
                    steps,
                    limit,
                    max,
                ));
            }
            (0..steps)
                .map(|i| {
                    let f = if steps == 1 {
                        0.0
                    } else {
                        i as f64 / (steps - 1) as f64
                    };
                    Value::Float(from + (to - from) * f)
                })
                .collect()
        }
        _ => {
            return Err(format!(
                "key `sweep.\"{key}\"`: expected a list of values or {{ from, to, steps }}"
            ))
        }
    };
    if values.is_empty() {
        return Err(format!(
            "key `sweep.\"{key}\"`: expected at least one value"
        ));
    }
    if !numbers_or_strings(&values) {
        return Err(format!(
            "key `sweep.\"{key}\"`: expected all numbers or all strings"
        ));
    }
    Ok(values)
}

/// Why `path` cannot be one of the `what` (sampled factors, design points): a terrain or speed
/// key, or a path a sweep or a variant sets already; `None` when it can.
pub(super) fn not_a_factor(
    path: &str,
    what: &str,
    variant_overrides: &[Vec<(String, Value)>],
    fixed: &[Axis],
) -> Option<String> {
    if path.starts_with("terrain.") || path == "speed_kmh" {
        return Some(format!(
            "{what} are design parameters; sweep terrain and speed in [sweep]"
        ));
    }
    (fixed.iter().any(|a| a.name == path)
        || variant_overrides
            .iter()
            .any(|ov| ov.iter().any(|(k, _)| k == path)))
    .then(|| "also set by [sweep] or a [[variant]]; set it in one place".to_string())
}

/// The sampled factors as design axes, each with one value per sample point. A factor must be
/// a design parameter set in no other place; its values are checked against the parameter's type.
pub(super) fn sampled_axes(
    spec: &SampleSpec,
    base: &toml::Table,
    study: &Study,
    variant_overrides: &[Vec<(String, Value)>],
    fixed: &[Axis],
) -> std::result::Result<Vec<Axis>, String> {
    let sampler = Sampler::new(spec, study.info.seed);
    let mut axes = Vec::with_capacity(spec.factors.len());
    for (d, f) in spec.factors.iter().enumerate() {
        let key = format!("key `sample.factors.\"{}\"`", f.path);
        if let Some(why) = not_a_factor(&f.path, "sampled factors", variant_overrides, fixed) {
            return Err(format!("{key}: {why}"));
        }
        let values: Vec<Value> = (0..sampler.count())
            .map(|i| f.distribution.quantile(sampler.unit(i, d)))
            .collect();
        if let Err(m) = resolve(base, &[(&f.path, &values[0])]) {
            return Err(format!("{key}: {m}"));
        }
        axes.push(Axis {
            name: f.path.clone(),
            values,
            origin: format!("{}: {}", spec.method.as_str(), f.distribution.describe()),
            kind: if spec.method == Method::Grid {
                AxisKind::Sweep
            } else if f.distribution.is_log() {
                AxisKind::SampledLog
            } else {
                AxisKind::Sampled
            },
        });
    }
    Ok(axes)
}

/// The columns of given design points as design axes: each a design parameter set in no
/// other place, of one kind (numbers or strings) that its first value shows the parameter takes.
pub(super) fn given_axes(
    points: &Points,
    base: &toml::Table,
    variant_overrides: &[Vec<(String, Value)>],
    fixed: &[Axis],
) -> std::result::Result<Vec<Axis>, String> {
    let mut axes = Vec::with_capacity(points.columns().len());
    for (path, values) in points.columns() {
        let column = format!("{}: column `{path}`", points.source());
        if let Some(why) = not_a_factor(path, "design points", variant_overrides, fixed) {
            return Err(format!("{column}: {why}"));
        }
        if let Err(m) = resolve(base, &[(path, &values[0])]) {
            // An unknown path is the column's fault; a value of the wrong kind, its row's.
            return Err(match get_path(base, path) {
                None => format!("{column}: {m}"),
                Some(_) => format!("{}: row 0, column `{path}`: {m}", points.source()),
            });
        }
        axes.push(Axis {
            name: path.clone(),
            values: values.clone(),
            origin: format!("points: {}", points.source()),
            kind: AxisKind::Points,
        });
    }
    Ok(axes)
}

/// Each path the variants set, as a design axis of one value per variant: the variant's, or
/// the base's where the variant leaves the path as it is. In the order the paths first appear.
pub(super) fn variant_columns(
    base: &toml::Table,
    variant_overrides: &[Vec<(String, Value)>],
) -> Vec<Axis> {
    let mut paths: Vec<&str> = Vec::new();
    for (k, _) in variant_overrides.iter().flatten() {
        if !paths.contains(&k.as_str()) {
            paths.push(k);
        }
    }
    paths
        .into_iter()
        .map(|path| {
            let base_value = get_path(base, path);
            let values = variant_overrides
                .iter()
                .map(|ov| {
                    ov.iter()
                        .find(|(k, _)| k == path)
                        .map(|(_, v)| v)
                        .or(base_value)
                        .cloned()
                        .expect("a variant's path resolved in the base")
                })
                .collect();
            Axis {
                name: path.to_string(),
                values,
                origin: "set by the variants".into(),
                kind: AxisKind::Variant,
            }
        })
        .collect()
}

/// Mixed-radix decomposition of `index` over axes of the given sizes (last axis fastest).
pub(super) fn digits(mut index: usize, sizes: &[usize]) -> Vec<usize> {
    let mut out = vec![0; sizes.len()];
    for (slot, &n) in out.iter_mut().zip(sizes).rev() {
        *slot = index % n;
        index /= n;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::spec::Model;

    #[test]
    fn a_path_that_is_not_a_parameter_suggests_the_parameters_near_it() {
        let Ok(Value::Table(base)) = Value::try_from(Model::default()) else {
            unreachable!("a struct serialises to a table")
        };
        let err = |path: &str| resolve(&base, &[(path, &Value::Float(1.0))]).unwrap_err();
        assert_eq!(
            err("suspension.prechrage_pa"),
            "`suspension.prechrage_pa` is not a parameter (no `prechrage_pa`); did you mean `suspension.precharge_pa`?"
        );
        assert_eq!(
            err("control.precharge_pa"),
            "`control.precharge_pa` is not a parameter (no `precharge_pa`); did you mean `suspension.precharge_pa`?"
        );
        assert_eq!(
            err("csky_ns_per_m"),
            "`csky_ns_per_m` is not a parameter (no `csky_ns_per_m`); did you mean `control.csky_ns_per_m`?"
        );
        assert_eq!(
            err("speed_kph"),
            "`speed_kph` is not a parameter (no `speed_kph`); did you mean `speed_kmh`?"
        );
        assert_eq!(
            err("vehicle.mass"),
            "`vehicle.mass` is not a parameter (no `mass`)"
        );
        let range: toml::Table = "from = 0\nto = 1\nstep = 2".parse().unwrap();
        assert_eq!(
            axis_values("a", &Value::Table(range), "max_designs", 9).unwrap_err(),
            "key `sweep.\"a\".step`: expected only `from`, `to` and `steps`; did you mean `steps`?"
        );
    }
}

//! [`Plan::new`]: a study resolved into its plan — every design and terrain case resolved,
//! validated and linearised by its model, measured profiles read once, sizes checked first.

use super::axes::{axis_values, digits, given_axes, sampled_axes, variant_columns};
use super::paths::{axis_key, flatten, resolve, STUDY_KEYS};
use super::runs::{
    design_bytes, Axis, AxisKind, Boundaries, Design, DesignState, Plan, TerrainCase,
};
use super::size::{check_memory, largest, product, size_runs, size_terrains};
use crate::error::{Error, Result};
use crate::metrics::boundaries::BoundaryTable;
use crate::model::characteristics::Linearised;
use crate::model::hsu::NoEquilibrium;
use crate::model::vehicle::{DetailColumn, VehicleModel};
use crate::model::{with_model, ModelTask};
use crate::study::limits::{self, over, Size};
use crate::study::points::{Points, PointsSource};
use crate::study::sample::Method;
use crate::study::spec::{Model, ModelKind, Samples, Terrain};
use crate::study::Study;
use toml::Value;

/// A design's linearisation at static by its model ([`VehicleModel::linearise`]).
pub(super) struct Linearise<'a>(&'a Model);

impl ModelTask for Linearise<'_> {
    type Output = std::result::Result<Linearised, NoEquilibrium>;
    fn run<M: VehicleModel>(self) -> Self::Output {
        M::linearise(self.0)
    }
}

/// What the plan asks of its model once, given the study's base.
pub(super) struct ModelFacts {
    /// Keys no sweep or variant may vary, with the reason ([`VehicleModel::FIXED_KEYS`]).
    fixed_keys: &'static [(&'static str, &'static str)],
    /// The model's own result columns ([`VehicleModel::detail_columns`]).
    detail: Vec<DetailColumn>,
    /// Bytes of one design as held, before its axis indices ([`design_bytes`]).
    design_bytes: u64,
}

/// The [`ModelFacts`] of the study's base model.
pub(super) struct BaseModel<'a>(&'a Model);

impl ModelTask for BaseModel<'_> {
    type Output = ModelFacts;
    fn run<M: VehicleModel>(self) -> ModelFacts {
        ModelFacts {
            fixed_keys: M::FIXED_KEYS,
            detail: M::detail_columns(self.0),
            design_bytes: design_bytes::<M>(),
        }
    }
}

/// Reads the samples of a measured course (once per file, its path relative to the study file)
/// and checks that they cover the course.
pub(super) fn read_measured(
    terrain: &mut Terrain,
    study_file: &std::path::Path,
    cache: &mut std::collections::HashMap<std::path::PathBuf, Samples>,
) -> Result<()> {
    let Terrain::Measured {
        file,
        start_m,
        length_m,
        samples,
        ..
    } = terrain
    else {
        return Ok(());
    };
    let path = study_file
        .parent()
        .unwrap_or(std::path::Path::new(""))
        .join(&*file);
    let read = match cache.get(&path) {
        Some(s) => s.clone(),
        None => {
            let s = Samples::read(&path)?;
            cache.insert(path.clone(), s.clone());
            s
        }
    };
    let span = read.span_m();
    let needed = *start_m + length_m.unwrap_or(0.0);
    if needed > span || *start_m >= span {
        return Err(Error::input(
            study_file,
            format!(
                "key `terrain.length_m`: the profile {} covers {span} m; the course needs at least {} m (terrain.start_m {start_m} + terrain.length_m {}); give a longer profile or a shorter course",
                path.display(),
                if length_m.is_some() { needed } else { *start_m },
                length_m.map_or("(all)".to_string(), |l| l.to_string()),
            ),
        ));
    }
    *samples = read;
    Ok(())
}

impl Plan {
    pub fn new(study: Study) -> Result<Plan> {
        let file = study.path.clone();
        let bad = |m: String| Error::input(&file, m);
        let base = match Value::try_from(&study.base).map_err(|e| bad(e.to_string()))? {
            Value::Table(t) => t,
            _ => unreachable!("a struct serialises to a table"),
        };
        let mut design_axes = Vec::new();
        let mut terrain_axes = Vec::new();
        let mut speeds_kmh = vec![study.base.simulation.speed_kmh];
        let mut variant_overrides: Vec<Vec<(String, Value)>> = Vec::new();
        if !study.variants.is_empty() {
            let mut names = Vec::new();
            for (i, t) in study.variants.iter().enumerate() {
                let name = t.get("name").and_then(|n| n.as_str()).ok_or_else(|| {
                    bad(format!(
                        "key `variant[{i}].name`: expected the variant's name (a string)"
                    ))
                })?;
                let mut ov = Vec::new();
                let mut leaves = Vec::new();
                for (k, v) in t.iter().filter(|(k, _)| k.as_str() != "name") {
                    flatten(k, v, &mut leaves);
                }
                for (k, v) in &leaves {
                    if k.starts_with("terrain.") || k == "speed_kmh" {
                        return Err(bad(format!(
                            "key `variant[{i}].\"{k}\"`: variants set design parameters; sweep terrain and speed in [sweep]"
                        )));
                    }
                    if let Err(m) = resolve(&base, &[(k, v)]) {
                        return Err(bad(format!("key `variant[{i}].\"{k}\"`: {m}")));
                    }
                    ov.push((k.clone(), v.clone()));
                }
                names.push(Value::String(name.to_string()));
                variant_overrides.push(ov);
            }
            design_axes.push(Axis {
                name: "variant".into(),
                values: names,
                origin: "variant".into(),
                kind: AxisKind::Variant,
            });
        }
        let lim = study.limits.clone();
        for (key, v) in &study.sweep {
            let (limit, max) = if key == "speed_kmh" {
                ("max_runs", lim.max_runs)
            } else if key.starts_with("terrain.") {
                ("max_terrains", lim.max_terrains)
            } else {
                ("max_designs", lim.max_designs)
            };
            let values = axis_values(key, v, limit, max).map_err(bad)?;
            if key == "speed_kmh" {
                speeds_kmh = values
                    .iter()
                    .map(|x| x.as_float().or(x.as_integer().map(|i| i as f64)))
                    .collect::<Option<Vec<f64>>>()
                    .filter(|s| s.iter().all(|&x| x > 0.0 && x.is_finite()))
                    .ok_or_else(|| {
                        bad("key `sweep.speed_kmh`: expected positive speeds in km/h".into())
                    })?;
                continue;
            }
            if key == "simulation.speed_kmh" {
                return Err(bad(
                    "key `sweep.\"simulation.speed_kmh\"`: sweep speeds as `speed_kmh`".into(),
                ));
            }
            if variant_overrides
                .iter()
                .any(|ov| ov.iter().any(|(k, _)| k == key))
            {
                return Err(bad(format!(
                    "key `sweep.\"{key}\"`: also set by a [[variant]]; set it in one place"
                )));
            }
            let axis = Axis {
                name: key.clone(),
                values,
                origin: "sweep".into(),
                kind: AxisKind::Sweep,
            };
            if key.starts_with("terrain.") {
                terrain_axes.push(axis);
            } else {
                design_axes.push(axis);
            }
        }
        let model_kind = study.info.model;
        let facts = with_model(model_kind, BaseModel(&study.base));
        let points = match &study.points {
            None => None,
            Some(PointsSource::Table(p)) if p.rows() as u64 > lim.max_designs => {
                return Err(bad(over(
                    p.source(),
                    "the number of rows (designs)",
                    p.rows(),
                    "max_designs",
                    lim.max_designs,
                )))
            }
            Some(PointsSource::Table(p)) => Some(p.clone()),
            Some(PointsSource::File { named, path, key }) => {
                Some(std::sync::Arc::new(Points::read(path, named, key, &lim)?))
            }
        };
        let point_paths: Vec<&str> = points
            .iter()
            .flat_map(|p| p.columns().iter().map(|(k, _)| k.as_str()))
            .collect();
        for &(fixed, why) in facts.fixed_keys.iter().chain(&STUDY_KEYS) {
            if let Some(p) = points.as_ref().filter(|_| point_paths.contains(&fixed)) {
                return Err(bad(format!("{}: column `{fixed}`: {why}", p.source())));
            }
            if design_axes.iter().any(|a| a.name == fixed)
                || variant_overrides
                    .iter()
                    .any(|ov| ov.iter().any(|(k, _)| k == fixed))
                || study
                    .sample
                    .as_ref()
                    .is_some_and(|s| s.factors.iter().any(|f| f.path == fixed))
            {
                return Err(bad(format!("key `{fixed}`: {why}")));
            }
        }
        let has_variants = !variant_overrides.is_empty();
        // Mixed-radix digits of a design: one per variant/sweep axis, then one shared by
        // every sampled factor or points column (the point's index).
        let mut sizes: Vec<usize> = design_axes.iter().map(|a| a.values.len()).collect();
        // The counts, from the axes' lengths, before any design, sample or case is made.
        let mut design_factors: Vec<(String, u64)> = design_axes
            .iter()
            .map(|a| (axis_key(&a.name), a.values.len() as u64))
            .collect();
        if let Some(spec) = &study.sample {
            let points = spec
                .points()
                .expect("a sample's size is checked when it is parsed");
            design_factors.push((spec.count_key().into(), points as u64));
        }
        if let Some(p) = &points {
            design_factors.push((format!("{} (rows)", p.source()), p.rows() as u64));
        }
        let terrain_factors: Vec<(String, u64)> = terrain_axes
            .iter()
            .map(|a| (axis_key(&a.name), a.values.len() as u64))
            .collect();
        let n_designs =
            product(&design_factors, "designs", "max_designs", lim.max_designs).map_err(&bad)?;
        let n_terrains = product(
            &terrain_factors,
            "terrain cases",
            "max_terrains",
            lim.max_terrains,
        )
        .map_err(&bad)?;
        let run_factors = [
            (format!("{} (designs)", largest(&design_factors)), n_designs),
            (
                format!("{} (terrain cases)", largest(&terrain_factors)),
                n_terrains,
            ),
            (axis_key("speed_kmh"), speeds_kmh.len() as u64),
        ];
        let runs = product(&run_factors, "runs", "max_runs", lim.max_runs).map_err(&bad)?;
        // Each sampled factor or points column is a design axis holding one value per point;
        // each path a variant sets is one holding one value per variant.
        let (point_columns, n_points) = match (&study.sample, &points) {
            (Some(spec), _) => (spec.factors.len(), design_factors.last().map_or(0, |f| f.1)),
            (None, Some(p)) => (p.columns().len(), p.rows() as u64),
            (None, None) => (0, 0),
        };
        let variant_columns = variant_columns(&base, &variant_overrides);
        let n_axes = design_axes.len() + variant_columns.len() + point_columns;
        let mut size = Size {
            designs: n_designs,
            terrains: n_terrains,
            speeds: speeds_kmh.len() as u64,
            runs,
            axis_values: design_axes
                .iter()
                .map(|a| a.values.len() as u64)
                .sum::<u64>()
                + (variant_columns.len() * variant_overrides.len()) as u64
                + point_columns as u64 * n_points,
            row_bytes: limits::row_bytes(
                n_axes,
                terrain_axes.len(),
                &facts.detail,
                study.exposure.bands_on(),
            ) + 8 * match study.info.model {
                // The rows' `static_travel_m_per_station`.
                ModelKind::InPlane => study.base.in_plane.station_positions_m.len() as u64,
                ModelKind::QuarterCar => 0,
            },
            design_bytes: facts.design_bytes,
            ..Size::default()
        };
        check_memory(&size, n_axes as u64, &lim).map_err(&bad)?;
        // Each swept value resolves on its own, once the counts are known to be bounded.
        for axis in design_axes.iter().chain(&terrain_axes) {
            for x in axis.values.iter().filter(|_| axis.kind == AxisKind::Sweep) {
                if let Err(m) = resolve(&base, &[(&axis.name, x)]) {
                    return Err(bad(format!("key `sweep.\"{}\"`: {m}", axis.name)));
                }
            }
        }
        // The digit each design axis reads: its own, the variant's for the variants' columns,
        // and the point's for the sampled or given columns.
        let mut digit_of: Vec<usize> = (0..design_axes.len()).collect();
        let n_variant_columns = variant_columns.len();
        if has_variants {
            digit_of.splice(1..1, std::iter::repeat_n(0, n_variant_columns));
            design_axes.splice(1..1, variant_columns);
        }
        let point_axes = match (&study.sample, &points) {
            (Some(spec), _) => {
                sampled_axes(spec, &base, &study, &variant_overrides, &design_axes).map_err(&bad)?
            }
            (None, Some(p)) => {
                given_axes(p, &base, &variant_overrides, &design_axes).map_err(&bad)?
            }
            (None, None) => Vec::new(),
        };
        if let Some(first) = point_axes.first() {
            sizes.push(first.values.len());
            digit_of.extend(std::iter::repeat_n(sizes.len() - 1, point_axes.len()));
            design_axes.extend(point_axes);
        }
        let is_variant_column = |a: usize| has_variants && (1..=n_variant_columns).contains(&a);
        let n_designs = n_designs as usize;
        let given = study
            .sample
            .as_ref()
            .is_some_and(|s| s.method == Method::Given);
        let mut designs = Vec::with_capacity(n_designs);
        for d in 0..n_designs {
            let digit = digits(d, &sizes);
            let axis_index: Vec<usize> = digit_of.iter().map(|&k| digit[k]).collect();
            let mut ov: Vec<(&str, &Value)> = Vec::new();
            for (a, (axis, &i)) in design_axes.iter().zip(&axis_index).enumerate() {
                if has_variants && a == 0 {
                    ov.extend(variant_overrides[i].iter().map(|(k, v)| (k.as_str(), v)));
                } else if !is_variant_column(a) {
                    ov.push((axis.name.as_str(), &axis.values[i]));
                }
            }
            // A points row's design names its row and column in errors.
            let row = points
                .as_ref()
                .map(|p| (p, *digit.last().expect("a points digit")));
            let model = resolve(&base, &ov).map_err(|m| match row {
                // The column whose value of this row does not resolve on its own.
                Some((p, r)) => match p
                    .columns()
                    .iter()
                    .find(|(k, v)| resolve(&base, &[(k, &v[r])]).is_err())
                {
                    Some((k, _)) => bad(format!("{}: row {r}, column `{k}`: {m}", p.source())),
                    None => bad(format!("{}: row {r}: {m}", p.source())),
                },
                None => bad(m),
            })?;
            let which = match row {
                Some((p, r)) => format!(", {} row {r}", p.source()),
                None if n_designs > 1 => format!(", design {d}"),
                None => String::new(),
            };
            // The rows hold one value per station of the base (fixed-size lists): a design with
            // another number of stations could not be written.
            let stations = study.base.in_plane.station_positions_m.len();
            if model_kind == ModelKind::InPlane
                && model.in_plane.station_positions_m.len() != stations
            {
                return Err(bad(format!(
                    "key `in_plane.station_positions_m`: the result rows hold one value per station of the study's base, {stations}{which}; expected {stations} positions, got {}",
                    model.in_plane.station_positions_m.len()
                )));
            }
            let state = match crate::study::validate_model(&model) {
                // A given value out of its range is the points' error; a design a variant or a
                // sweep puts out of range is `invalid`, as it is without points.
                Err(e) => match row {
                    Some((p, r)) if point_paths.contains(&e.key.as_str()) => {
                        return Err(bad(format!(
                            "{}: row {r}, column `{}`: expected {}, got {}",
                            p.source(),
                            e.key,
                            e.expected,
                            e.got
                        )))
                    }
                    _ => DesignState::Invalid(e.to_string()),
                },
                Ok(()) => match with_model(model_kind, Linearise(&model)) {
                    Err(e) => DesignState::NoEquilibrium(e.0),
                    Ok(lin) if given && model.simulation.dt_s > lin.max_stable_dt_s => {
                        // A program's point (an optimiser's child) is one design, not the
                        // study: it cannot run, as a design outside its range cannot.
                        DesignState::Invalid(format!(
                            "simulation.dt_s = {} is above the stable step of this design, {:.3e} s (2.8/ω of the stiffest mode)",
                            model.simulation.dt_s, lin.max_stable_dt_s
                        ))
                    }
                    Ok(lin) => {
                        if model.simulation.dt_s > lin.max_stable_dt_s {
                            return Err(bad(format!(
                                "key `simulation.dt_s`: expected a step of at most {:.3e} s (2.8/ω of the stiffest mode{which}), got {}",
                                lin.max_stable_dt_s,
                                model.simulation.dt_s
                            )));
                        }
                        let max_band_dt_s = crate::metrics::bands::max_band_dt_s();
                        if study.exposure.bands_on() && model.simulation.dt_s > max_band_dt_s {
                            return Err(bad(format!(
                                "key `simulation.dt_s`: the 1/3-octave bands of [exposure] (to 89.1 Hz) need a step of at most {max_band_dt_s:.3e} s{}, got {}",
                                if which.is_empty() { String::new() } else { format!(" ({})", &which[2..]) },
                                model.simulation.dt_s
                            )));
                        }
                        DesignState::Ready(Box::new(model), Box::new(lin))
                    }
                },
            };
            designs.push(Design { state, axis_index });
        }
        let tsizes: Vec<usize> = terrain_axes.iter().map(|a| a.values.len()).collect();
        let mut terrains = Vec::with_capacity(n_terrains as usize);
        let mut measured = std::collections::HashMap::new();
        for t in 0..n_terrains as usize {
            let axis_index = digits(t, &tsizes);
            let ov: Vec<(&str, &Value)> = terrain_axes
                .iter()
                .zip(&axis_index)
                .map(|(a, &i)| (a.name.as_str(), &a.values[i]))
                .collect();
            let mut terrain = resolve(&base, &ov).map_err(bad)?.terrain;
            terrain
                .validate()
                .map_err(|e| bad(format!("terrain case {t}: {e}")))?;
            read_measured(&mut terrain, &file, &mut measured)?;
            terrains.push(TerrainCase {
                terrain,
                axis_index,
            });
        }
        size_terrains(
            &mut size,
            &terrains,
            study.base.simulation.terrain_spacing_m,
            &lim,
        )
        .map_err(&bad)?;
        size_runs(&mut size, &designs, &terrains, &speeds_kmh, &lim).map_err(&bad)?;
        check_memory(&size, design_axes.len() as u64, &lim).map_err(&bad)?;
        let boundaries = match &study.exposure.boundaries {
            None => None,
            Some(name) => {
                let path = file.parent().unwrap_or(std::path::Path::new("")).join(name);
                // Errors name the study and its key, then the table and what is wrong in it.
                let (table, sha256) = BoundaryTable::read(&path)
                    .map_err(|e| bad(format!("key `exposure.boundaries`: {e}")))?;
                Some(Boundaries {
                    file: name.clone(),
                    table,
                    sha256,
                })
            }
        };
        Ok(Plan {
            points,
            boundaries,
            study,
            design_axes,
            terrain_axes,
            designs,
            terrains,
            speeds_kmh,
            size,
            detail: facts.detail,
        })
    }
}

//! Study files (DESIGN §4): a model, base parameters (each one defaulted), a course, and the
//! axes to vary — `[[variant]]` cases, full-factorial `[sweep]` axes over any dotted path and
//! sampled `[sample]` factors.

pub mod facts;
pub mod limits;
pub mod plan;
pub mod points;
pub mod sample;
pub mod spec;

use crate::error::{Error, Result};
use crate::files::read_regular_file;
use serde::Deserialize;
use spec::{Control, InPlane, Model, Simulation, StudyInfo, Suspension, Terrain, Vehicle};
use std::path::{Path, PathBuf};

/// The study file as written.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct StudyFile {
    study: StudyInfo,
    #[serde(default)]
    simulation: Simulation,
    #[serde(default)]
    vehicle: Vehicle,
    #[serde(default)]
    suspension: Suspension,
    #[serde(default)]
    control: Control,
    #[serde(default)]
    in_plane: InPlane,
    #[serde(default)]
    terrain: Terrain,
    #[serde(default)]
    sweep: toml::Table,
    #[serde(default)]
    variant: Vec<toml::Table>,
    #[serde(default)]
    sample: Option<toml::Table>,
    #[serde(default)]
    points: Option<PointsFile>,
    #[serde(default)]
    limits: limits::Limits,
    #[serde(default)]
    exposure: spec::Exposure,
}

/// `[points]`: the file of design points, relative to the study file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PointsFile {
    file: String,
}

/// A parsed, validated study.
#[derive(Clone, Debug)]
pub struct Study {
    pub path: PathBuf,
    pub text: String,
    pub info: StudyInfo,
    pub base: Model,
    pub sweep: toml::Table,
    pub variants: Vec<toml::Table>,
    /// The `[sample]` block, when the study samples design factors.
    pub sample: Option<sample::SampleSpec>,
    /// The design points given as a table (`[points] file`, `run --points`, a program's).
    pub points: Option<points::PointsSource>,
    /// The `[limits]` ceilings on the study's size.
    pub limits: limits::Limits,
    /// The `[exposure]` options.
    pub exposure: spec::Exposure,
}

/// Most bytes of a study file: a study is a page or two of text, and 16 MiB still holds
/// variant lists of a hundred thousand cases.
pub const MAX_STUDY_BYTES: u64 = 16 << 20;

/// Checks a model's parameters ([`Model::validate`]) and then its linkage's geometry
/// ([`crate::model::hsu::validate_geometry`]); the first violation is returned.
pub fn validate_model(model: &Model) -> std::result::Result<(), spec::RangeError> {
    model.validate()?;
    crate::model::hsu::validate_geometry(&model.suspension)
}

/// A TOML or type error with the dotted key it concerns (serde's path to the value), then
/// toml's message with the line and column: `key \`vehicle.sprung_mass_kg\`: TOML parse error
/// at line 12 …`. The key of an unknown field is the table's path and the field's name.
fn keyed_toml_error(e: serde_path_to_error::Error<toml::de::Error>) -> String {
    let mut key = e.path().to_string();
    let inner = e.into_inner();
    let mut message = inner.to_string();
    if let Some(field) = message
        .split("unknown field `")
        .nth(1)
        .and_then(|rest| rest.split('`').next())
        .map(str::to_string)
    {
        // serde lists the table's fields: "expected one of `a`, `b`" (or "expected `a`").
        let fields: Vec<&str> = message
            .split_once("expected ")
            .map_or("", |(_, list)| list)
            .split('`')
            .skip(1)
            .step_by(2)
            .collect();
        let hint = crate::text::hint(&field, fields);
        if !hint.is_empty() {
            message = format!("{}{hint}", message.trim_end());
        }
        key = if key.ends_with(&field) {
            key
        } else if key == "." || key.is_empty() {
            field.clone()
        } else {
            format!("{key}.{field}")
        };
    }
    if key == "." || key.is_empty() || message.contains("key `") {
        message
    } else {
        format!("key `{key}`: {message}")
    }
}

impl Study {
    /// Reads and parses a study file (a regular file of at most [`MAX_STUDY_BYTES`]); unknown
    /// keys and wrong types are errors with line and column.
    pub fn load(path: &Path) -> Result<Study> {
        let bytes = read_regular_file(path, "the study file", MAX_STUDY_BYTES)?;
        let text = crate::text::utf8(bytes)
            .map_err(|m| Error::input(path, format!("the study file: {m}")))?;
        Study::parse(path, text)
    }

    /// Parses and validates the text of a study; `path` names it in errors.
    pub fn parse(path: &Path, text: String) -> Result<Study> {
        let file: StudyFile = serde_path_to_error::deserialize(toml::Deserializer::new(&text))
            .map_err(|e| Error::input(path, keyed_toml_error(e)))?;
        let mut names = std::collections::HashMap::new();
        for (i, v) in file.variant.iter().enumerate() {
            let Some(name) = v.get("name").and_then(|n| n.as_str()) else {
                continue;
            };
            if let Some(j) = names.insert(name, i) {
                return Err(Error::input(
                    path,
                    format!(
                        "key `variant[{i}].name`: expected a name no other variant has, got {} (the name of variant[{j}])",
                        crate::text::quoted(name)
                    ),
                ));
            }
        }
        let base = Model {
            simulation: file.simulation,
            vehicle: file.vehicle,
            suspension: file.suspension,
            control: file.control,
            in_plane: file.in_plane,
            terrain: file.terrain,
        };
        let range = |e: spec::RangeError| Error::input(path, e.to_string());
        validate_model(&base).map_err(range)?;
        let sample = file
            .sample
            .as_ref()
            .map(sample::parse)
            .transpose()
            .map_err(|m| Error::input(path, m))?;
        if sample.is_some() && file.points.is_some() {
            return Err(Error::input(
                path,
                "keys `sample` and `points`: expected one source of design points, got both",
            ));
        }
        let points = file.points.map(|p| points::PointsSource::File {
            path: path.parent().unwrap_or(Path::new("")).join(&p.file),
            named: p.file,
            key: "key `points.file`".into(),
        });
        file.limits.validate().map_err(|m| Error::input(path, m))?;
        file.exposure
            .validate()
            .map_err(|m| Error::input(path, m))?;
        Ok(Study {
            path: path.to_path_buf(),
            text,
            info: file.study,
            base,
            sweep: file.sweep,
            variants: file.variant,
            sample,
            points,
            limits: file.limits,
            exposure: file.exposure,
        })
    }

    /// The study with its design points from `source` (`hydrogas run --points`, a program's
    /// table); `what` names the source in errors. A study that has `[points]` or `[sample]`
    /// already is refused: one source of design points.
    pub fn with_points(mut self, source: points::PointsSource, what: &str) -> Result<Study> {
        let theirs = if self.points.is_some() {
            Some("[points]")
        } else if self.sample.is_some() {
            Some("[sample]")
        } else {
            None
        };
        if let Some(key) = theirs {
            return Err(Error::input(
                &self.path,
                format!(
                    "{what}: the study gives its design points in {key}; expected one source of design points (drop {key}, or {what})"
                ),
            ));
        }
        self.points = Some(source);
        Ok(self)
    }
}

//! A dataset's identity: what its rows depend on besides their run ids, recorded in every
//! result file's metadata and every manifest, so that files or parts of different studies or
//! conditions are never mixed.

use crate::error::{Error, Result};
use crate::files::sha256_hex;
use crate::output::file::Format;
use crate::study::plan::Plan;
use crate::study::spec::Terrain;
use crate::text::quoted;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The schema metadata key holding a result file's [`Identity`] (JSON).
pub const IDENTITY_KEY: &str = "hydrogas.identity";

/// What the rows of a result file depend on besides their run ids: the study text, the resolved
/// parameters (defaults included), the measured profiles' contents, the number of runs, the
/// precision and the engine class, the tool version, and for a dataset its part size and format.
/// Recorded in every result file's metadata and every manifest; files or parts whose identities
/// differ are never mixed.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Identity {
    pub study: String,
    pub study_sha256: String,
    pub parameters_sha256: String,
    /// Each measured profile (as the study names it) and the SHA-256 of its bytes.
    pub terrain_inputs: BTreeMap<String, String>,
    /// The `[exposure] boundaries` table (as the study names it) and the SHA-256 of its bytes.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub exposure_inputs: BTreeMap<String, String>,
    pub runs: u64,
    /// The SHA-256 of design points the study text does not hold: a points table's values
    /// (`[points]`, `--points`, a program's table) or an optimiser's generation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub design_points_sha256: Option<String>,
    pub precision: String,
    /// `cpu` or `gpu`.
    pub backend: String,
    pub version: String,
    /// Runs per part of a dataset; `None` for a single file.
    pub part_runs: Option<u64>,
    pub format: Format,
}

impl Identity {
    /// The identity of `plan`'s results computed as `precision` on `backend`, stored as
    /// `format` (in parts of `part_runs` runs for a dataset).
    pub fn of(
        plan: &Plan,
        precision: &str,
        backend: &str,
        part_runs: Option<u64>,
        format: Format,
    ) -> Result<Identity> {
        let study = &plan.study;
        let parameters =
            serde_json::to_string(&study.base).map_err(|e| Error::Run(e.to_string()))?;
        // The hashes of the bytes the plan read: what the runs integrate.
        let terrain_inputs: BTreeMap<String, String> = plan
            .terrains
            .iter()
            .filter_map(|case| match &case.terrain {
                Terrain::Measured { file, samples, .. } => {
                    Some((file.clone(), samples.sha256()?.to_string()))
                }
                _ => None,
            })
            .collect();
        Ok(Identity {
            study: study.info.name.clone(),
            study_sha256: sha256_hex(study.text.as_bytes()),
            parameters_sha256: sha256_hex(parameters.as_bytes()),
            terrain_inputs,
            exposure_inputs: plan
                .boundaries
                .iter()
                .map(|b| (b.file.clone(), b.sha256.clone()))
                .collect(),
            runs: plan.runs(),
            design_points_sha256: plan
                .points
                .as_ref()
                .map(|p| p.sha256().to_string())
                .or(study
                    .sample
                    .as_ref()
                    .filter(|s| s.method == crate::study::sample::Method::Given)
                    .map(|s| {
                        let bits: Vec<u8> = s
                            .given
                            .iter()
                            .flatten()
                            .flat_map(|u| u.to_le_bytes())
                            .collect();
                        sha256_hex(&bits)
                    })),
            precision: precision.to_string(),
            backend: backend.to_string(),
            version: env!("CARGO_PKG_VERSION").to_string(),
            part_runs,
            format,
        })
    }

    /// The identity of the rows alone: the same without the part size and the format, which
    /// change how rows are stored but not the rows.
    pub fn rows(&self) -> Identity {
        Identity {
            part_runs: None,
            format: Format::Arrow,
            ..self.clone()
        }
    }

    /// In words, how `other` (`there`) differs from `self` (`here`), one item per field;
    /// empty when they are equal.
    pub fn differences(&self, other: &Identity, here: &str, there: &str) -> Vec<String> {
        let mut out = Vec::new();
        let mut field = |name: &str, a: String, b: String| {
            if a != b {
                out.push(format!("{name}: {a} {here}, {b} {there}"));
            }
        };
        field("study", quoted(&self.study), quoted(&other.study));
        field(
            "study text (SHA-256)",
            short(&self.study_sha256),
            short(&other.study_sha256),
        );
        field(
            "resolved parameters (SHA-256)",
            short(&self.parameters_sha256),
            short(&other.parameters_sha256),
        );
        for (what, a, b) in [
            (
                "measured profile",
                &self.terrain_inputs,
                &other.terrain_inputs,
            ),
            (
                "exposure boundary table",
                &self.exposure_inputs,
                &other.exposure_inputs,
            ),
        ] {
            let files: std::collections::BTreeSet<&String> = a.keys().chain(b.keys()).collect();
            for f in files {
                let show =
                    |m: &BTreeMap<String, String>| m.get(f).map_or("absent".into(), |h| short(h));
                field(&format!("{what} {} (SHA-256)", quoted(f)), show(a), show(b));
            }
        }
        field("runs", self.runs.to_string(), other.runs.to_string());
        let points = |p: &Option<String>| p.clone().unwrap_or_else(|| "the study's".into());
        field(
            "design points (SHA-256)",
            points(&self.design_points_sha256),
            points(&other.design_points_sha256),
        );
        field("precision", self.precision.clone(), other.precision.clone());
        field("engine", self.backend.clone(), other.backend.clone());
        field(
            "hydrogas version",
            self.version.clone(),
            other.version.clone(),
        );
        let parts =
            |p: Option<u64>| p.map_or("a single file".into(), |n| format!("parts of {n} runs"));
        field("part size", parts(self.part_runs), parts(other.part_runs));
        field(
            "format",
            self.format.extension().into(),
            other.format.extension().into(),
        );
        out
    }
}

/// The first 12 hex digits of a digest: enough to tell two apart in a message.
fn short(hash: &str) -> String {
    hash.chars().take(12).collect()
}

/// `schema` with `identity` recorded in its metadata ([`IDENTITY_KEY`]).
pub fn with_identity(
    schema: &arrow::datatypes::Schema,
    identity: &Identity,
) -> Result<std::sync::Arc<arrow::datatypes::Schema>> {
    let mut metadata = schema.metadata().clone();
    metadata.insert(
        IDENTITY_KEY.to_string(),
        serde_json::to_string(identity).map_err(|e| Error::Run(e.to_string()))?,
    );
    Ok(std::sync::Arc::new(schema.clone().with_metadata(metadata)))
}

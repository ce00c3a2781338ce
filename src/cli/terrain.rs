//! `hydrogas terrain`: one terrain case of a study exported as the engines see it.

use arrow::array::{ArrayRef, Float64Array};
use arrow::datatypes::{DataType, Field, Schema};
use arrow::record_batch::RecordBatch;
use hydrogas::error::{Error, Result};
use hydrogas::output::file::ResultFile;
use hydrogas::output::target::Outputs;
use hydrogas::plot::{line_chart, write_svg, Series};
use hydrogas::study::plan::Plan;
use hydrogas::study::Study;
use hydrogas::terrain::detrended_rms_m;
use hydrogas::text::terminal_safe;
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

pub fn terrain(
    study_path: &Path,
    terrain_id: u64,
    output: &Path,
    plot: Option<&Path>,
) -> Result<()> {
    let plan = Plan::new(Study::load(study_path)?)?;
    let mut outputs = Outputs::of_plan(&plan);
    let target = outputs.file(output, "argument `-o`")?;
    let plot = plot
        .map(|p| outputs.file(p, "argument `--plot`"))
        .transpose()?;
    let n = plan.terrains.len() as u64;
    if terrain_id >= n {
        return Err(Error::Input {
            file: "command line".into(),
            message: format!(
                "argument `--terrain`: expected a terrain case from 0 to {} (the study has {n}), got {terrain_id}",
                n - 1
            ),
        });
    }
    let case = &plan.terrains[terrain_id as usize];
    let base = &plan.study.base;
    let spacing_m = base.simulation.terrain_spacing_m;
    let bridge_m = base.in_plane.track_contact_length_m;
    let profile = plan.profile::<f64>(terrain_id);
    let bridged = profile.bridged(bridge_m);
    let x_m: Vec<f64> = (0..profile.z_m.len())
        .map(|i| i as f64 * spacing_m)
        .collect();
    let schema = Arc::new(
        Schema::new(vec![
            Field::new("x_m", DataType::Float64, false),
            Field::new("z_m", DataType::Float64, false),
            Field::new("z_bridged_m", DataType::Float64, false),
        ])
        .with_metadata(HashMap::from([
            ("hydrogas.study".to_string(), plan.study.text.clone()),
            ("hydrogas.terrain_id".to_string(), terrain_id.to_string()),
            (
                "hydrogas.terrain".to_string(),
                serde_json::to_string(&case.terrain).map_err(|e| Error::Run(e.to_string()))?,
            ),
            (
                "hydrogas.seed".to_string(),
                plan.study.info.seed.to_string(),
            ),
            (
                "hydrogas.track_contact_length_m".to_string(),
                bridge_m.to_string(),
            ),
        ])),
    );
    let cols: Vec<ArrayRef> = vec![
        Arc::new(Float64Array::from(x_m.clone())),
        Arc::new(Float64Array::from(profile.z_m.clone())),
        Arc::new(Float64Array::from(bridged.z_m.clone())),
    ];
    let batch = RecordBatch::try_new(schema.clone(), cols)
        .map_err(|e| Error::Run(format!("building the profile table: {e}")))?;
    let mut file = ResultFile::create(&target, &schema)?;
    file.write(&batch)?;
    file.finish()?;

    let factors: Vec<String> = plan
        .terrain_axes
        .iter()
        .zip(&case.axis_index)
        .map(|(a, &i)| format!("{} = {}", a.name, a.values[i]))
        .collect();
    println!(
        "terrain case {terrain_id} of {n}{}",
        if factors.is_empty() {
            String::new()
        } else {
            format!(" ({})", terminal_safe(&factors.join(", ")))
        }
    );
    let (lead_in, lead_out) = case.terrain.leads_m();
    let length = case.terrain.length_m();
    println!(
        "course     {length} m at {spacing_m} m spacing ({} samples): lead-in {lead_in} m, feature {} m, lead-out {lead_out} m",
        profile.z_m.len(),
        length - lead_in - lead_out
    );
    let (a, b) = (
        (lead_in / spacing_m).round() as usize,
        (((length - lead_out) / spacing_m).round() as usize).min(profile.z_m.len()),
    );
    for (label, z) in [("profile", &profile.z_m), ("bridged", &bridged.z_m)] {
        let feature = &z[a.min(b)..b];
        let n = feature.len().max(1) as f64;
        let mean = feature.iter().sum::<f64>() / n;
        let rms = (feature.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
        let (lo, hi) = feature
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            });
        println!(
            "{label:<10} over the feature: rms {rms:.4} m, NRMM detrended rms (60 ft high-pass) {:.4} m, z {lo:.4} to {hi:.4} m{}",
            detrended_rms_m(feature, spacing_m),
            if label == "bridged" {
                format!(" (moving average over {bridge_m} m, as the in-plane stations see it)")
            } else {
                String::new()
            }
        );
    }
    println!("wrote      {}", target.path().display());
    if let Some(svg) = plot {
        let pz: Vec<(f64, f64)> = x_m
            .iter()
            .copied()
            .zip(profile.z_m.iter().copied())
            .collect();
        let pb: Vec<(f64, f64)> = x_m
            .iter()
            .copied()
            .zip(bridged.z_m.iter().copied())
            .collect();
        let text = line_chart(
            &format!("{}: terrain case {terrain_id}", plan.study.info.name),
            "distance x (m)",
            "elevation z (m)",
            &[
                Series {
                    name: "z_m",
                    points: &pz,
                },
                Series {
                    name: "z_bridged_m",
                    points: &pb,
                },
            ],
        )?;
        write_svg(&svg, &text)?;
        println!("plot       {}", svg.path().display());
    }
    Ok(())
}

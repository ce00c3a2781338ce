//! `hydrogas terrain`: one terrain case of a study exported as the engines see it.

use arrow::array::{ArrayRef, Float64Array};
use arrow::datatypes::{DataType, Field, Schema};
use arrow::record_batch::RecordBatch;
use hydrogas::error::{Error, Result};
use hydrogas::output::file::ResultFile;
use hydrogas::output::target::Outputs;
use hydrogas::plot::{render, write_svg, Axis, Figure, Layer, Panel, GREY};
use hydrogas::study::plan::Plan;
use hydrogas::study::spec::Terrain;
use hydrogas::study::Study;
use hydrogas::terrain::detrended_rms_m;
use hydrogas::terrain::psd::welch_psd_m3;
use hydrogas::text::terminal_safe;
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;

/// What `hydrogas terrain` is asked.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The study file (TOML; see `studies/`).
    study: PathBuf,
    /// The terrain case (the output's `terrain_id`).
    #[arg(long)]
    terrain: u64,
    /// The profile: x_m, z_m and z_bridged_m (Arrow IPC, or Parquet for a name ending in
    /// `.parquet`).
    #[arg(short, long)]
    output: PathBuf,
    /// Also draw the profile to this SVG file.
    #[arg(long)]
    plot: Option<PathBuf>,
}

pub fn terrain(a: &Args) -> Result<()> {
    let (study_path, terrain_id, output) = (a.study.as_path(), a.terrain, a.output.as_path());
    let plan = Plan::new(Study::load(study_path)?)?;
    let mut outputs = Outputs::of_plan(&plan);
    let target = outputs.file(output, "argument `-o`")?;
    let plot = a
        .plot
        .as_deref()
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
    say!(
        "terrain case {terrain_id} of {n}{}",
        if factors.is_empty() {
            String::new()
        } else {
            format!(" ({})", terminal_safe(&factors.join(", ")))
        }
    );
    let (lead_in, lead_out) = case.terrain.leads_m();
    let length = case.terrain.length_m();
    say!(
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
        say!(
            "{label:<10} over the feature: rms {rms:.4} m, NRMM detrended rms (60 ft high-pass) {:.4} m, z {lo:.4} to {hi:.4} m{}",
            detrended_rms_m(feature, spacing_m),
            if label == "bridged" {
                format!(" (moving average over {bridge_m} m, as the in-plane stations see it)")
            } else {
                String::new()
            }
        );
    }
    say!("wrote      {}", target.path().display());
    if let Some(svg) = plot {
        let text = terrain_svg(&plan, terrain_id, &x_m, &profile.z_m, &bridged.z_m, (a, b))?;
        write_svg(&svg, &text)?;
        say!("plot       {}", svg.path().display());
    }
    Ok(())
}

/// The spatial frequencies over which ISO 8608 classifies roads (cycles/m).
const ISO_BAND_CYCLES_PER_M: (f64, f64) = (0.011, 2.83);

/// ISO 8608's class boundaries: G_d(n0) = 32·4^k × 10⁻⁶ m³ between classes k and k + 1 (A/B …
/// G/H), each class's band a factor 4 wide about its geometric mean 16·4^k × 10⁻⁶ m³.
const CLASSES: [&str; 8] = ["A", "B", "C", "D", "E", "F", "G", "H"];

/// The profile (and its track-bridged form) over distance, and the feature's PSD (Welch)
/// against the ISO 8608 class boundaries about it.
fn terrain_svg(
    plan: &Plan,
    terrain_id: u64,
    x_m: &[f64],
    z_m: &[f64],
    bridged_m: &[f64],
    (a, b): (usize, usize),
) -> Result<String> {
    use hydrogas::terrain::ISO8608_N0_CYCLES_PER_M as N0;
    let base = &plan.study.base;
    let spacing_m = base.simulation.terrain_spacing_m;
    let bridge_m = base.in_plane.track_contact_length_m;
    let case = &plan.terrains[terrain_id as usize];
    let what = match &case.terrain {
        Terrain::Iso8608 {
            class,
            realisation,
            gd_n0_m3,
            ..
        } => format!(
            "ISO 8608 {}, realisation {realisation}",
            class.as_ref().map_or_else(
                || format!("G_{{d}}(n0) = {:.3e} m³", gd_n0_m3.unwrap_or(f64::NAN)),
                |c| format!("class {c}")
            )
        ),
        t => format!(
            "{} course",
            serde_json::to_value(t)
                .ok()
                .and_then(|v| v["kind"].as_str().map(str::to_string))
                .unwrap_or_default()
        ),
    };
    let pairs =
        |z: &[f64]| -> Vec<(f64, f64)> { x_m.iter().copied().zip(z.iter().copied()).collect() };
    let mut bridged = Layer::line(
        format!("track-bridged over {bridge_m} m"),
        pairs(bridged_m),
        1,
    );
    bridged.dash = Some((8.0, 4.0));
    let profile_panel = Panel::new(
        Axis::of("x_m"),
        Axis::of("z_m"),
        vec![Layer::line("profile", pairs(z_m), 0), bridged],
    );
    let feature = &z_m[a.min(b)..b];
    // Over ISO 8608's band of spatial frequencies (its classes are defined there; outside a
    // generated road's band the estimate is leakage many decades down).
    let psd: Vec<(f64, f64)> = welch_psd_m3(feature, spacing_m)
        .into_iter()
        .filter(|p| p.1 > 0.0 && (ISO_BAND_CYCLES_PER_M.0..=ISO_BAND_CYCLES_PER_M.1).contains(&p.0))
        .collect();
    let mut figure_panels = vec![profile_panel];
    if let (Some(first), Some(last)) = (psd.first(), psd.last()) {
        let (n_lo, n_hi) = (first.0, last.0);
        // The class of the spectrum's level at n0 (its mean G·(n/n0)² over the bins up to
        // 10 n0, waviness 2), and the boundaries one class either side of it.
        let level: Vec<f64> = psd
            .iter()
            .filter(|p| p.0 <= 10.0 * N0)
            .map(|&(n, g)| (g * (n / N0).powi(2)).log10())
            .collect();
        let g_n0 = if level.is_empty() {
            256e-6
        } else {
            10f64.powf(level.iter().sum::<f64>() / level.len() as f64)
        };
        let k = ((g_n0 / 16e-6).log(4.0).round() as i64).clamp(0, 7) as usize;
        let mut layers = vec![Layer::line("feature PSD (Welch, Hann)", psd.clone(), 0)];
        for i in k.saturating_sub(2)..(k + 1).min(7) {
            let g = 32e-6 * 4f64.powi(i as i32);
            let line = |n: f64| (n, g * (n / N0).powi(-2));
            layers.push(Layer {
                name: (i == k.saturating_sub(2)).then(|| "ISO 8608 class boundaries".to_string()),
                points: vec![line(n_lo), line(n_hi)],
                mark: hydrogas::plot::Mark::Line(1.0),
                colour: GREY,
                dash: Some((6.0, 4.0)),
                end_label: Some(format!("{}/{}", CLASSES[i], CLASSES[i + 1])),
            });
        }
        figure_panels.push(Panel::new(
            Axis::titled("spatial frequency n", "cycles/m", 1.0).log(),
            Axis::titled("displacement PSD G_{d}", "m³", 1.0).log(),
            layers,
        ));
    }
    Ok(render(&Figure::new(
        format!(
            "{}: terrain case {terrain_id}, {what}",
            plan.study.info.name
        ),
        figure_panels,
    )))
}

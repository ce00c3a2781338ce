//! The benchmark workload shared by `hydrogas bench` and `cargo bench`: N designs of on-off
//! sky-hook with the ideal valve (Csky spread over 0–30 000 N s/m) on the paper's course (seven
//! 4 m waves of 150 mm, entered at once) at 40 km/h, each run integrated for a fixed number of
//! steps: 2000 steps (1 s) cover five and a half waves; for either vehicle model (the in-plane
//! vehicle with its default seven stations). With `bands`, the runs also carry the seat's
//! 1/3-octave filters (`[exposure] bands`), so the two workloads price the bands.

use crate::error::Result;
use crate::study::plan::Plan;
use crate::study::spec::ModelKind;
use crate::study::Study;
use std::path::Path;

/// A plan of `runs` runs of `steps` RK4 steps each (0.5 ms) of `model`, with or without seat
/// bands.
pub fn bench_plan(model: ModelKind, runs: u64, steps: u32, bands: bool) -> Result<Plan> {
    let text = format!(
        r#"[study]
name = "bench"
model = {model}
seed = 1
[simulation]
dt_s = 0.0005
speed_kmh = 40.0
duration_s = {duration_s}
[control]
law = "skyhook-on-off"
actuator = "ideal"
[terrain]
kind = "sine"
wavelength_m = 4.0
amplitude_m = 0.15
waves = 7
lead_in_m = 0.0
lead_out_m = 20.0
[exposure]
bands = {bands}
[sweep]
"control.csky_ns_per_m" = {{ from = 0, to = 30000, steps = {runs} }}
"#,
        duration_s = steps as f64 * 0.0005,
        model = serde_json::to_string(&model).expect("a model kind is a string")
    );
    Plan::new(Study::parse(Path::new("<bench>"), text)?)
}

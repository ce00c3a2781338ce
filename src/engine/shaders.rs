//! The WGSL sources, composed by concatenation in dependency order (WGSL resolves module-scope
//! names regardless of order, so concatenation is all the linking they need): the shared
//! modules, the model's own (from its folder), two aliases and a wrapper naming the model's parameter and
//! state structs and its advance function, and the one entry point. Each file mirrors one Rust
//! module function by function.

use crate::model::in_plane::InPlane;
use crate::model::quarter_car::QuarterCar;
use crate::model::vehicle::VehicleModel;

/// (file name, source) of the modules every model shares, in the order they are concatenated.
pub const SHARED_SOURCES: [(&str, &str); 7] = [
    ("real.wgsl", include_str!("../../shaders/real.wgsl")),
    ("hsu.wgsl", include_str!("../../shaders/hsu.wgsl")),
    ("control.wgsl", include_str!("../../shaders/control.wgsl")),
    ("terrain.wgsl", include_str!("../../shaders/terrain.wgsl")),
    ("metrics.wgsl", include_str!("../../shaders/metrics.wgsl")),
    ("comfort.wgsl", include_str!("../../shaders/comfort.wgsl")),
    ("bands.wgsl", include_str!("../../shaders/bands.wgsl")),
];

/// The entry point's modules: the run description and the dispatch.
pub const ENTRY_SOURCES: [(&str, &str); 2] = [
    ("runs.wgsl", include_str!("../../shaders/runs.wgsl")),
    ("main.wgsl", include_str!("../../shaders/main.wgsl")),
];

fn module(name: &str, src: &str) -> String {
    format!("// ---- {name}\n{src}\n")
}

/// Model M's compute shader: every module concatenated, each headed by its file name.
pub fn shader<M: VehicleModel>() -> String {
    let aliases = format!(
        "alias ModelParams = {};\nalias ModelRunState = {};\n\
         fn model_advance(p: ModelParams, road: BankRoad, dt_s: f32, run: ptr<function, ModelRunState>, \
         step_end: u32, metrics_from_step: u32, design: u32, bands: ptr<function, BandState>) {{\n    \
         {}(p, road, dt_s, run, step_end, metrics_from_step, design, bands);\n}}\n",
        M::WGSL_PARAMS,
        M::WGSL_STATE,
        M::WGSL_ADVANCE
    );
    SHARED_SOURCES
        .iter()
        .chain(M::WGSL)
        .map(|(name, src)| module(name, src))
        .chain(std::iter::once(module("model", &aliases)))
        .chain(ENTRY_SOURCES.iter().map(|(name, src)| module(name, src)))
        .collect()
}

/// The quarter-car compute shader.
pub fn quarter_car_shader() -> String {
    shader::<QuarterCar>()
}

/// The in-plane compute shader.
pub fn in_plane_shader() -> String {
    shader::<InPlane>()
}

/// Parses and validates a composed shader with naga (no GPU needed): the module, or the error
/// rendered against the source.
pub fn validate(source: &str) -> Result<naga::Module, String> {
    let module = naga::front::wgsl::parse_str(source).map_err(|e| e.emit_to_string(source))?;
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::empty(),
    )
    .validate(&module)
    .map_err(|e| e.emit_to_string(source))?;
    Ok(module)
}

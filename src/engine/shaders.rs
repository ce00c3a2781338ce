//! The WGSL sources, composed by concatenation in dependency order (WGSL resolves module-scope
//! names regardless of order, so concatenation is all the linking they need). Each file mirrors
//! one Rust module function by function.

/// (file name, source) of each shader module, in the order they are concatenated.
pub const QUARTER_CAR_SOURCES: [(&str, &str); 10] = [
    ("real.wgsl", include_str!("../../shaders/real.wgsl")),
    ("hsu.wgsl", include_str!("../../shaders/hsu.wgsl")),
    ("control.wgsl", include_str!("../../shaders/control.wgsl")),
    ("terrain.wgsl", include_str!("../../shaders/terrain.wgsl")),
    ("metrics.wgsl", include_str!("../../shaders/metrics.wgsl")),
    ("comfort.wgsl", include_str!("../../shaders/comfort.wgsl")),
    ("bands.wgsl", include_str!("../../shaders/bands.wgsl")),
    (
        "quarter_car.wgsl",
        include_str!("../../shaders/quarter_car.wgsl"),
    ),
    ("runs.wgsl", include_str!("../../shaders/runs.wgsl")),
    (
        "quarter_car_main.wgsl",
        include_str!("../../shaders/quarter_car_main.wgsl"),
    ),
];

/// The in-plane engine's modules: the quarter-car's (whose unit, controller, metrics and RK4
/// helpers it shares) with its own model and entry point in place of the quarter-car's entry.
pub const IN_PLANE_SOURCES: [(&str, &str); 11] = [
    QUARTER_CAR_SOURCES[0],
    QUARTER_CAR_SOURCES[1],
    QUARTER_CAR_SOURCES[2],
    QUARTER_CAR_SOURCES[3],
    QUARTER_CAR_SOURCES[4],
    QUARTER_CAR_SOURCES[5],
    QUARTER_CAR_SOURCES[6],
    QUARTER_CAR_SOURCES[7],
    QUARTER_CAR_SOURCES[8],
    ("in_plane.wgsl", include_str!("../../shaders/in_plane.wgsl")),
    (
        "in_plane_main.wgsl",
        include_str!("../../shaders/in_plane_main.wgsl"),
    ),
];

fn compose(sources: &[(&str, &str)]) -> String {
    sources
        .iter()
        .map(|(name, src)| format!("// ---- {name}\n{src}\n"))
        .collect()
}

/// The quarter-car compute shader: every module concatenated, each headed by its file name.
pub fn quarter_car_shader() -> String {
    compose(&QUARTER_CAR_SOURCES)
}

/// The in-plane compute shader.
pub fn in_plane_shader() -> String {
    compose(&IN_PLANE_SOURCES)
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

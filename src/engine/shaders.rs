//! The WGSL sources, composed by concatenation in dependency order (WGSL resolves module-scope
//! names regardless of order, so concatenation is all the linking they need): the shared
//! modules, the model's own (from its folder), two aliases and a wrapper naming the model's parameter and
//! state structs and its advance function, and the one entry point. Each file mirrors one Rust
//! module function by function. Loops over the stations are unrolled on the way
//! ([`unroll_station_loops`]), so that every index into a station array is a constant.

use crate::model::in_plane::InPlane;
use crate::model::quarter_car::QuarterCar;
use crate::model::vehicle::VehicleModel;
use crate::study::spec::MAX_STATIONS;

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

/// Model M's compute shader: every module concatenated, each headed by its file name, its
/// station loops written out ([`unroll_station_loops`]).
pub fn shader<M: VehicleModel>() -> String {
    unroll_station_loops(&shader_as_written::<M>())
}

/// Model M's compute shader as its sources read, loops and all (what `tests/shaders.rs`
/// compares with the unrolled one).
pub fn shader_as_written<M: VehicleModel>() -> String {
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

/// The station loops of a WGSL source written out, station by station: a loop
/// `for (var i = 0u; i < MAX_STATIONS; i = i + 1u) { body }` becomes MAX_STATIONS blocks
/// `{ body }` with `i` replaced by `0u`, `1u`, …, and one to `p.stations` becomes the blocks
/// `if (ku < p.stations) { body }` (the same iterations: a design has at most MAX_STATIONS
/// stations); so do loops to a literal bound of at most MAX_STATIONS (the comfort filters'
/// sections, a band's three), while longer ones (the twenty bands) stay loops. Indices into the per-station arrays are then constants, which GPU compilers keep
/// in registers, where an index known only at run time puts the array in per-thread memory
/// (lavapipe's scratch). The loops stay loops in the sources, which read as their Rust twins.
pub fn unroll_station_loops(src: &str) -> String {
    let mut out = String::with_capacity(src.len() * 4);
    let mut rest = src;
    while let Some(at) = rest.find("for (var ") {
        out.push_str(&rest[..at]);
        let tail = &rest[at..];
        match station_loop(tail) {
            Some((ident, count, guarded, body, len)) => {
                let body = unroll_station_loops(body);
                for k in 0..count {
                    let copy = replace_word(&body, ident, &format!("{k}u"));
                    if guarded {
                        out.push_str(&format!("if ({k}u < p.stations) {{{copy}}}\n"));
                    } else {
                        out.push_str(&format!("{{{copy}}}\n"));
                    }
                }
                rest = &tail[len..];
            }
            None => {
                out.push_str("for (var ");
                rest = &tail["for (var ".len()..];
            }
        }
    }
    out.push_str(rest);
    out
}

/// A loop to unroll at the start of `src`: (its variable, its iterations, whether bounded by
/// `p.stations`, its body between the braces, the length of the whole loop), or None for any
/// other loop.
fn station_loop(src: &str) -> Option<(&str, usize, bool, &str, usize)> {
    let head = src.strip_prefix("for (var ")?;
    let ident_len = head.find(|c: char| !(c.is_alphanumeric() || c == '_'))?;
    let ident = &head[..ident_len];
    let after = head[ident_len..].strip_prefix(" = 0u; ")?;
    let after = after.strip_prefix(ident)?.strip_prefix(" < ")?;
    let (bound, after) = after.split_once("; ")?;
    let (count, guarded) = match bound {
        "MAX_STATIONS" => (MAX_STATIONS, false),
        "p.stations" => (MAX_STATIONS, true),
        literal => match literal.strip_suffix('u').map(str::parse::<usize>) {
            Some(Ok(n)) if n <= MAX_STATIONS => (n, false),
            _ => return None,
        },
    };
    let step = format!("{ident} = {ident} + 1u) {{");
    let after = after.strip_prefix(step.as_str())?;
    let body_start = src.len() - after.len();
    let mut depth = 1usize;
    for (i, c) in after.char_indices() {
        match c {
            '{' => depth += 1,
            '}' => {
                depth -= 1;
                if depth == 0 {
                    let body = &after[..i];
                    assert!(
                        !["break", "continue", "return"]
                            .iter()
                            .any(|w| contains_word(body, w)),
                        "a station loop to unroll may not break, continue or return:\n{body}"
                    );
                    return Some((ident, count, guarded, body, body_start + i + 1));
                }
            }
            _ => {}
        }
    }
    None
}

fn is_ident_char(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// Byte ranges of `word` in `src` standing alone (not part of a longer identifier).
fn word_matches<'a>(src: &'a str, word: &'a str) -> impl Iterator<Item = usize> + 'a {
    src.match_indices(word).map(|(i, _)| i).filter(move |&i| {
        let before = src[..i]
            .chars()
            .next_back()
            .is_none_or(|c| !is_ident_char(c));
        let after = src[i + word.len()..]
            .chars()
            .next()
            .is_none_or(|c| !is_ident_char(c));
        before && after
    })
}

fn contains_word(src: &str, word: &str) -> bool {
    word_matches(src, word).next().is_some()
}

/// `src` with every standalone `word` replaced by `with`.
fn replace_word(src: &str, word: &str, with: &str) -> String {
    let mut out = String::with_capacity(src.len());
    let mut last = 0;
    for i in word_matches(src, word) {
        out.push_str(&src[last..i]);
        out.push_str(with);
        last = i + word.len();
    }
    out.push_str(&src[last..]);
    out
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

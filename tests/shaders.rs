//! Shader checks that need no GPU: every composed shader parses and validates with naga, and
//! the structs and constants it shares with Rust have the same layout and values.

use hydrogas::engine::gpu::RunSpec;
use hydrogas::engine::shaders::{quarter_car_shader, validate};
use hydrogas::metrics::bands::{BandFilters, BandState};
use hydrogas::model::control::*;
use hydrogas::model::quarter_car::{QuarterCarParams, RunState};

fn struct_size(module: &naga::Module, name: &str) -> u32 {
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    let (handle, _) = module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("no struct {name} in the shader"));
    layouter[handle].size
}

#[test]
fn quarter_car_shader_validates() {
    if let Err(e) = validate(&quarter_car_shader()) {
        panic!("{e}");
    }
}

#[test]
fn shared_structs_have_the_rust_layout() {
    let m = validate(&quarter_car_shader()).unwrap();
    assert_eq!(
        struct_size(&m, "QuarterCarParams") as usize,
        std::mem::size_of::<QuarterCarParams<f32>>()
    );
    assert_eq!(
        struct_size(&m, "RunState") as usize,
        std::mem::size_of::<RunState<f32>>()
    );
    for (name, size) in [
        ("BandFilters", std::mem::size_of::<BandFilters<f32>>()),
        ("BandState", std::mem::size_of::<BandState<f32>>()),
    ] {
        assert_eq!(struct_size(&m, name) as usize, size, "{name}");
    }
    assert_eq!(
        struct_size(&m, "RunSpec") as usize,
        std::mem::size_of::<RunSpec>()
    );
}

#[test]
fn shared_constants_have_the_rust_values() {
    let m = validate(&quarter_car_shader()).unwrap();
    let value = |name: &str| -> u32 {
        let (_, c) = m
            .constants
            .iter()
            .find(|(_, c)| c.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("{name}"));
        match m.global_expressions[c.init] {
            naga::Expression::Literal(naga::Literal::U32(v)) => v,
            ref e => panic!("{name} = {e:?}"),
        }
    };
    for (name, v) in [
        ("LAW_PASSIVE", LAW_PASSIVE),
        ("LAW_SKYHOOK_ON_OFF", LAW_SKYHOOK_ON_OFF),
        ("LAW_SKYHOOK_CONTINUOUS", LAW_SKYHOOK_CONTINUOUS),
        ("LAW_GROUNDHOOK", LAW_GROUNDHOOK),
        ("LAW_HYBRID", LAW_HYBRID),
        ("LAW_ADD", LAW_ADD),
        ("LAW_SH_ADD", LAW_SH_ADD),
        ("ACTUATOR_IDEAL", ACTUATOR_IDEAL),
        ("ACTUATOR_PID_VALVE", ACTUATOR_PID_VALVE),
        (
            "RELIEF_NEWTON_ITERATIONS",
            hydrogas::model::hsu::RELIEF_NEWTON_ITERATIONS,
        ),
    ] {
        assert_eq!(value(name), v, "{name}");
    }
    // The laws' dead-band, as the f32 the CPU engine rounds it to.
    for (name, v) in [
        ("REST_VELOCITY_MPS", REST_VELOCITY_MPS),
        ("REST_ACCEL_MPS2", REST_ACCEL_MPS2),
    ] {
        let (_, c) = m
            .constants
            .iter()
            .find(|(_, c)| c.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("{name}"));
        match m.global_expressions[c.init] {
            naga::Expression::Literal(naga::Literal::F32(x)) => assert_eq!(x, v as f32, "{name}"),
            ref e => panic!("{name} = {e:?}"),
        }
    }
}

/// SPIR-V words of a validated module with the override `SEAT_BANDS` set to `bands` (the
/// pipeline constants are applied first, as wgpu does when it creates a pipeline).
fn spirv(module: &naga::Module, bands: bool) -> Vec<u32> {
    let info = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::empty(),
    )
    .validate(module)
    .unwrap();
    let mut constants = naga::back::PipelineConstants::default();
    constants.insert("SEAT_BANDS".to_string(), f64::from(u8::from(bands)));
    let (module, info) = naga::back::pipeline_constants::process_overrides(
        module,
        &info,
        Some((naga::ShaderStage::Compute, "main")),
        &constants,
    )
    .unwrap();
    naga::back::spv::write_vec(&module, &info, &naga::back::spv::Options::default(), None).unwrap()
}

#[test]
fn quarter_car_shader_compiles_to_spirv() {
    // The Vulkan path (lavapipe, most Linux GPUs) goes through naga's SPIR-V writer, whose
    // failures otherwise surface only at pipeline creation on a device.
    let module = validate(&quarter_car_shader()).unwrap();
    for bands in [false, true] {
        assert!(spirv(&module, bands).len() > 1000);
    }
}

#[test]
fn in_plane_shader_validates_and_compiles_to_spirv() {
    use hydrogas::engine::shaders::in_plane_shader;
    use hydrogas::model::in_plane::{InPlaneParams, InPlaneRunState};
    let module = validate(&in_plane_shader()).unwrap_or_else(|e| panic!("{e}"));
    for bands in [false, true] {
        assert!(spirv(&module, bands).len() > 1000);
    }
    assert_eq!(
        struct_size(&module, "InPlaneParams") as usize,
        std::mem::size_of::<InPlaneParams<f32>>()
    );
    assert_eq!(
        struct_size(&module, "InPlaneRunState") as usize,
        std::mem::size_of::<InPlaneRunState<f32>>()
    );
    assert_eq!(
        struct_size(&module, "RunSpec") as usize,
        std::mem::size_of::<RunSpec>()
    );
}

mod layout {
    //! Every struct the GPU shares, read through naga and compared member by member (name,
    //! byte offset, type, recursively) with the layout its one Rust declaration gives.

    use hydrogas::engine::gpu::{BankRoad, Chunk, RunSpec};
    use hydrogas::engine::shaders::{in_plane_shader, quarter_car_shader, validate};
    use hydrogas::kahan::KahanSum;
    use hydrogas::layout::{Member, Shared, WgslType};
    use hydrogas::metrics::bands::{BandFilters, BandState};
    use hydrogas::metrics::comfort::{ComfortFilters, ComfortState, OnePole, Svf, SvfState};
    use hydrogas::metrics::Accumulator;
    use hydrogas::model::control::{ControlParams, ControllerState};
    use hydrogas::model::hsu::HsuParams;
    use hydrogas::model::in_plane::{
        InPlaneParams, InPlaneRunState, InPlaneState, SeatAccumulator,
    };
    use hydrogas::model::quarter_car::{QuarterCarParams, QuarterCarState, RunState};
    use std::collections::{BTreeMap, BTreeSet};

    fn entry<T: Shared>() -> (&'static str, Vec<Member>) {
        (T::NAME, T::members())
    }

    /// Every shared struct's Rust layout, by name.
    pub fn rust_layouts() -> BTreeMap<&'static str, Vec<Member>> {
        [
            entry::<HsuParams<f32>>(),
            entry::<ControlParams<f32>>(),
            entry::<ControllerState<f32>>(),
            entry::<QuarterCarParams<f32>>(),
            entry::<QuarterCarState<f32>>(),
            entry::<RunState<f32>>(),
            entry::<InPlaneParams<f32>>(),
            entry::<InPlaneState<f32>>(),
            entry::<InPlaneRunState<f32>>(),
            entry::<SeatAccumulator<f32>>(),
            entry::<Accumulator<f32>>(),
            entry::<KahanSum<f32>>(),
            entry::<Svf<f32>>(),
            entry::<SvfState<f32>>(),
            entry::<OnePole<f32>>(),
            entry::<ComfortFilters<f32>>(),
            entry::<ComfortState<f32>>(),
            entry::<BandFilters<f32>>(),
            entry::<BandState<f32>>(),
            entry::<BankRoad>(),
            entry::<RunSpec>(),
            entry::<Chunk>(),
        ]
        .into_iter()
        .collect()
    }

    /// The structs the shaders bind (parameters, run specs, states, chunk, bands).
    pub const BOUND: [&str; 8] = [
        "QuarterCarParams",
        "RunState",
        "InPlaneParams",
        "InPlaneRunState",
        "RunSpec",
        "Chunk",
        "BandFilters",
        "BandState",
    ];

    fn wgsl_type(m: &naga::Module, ty: naga::Handle<naga::Type>) -> WgslType {
        match &m.types[ty].inner {
            naga::TypeInner::Scalar(s) if *s == naga::Scalar::F32 => WgslType::F32,
            naga::TypeInner::Scalar(s) if *s == naga::Scalar::U32 => WgslType::U32,
            naga::TypeInner::Struct { .. } => WgslType::Struct(
                m.types[ty]
                    .name
                    .clone()
                    .map(|n| &*Box::leak(n.into_boxed_str()))
                    .unwrap_or("?"),
            ),
            naga::TypeInner::Array {
                base,
                size: naga::ArraySize::Constant(n),
                ..
            } => WgslType::Array(Box::new(wgsl_type(m, *base)), n.get() as usize),
            other => panic!("a shared struct holds {other:?}, which Rust has no twin of"),
        }
    }

    /// The WGSL struct `name` as (member name, offset, type) and its size.
    fn wgsl_struct(m: &naga::Module, name: &str) -> Option<(Vec<Member>, usize)> {
        let (_, ty) = m
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(name))?;
        let naga::TypeInner::Struct { members, span } = &ty.inner else {
            return None;
        };
        let members = members
            .iter()
            .map(|s| Member {
                name: Box::leak(s.name.clone().unwrap_or_default().into_boxed_str()),
                offset: s.offset as usize,
                ty: wgsl_type(m, s.ty),
            })
            .collect();
        Some((members, *span as usize))
    }

    fn rust_size(layouts: &BTreeMap<&str, Vec<Member>>, ty: &WgslType) -> usize {
        match ty {
            WgslType::F32 | WgslType::U32 => 4,
            WgslType::Array(t, n) => rust_size(layouts, t) * n,
            WgslType::Struct(name) => {
                let members = &layouts[name];
                members
                    .last()
                    .map_or(0, |l| l.offset + rust_size(layouts, &l.ty))
            }
        }
    }

    /// Compares struct `name` and every struct it holds; the mismatches, and the names visited.
    pub fn compare(
        m: &naga::Module,
        layouts: &BTreeMap<&'static str, Vec<Member>>,
        name: &str,
        visited: &mut BTreeSet<String>,
    ) -> Vec<String> {
        if !visited.insert(name.to_string()) {
            return Vec::new();
        }
        let Some(rust) = layouts.get(name) else {
            return vec![format!("{name}: no Rust declaration")];
        };
        let Some((wgsl, span)) = wgsl_struct(m, name) else {
            return vec![format!("{name}: not in the shader")];
        };
        let mut errors = Vec::new();
        if rust.len() != wgsl.len() {
            errors.push(format!(
                "{name}: {} members in Rust, {} in WGSL",
                rust.len(),
                wgsl.len()
            ));
        }
        for (r, w) in rust.iter().zip(&wgsl) {
            if r != w {
                errors.push(format!("{name}: Rust {r:?} but WGSL {w:?}"));
            }
        }
        let size = rust_size(
            layouts,
            &WgslType::Struct(layouts.get_key_value(name).unwrap().0),
        );
        if size != span {
            errors.push(format!("{name}: {size} B in Rust, {span} B in WGSL"));
        }
        let mut nested = BTreeSet::new();
        for r in rust {
            let mut t = &r.ty;
            while let WgslType::Array(inner, _) = t {
                t = inner;
            }
            if let WgslType::Struct(n) = t {
                nested.insert(*n);
            }
        }
        for n in nested {
            errors.extend(compare(m, layouts, n, visited));
        }
        errors
    }

    fn check_all(source: &str, layouts: &BTreeMap<&'static str, Vec<Member>>) -> Vec<String> {
        let m = validate(source).unwrap_or_else(|e| panic!("{e}"));
        let mut visited = BTreeSet::new();
        BOUND
            .iter()
            .filter(|n| wgsl_struct(&m, n).is_some())
            .flat_map(|n| compare(&m, layouts, n, &mut visited))
            .collect()
    }

    #[test]
    fn every_shared_struct_has_the_rust_layout_member_by_member() {
        let layouts = rust_layouts();
        let mut errors = check_all(&quarter_car_shader(), &layouts);
        errors.extend(check_all(&in_plane_shader(), &layouts));
        assert!(errors.is_empty(), "{errors:#?}");
        // Every declared struct is reached from a bound one, so none goes unchecked.
        let mut visited = BTreeSet::new();
        for source in [quarter_car_shader(), in_plane_shader()] {
            let m = validate(&source).unwrap();
            for n in BOUND.iter().filter(|n| wgsl_struct(&m, n).is_some()) {
                compare(&m, &layouts, n, &mut visited);
            }
        }
        let declared: BTreeSet<String> = layouts.keys().map(|k| k.to_string()).collect();
        assert_eq!(visited, declared);
    }

    /// Swaps the first two lines of `struct name { ... }` in `source` that declare members.
    fn swap_wgsl_members(source: &str, name: &str, a: &str, b: &str) -> String {
        let start = source
            .find(&format!("struct {name} {{"))
            .unwrap_or_else(|| panic!("struct {name}"));
        let end = start + source[start..].find('}').unwrap();
        let body = &source[start..end];
        let (la, lb) = (format!("    {a}:"), format!("    {b}:"));
        let swapped = body
            .replace(&la, "\u{0}A:")
            .replace(&lb, &la)
            .replace("\u{0}A:", &lb);
        assert_ne!(swapped, body, "{a} and {b} in {name}");
        format!("{}{}{}", &source[..start], swapped, &source[end..])
    }

    #[test]
    fn two_swapped_members_in_either_twin_are_caught() {
        let layouts = rust_layouts();
        // In the WGSL twin: two f32 members of the unit's parameters, and two u32 settings of
        // the controller's, swapped in the source text.
        for (name, a, b) in [
            ("HsuParams", "precharge_pa", "polytropic_index"),
            ("ControlParams", "law", "actuator"),
            ("InPlaneParams", "hull_mass_kg", "inv_hull_mass_per_kg"),
            ("BandState", "raw", "weighted"),
        ] {
            for source in [quarter_car_shader(), in_plane_shader()] {
                if !source.contains(&format!("struct {name} {{")) {
                    continue;
                }
                let errors = check_all(&swap_wgsl_members(&source, name, a, b), &layouts);
                assert!(
                    errors.iter().any(|e| e.starts_with(&format!("{name}:"))),
                    "{name}.{a} ↔ {b} in WGSL not caught: {errors:?}"
                );
            }
        }
        // In the Rust twin: the same swap in the declaration's member list.
        for (name, a, b) in [
            ("HsuParams", "precharge_pa", "polytropic_index"),
            ("RunSpec", "steps", "metrics_from_step"),
        ] {
            let mut swapped = layouts.clone();
            let members = swapped.get_mut(name).unwrap();
            let ia = members.iter().position(|m| m.name == a).unwrap();
            let ib = members.iter().position(|m| m.name == b).unwrap();
            let (oa, ob) = (members[ia].offset, members[ib].offset);
            members.swap(ia, ib);
            (members[ia].offset, members[ib].offset) = (oa, ob);
            let errors = check_all(&quarter_car_shader(), &swapped);
            assert!(
                errors.iter().any(|e| e.starts_with(&format!("{name}:"))),
                "{name}.{a} ↔ {b} in Rust not caught: {errors:?}"
            );
        }
    }
}

#[test]
fn station_loops_are_written_out_with_constant_indices() {
    use hydrogas::engine::shaders::{in_plane_shader, unroll_station_loops};
    use hydrogas::model::in_plane::InPlane;
    use hydrogas::study::spec::MAX_STATIONS;
    let src = "fn f(p: P) {\n    for (var i = 0u; i < p.stations; i = i + 1u) {\n        a[i] = b[i] + pi;\n    }\n    for (var j = 0u; j < MAX_STATIONS; j = j + 1u) { c[j] = 0.0; }\n    for (var k = 0u; k < 4u; k = k + 1u) { d[k] = 1.0; }\n}\n";
    let out = unroll_station_loops(src);
    for s in 0..MAX_STATIONS {
        // Each station guarded by the design's count (or not, for MAX_STATIONS), and only the
        // loop variable replaced (`pi` keeps its name).
        assert!(
            out.contains(&format!(
                "if ({s}u < p.stations) {{\n        a[{s}u] = b[{s}u] + pi;\n    }}"
            )),
            "{out}"
        );
        assert!(out.contains(&format!("{{ c[{s}u] = 0.0; }}")), "{out}");
    }
    // Loops to a literal bound up to MAX_STATIONS are written out too; longer ones stay.
    for s in 0..4 {
        assert!(out.contains(&format!("{{ d[{s}u] = 1.0; }}")), "{out}");
    }
    assert!(!out.contains("{ d[4u] = 1.0; }"), "{out}");
    let long = "for (var k = 0u; k < 20u; k = k + 1u) { d[k] = 1.0; }";
    assert_eq!(unroll_station_loops(long), long);
    assert!(
        !out.contains("i < p.stations") && !out.contains("j < MAX_STATIONS"),
        "{out}"
    );
    // The composed in-plane shader has no station loop left, and validates.
    let shader = in_plane_shader();
    assert!(!shader.contains("< p.stations; i = i + 1u)"));
    assert!(!shader.contains("< MAX_STATIONS; i = i + 1u)"));
    let module = validate(&shader).unwrap_or_else(|e| panic!("{e}"));
    // The sizes the drivers compile, as written and unrolled (printed with --nocapture).
    let written = hydrogas::engine::shaders::shader_as_written::<InPlane>();
    let written_module = validate(&written).unwrap_or_else(|e| panic!("{e}"));
    println!(
        "in-plane shader: {} SPIR-V words, {} WGSL bytes (as written: {}, {})",
        spirv(&module, false).len(),
        shader.len(),
        spirv(&written_module, false).len(),
        written.len()
    );
}

#[test]
#[should_panic(expected = "may not break, continue or return")]
fn a_station_loop_that_breaks_is_refused() {
    hydrogas::engine::shaders::unroll_station_loops(
        "for (var i = 0u; i < p.stations; i = i + 1u) { if (x[i] > 0.0) { break; } }",
    );
}

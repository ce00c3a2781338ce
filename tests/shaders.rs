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

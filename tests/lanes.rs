//! The CPU engine's lane groups (every width this processor runs, f32 and f64) compute, run for
//! run, the same bits as one run at a time of their precision — whatever runs share a lane group.

use hydrogas::engine::cpu::{run_range, run_range_scalar, CpuPrecision, Prepared};
use hydrogas::engine::lanes::{run_range_lanes, run_range_lanes_with, LaneScalar, LaneWidth};
use hydrogas::study::plan::Plan;
use hydrogas::study::Study;
use std::path::Path;

fn plan_of(text: &str) -> Plan {
    Plan::new(Study::parse(Path::new("t.toml"), text.to_string()).unwrap()).unwrap()
}

fn bundled(name: &str) -> Plan {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("studies")
        .join(name);
    Plan::new(Study::load(&path).unwrap()).unwrap()
}

fn assert_lanes_equal_scalar(plan: &Plan) {
    assert_lanes_equal_scalar_in::<f32>(plan);
    assert_lanes_equal_scalar_in::<f64>(plan);
}

fn assert_lanes_equal_scalar_in<S: LaneScalar + CpuPrecision>(plan: &Plan) {
    let prepared = Prepared::<S>::new(plan);
    let scalar = run_range_scalar(plan, &prepared, 0..plan.runs());
    let lanes = run_range_lanes(plan, &prepared, 0..plan.runs());
    assert_eq!(scalar, lanes);
    // A sub-range groups the runs differently; the rows must not change.
    let part = run_range_lanes(plan, &prepared, 3..plan.runs() - 2);
    assert_eq!(&scalar[3..plan.runs() as usize - 2], &part[..]);
    // Every width this processor runs (8 portable, 8 AVX2, 16 AVX-512) gives the same bits.
    for width in LaneWidth::available() {
        let lanes = run_range_lanes_with(plan, &prepared, 0..plan.runs(), width);
        assert_eq!(scalar, lanes, "{width:?} {}", S::NAME);
    }
    // The engine's own way through a range of runs is the lanes, for both precisions.
    assert_eq!(
        scalar,
        run_range(plan, &prepared, 0..plan.runs()),
        "{}",
        S::NAME
    );
}

#[test]
fn in_plane_lanes_equal_scalar_on_the_bundled_studies() {
    // The in-plane model rides in the lanes too: stations, bands, failed designs.
    for name in [
        "in_plane_bump.toml",
        "in_plane_sine.toml",
        "precharge_robustness_in_plane.toml",
    ] {
        assert_lanes_equal_scalar(&bundled(name));
    }
}

#[test]
fn in_plane_lanes_equal_scalar_for_every_law_and_failure() {
    // Laws with both actuators, the seat bands, designs with no equilibrium mixed in, and
    // runs of different lengths.
    let plan = plan_of(
        r#"[study]
name = "lanes-in-plane"
model = "in-plane"
[terrain]
kind = "half-sine-bump"
length_m = 1.5
height_m = 0.12
lead_out_m = 4.0
[exposure]
bands = true
[sweep]
"control.law" = ["passive", "skyhook-on-off", "groundhook", "sh-add"]
"control.actuator" = ["ideal", "pid-valve"]
"suspension.precharge_pa" = [0.5e6, 7.0e6]
speed_kmh = [15, 40]
"#,
    );
    assert_lanes_equal_scalar(&plan);
}

#[test]
fn lanes_equal_scalar_on_the_bundled_studies() {
    for name in [
        "paper_csky_sweep.toml",
        "passive_vs_semiactive.toml",
        "iso8608_classes.toml",
        // The seat's 1/3-octave bands ride in the lanes too.
        "exposure_iso8608.toml",
    ] {
        assert_lanes_equal_scalar(&bundled(name));
    }
}

#[test]
fn lanes_equal_scalar_for_every_law_actuator_and_failure() {
    // Every law with both actuators, friction on, a relief valve that opens, failed designs
    // mixed in (invalid and no_equilibrium rows stay in place) and several speeds per group.
    let plan = plan_of(
        r#"[study]
name = "lanes"
[suspension.friction]
seal_force_n = 400.0
[terrain]
kind = "half-sine-bump"
length_m = 1.5
height_m = 0.12
lead_out_m = 5.0
[sweep]
"control.law" = ["passive", "skyhook-on-off", "skyhook-continuous", "groundhook", "hybrid", "add", "sh-add"]
"control.actuator" = ["ideal", "pid-valve"]
"suspension.precharge_pa" = [0.5e6, 7.0e6]
"vehicle.unsprung_mass_kg" = [-1.0, 380.0, 420.0]
speed_kmh = [15, 30, 45]
"#,
    );
    assert_lanes_equal_scalar(&plan);
}

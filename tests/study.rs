//! Study files: parsing, dotted-path sweeps, variants and the run index.

use hydrogas::error::Error;
use hydrogas::study::plan::{DesignState, Plan};
use hydrogas::study::spec::{Law, Terrain};
use hydrogas::study::Study;
use std::path::Path;

fn plan(text: &str) -> Result<Plan, Error> {
    Plan::new(Study::parse(Path::new("t.toml"), text.to_string())?)
}

const HEAD: &str = "[study]\nname = \"t\"\n";

fn model(p: &Plan, d: usize) -> &hydrogas::study::spec::Model {
    match &p.designs[d].state {
        DesignState::Ready(m, _) => m,
        other => panic!("design {d}: {other:?}"),
    }
}

#[test]
fn sweep_is_full_factorial_with_the_last_axis_fastest() {
    let p = plan(&format!(
        "{HEAD}[sweep]\n\"control.csky_ns_per_m\" = {{ from = 0, to = 30000, steps = 4 }}\n\"suspension.precharge_pa\" = [6.5e6, 7.0e6]\nspeed_kmh = [20, 40]\n"
    ))
    .unwrap();
    assert_eq!(p.designs.len(), 8);
    assert_eq!(p.runs(), 16);
    assert_eq!(model(&p, 0).control.csky_ns_per_m, 0.0);
    assert_eq!(model(&p, 1).suspension.precharge_pa, 7.0e6);
    assert_eq!(model(&p, 7).control.csky_ns_per_m, 30000.0);
    assert_eq!(model(&p, 2).control.csky_ns_per_m, 10000.0);
    let ix = p.run_index(13);
    assert_eq!((ix.design_id, ix.terrain_id, ix.speed_index), (6, 0, 1));
}

#[test]
fn terrain_paths_form_the_terrain_axis_and_integers_convert() {
    let p = plan(&format!(
        "{HEAD}[sweep]\n\"terrain.waves\" = {{ from = 1, to = 3, steps = 3 }}\n"
    ))
    .unwrap();
    assert_eq!(p.designs.len(), 1);
    assert_eq!(p.terrains.len(), 3);
    match p.terrains[2].terrain {
        Terrain::Sine { waves, .. } => assert_eq!(waves, 3),
        ref t => panic!("{t:?}"),
    }
}

#[test]
fn variants_set_several_parameters_at_once() {
    let p = plan(&format!(
        "{HEAD}[[variant]]\nname = \"a\"\n\"control.law\" = \"passive\"\n[[variant]]\nname = \"b\"\n\"control.law\" = \"sh-add\"\n\"control.c_max_ns_per_m\" = 40000.0\n[sweep]\n\"vehicle.sprung_mass_kg\" = [4000.0, 4100.0]\n"
    ))
    .unwrap();
    assert_eq!(p.designs.len(), 4);
    assert_eq!(p.design_axes[0].name, "variant");
    assert_eq!(model(&p, 2).control.law, Law::ShAdd);
    assert_eq!(model(&p, 3).control.c_max_ns_per_m, 40000.0);
    assert_eq!(model(&p, 3).vehicle.sprung_mass_kg, 4100.0);
    assert_eq!(model(&p, 0).control.law, Law::Passive);
}

#[test]
fn a_path_set_twice_is_an_error() {
    let e = plan(&format!(
        "{HEAD}[[variant]]\nname = \"a\"\n\"control.law\" = \"passive\"\n[sweep]\n\"control.law\" = [\"add\"]\n"
    ))
    .unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("also set by a [[variant]]"), "{e}");
}

#[test]
fn a_wrong_type_in_a_sweep_is_an_error() {
    let e = plan(&format!(
        "{HEAD}[sweep]\n\"control.csky_ns_per_m\" = [\"high\"]\n"
    ))
    .unwrap_err();
    assert!(e.to_string().contains("control.csky_ns_per_m"), "{e}");
}

#[test]
fn speed_sweep_must_be_positive() {
    let e = plan(&format!("{HEAD}[sweep]\nspeed_kmh = [0, 10]\n")).unwrap_err();
    assert!(e.to_string().contains("sweep.speed_kmh"), "{e}");
}

#[test]
fn run_time_covers_the_course() {
    let p = plan(HEAD).unwrap();
    let m = model(&p, 0);
    // 10 m lead-in + 7 × 4 m + 20 m lead-out at 40 km/h.
    assert!((p.duration_s(m, &p.terrains[0].terrain, 40.0) - 58.0 / (40.0 / 3.6)).abs() < 1e-12);
}

//! DESIGN §3.1's sanity list for the default parameter set, one test each.

use hydrogas::model::characteristics::{linearise, relief_crack_travel_m, Linearised};
use hydrogas::study::spec::Model;

fn lin() -> Linearised {
    linearise(&Model::default()).expect("the default design has a static position")
}

#[test]
fn static_load_sits_at_35_to_50_percent_of_travel() {
    let f = lin().static_travel_fraction;
    assert!(
        (0.35..=0.50).contains(&f),
        "static at {:.1} % of travel",
        100.0 * f
    );
}

#[test]
fn total_travel_is_045_to_055_m() {
    let t = lin().travel_max_m;
    assert!((0.45..=0.55).contains(&t), "travel {t} m");
}

#[test]
fn static_gas_pressure_is_5_to_25_mpa() {
    let p = lin().static_gas_pressure_pa;
    assert!((5e6..=25e6).contains(&p), "static pressure {p} Pa");
}

#[test]
fn gas_volume_at_full_bump_is_at_least_20_percent() {
    let v = lin().bump_volume_fraction;
    assert!(v >= 0.20, "V_bump / V_0 = {v}");
}

#[test]
fn body_natural_frequency_is_09_to_14_hz() {
    let f = lin().body_frequency_hz;
    assert!((0.9..=1.4).contains(&f), "body frequency {f} Hz");
}

#[test]
fn force_at_full_bump_is_at_least_5_times_static() {
    let r = lin().full_bump_force_ratio;
    assert!(r >= 5.0, "full bump / static = {r}");
}

#[test]
fn passive_damping_ratio_at_03_mps_is_02_to_04() {
    let z = lin().damping_ratio;
    assert!((0.2..=0.4).contains(&z), "ζ = {z}");
}

#[test]
fn relief_valve_cracks_in_the_papers_220_to_250_mm_band() {
    // The paper's rig case: 150 mm about a 300 mm mean at 0.8 Hz (its Fig. 6).
    let d =
        relief_crack_travel_m(&Model::default(), 0.3, 0.15, 0.8).expect("the relief valve cracks");
    assert!((0.220..=0.250).contains(&d), "cracks at {d} m");
}

#[test]
fn default_step_is_inside_the_stability_bound() {
    let l = lin();
    assert!(Model::default().simulation.dt_s < l.max_stable_dt_s);
}

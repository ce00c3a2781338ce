//! Courses: shapes, lengths, amplitude conventions and the stored profile's interpolation.

use hydrogas::study::spec::Terrain;
use hydrogas::terrain::terrain_sample;
use std::f64::consts::PI;

#[test]
fn sine_course_has_the_stated_semi_amplitude_and_length() {
    let t = Terrain::Sine {
        wavelength_m: 4.0,
        amplitude_m: 0.15,
        waves: 7,
        lead_in_m: 10.0,
        lead_out_m: 20.0,
    };
    assert_eq!(t.length_m(), 58.0);
    assert!(
        (t.elevation_m(11.0) - 0.15).abs() < 1e-12,
        "crest a quarter wave in"
    );
    assert!(
        (t.elevation_m(13.0) + 0.15).abs() < 1e-12,
        "trough three quarters in"
    );
    assert_eq!(t.elevation_m(5.0), 0.0);
    assert_eq!(t.elevation_m(39.0), 0.0);
}

#[test]
fn obstacle_heights_are_peak_to_trough() {
    let hav = Terrain::Haversine {
        wavelength_m: 2.0,
        height_m: 0.1,
        waves: 1,
        lead_in_m: 1.0,
        lead_out_m: 1.0,
    };
    assert!((hav.elevation_m(2.0) - 0.1).abs() < 1e-12);
    let bump = Terrain::HalfSineBump {
        length_m: 1.0,
        height_m: 0.2,
        lead_in_m: 1.0,
        lead_out_m: 1.0,
    };
    assert!((bump.elevation_m(1.5) - 0.2).abs() < 1e-12);
    let trap = Terrain::Trapezoid {
        ramp_m: 0.5,
        top_m: 1.0,
        height_m: 0.3,
        lead_in_m: 1.0,
        lead_out_m: 1.0,
    };
    assert!((trap.elevation_m(1.25) - 0.15).abs() < 1e-12);
    assert!((trap.elevation_m(2.0) - 0.3).abs() < 1e-12);
    assert!(trap.elevation_m(3.5).abs() < 1e-12);
    assert_eq!(trap.length_m(), 4.0);
    let step = Terrain::Step {
        height_m: 0.1,
        lead_in_m: 1.0,
        lead_out_m: 5.0,
    };
    assert_eq!(step.elevation_m(0.99), 0.0);
    assert_eq!(step.elevation_m(3.0), 0.1);
    let hole = Terrain::Pothole {
        length_m: 0.6,
        depth_m: 0.1,
        lead_in_m: 1.0,
        lead_out_m: 1.0,
    };
    assert_eq!(hole.elevation_m(1.3), -0.1);
    assert_eq!(hole.elevation_m(1.7), 0.0);
}

#[test]
fn stored_profile_interpolates_within_its_second_order_error() {
    // Linear interpolation of a sine: error ≤ A (2π/λ)² h² / 8, slope error ≤ A (2π/λ)² h / 2.
    let (lambda, a, h) = (4.0, 0.15, 0.02);
    let t = Terrain::Sine {
        wavelength_m: lambda,
        amplitude_m: a,
        waves: 3,
        lead_in_m: 0.0,
        lead_out_m: 1.0,
    };
    let p = t.profile::<f64>(h, 0);
    let k = 2.0 * PI / lambda;
    for i in 0..1000 {
        let x = 0.01 + 11.9 * i as f64 / 1000.0;
        let (z, slope) = terrain_sample(&p.z_m, p.cells_per_m, x);
        assert!(
            (z - a * (k * x).sin()).abs() <= a * k * k * h * h / 8.0 * 1.0001,
            "z at {x}"
        );
        assert!(
            (slope - a * k * (k * x).cos()).abs() <= a * k * k * h / 2.0 * 1.0001,
            "slope at {x}"
        );
    }
    // Past the end the road is flat at its last value.
    assert_eq!(
        terrain_sample(&p.z_m, p.cells_per_m, 1e4),
        (*p.z_m.last().unwrap(), 0.0)
    );
}

//! `[suspension]`: the hydro-gas unit's kinematics, gas spring, damper network, stops and
//! friction (DESIGN §3.1), with the defaults of the 57 t reference vehicle.

use super::range::Checker;
use serde::{Deserialize, Serialize};

/// Spring model of the unit: the hydro-gas unit, or a linear spring (a test configuration).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SpringKind {
    Gas,
    Linear,
}

/// Damper model: the conductance network, or a linear dashpot (a test configuration).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DamperKind {
    Hydraulic,
    Linear,
}

/// `[suspension]`: the hydro-gas unit's kinematics and gas spring (DESIGN §3.1).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Suspension {
    pub spring: SpringKind,
    /// Trailing-arm length, pivot to wheel centre, m.
    pub arm_length_m: f64,
    /// Arm angle at full rebound (positive up), rad.
    pub arm_angle_rebound_rad: f64,
    /// Arm angle at full bump, rad.
    pub arm_angle_bump_rad: f64,
    /// Crank radius, m.
    pub crank_radius_m: f64,
    /// Crank angle relative to the arm, φ = θ + β, rad.
    pub crank_phase_rad: f64,
    /// Connecting-rod length, m.
    pub rod_length_m: f64,
    /// Offset of the piston line from the pivot, m.
    pub piston_offset_m: f64,
    /// Piston area, m².
    pub piston_area_m2: f64,
    /// Gas precharge at full rebound, Pa (absolute).
    pub precharge_pa: f64,
    /// Gas volume at full rebound, m³.
    pub gas_volume_m3: f64,
    /// Polytropic index n of p V^n = const.
    pub polytropic_index: f64,
    /// Ambient pressure acting on the other side of the piston, Pa.
    pub ambient_pressure_pa: f64,
    /// Spring rate of the linear test spring (free at full rebound), N/m.
    pub linear_stiffness_n_per_m: f64,
    pub damper: Damper,
    pub stops: Stops,
    pub friction: Friction,
}

impl Default for Suspension {
    fn default() -> Self {
        Suspension {
            spring: SpringKind::Gas,
            // Geometry of a heavy-tank trailing-arm unit: 0.56 m arm swinging from −43° to +11.5°
            // gives 0.49 m of wheel travel (DESIGN §3.1 asks 0.45–0.55 m); a 0.18 m crank at
            // 0.9 rad ahead of the arm on a 0.45 m rod gives a progressive motion ratio of
            // 0.10 at rebound to 0.35 at bump and a 0.125 m piston stroke.
            arm_length_m: 0.56,
            arm_angle_rebound_rad: -0.75,
            arm_angle_bump_rad: 0.20,
            crank_radius_m: 0.18,
            crank_phase_rad: 0.9,
            rod_length_m: 0.45,
            piston_offset_m: 0.0,
            // 140 mm bore: the static pressure lands at 10.4 MPa, inside the 5–25 MPa of
            // production hydro-gas units.
            piston_area_m2: std::f64::consts::PI * 0.07 * 0.07,
            // Gas volume sized so full bump leaves 22 % of V_0; precharge so the static wheel
            // load of 4100 g sits at 43 % of the travel (0.214 m).
            precharge_pa: 7.0e6,
            gas_volume_m3: 2.47e-3,
            // Near-adiabatic compression of nitrogen at ride frequencies.
            polytropic_index: 1.4,
            ambient_pressure_pa: 101_325.0,
            linear_stiffness_n_per_m: 160_000.0,
            damper: Damper::default(),
            stops: Stops::default(),
            friction: Friction::default(),
        }
    }
}

/// `[suspension.damper]`: the conductance network between actuator cylinder and accumulator.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Damper {
    pub model: DamperKind,
    /// Coefficient of the linear test dashpot (wheel travel), N s/m.
    pub linear_ns_per_m: f64,
    /// Discharge coefficient C_d of every orifice.
    pub discharge_coefficient: f64,
    /// Oil density ρ, kg/m³.
    pub fluid_density_kg_per_m3: f64,
    /// Fixed bleed orifice (always open), m².
    pub bleed_area_m2: f64,
    /// Bump passage (check valve open for Q > 0), m².
    pub bump_area_m2: f64,
    /// Rebound passage (check valve open for Q < 0), m².
    pub rebound_area_m2: f64,
    /// Variable orifice area at u = 0, m².
    pub valve_area_min_m2: f64,
    /// Variable orifice area at u = 1, m².
    pub valve_area_max_m2: f64,
    /// Port in series with the parallel passages, m².
    pub port_area_m2: f64,
    /// Relief valve cracking pressure drop, Pa.
    pub relief_crack_pa: f64,
    /// Pressure drop at which the relief valve is fully open, Pa.
    pub relief_full_pa: f64,
    /// Relief valve area when fully open, m².
    pub relief_area_m2: f64,
}

impl Default for Damper {
    fn default() -> Self {
        Damper {
            model: DamperKind::Hydraulic,
            linear_ns_per_m: 15_000.0,
            // Sharp-edged orifices in mineral hydraulic oil.
            discharge_coefficient: 0.7,
            fluid_density_kg_per_m3: 870.0,
            bleed_area_m2: 2.0e-6,
            bump_area_m2: 18.0e-6,
            rebound_area_m2: 6.0e-6,
            valve_area_min_m2: 1.0e-6,
            valve_area_max_m2: 40.0e-6,
            port_area_m2: 200.0e-6,
            relief_crack_pa: 4.25e6,
            relief_full_pa: 7.0e6,
            relief_area_m2: 40.0e-6,
        }
    }
}

/// `[suspension.stops]`: progressive bump and rebound stops beyond [0, δ_max].
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Stops {
    pub bump_stiffness_n_per_m: f64,
    pub bump_cubic_n_per_m3: f64,
    pub rebound_stiffness_n_per_m: f64,
    pub rebound_cubic_n_per_m3: f64,
    /// Contact damping while a stop is engaged, N s/m.
    pub damping_ns_per_m: f64,
}

impl Default for Stops {
    fn default() -> Self {
        Stops {
            // Elastomer bump stop: 2 MN/m growing to ~6 MN/m at 25 mm of penetration.
            bump_stiffness_n_per_m: 2.0e6,
            bump_cubic_n_per_m3: 2.0e9,
            rebound_stiffness_n_per_m: 2.0e6,
            rebound_cubic_n_per_m3: 2.0e9,
            damping_ns_per_m: 5000.0,
        }
    }
}

/// `[suspension.friction]`: seal friction F_c tanh(δ̇ / v_ε).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Friction {
    pub seal_force_n: f64,
    pub velocity_scale_mps: f64,
}

impl Default for Friction {
    fn default() -> Self {
        Friction {
            seal_force_n: 0.0,
            velocity_scale_mps: 0.01,
        }
    }
}

impl Suspension {
    /// Checks the unit's geometry, gas spring, damper, stops and friction against their physical ranges (in the order [`Model::validate`](super::Model::validate) reports
    /// them).
    pub(super) fn check(&self, c: &mut Checker) {
        let u = self;
        c.positive("suspension.arm_length_m", u.arm_length_m, "length in m");
        c.check(
            "suspension.arm_angle_rebound_rad",
            u.arm_angle_rebound_rad,
            u.arm_angle_rebound_rad > -1.5 && u.arm_angle_rebound_rad < u.arm_angle_bump_rad,
            "an angle in (−1.5, arm_angle_bump_rad) rad",
        );
        c.check(
            "suspension.arm_angle_bump_rad",
            u.arm_angle_bump_rad,
            u.arm_angle_bump_rad < 1.5,
            "an angle below 1.5 rad",
        );
        c.positive("suspension.crank_radius_m", u.crank_radius_m, "length in m");
        c.check(
            "suspension.rod_length_m",
            u.rod_length_m,
            u.rod_length_m > u.crank_radius_m + u.piston_offset_m.abs(),
            "a length above crank_radius_m + |piston_offset_m| (the rod must reach)",
        );
        c.check(
            "suspension.crank_phase_rad",
            u.crank_phase_rad,
            true,
            "an angle in rad",
        );
        c.check(
            "suspension.piston_offset_m",
            u.piston_offset_m,
            true,
            "a length in m",
        );
        c.positive("suspension.piston_area_m2", u.piston_area_m2, "area in m²");
        c.check(
            "suspension.precharge_pa",
            u.precharge_pa,
            u.precharge_pa > u.ambient_pressure_pa,
            "an absolute pressure above ambient_pressure_pa",
        );
        c.positive("suspension.gas_volume_m3", u.gas_volume_m3, "volume in m³");
        c.check(
            "suspension.polytropic_index",
            u.polytropic_index,
            (1.0..=1.67).contains(&u.polytropic_index),
            "an index in [1, 1.67] (isothermal to monatomic adiabatic)",
        );
        c.non_negative(
            "suspension.ambient_pressure_pa",
            u.ambient_pressure_pa,
            "pressure in Pa",
        );
        c.positive(
            "suspension.linear_stiffness_n_per_m",
            u.linear_stiffness_n_per_m,
            "stiffness in N/m",
        );
        let d = &u.damper;
        c.non_negative(
            "suspension.damper.linear_ns_per_m",
            d.linear_ns_per_m,
            "damping in N s/m",
        );
        c.check(
            "suspension.damper.discharge_coefficient",
            d.discharge_coefficient,
            d.discharge_coefficient > 0.0 && d.discharge_coefficient <= 1.0,
            "a coefficient in (0, 1]",
        );
        c.positive(
            "suspension.damper.fluid_density_kg_per_m3",
            d.fluid_density_kg_per_m3,
            "density in kg/m³",
        );
        c.non_negative(
            "suspension.damper.bleed_area_m2",
            d.bleed_area_m2,
            "area in m²",
        );
        c.non_negative(
            "suspension.damper.bump_area_m2",
            d.bump_area_m2,
            "area in m²",
        );
        c.non_negative(
            "suspension.damper.rebound_area_m2",
            d.rebound_area_m2,
            "area in m²",
        );
        c.non_negative(
            "suspension.damper.valve_area_min_m2",
            d.valve_area_min_m2,
            "area in m²",
        );
        c.check(
            "suspension.damper.valve_area_max_m2",
            d.valve_area_max_m2,
            d.valve_area_max_m2 > d.valve_area_min_m2,
            "an area above valve_area_min_m2",
        );
        c.check(
            "suspension.damper.bleed_area_m2",
            d.bleed_area_m2,
            d.bleed_area_m2 + d.valve_area_min_m2 > 0.0,
            "bleed_area_m2 + valve_area_min_m2 > 0 (the damper must pass some flow)",
        );
        c.positive(
            "suspension.damper.port_area_m2",
            d.port_area_m2,
            "area in m²",
        );
        c.positive(
            "suspension.damper.relief_crack_pa",
            d.relief_crack_pa,
            "pressure in Pa",
        );
        c.check(
            "suspension.damper.relief_full_pa",
            d.relief_full_pa,
            d.relief_full_pa > d.relief_crack_pa,
            "a pressure above relief_crack_pa",
        );
        c.non_negative(
            "suspension.damper.relief_area_m2",
            d.relief_area_m2,
            "area in m²",
        );
        let st = &u.stops;
        c.positive(
            "suspension.stops.bump_stiffness_n_per_m",
            st.bump_stiffness_n_per_m,
            "stiffness in N/m",
        );
        c.non_negative(
            "suspension.stops.bump_cubic_n_per_m3",
            st.bump_cubic_n_per_m3,
            "coefficient in N/m³",
        );
        c.positive(
            "suspension.stops.rebound_stiffness_n_per_m",
            st.rebound_stiffness_n_per_m,
            "stiffness in N/m",
        );
        c.non_negative(
            "suspension.stops.rebound_cubic_n_per_m3",
            st.rebound_cubic_n_per_m3,
            "coefficient in N/m³",
        );
        c.non_negative(
            "suspension.stops.damping_ns_per_m",
            st.damping_ns_per_m,
            "damping in N s/m",
        );
        c.non_negative(
            "suspension.friction.seal_force_n",
            u.friction.seal_force_n,
            "force in N",
        );
        c.positive(
            "suspension.friction.velocity_scale_mps",
            u.friction.velocity_scale_mps,
            "velocity in m/s",
        );
    }
}

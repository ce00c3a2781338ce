//! The in-plane tracked vehicle (DESIGN §3.4): hull bounce z and pitch θ (positive nose up) on N
//! road-wheel stations, each lumping the left and right units. Station i sits a_i forward of the
//! CG; the hull above it moves by z + a_i θ (small angles):
//!
//! M z̈ = Σ F_u,i − M g,  I θ̈ = Σ a_i F_u,i,  m_u,i z̈_u,i = F_c,i − F_u,i − m_u,i g,
//!
//! with F_u,i twice the unit force and m_u,i, k_t,i, c_t,i twice a wheel's. Station i meets the
//! terrain at x(t) − (a_1 − a_i). Wheel motion is vertical (the arm's arc is neglected) and
//! track tension is neglected. The driver's seat at a_d sees z̈ + a_d θ̈.
//!
//! Parameters and the static solve are in `params.rs`, the derivative in `dynamics.rs`, the RK4
//! step in `rk4.rs`, the run state and its loop over steps in `advance.rs`, the seat and pitch
//! sums in `seat.rs`, the finished run's metrics in `finish.rs` and the linearised modes in
//! `modes.rs`; this file runs them, for the engines (`impl VehicleModel`) and for traces.

mod advance;
mod dynamics;
mod finish;
mod modes;
mod params;
mod rk4;
mod seat;

pub use advance::InPlaneRunState;
pub use dynamics::{station_roads_at_step, InPlaneState};
pub use modes::bounce_pitch_frequencies_hz;
pub use params::{in_plane_static, InPlaneParams};
pub use rk4::in_plane_rk4_step;
pub use seat::{SeatAccumulator, PITCH_METRICS};

use crate::metrics::bands::{NoBands, SeatSpectrum};
use crate::model::characteristics::{linearise, Linearised};
use crate::model::hsu::NoEquilibrium;
use crate::model::road::{Road, RoadInput};
use crate::model::vehicle::{DetailColumn, DetailKind, Finished, RunEnd, VehicleModel};
use crate::real::{Real, Scalar};
use crate::study::spec::{Model, G_MPS2};
use advance::{in_plane_advance, in_plane_initial_state};
use dynamics::InPlaneOutputs;
use finish::{in_plane_finish, station_float_columns, InPlaneMetrics};
use params::UNITS_PER_STATION;

/// Integrates one in-plane run from static equilibrium for `steps` steps (see
/// [`in_plane_advance`]).
pub fn simulate_in_plane<R: Scalar>(
    p: &InPlaneParams<R>,
    road: &Road<R>,
    dt_s: R,
    steps: u32,
    metrics_from_step: u32,
    observe: impl FnMut(u32, &InPlaneState<R>, &InPlaneOutputs<R>),
) -> (RunEnd, InPlaneMetrics) {
    let mut run = in_plane_initial_state(p);
    in_plane_advance(
        p,
        road,
        dt_s,
        &mut run,
        0..steps,
        steps,
        metrics_from_step,
        &mut NoBands,
        observe,
    );
    in_plane_finish(p, &run, 0)
}

/// The in-plane vehicle as the engines run it.
pub struct InPlane;

impl VehicleModel for InPlane {
    const NAME: &'static str = "in_plane";
    const WGSL: &'static [(&'static str, &'static str)] = &[
        (
            "quarter_car.wgsl",
            include_str!("../quarter_car/quarter_car.wgsl"),
        ),
        ("in_plane.wgsl", include_str!("in_plane.wgsl")),
    ];
    const WGSL_ADVANCE: &'static str = "in_plane_advance";
    const FIXED_KEYS: &'static [(&'static str, &'static str)] = &[(
        "in_plane.track_contact_length_m",
        "the track-bridged profiles are shared by every design; expected it set once in [in_plane], not varied",
    )];
    crate::vehicle_model_structs!(InPlaneParams, InPlaneRunState);

    fn prepare<R: Scalar>(m: &Model) -> Result<InPlaneParams<R>, NoEquilibrium> {
        InPlaneParams::new(m)
    }
    #[inline(always)]
    fn initial<R: Real>(p: &InPlaneParams<R>) -> InPlaneRunState<R> {
        in_plane_initial_state(p)
    }
    #[inline(always)]
    fn advance<R: Real>(
        p: &InPlaneParams<R>,
        road: &impl RoadInput<R>,
        dt_s: R,
        run: &mut InPlaneRunState<R>,
        steps: std::ops::Range<u32>,
        step_end: R::Count,
        metrics_from_step: R::Count,
        bands: &mut impl SeatSpectrum<R>,
    ) {
        in_plane_advance(
            p,
            road,
            dt_s,
            run,
            steps,
            step_end,
            metrics_from_step,
            bands,
            |_, _, _| {},
        )
    }
    fn finish<R: Real>(p: &InPlaneParams<R>, run: &InPlaneRunState<R>, lane: usize) -> Finished {
        let (end, m) = in_plane_finish(p, run, lane);
        Finished {
            end,
            metrics: m.summary(),
            detail: Some(Box::new(m.detail())),
        }
    }
    fn progress(run: &InPlaneRunState<f32>) -> (u32, bool) {
        (run.step, run.diverged != 0)
    }
    fn step_cost(m: &Model) -> u64 {
        1 + m.in_plane.station_positions_m.len() as u64
    }
    fn bridge_m(m: &Model) -> Option<f64> {
        Some(m.in_plane.track_contact_length_m)
    }
    /// The unit linearised carries the front station's share of the hull, from the in-plane
    /// static solve: m_s = F_u,1 / (2 g); every station's static travel comes with it.
    fn linearise(m: &Model) -> Result<Linearised, NoEquilibrium> {
        let st = in_plane_static(m)?;
        let mut unit = m.clone();
        unit.vehicle.sprung_mass_kg = st.station_force_n[0] / UNITS_PER_STATION / G_MPS2;
        Ok(Linearised {
            station_static_travel_m: st.travel_m,
            ..linearise(&unit)?
        })
    }
    /// The pitch figures ([`PITCH_METRICS`]), each station metric as a list over the stations,
    /// then the stations' stop contacts ([`InPlaneMetrics::detail`]).
    fn detail_columns(m: &Model) -> Vec<DetailColumn> {
        let n = m.in_plane.station_positions_m.len();
        let column = |name: String, kind| DetailColumn { name, kind };
        PITCH_METRICS
            .iter()
            .map(|name| column(name.to_string(), DetailKind::Float))
            .chain(
                station_float_columns().map(|(_, name)| column(name, DetailKind::FloatPerUnit(n))),
            )
            .chain(std::iter::once(column(
                "stop_contacts_per_station".into(),
                DetailKind::CountPerUnit(n),
            )))
            .collect()
    }
}

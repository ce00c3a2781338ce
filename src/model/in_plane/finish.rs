//! A finished in-plane run: how it ended, its metrics (the seat, pitch and each station), the
//! row's summary over the stations and the per-station detail columns.

use super::advance::InPlaneRunState;
use super::params::InPlaneParams;
use super::seat::SeatMetrics;
use crate::metrics::comfort::ComfortMetrics;
use crate::metrics::{Metrics, FLOAT_METRICS};
use crate::model::vehicle::{DetailValue, RunEnd};
use crate::real::{Count, Real};

/// Metrics of a finished in-plane run: the seat and pitch, and each station's unit.
#[derive(Clone, Debug, PartialEq)]
pub struct InPlaneMetrics {
    pub seat: SeatMetrics,
    pub comfort: ComfortMetrics,
    pub stations: Vec<Metrics>,
}

/// How lane `lane` of a finished in-plane run state ended, and its metrics.
pub fn in_plane_finish<R: Real>(
    p: &InPlaneParams<R>,
    run: &InPlaneRunState<R>,
    lane: usize,
) -> (RunEnd, InPlaneMetrics) {
    let end = if run.diverged.lane(lane) != 0 {
        RunEnd::Diverged(run.step.lane(lane))
    } else {
        RunEnd::Ok
    };
    let travel_max_m = p.hsu.travel_max_m.lane(lane);
    let stations = (0..p.stations as usize)
        .map(|i| {
            run.station[i].finish(
                lane,
                p.static_travel_m[i].lane(lane),
                travel_max_m,
                p.static_contact_force_n[i].lane(lane),
            )
        })
        .collect();
    (
        end,
        InPlaneMetrics {
            seat: run.seat.finish(lane),
            comfort: run.comfort.finish(&p.comfort, lane),
            stations,
        },
    )
}

/// The station metrics of the output, as (index into [`Metrics::floats`], column name): a
/// station's hull acceleration rms, then every metric after the two seat accelerations.
pub(super) fn station_float_columns() -> impl Iterator<Item = (usize, String)> {
    std::iter::once((0, "station_accel_rms_mps2".to_string())).chain(
        FLOAT_METRICS
            .iter()
            .enumerate()
            .skip(2)
            .map(|(k, name)| (k, format!("{name}_per_station"))),
    )
}

impl InPlaneMetrics {
    /// The run's row: the seat's accelerations, and for every station metric the largest over
    /// the stations (the station closest to its limit decides). The seat bands are the
    /// caller's.
    pub fn summary(&self) -> Metrics {
        let max = |f: &dyn Fn(&Metrics) -> f64| {
            self.stations
                .iter()
                .map(f)
                .fold(f64::NEG_INFINITY, f64::max)
        };
        Metrics {
            accel_rms_mps2: self.seat.accel_rms_mps2,
            accel_peak_mps2: self.seat.accel_peak_mps2,
            sws_bump_max_m: max(&|m| m.sws_bump_max_m),
            sws_rebound_max_m: max(&|m| m.sws_rebound_max_m),
            sws_range_m: max(&|m| m.sws_range_m),
            sws_rms_m: max(&|m| m.sws_rms_m),
            sws_used_fraction: max(&|m| m.sws_used_fraction),
            stop_contacts: self
                .stations
                .iter()
                .map(|m| m.stop_contacts)
                .max()
                .unwrap_or(0),
            stop_time_fraction: max(&|m| m.stop_time_fraction),
            contact_force_rms_ratio: max(&|m| m.contact_force_rms_ratio),
            airborne_fraction: max(&|m| m.airborne_fraction),
            damper_power_mean_w: max(&|m| m.damper_power_mean_w),
            damper_dp_max_pa: max(&|m| m.damper_dp_max_pa),
            gas_pressure_max_pa: max(&|m| m.gas_pressure_max_pa),
            valve_clipped_fraction: max(&|m| m.valve_clipped_fraction),
            valve_open_fraction: max(&|m| m.valve_open_fraction),
            samples: self.stations.first().map_or(0, |m| m.samples),
            comfort: self.comfort,
            bands: None,
            boundary: None,
        }
    }

    /// The values of [`InPlane`](super::InPlane)'s detail columns: the pitch figures, each station metric as a
    /// list over the stations (front first), and the stations' stop contacts.
    pub fn detail(&self) -> Vec<DetailValue> {
        let per_station = |k: usize| {
            DetailValue::FloatPerUnit(self.stations.iter().map(|m| m.floats()[k]).collect())
        };
        self.seat
            .pitch()
            .map(DetailValue::Float)
            .into_iter()
            .chain(station_float_columns().map(|(k, _)| per_station(k)))
            .chain(std::iter::once(DetailValue::CountPerUnit(
                self.stations.iter().map(|m| m.stop_contacts).collect(),
            )))
            .collect()
    }
}

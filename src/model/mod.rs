//! The reference model (DESIGN §3): the hydro-gas unit and its controller, shared by the
//! vehicle models, and the vehicle models themselves, one folder each (its Rust and its WGSL
//! twin side by side). The engines are generic over [`VehicleModel`]; [`with_model`] is the one
//! place a study's model kind picks the type.

pub mod characteristics;
pub mod control;
pub mod hsu;
pub mod in_plane;
pub mod quarter_car;
pub mod road;
pub mod vehicle;

use crate::study::spec::ModelKind;
use vehicle::VehicleModel;

/// Work generic over the vehicle model, handed the study's model by [`with_model`].
pub trait ModelTask {
    type Output;
    fn run<M: VehicleModel>(self) -> Self::Output;
}

/// Runs `task` with the vehicle model of `kind`: the one match over the model kinds.
pub fn with_model<T: ModelTask>(kind: ModelKind, task: T) -> T::Output {
    match kind {
        ModelKind::QuarterCar => task.run::<quarter_car::QuarterCar>(),
        ModelKind::InPlane => task.run::<in_plane::InPlane>(),
    }
}

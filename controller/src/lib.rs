//! The two-phase auxiliary-bearing controller of Ginzinger & Ulbrich (docs/controller.md): automatic
//! activation, phase 1 soft approach, phase 2 permanent contact, feedback linearisation of the
//! electromagnetic actuators. A pure step function; the in-process loop and the controller
//! binary both call it, nothing else differs. The binaries' transport (iceoryx2) is behind the
//! feature `ipc`.

#![forbid(unsafe_code)]

pub mod actuator_model;
pub mod geometry;
pub mod params;
pub mod params_file;
pub mod positioner;
#[cfg(feature = "ipc")]
pub mod process;
pub mod ring_loop;
pub mod synchronous;
pub mod two_phase;

pub use actuator_model::ActuatorModel;
pub use params::{ControllerParameters, ParameterError, CUSTOM};
pub use params_file::ControllerFile;
pub use positioner::RingPositioner;
pub use ring_loop::RingLoop;
pub use synchronous::{SynchronousLaw, SynchronousState};
pub use two_phase::{ControllerConfig, ControllerState, Phase, StepReport};

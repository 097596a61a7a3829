//! The finite-element rotor of docs/model.md.

pub mod complex;
pub mod model;
pub mod reduction;
pub mod shaft;

pub use complex::{ComplexRotor, ComplexRotorError, DampedMode};
pub use model::{dof, Bearing, Disc, RotorDamping, RotorDefinition, RotorError, RotorModel};
pub use reduction::{ReducedRotor, Reduction};
pub use shaft::ShaftSection;

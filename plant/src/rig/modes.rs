//! The rotor's damped modes with the aux node free (the rotor out of contact) and pinned (the
//! rotor held in the auxiliary bearing): what the Campbell diagram draws. The held rotor keeps
//! the free rotor's damping (docs/rig.md "Modes").

use super::parameters::rotor_definition;
use super::RigError;
use crate::rotor::ComplexRotor;
use crate::scenario::Scenario;

/// The rotor of a scenario in complex form, aux node free and pinned.
#[derive(Debug, Clone)]
pub struct RotorModes {
    /// Aux node free.
    pub free: ComplexRotor,
    /// Aux node pinned: the free rotor's matrices without the aux node's translations, its
    /// damping the free rotor's.
    pub pinned: ComplexRotor,
    /// Axial position of the aux node [m].
    pub aux_z: f64,
}

impl RotorModes {
    /// The free and the pinned rotor of a validated scenario.
    pub fn of(s: &Scenario) -> Result<Self, RigError> {
        let free = rotor_definition(s, Vec::new());
        let aux = free.disc(&s.ring.disc).ok_or_else(|| RigError::UnknownDisc { name: s.ring.disc.clone() })?.node;
        let model = free.assemble()?;
        Ok(Self {
            free: ComplexRotor::new(&model)?,
            pinned: ComplexRotor::new(&model.with_nodes_held(&[aux]))?,
            aux_z: free.node_z(aux),
        })
    }
}

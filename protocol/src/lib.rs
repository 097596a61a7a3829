//! Messages shared by the rubsim plant and controller.
//!
//! The plant publishes one [`SensorFrame`] per controller period, at the sync point t_k = k·ΔtC
//! (docs/protocol.md). It holds only what the rig measures: the ring position, the rotor position in
//! the auxiliary bearing and the shaft encoder. All fields SI; the layout is `#[repr(C)]` so a
//! controller in another language can read it.

#[cfg(feature = "ipc")]
pub mod ipc;
#[cfg(feature = "ipc")]
pub mod layout;
#[cfg(feature = "ipc")]
pub mod realtime;
pub mod sync_log;

#[cfg(feature = "ipc")]
use iceoryx2::prelude::ZeroCopySend;
use serde::{Deserialize, Serialize};

/// Version of the messages and the sync-log format; a peer or a log of another version is
/// rejected. Bump on any change of a message's fields or meaning.
pub const PROTOCOL_VERSION: u32 = 4;

/// What the rig's sensors read at t_k.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "ipc", derive(ZeroCopySend), type_name("RubsimSensorFrame"))]
#[repr(C)]
pub struct SensorFrame {
    /// Controller period index k.
    pub k: u64,
    /// Sync time t_k = k·ΔtC [s].
    pub t: f64,
    /// Rotor centre x in the auxiliary-bearing plane, r_r [m].
    pub rotor_x: f64,
    /// Rotor centre y [m].
    pub rotor_y: f64,
    /// Ring centre x, r_a [m].
    pub ring_x: f64,
    /// Ring centre y [m].
    pub ring_y: f64,
    /// Shaft encoder angle φ = ∫Ω dt [rad], not wrapped.
    pub encoder_angle: f64,
}

impl SensorFrame {
    /// Rotor centre relative to ring centre, r_N = r_r − r_a [m].
    pub fn relative_position(&self) -> (f64, f64) {
        (self.rotor_x - self.ring_x, self.rotor_y - self.ring_y)
    }
}

/// What the controller commands for period k: the two actuator control currents, applied by the
/// plant from t_{k+1} and held over one period (docs/protocol.md).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "ipc", derive(ZeroCopySend), type_name("RubsimActuatorCommand"))]
#[repr(C)]
pub struct ActuatorCommand {
    /// The period index k of the sensor frame this answers.
    pub k: u64,
    /// Control current command of the x actuator, i_x [A].
    pub current_x: f64,
    /// Control current command of the y actuator, i_y [A].
    pub current_y: f64,
    /// Controller phase for the records: a [`Phase`] code, 0 inactive, 1 approach (phase 1),
    /// 2 contact (phase 2).
    pub phase: u64,
}

/// The phase of the two-phase controller, as [`ActuatorCommand::phase`] carries it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Default)]
pub enum Phase {
    /// |r_N| has stayed within r_limit: hold the ring at the centre.
    #[default]
    Inactive,
    /// Phase 1: approach the rotor with the contact points' speed limited to v_pmax.
    Approach,
    /// Phase 2: permanent contact with the force f_perm.
    Contact,
}

impl Phase {
    /// The code carried in [`ActuatorCommand::phase`].
    pub fn code(self) -> u64 {
        match self {
            Phase::Inactive => 0,
            Phase::Approach => 1,
            Phase::Contact => 2,
        }
    }

    /// The phase of a code; `None` for a code no phase has.
    pub fn from_code(code: u64) -> Option<Self> {
        match code {
            0 => Some(Phase::Inactive),
            1 => Some(Phase::Approach),
            2 => Some(Phase::Contact),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phase_codes_round_trip_and_nothing_else_is_a_phase() {
        for p in [Phase::Inactive, Phase::Approach, Phase::Contact] {
            assert_eq!(Phase::from_code(p.code()), Some(p));
        }
        assert_eq!(Phase::from_code(3), None);
    }

    #[test]
    fn layout_is_seven_packed_eight_byte_fields() {
        assert_eq!(std::mem::size_of::<SensorFrame>(), 56);
        assert_eq!(std::mem::align_of::<SensorFrame>(), 8);
        assert_eq!(std::mem::offset_of!(SensorFrame, encoder_angle), 48);
        assert_eq!(std::mem::size_of::<ActuatorCommand>(), 32);
        assert_eq!(std::mem::offset_of!(ActuatorCommand, phase), 24);
    }
}

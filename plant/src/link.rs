//! The controller as the plant sees it (docs/protocol.md): a link that takes y_k at t_k
//! (synchronisation A) and gives u_k at t_{k+1} (B), computed in this process or in another,
//! and what the exchange cost the plant when it crossed processes.

use protocol::{ActuatorCommand, SensorFrame};
use serde::{Deserialize, Serialize};

/// The controller behind the run loop: a library call or another process, the trajectory is
/// the same.
pub trait ControllerLink {
    /// Why the controller could not answer.
    type Error: std::error::Error + Send + Sync + 'static;
    /// Synchronisation A: y_k is the controller's from now.
    fn publish(&mut self, frame: &SensorFrame) -> Result<(), Self::Error>;
    /// u_k, at t_{k+1}.
    fn collect(&mut self, k: u64) -> Result<ActuatorCommand, Self::Error>;
    /// What the exchange cost the plant, for a controller in another process; `None` for one
    /// computed in this process, whose u_k is there when the plant collects it.
    fn transport(&self) -> Option<Transport> {
        None
    }
}

/// What the exchange with a controller in another process cost the plant (docs/protocol.md,
/// "Who sets the pace"): the periods in which u_k had not come when the plant, its period
/// integrated, looked for it (the controller set their pace), and the plant's own share of
/// every period, the publish of y_k and the take of u_k.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Transport {
    /// Periods in which the plant looked for u_k, the one a failed run ended in included [-].
    #[serde(default)]
    pub collected_periods: u64,
    /// Periods in which the plant waited for u_k [-]; at most `collected_periods`.
    pub waited_periods: u64,
    /// Wall time it waited in them, from the first empty look to the command [s].
    pub wait_s: f64,
    /// Mean wall time of publishing y_k [s], over every [`TIMED_EVERY`]th period.
    pub publish_s: f64,
    /// Mean wall time of taking u_k when it was there at the first look [s], over every
    /// [`TIMED_EVERY`]th period.
    pub take_s: f64,
    /// Publishes of y_k that woke the controller through its event [-]; the others came while
    /// it was still polling, by its own account (docs/protocol.md, "Waking the controller").
    #[serde(default)]
    pub woken_periods: u64,
}

/// The periods whose publish and take a two-process plant times: one in this many, so that the
/// clock's reads (about 30 ns each) cost the run nothing it could measure.
pub const TIMED_EVERY: u64 = 64;

/// A controller computed in this process by a function of the frame.
pub struct Computed<F: FnMut(&SensorFrame) -> ActuatorCommand> {
    law: F,
    pending: Option<ActuatorCommand>,
}

impl<F: FnMut(&SensorFrame) -> ActuatorCommand> Computed<F> {
    /// Wraps `law`.
    pub fn new(law: F) -> Self {
        Self { law, pending: None }
    }
}

impl<F: FnMut(&SensorFrame) -> ActuatorCommand> ControllerLink for Computed<F> {
    type Error = std::convert::Infallible;

    fn publish(&mut self, frame: &SensorFrame) -> Result<(), Self::Error> {
        self.pending = Some((self.law)(frame));
        Ok(())
    }

    fn collect(&mut self, _k: u64) -> Result<ActuatorCommand, Self::Error> {
        Ok(self.pending.take().expect("the run loop publishes y_k before it collects u_k"))
    }
}

/// The passive ring's "controller": always the zero command.
pub fn passive() -> Computed<impl FnMut(&SensorFrame) -> ActuatorCommand> {
    Computed::new(|frame: &SensorFrame| ActuatorCommand { k: frame.k, ..Default::default() })
}

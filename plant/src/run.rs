//! The run loop with the A/B timing of DESIGN.md §5, in one process: at t_k the plant takes
//! u_{k−1} (B), gives y_k (A) and integrates [t_k, t_{k+1}] while the controller computes u_k.
//! u_{−1} = 0, so every command acts one controller period late, as at the rig.

use protocol::{ActuatorCommand, SensorFrame};

use crate::rig::Rig;
use crate::timestepping::StepError;

/// What is recorded for controller period k.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    /// The sensor frame y_k at t_k.
    pub frame: SensorFrame,
    /// Largest lateral shaft deflection at t_k [m].
    pub shaft_deflection: f64,
    /// F_k = (Σ normal impulses over [t_k, t_{k+1}])/ΔtC [N] (DESIGN.md §6).
    pub contact_force: f64,
    /// End-stop force over the period, Σ impulses/ΔtC [N].
    pub stop_force: f64,
    /// Coil control currents at t_k [A].
    pub coil_current: [f64; 2],
    /// The command u_k the controller answered y_k with (applied from t_{k+1}).
    pub command: ActuatorCommand,
    /// Largest number of prox iterations in a step of the period.
    pub contact_iterations: usize,
}

/// Why a run stopped early.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RunError<E: std::error::Error + 'static> {
    #[error(transparent)]
    Step(#[from] StepError),
    #[error("recording failed: {0}")]
    Record(E),
}

/// Runs `periods` controller periods. `controller` maps y_k to u_k (a passive ring: always the
/// zero command); each sample goes to `record` as soon as it is complete.
pub fn run_closed_loop<E: std::error::Error + 'static>(
    rig: &mut Rig,
    periods: u64,
    controller: &mut dyn FnMut(&SensorFrame) -> ActuatorCommand,
    mut record: impl FnMut(&Sample) -> Result<(), E>,
) -> Result<(), RunError<E>> {
    let dt_controller = rig.dt_controller();
    let mut previous = ActuatorCommand::default();
    for k in 0..periods {
        rig.apply(&previous);
        let frame = rig.sensor_frame(k);
        let shaft_deflection = rig.largest_deflection();
        let coil_current = rig.coils.current;
        let period = rig.step_period()?;
        let command = controller(&frame);
        previous = command;
        record(&Sample {
            frame,
            shaft_deflection,
            contact_force: period.contact_impulse / dt_controller,
            stop_force: period.stop_impulse / dt_controller,
            coil_current,
            command,
            contact_iterations: period.max_iterations,
        })
        .map_err(RunError::Record)?;
    }
    Ok(())
}

/// The passive experiment: the closed loop with no controller.
pub fn run_passive<E: std::error::Error + 'static>(
    rig: &mut Rig,
    periods: u64,
    record: impl FnMut(&Sample) -> Result<(), E>,
) -> Result<(), RunError<E>> {
    run_closed_loop(rig, periods, &mut |frame| ActuatorCommand { k: frame.k, ..Default::default() }, record)
}

//! The passive experiment's run loop: one sample per controller period.

use protocol::SensorFrame;

use crate::rig::Rig;
use crate::timestepping::StepError;

/// What is recorded for controller period k.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    /// The sensor frame at t_k.
    pub frame: SensorFrame,
    /// Largest lateral shaft deflection at t_k [m].
    pub shaft_deflection: f64,
    /// F_k = (Σ normal impulses over [t_k, t_{k+1}])/ΔtC [N] (DESIGN.md §6).
    pub contact_force: f64,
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

/// Runs `periods` controller periods, handing each sample to `record` as soon as it is complete.
pub fn run_passive<E: std::error::Error + 'static>(
    rig: &mut Rig,
    periods: u64,
    mut record: impl FnMut(&Sample) -> Result<(), E>,
) -> Result<(), RunError<E>> {
    let n = rig.steps_per_period();
    let dt_controller = n as f64 * rig.integrator.parameters().dt;
    for k in 0..periods {
        let frame = rig.sensor_frame(k);
        let shaft_deflection = rig.largest_deflection();
        let mut impulse = 0.0;
        let mut iterations = 0;
        for _ in 0..n {
            let iterations_before = rig.integrator.statistics().iterations;
            rig.integrator.step()?;
            impulse += rig.integrator.link_impulses()[Rig::CONTACT_LINK].impulse[0];
            iterations = iterations
                .max((rig.integrator.statistics().iterations - iterations_before) as usize);
        }
        record(&Sample {
            frame,
            shaft_deflection,
            contact_force: impulse / dt_controller,
            contact_iterations: iterations,
        })
        .map_err(RunError::Record)?;
    }
    Ok(())
}

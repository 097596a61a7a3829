//! The closed loop with the A/B timing of docs/protocol.md: at t_k the plant takes u_{k−1} (B),
//! publishes y_k (A) and integrates [t_k, t_{k+1}] while the controller computes u_k, which it
//! collects at t_{k+1}. u_{−1} = 0, so every command acts one controller period late, as at the
//! rig. The controller is behind a [`ControllerLink`]; each period's [`Sample`] goes to a
//! [`SampleSink`].

use protocol::{ActuatorCommand, SensorFrame};

use crate::link::{passive, ControllerLink};
use crate::rig::{PeriodResult, Rig};
use crate::timestepping::StepError;

/// What is recorded for controller period k.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    /// The sensor frame y_k at t_k.
    pub frame: SensorFrame,
    /// Largest lateral shaft deflection at t_k [m].
    pub shaft_deflection: f64,
    /// F_k = (Σ normal impulses over [t_k, t_{k+1}])/ΔtC [N] (docs/metrics.md).
    pub contact_force: f64,
    /// End-stop force over the period, Σ impulses/ΔtC [N].
    pub stop_force: f64,
    /// Coil control currents at t_k [A].
    pub coil_current: [f64; 2],
    /// Magnet forces on the ring (F_x, F_y) at t_k [N], from the coil currents and the ring
    /// position at t_k ([`Rig::actuator_force`]); zero for a passive ring.
    pub actuator_force: [f64; 2],
    /// The command applied from t_{k+1}: the controller's answer u_k to y_k, or in a real-time
    /// run whose u_k missed its deadline the last command, held (`held`).
    pub command: ActuatorCommand,
    /// u_k missed its deadline and `command` is the one held from before (real-time runs only).
    pub held: bool,
    /// Largest number of prox iterations in a step of the period.
    pub contact_iterations: usize,
    /// Plant steps of the period in which the rotor–ring contact carried load (normal impulse
    /// above zero) [-]: the time in contact at the step's resolution.
    pub contact_steps: usize,
}

/// Why a run stopped early.
#[derive(Debug, thiserror::Error)]
pub enum RunError<E: std::error::Error + 'static> {
    /// The plant's time-stepping failed in a controller period.
    #[error(transparent)]
    Step(#[from] StepError),
    /// The controller link failed to take the frame y_k or to return the command u_k.
    #[error("controller: {0}")]
    Controller(E),
    /// The [`SampleSink`] could not take a sample.
    #[error("recording failed: {0}")]
    Recording(std::io::Error),
    /// A stop was requested from outside the loop ([`StopRequest`]), by what it names.
    #[error("interrupted by {0}")]
    Interrupted(&'static str),
    /// A real-time run with the miss policy stop: u_k had not come by its deadline t_{k+1}.
    #[error(
        "the controller missed its deadline: no command for period k = {k} by t_{{k+1}} = {deadline_s} s \
         (miss policy stop)"
    )]
    Missed {
        /// The period whose command was missing.
        k: u64,
        /// Its deadline t_{k+1} [s].
        deadline_s: f64,
    },
}

/// What the plant measured at t_k, after it published y_k and before it integrated the period.
pub(crate) struct Published {
    frame: SensorFrame,
    shaft_deflection: f64,
    coil_current: [f64; 2],
    actuator_force: [f64; 2],
}

/// Where the run loop puts each period's sample: a function of it, or a run's recorder.
pub trait SampleSink {
    /// Takes the sample of period k; an error stops the run.
    fn record(&mut self, sample: &Sample) -> std::io::Result<()>;

    /// Where to copy the state at t_k ([`Rig::deflection_state`]) if this sink evaluates the
    /// sample's largest deflection itself; the sample then comes with NaN in its place.
    fn deflection_state(&mut self) -> Option<&mut Vec<f64>> {
        None
    }
}

impl<F: FnMut(&Sample) -> std::io::Result<()>> SampleSink for F {
    fn record(&mut self, sample: &Sample) -> std::io::Result<()> {
        self(sample)
    }
}

/// B and A at t_k: applies `command`, publishes y_k, and takes what is recorded at t_k; the
/// largest deflection, or a copy of its state into `deflection_state`.
pub(crate) fn publish<C: ControllerLink>(
    rig: &mut Rig,
    k: u64,
    command: &ActuatorCommand,
    controller: &mut C,
    deflection_state: Option<&mut Vec<f64>>,
) -> Result<Published, RunError<C::Error>> {
    rig.apply(command);
    let frame = rig.sensor_frame(k);
    controller.publish(&frame).map_err(RunError::Controller)?;
    let shaft_deflection = match deflection_state {
        Some(state) => {
            rig.deflection_state(state);
            f64::NAN
        }
        None => rig.largest_deflection(),
    };
    Ok(Published { frame, shaft_deflection, coil_current: rig.coil_current(), actuator_force: rig.actuator_force() })
}

impl Published {
    /// The period's sample, once its integration and the command applied next are known.
    pub(crate) fn sample(
        self,
        period: &PeriodResult,
        dt_controller: f64,
        command: ActuatorCommand,
        held: bool,
    ) -> Sample {
        Sample {
            frame: self.frame,
            shaft_deflection: self.shaft_deflection,
            contact_force: period.contact_impulse / dt_controller,
            stop_force: period.stop_impulse / dt_controller,
            coil_current: self.coil_current,
            actuator_force: self.actuator_force,
            command,
            held,
            contact_iterations: period.max_iterations,
            contact_steps: period.contact_steps,
        }
    }
}

/// A request to stop a run at the end of a period, set from outside the loop (a signal the
/// caller caught) with what to name as its cause.
pub type StopRequest = std::sync::OnceLock<&'static str>;

/// The request nobody sets.
static NEVER: StopRequest = StopRequest::new();

/// Runs `periods` controller periods; each sample goes to `record` as soon as it is complete.
pub fn run_closed_loop<C: ControllerLink>(
    rig: &mut Rig,
    periods: u64,
    controller: &mut C,
    record: impl FnMut(&Sample) -> std::io::Result<()>,
) -> Result<(), RunError<C::Error>> {
    run_closed_loop_until(rig, periods, controller, record, &NEVER)
}

/// [`run_closed_loop`] that stops after the period in which `stop` was set.
pub fn run_closed_loop_until<C: ControllerLink>(
    rig: &mut Rig,
    periods: u64,
    controller: &mut C,
    mut sink: impl SampleSink,
    stop: &StopRequest,
) -> Result<(), RunError<C::Error>> {
    let dt_controller = rig.dt_controller();
    let mut previous = ActuatorCommand::default();
    for k in 0..periods {
        let published = publish(rig, k, &previous, controller, sink.deflection_state())?;
        let period = rig.step_period()?;
        previous = controller.collect(k).map_err(RunError::Controller)?;
        sink.record(&published.sample(&period, dt_controller, previous, false)).map_err(RunError::Recording)?;
        if let Some(&cause) = stop.get() {
            return Err(RunError::Interrupted(cause));
        }
    }
    Ok(())
}

/// The passive experiment: the closed loop with no controller.
pub fn run_passive(
    rig: &mut Rig,
    periods: u64,
    record: impl FnMut(&Sample) -> std::io::Result<()>,
) -> Result<(), RunError<std::convert::Infallible>> {
    run_closed_loop(rig, periods, &mut passive(), record)
}

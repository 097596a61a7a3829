//! The stepper's parameters, its errors and its effort statistics.

use crate::contact::SolverParameters;

/// Relative tolerance of a whole multiple ([`whole_steps`]) [-].
const WHOLE_MULTIPLE_TOLERANCE: f64 = 1e-9;

/// The number N ≥ 1 of steps `step` in `span` when `span` is a whole multiple of it to 1e-9
/// relative: the one rule for ΔtC = N ΔtS, t_end = K ΔtC and an FMU's communication step h =
/// N ΔtS. `None` otherwise, and for a span or step that is not finite.
pub fn whole_steps(span: f64, step: f64) -> Option<u64> {
    let n = (span / step).round();
    (n >= 1.0 && (span - n * step).abs() <= WHOLE_MULTIPLE_TOLERANCE * span.abs()).then_some(n as u64)
}

/// How the free-flight map u_free = u_n + P [q_M; u_n] + Δt S⁻¹ f is evaluated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FreeFlight {
    /// Each block of [`MODAL_MIN_DOFS`] to [`MODAL_MAX_DOFS`] coupled DOFs in its modal
    /// coordinates when the spin is constant: O(n) per step. A block whose map does not
    /// diagonalise cleanly ([`super::modal::ModalForm::new`]) keeps the dense map, as does every block under a
    /// speed profile. The DOFs left, if there are at least [`BANDED_MIN_DOFS`] of them and their
    /// matrices are banded (half-bandwidth at most a quarter of their number), are stepped as
    /// [`FreeFlight::Banded`] does.
    #[default]
    Modal,
    /// Every DOF in physical coordinates by banded matrices: a banded LU of S per spin speed,
    /// O(n b) per step for half-bandwidth b (a full FE shaft with Rayleigh damping).
    Banded,
    /// The dense n × 2n map in physical coordinates: O(n²) per step, the reference.
    Dense,
}

/// Fewer dense DOFs than this keep the dense map under [`FreeFlight::Modal`]: their product is
/// a few hundred multiply–adds, no more than the banded step's.
pub const BANDED_MIN_DOFS: usize = 16;

/// Blocks smaller than this keep the dense map: it costs no more than their modal coordinates.
pub const MODAL_MIN_DOFS: usize = 5;
/// Blocks larger than this keep the dense map: the Schur form and the inverse iteration of the
/// 2n × 2n step map cost O(n⁴) when the rig is built (seconds at this size).
pub const MODAL_MAX_DOFS: usize = 140;

/// Parameters of the time-stepping scheme (rapier's `IntegrationParameters` shape).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeSteppingParameters {
    /// Plant step ΔtS [s] (default `1e-5`).
    pub dt: f64,
    /// g_tol: a unilateral law is active when its gap at the midpoint is ≤ this [m]
    /// (default `1e-8`, MBSim's gTol).
    pub gap_tolerance: f64,
    /// Project positions back onto g_N ≥ 0 after each step (default `true`).
    pub projection: bool,
    /// The operators (S⁻¹ and the free-flight map, which hold Ω through the gyroscopic term Ω G)
    /// are rebuilt when the spin has moved more than this from the speed they were built at
    /// [rad/s] (default `1e-2`: 5e-4 of the gyroscopic moment at 200 rpm; the unbalance and the
    /// contact's slip always take the exact Ω(t)). Only a speed profile rebuilds.
    pub spin_tolerance: f64,
    /// Prox solver settings.
    pub solver: SolverParameters,
    /// How the free-flight map is evaluated (default [`FreeFlight::Modal`]).
    pub free_flight: FreeFlight,
}

impl Default for TimeSteppingParameters {
    fn default() -> Self {
        Self {
            dt: 1e-5,
            gap_tolerance: 1e-8,
            projection: true,
            spin_tolerance: 1e-2,
            solver: SolverParameters::default(),
            free_flight: FreeFlight::default(),
        }
    }
}

/// Why the time-stepping stopped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StepError {
    /// A step's prox iteration did not converge within the iteration limit.
    #[error(
        "contact solver did not converge at t = {time} s (step {step}) on link `{link}`: {iterations} iterations, \
         relative velocity {velocity:.3e} m/s, impulse {impulse:.3e} N s"
    )]
    NotConverged {
        /// Simulation time t_n at the start of the failing step [s].
        time: f64,
        /// Index of the failing step (steps completed before it).
        step: u64,
        /// Name of the link whose law was still violated (the first such).
        link: String,
        /// Prox iterations done: the solver's `max_iterations`.
        iterations: usize,
        /// Relative velocity ξ of that law's first row when the iteration stopped [m/s].
        velocity: f64,
        /// Impulse Λ of that law's first row when the iteration stopped [N s].
        impulse: f64,
    },
    /// The iteration matrix S = M + ½ΔtS (C + ΩG) + ¼ΔtS² K cannot be inverted at this spin.
    #[error("the iteration matrix S = M + ΔtD/2 + Δt²K/4 is singular at Ω = {omega} rad/s")]
    SingularIteration {
        /// Spin Ω the operators were built for [rad/s].
        omega: f64,
    },
    /// The mass matrix M is not positive definite (no Cholesky factor) when the integrator is built.
    #[error("the mass matrix is not positive definite")]
    MassNotDefinite,
    /// More links than an integrator takes.
    #[error("{links} links, more than the integrator takes ({max})", max = super::MAX_LINKS)]
    TooManyLinks {
        /// Links given [-].
        links: usize,
    },
    /// A step left a position or velocity that is NaN or infinite.
    #[error("the state is not finite at t = {time} s (step {step})")]
    NotFinite {
        /// Simulation time t_{n+1} at the end of the failing step [s].
        time: f64,
        /// Steps taken, the failing one included.
        step: u64,
    },
}

/// Solver effort so far (MBSim prints the same at the end of a run).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Statistics {
    /// Steps taken.
    pub steps: u64,
    /// Steps with at least one active law.
    pub steps_with_laws: u64,
    /// Prox iterations summed over those steps.
    pub iterations: u64,
    /// Largest number of prox iterations in one step.
    pub max_iterations: usize,
    /// Steps after which positions were projected.
    pub projections: u64,
}

#[cfg(test)]
mod tests {
    use super::whole_steps;

    #[test]
    fn a_whole_multiple_is_counted_to_its_tolerance() {
        assert_eq!(whole_steps(1e-4, 1e-5), Some(10));
        assert_eq!(whole_steps(8.0, 1e-4), Some(80_000));
        assert_eq!(whole_steps(1e-4 * (1.0 + 5e-10), 1e-5), Some(10), "within 1e-9");
        assert_eq!(whole_steps(1e-4 * (1.0 + 2e-9), 1e-5), None, "beyond 1e-9");
        assert_eq!(whole_steps(1.5e-5, 1e-5), None);
        assert_eq!(whole_steps(0.4e-5, 1e-5), None, "less than one step");
        for bad in [f64::NAN, f64::INFINITY, -1e-4, 0.0] {
            assert_eq!(whole_steps(bad, 1e-5), None, "{bad}");
            assert_eq!(whole_steps(1e-4, bad), None, "step {bad}");
        }
    }
}

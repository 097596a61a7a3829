//! The steady synchronous forward full annular rub of the rotor in a ring of a given dynamic
//! stiffness, solved in the frequency domain (docs/validation.md "Rub with a moving ring"): the
//! oracle of the moving-ring tests, and the passive floor of the robustness map's deflection
//! criterion (docs/metrics.md "Baselines"), a rigid centred ring.

use nalgebra::{Complex, DVector};

use crate::rig::{rotor_definition, rpm_to_rad_per_s, Rig, RigError};
use crate::rotor::{dof, ComplexRotor, ComplexRotorError};
use crate::scenario::Scenario;

type C64 = Complex<f64>;

/// Fixed-point iterations on the ring's orbit radius before [`SteadyRubError::NotSettled`].
const ITERATIONS: usize = 100;

/// A steady synchronous rub: the contact force and the complex amplitudes of e^{iΩt}.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteadyRub {
    /// Normal contact force F_N [N].
    pub force: f64,
    /// Rotor centre at the ring's disc, R [m].
    pub rotor: C64,
    /// Ring centre, X [m].
    pub ring: C64,
    /// Largest lateral deflection over the shaft's nodes [m].
    pub deflection: f64,
}

/// Why there is no steady rub.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SteadyRubError {
    /// The rig does not assemble from the scenario.
    #[error(transparent)]
    Rig(#[from] RigError),
    /// The rotor has no complex (isotropic) form, or its forced response is singular.
    #[error(transparent)]
    Complex(#[from] ComplexRotorError),
    /// The free synchronous orbit at the ring's disc lies inside the clearance: no rub.
    #[error("no contact: the free orbit {free_orbit_m:.3e} m lies inside the clearance {clearance_m:.3e} m")]
    NoContact {
        /// Free orbit radius |R_u| at the ring's disc [m].
        free_orbit_m: f64,
        /// Radial clearance δ0 [m].
        clearance_m: f64,
        /// Largest deflection over the shaft of the free orbit [m].
        free_deflection_m: f64,
    },
    /// The fixed point on the ring's orbit radius did not settle.
    #[error("the ring's orbit radius did not settle in {ITERATIONS} iterations (last {radius_m:.3e} m)")]
    NotSettled {
        /// The last iterate |X| [m].
        radius_m: f64,
    },
}

/// The ring's dynamic compliance 1/Z(|X|): its displacement over the force on it, as complex
/// amplitudes of e^{iΩt}; it may depend on the orbit radius |X| (a friction's does). A rigid
/// ring has 0.
pub type RingCompliance<'a> = &'a dyn Fn(f64) -> C64;

/// The synchronous responses a steady rub is made of, at scenario `s`'s speed: the free orbit
/// W_u to the unbalance and W_b to a unit force at the ring's disc, over the shaft's nodes.
#[derive(Debug, Clone)]
pub struct RubModel {
    /// W_u at each node [m].
    free: Vec<C64>,
    /// W_b at each node [m/N].
    receptance: Vec<C64>,
    /// The ring's disc's node.
    aux: usize,
    /// Radial clearance δ0 [m].
    clearance: f64,
    /// Coulomb friction μ [-].
    mu: f64,
}

impl RubModel {
    /// The responses of scenario `s`'s rotor at its speed and unbalance.
    pub fn new(s: &Scenario) -> Result<Self, SteadyRubError> {
        let omega = rpm_to_rad_per_s(s.spin.speed_rpm);
        let rig = Rig::from_scenario(s)?;
        let model = rig.rotor();
        let complex = ComplexRotor::new(model)?;
        let definition = rotor_definition(s, vec![]);
        // Both discs are a validated scenario's, and a free rotor has every node's U.
        let node_of = |name: &str| definition.disc(name).expect("a validated scenario names its discs").node;
        let index = |node: usize| {
            complex.index_of(model.free_index(node, dof::U).expect("a free rotor")).expect("a translational DOF")
        };
        let response = |node: usize, f: C64| -> Result<Vec<C64>, ComplexRotorError> {
            let mut force = DVector::from_element(complex.dofs(), C64::new(0.0, 0.0));
            force[index(node)] = f;
            let w = complex.forced_response(omega, &force)?;
            Ok((0..definition.nodes()).map(|n| w[index(n)]).collect())
        };
        let aux = node_of(&s.ring.disc);
        Ok(Self {
            free: response(node_of(&s.unbalance.disc), C64::from_polar(s.unbalance.force, s.unbalance.phase))?,
            receptance: response(aux, C64::new(1.0, 0.0))?,
            aux,
            clearance: s.ring.clearance,
            mu: s.contact.mu,
        })
    }

    /// The largest deflection over the nodes with the force `contact` on the ring [m].
    fn largest(&self, contact: C64) -> f64 {
        self.free.iter().zip(&self.receptance).map(|(w_u, w_b)| (w_u - contact * w_b).norm()).fold(0.0, f64::max)
    }

    /// The steady rub in a ring of compliance `ring`: W = W_u − F_N(1 + iμ)e^{iψ} W_b,
    /// X = F_N(1 + iμ)e^{iψ}/Z and R − X = δ0 e^{iψ} at the ring's disc. With
    /// q = (1 + iμ)(h_r + 1/Z), |δ0 + F_N q| = |R_u|: F_N is the positive root of
    /// |q|²F² + 2δ0 Re(q) F + δ0² − |R_u|² = 0 and e^{iψ} = R_u/(δ0 + F_N q). A compliance that
    /// depends on |X| is iterated to a fixed point.
    pub fn rub(&self, ring: RingCompliance) -> Result<SteadyRub, SteadyRubError> {
        let (r_u, h_r) = (self.free[self.aux], self.receptance[self.aux]);
        let (delta, friction) = (self.clearance, C64::new(1.0, self.mu));
        if r_u.norm() <= delta {
            return Err(SteadyRubError::NoContact {
                free_orbit_m: r_u.norm(),
                clearance_m: delta,
                free_deflection_m: self.largest(C64::new(0.0, 0.0)),
            });
        }
        let mut radius = 0.0;
        for _ in 0..ITERATIONS {
            let compliance = ring(radius);
            let q = friction * (h_r + compliance);
            let (a, b, c) = (q.norm_sqr(), 2.0 * delta * q.re, delta * delta - r_u.norm_sqr());
            let force = (-b + (b * b - 4.0 * a * c).sqrt()) / (2.0 * a);
            // The force on the ring; the rotor takes its opposite.
            let contact = friction * force * r_u / (delta + q * force);
            let next = (contact * compliance).norm();
            if (next - radius).abs() <= 1e-13 * next || next == 0.0 {
                return Ok(SteadyRub {
                    force,
                    rotor: r_u - contact * h_r,
                    ring: contact * compliance,
                    deflection: self.largest(contact),
                });
            }
            radius = next;
        }
        Err(SteadyRubError::NotSettled { radius_m: radius })
    }

    /// The passive floor of the steady largest deflection [m]: a rigid ring centred on the
    /// bearing axis in synchronous full rub, or the free orbit if it does not reach the ring. A
    /// passive mount with k > m_a Ω² and c ≥ 0 yields outward, so the rotor at the ring's disc
    /// stays at δ0 or more from the centre (docs/metrics.md "Baselines").
    pub fn passive_floor(&self) -> Result<f64, SteadyRubError> {
        match self.rub(&|_| C64::new(0.0, 0.0)) {
            Ok(rub) => Ok(rub.deflection),
            Err(SteadyRubError::NoContact { free_deflection_m, .. }) => Ok(free_deflection_m),
            Err(other) => Err(other),
        }
    }
}

/// The steady rub of scenario `s` in a ring of compliance `ring` ([`RubModel::rub`]).
pub fn steady_rub(s: &Scenario, ring: RingCompliance) -> Result<SteadyRub, SteadyRubError> {
    RubModel::new(s)?.rub(ring)
}

/// The passive floor at scenario `s`'s conditions ([`RubModel::passive_floor`]) [m].
pub fn passive_floor(s: &Scenario) -> Result<f64, SteadyRubError> {
    RubModel::new(s)?.passive_floor()
}

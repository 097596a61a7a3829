//! The linear mechanical system and its smooth excitation: what the stepper integrates between
//! the set-valued links (docs/numerics.md, "The equations").

use nalgebra::{DMatrix, DVector};

/// M q̈ + (C + Ω G) q̇ + K q = f: the linear part of the plant, all n × n.
#[derive(Debug, Clone)]
pub struct LinearSystem {
    /// Mass matrix M (symmetric positive definite).
    pub mass: DMatrix<f64>,
    /// Damping C.
    pub damping: DMatrix<f64>,
    /// Gyroscopic matrix G per unit spin.
    pub gyroscopic: DMatrix<f64>,
    /// Stiffness K.
    pub stiffness: DMatrix<f64>,
}

impl LinearSystem {
    /// A system of n DOFs with the given diagonal mass and nothing else.
    pub fn with_mass(mass: &[f64]) -> Self {
        let n = mass.len();
        Self {
            mass: DMatrix::from_diagonal(&DVector::from_column_slice(mass)),
            damping: DMatrix::zeros(n, n),
            gyroscopic: DMatrix::zeros(n, n),
            stiffness: DMatrix::zeros(n, n),
        }
    }

    /// Number of DOFs.
    pub fn dofs(&self) -> usize {
        self.mass.nrows()
    }

    /// Mechanical energy ½ uᵀ M u + ½ qᵀ K q [J].
    pub fn energy(&self, q: &[f64], u: &[f64]) -> f64 {
        let (q, u) = (DVector::from_column_slice(q), DVector::from_column_slice(u));
        0.5 * (u.dot(&(&self.mass * &u)) + q.dot(&(&self.stiffness * &q)))
    }
}

/// A smooth external force f(t) as a combination of fixed generalised-force vectors.
#[derive(Debug, Clone, PartialEq)]
pub enum Excitation {
    /// A constant generalised force (e.g. gravity) [N].
    Constant(DVector<f64>),
    /// A force rotating with the shaft from `t_on` along the generalised directions `x` and `y`:
    /// the sudden unbalance of the magnetic bearing, or a mass unbalance.
    Rotating {
        /// Generalised direction of a unit x force.
        x: DVector<f64>,
        /// Generalised direction of a unit y force.
        y: DVector<f64>,
        /// Its magnitude.
        amplitude: Unbalance,
        /// β [rad].
        phase: f64,
        /// Onset t_on [s].
        t_on: f64,
    },
}

/// Nonlinear smooth forces taken explicitly in a step: `(t_M, q_M, u_n, out)`, pushing
/// (DOF, generalised force [N]) pairs onto `out`.
pub type SmoothForces<'a> = dyn FnMut(f64, &[f64], &[f64], &mut Vec<(usize, f64)>) + 'a;

/// The magnitude of a rotating force.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Unbalance {
    /// A force of constant magnitude F_u [N]: F_u (cos(φ + β), sin(φ + β)), as the magnetic
    /// bearing applies it.
    Force(f64),
    /// A mass unbalance m·e [kg m]: m e (Ω² (cos, sin) − Ω̇ (−sin, cos))(φ + β), the reaction
    /// of the eccentric mass on the shaft, −m e d²(cos, sin)/dt²: outward, and against the spin
    /// while it accelerates (the mass lags), along it while it slows down.
    MassEccentricity(f64),
}

impl Unbalance {
    /// The force (x, y) at shaft angle φ + β = `angle` [rad], spin Ω [rad/s] and spin
    /// acceleration Ω̇ [rad/s²].
    pub fn force(&self, angle: f64, omega: f64, omega_dot: f64) -> (f64, f64) {
        let (s, c) = angle.sin_cos();
        match *self {
            Unbalance::Force(f) => (f * c, f * s),
            Unbalance::MassEccentricity(me) => {
                let (radial, tangential) = (me * omega * omega, me * omega_dot);
                (radial * c + tangential * s, radial * s - tangential * c)
            }
        }
    }
}

//! Links: the kinematics that turn positions into gaps and constraint rows W, kept apart from
//! the force laws (MBSim's link/law split). The solver only sees [`Constraint`]s.

use super::laws::SetValuedLaw;

/// A sparse row of Wᵀ: ġ = Σ coeff·u[dof] (at most four entries).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SparseRow {
    len: usize,
    dofs: [usize; 4],
    coeffs: [f64; 4],
}

impl SparseRow {
    /// A row from (dof, coefficient) pairs; panics on more than four (a programming error).
    pub fn new(entries: &[(usize, f64)]) -> Self {
        assert!(entries.len() <= 4, "a sparse row holds at most four entries");
        let mut row = Self::default();
        for &(d, c) in entries {
            row.dofs[row.len] = d;
            row.coeffs[row.len] = c;
            row.len += 1;
        }
        row
    }

    /// The DOFs of the row, in entry order.
    pub fn dofs(&self) -> &[usize] {
        &self.dofs[..self.len]
    }

    /// The (dof, coefficient) pairs.
    pub fn entries(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        self.dofs[..self.len].iter().copied().zip(self.coeffs[..self.len].iter().copied())
    }

    /// w · x.
    #[inline]
    pub fn dot(&self, x: &[f64]) -> f64 {
        self.entries().fold(0.0, |s, (d, c)| s + c * x[d])
    }
}

/// What a link says about the current positions: its law, its gap and its rows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Constraint {
    /// The set-valued law.
    pub law: SetValuedLaw,
    /// Normal gap g_N [m]; `None` for a law that is always active.
    pub gap: Option<f64>,
    /// Rows of Wᵀ: [normal, tangent] for contact with friction, [row, -] otherwise.
    pub rows: [SparseRow; 2],
    /// Rheonomic terms w̃ of each row [m/s]: ġ = Wᵀ u + w̃.
    pub rheonomic: [f64; 2],
}

/// The scleronomic and rheonomic context a link is evaluated in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkInput<'a> {
    /// Generalised positions q.
    pub q: &'a [f64],
    /// Prescribed spin Ω [rad/s].
    pub spin: f64,
}

/// A link between bodies; evaluated at the midpoint of each step and after it (projection).
pub trait Link: std::fmt::Debug + Send {
    /// Name used in errors and statistics.
    fn name(&self) -> &str;
    /// The constraint at these positions.
    fn constraint(&self, input: &LinkInput) -> Constraint;
    /// Every DOF the link reads or acts on: its gap and its rows use these entries of q only,
    /// so the stepper keeps them physical (docs/numerics.md, "Free flight in modal coordinates").
    fn dofs(&self) -> Vec<usize>;

    /// Only the gap at these positions (`None` at every position: an always-active law); a cheap
    /// test before [`Link::constraint`], which the stepper calls for closed links only.
    fn gap(&self, input: &LinkInput) -> Option<f64> {
        self.constraint(input).gap
    }

    /// (w_N, g0) when the gap is g_N = w_N · q + g0 at every position, with [`Link::gap`]
    /// computing exactly that (`w_N.dot(q) + g0`): the stepper then evaluates it in line.
    fn linear_gap(&self) -> Option<(SparseRow, f64)> {
        None
    }
}

/// The rotor's aux disc (radius R) inside the ring (radius R + δ0), docs/model.md.
///
/// With r_N = r_rotor − r_ring, e_n = r_N/|r_N|, e_t = ẑ × e_n: g_N = δ0 − |r_N|,
/// ġ_N = −ṙ_N·e_n, ġ_T = ṙ_N·e_t + Ω R (the ring does not spin).
#[derive(Debug, Clone, PartialEq)]
pub struct RingContact {
    /// Name of the link.
    pub name: String,
    /// DOF indices of the rotor centre (x, y) in the aux plane.
    pub rotor: (usize, usize),
    /// DOF indices of the ring centre (x, y), `None` for a ring fixed at the origin.
    pub ring: Option<(usize, usize)>,
    /// Radial clearance δ0 [m].
    pub clearance: f64,
    /// Contact radius R of the disc [m].
    pub radius: f64,
    /// Coulomb coefficient μ [-].
    pub mu: f64,
    /// Newton restitution ε [-].
    pub restitution: f64,
}

impl RingContact {
    /// r_N = r_rotor − r_ring [m].
    pub fn relative_position(&self, q: &[f64]) -> (f64, f64) {
        let (rx, ry) = (q[self.rotor.0], q[self.rotor.1]);
        match self.ring {
            Some((ax, ay)) => (rx - q[ax], ry - q[ay]),
            None => (rx, ry),
        }
    }
}

impl Link for RingContact {
    fn name(&self) -> &str {
        &self.name
    }

    fn dofs(&self) -> Vec<usize> {
        let mut dofs = vec![self.rotor.0, self.rotor.1];
        dofs.extend(self.ring.iter().flat_map(|&(x, y)| [x, y]));
        dofs
    }

    fn gap(&self, input: &LinkInput) -> Option<f64> {
        let (x, y) = self.relative_position(input.q);
        Some(self.clearance - (x * x + y * y).sqrt())
    }

    fn constraint(&self, input: &LinkInput) -> Constraint {
        let (x, y) = self.relative_position(input.q);
        // sqrt(x² + y²) rather than libm's hypot: no overflow is possible at these scales, and
        // it costs a tenth.
        let r = (x * x + y * y).sqrt();
        // At the exact centre the direction is undefined; the gap is δ0 there, far from closed.
        let (nx, ny) = if r > 0.0 { (x / r, y / r) } else { (1.0, 0.0) };
        let (tx, ty) = (-ny, nx);
        let (ix, iy) = self.rotor;
        let (normal, tangent) = match self.ring {
            Some((ax, ay)) => (
                SparseRow::new(&[(ix, -nx), (iy, -ny), (ax, nx), (ay, ny)]),
                SparseRow::new(&[(ix, tx), (iy, ty), (ax, -tx), (ay, -ty)]),
            ),
            None => (SparseRow::new(&[(ix, -nx), (iy, -ny)]), SparseRow::new(&[(ix, tx), (iy, ty)])),
        };
        Constraint {
            law: SetValuedLaw::UnilateralFriction { mu: self.mu, restitution: self.restitution },
            gap: Some(self.clearance - r),
            rows: [normal, tangent],
            rheonomic: [0.0, input.spin * self.radius],
        }
    }
}

/// A contact whose gap is linear in q: g_N = w_N·q + g0, with optional friction on a tangent row
/// (a point on a plane, a stop, a block on a belt).
#[derive(Debug, Clone, PartialEq)]
pub struct LinearContact {
    /// Name of the link.
    pub name: String,
    /// Gap gradient w_N (= normal row).
    pub normal: SparseRow,
    /// g0 [m].
    pub gap_offset: f64,
    /// Tangent row and its rheonomic slip term (e.g. −v_belt) [m/s]; `None`: frictionless.
    pub tangent: Option<(SparseRow, f64)>,
    /// Coulomb coefficient μ [-] (ignored without a tangent).
    pub mu: f64,
    /// Newton restitution ε [-].
    pub restitution: f64,
}

impl Link for LinearContact {
    fn name(&self) -> &str {
        &self.name
    }

    fn dofs(&self) -> Vec<usize> {
        let mut dofs = self.normal.dofs().to_vec();
        dofs.extend(self.tangent.iter().flat_map(|(row, _)| row.dofs().iter().copied()));
        dofs
    }

    fn gap(&self, input: &LinkInput) -> Option<f64> {
        Some(self.normal.dot(input.q) + self.gap_offset)
    }

    fn linear_gap(&self) -> Option<(SparseRow, f64)> {
        Some((self.normal, self.gap_offset))
    }

    fn constraint(&self, input: &LinkInput) -> Constraint {
        let gap = Some(self.normal.dot(input.q) + self.gap_offset);
        match self.tangent {
            Some((row, slip)) => Constraint {
                law: SetValuedLaw::UnilateralFriction { mu: self.mu, restitution: self.restitution },
                gap,
                rows: [self.normal, row],
                rheonomic: [0.0, slip],
            },
            None => Constraint {
                law: SetValuedLaw::Unilateral { restitution: self.restitution },
                gap,
                rows: [self.normal, SparseRow::default()],
                rheonomic: [0.0, 0.0],
            },
        }
    }
}

/// Bilateral Coulomb friction with a fixed force bound on one row (a preloaded guidance).
#[derive(Debug, Clone, PartialEq)]
pub struct LinearFriction {
    /// Name of the link.
    pub name: String,
    /// Slip row.
    pub row: SparseRow,
    /// Friction force bound F_max [N].
    pub force_limit: f64,
}

impl Link for LinearFriction {
    fn name(&self) -> &str {
        &self.name
    }

    fn dofs(&self) -> Vec<usize> {
        self.row.dofs().to_vec()
    }

    fn gap(&self, _input: &LinkInput) -> Option<f64> {
        None
    }

    fn constraint(&self, _input: &LinkInput) -> Constraint {
        Constraint {
            law: SetValuedLaw::BilateralFriction { force_limit: self.force_limit },
            gap: None,
            rows: [self.row, SparseRow::default()],
            rheonomic: [0.0, 0.0],
        }
    }
}

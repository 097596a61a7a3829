//! Fixed-point iteration on prox functions, Gauss–Seidel over the laws (MBSim's
//! `FixedPointSingle`, docs/numerics.md, step 4), on the Delassus problem ξ = b + G Λ.

use crate::linalg::{Count, Fixed};

use super::laws::{friction_fulfilled, normal_fulfilled, prox_friction, prox_normal, SetValuedLaw};

/// Tolerances and iteration limits of the prox solver.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverParameters {
    /// gdTol: tolerance on relative velocities [m/s] (default `1e-10`).
    pub velocity_tolerance: f64,
    /// LaTol: tolerance on impulses [N s] (default `1e-10`).
    pub impulse_tolerance: f64,
    /// maxIter: iterations before a step is an error (default `10000`).
    pub max_iterations: usize,
    /// α in r = α/G_ii, 0 < α < 2 (default `1.0`).
    pub r_factor: f64,
    /// Iterations between reductions of r (×0.9) on rows that are not diagonally dominant
    /// (default `50`).
    pub r_decrease_interval: usize,
    /// gd_limit: approach speed below which no restitution is applied [m/s] (default `1e-2`).
    pub restitution_velocity_limit: f64,
}

impl Default for SolverParameters {
    fn default() -> Self {
        Self {
            velocity_tolerance: 1e-10,
            impulse_tolerance: 1e-10,
            max_iterations: 10_000,
            r_factor: 1.0,
            r_decrease_interval: 50,
            restitution_velocity_limit: 1e-2,
        }
    }
}

/// A law of the current problem and the index of its first row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActiveLaw {
    /// The law.
    pub law: SetValuedLaw,
    /// Index of its first row in the problem.
    pub first_row: usize,
}

/// The solver did not fulfil every law within `max_iterations`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NotConverged {
    /// Index (into the active laws) of the first law still violated.
    pub law: usize,
    /// Iterations done.
    pub iterations: usize,
    /// Its relative velocity ξ [m/s] (first row).
    pub velocity: f64,
    /// Its impulse Λ [N s] (first row).
    pub impulse: f64,
}

/// Buffers of one Delassus problem with `rows` rows: G (row-major), b, ġ before the step, Λ.
#[derive(Debug, Clone, Default)]
pub struct DelassusProblem {
    /// Number of rows in use.
    pub rows: usize,
    /// Delassus matrix G = Wᵀ S⁻¹ W, row-major `rows × rows`.
    pub delassus: Vec<f64>,
    /// Free relative velocities b = Wᵀ u_free + w̃ [m/s].
    pub free_velocity: Vec<f64>,
    /// Relative velocities before the step, ġ⁻ = Wᵀ u_n + w̃ [m/s] (Newton's law).
    pub velocity_before: Vec<f64>,
    /// Impulses Λ [N s]: warm start in, solution out.
    pub impulse: Vec<f64>,
    r: Vec<f64>,
    unsure: Vec<bool>,
    restitution: Vec<f64>,
}

impl DelassusProblem {
    /// Resizes for `rows` rows without shrinking the allocation.
    pub fn reset(&mut self, rows: usize) {
        // Persistent contact keeps the rows from step to step: nothing to resize.
        if rows == self.rows && self.delassus.len() == rows * rows {
            return;
        }
        self.rows = rows;
        self.delassus.resize(rows * rows, 0.0);
        for v in
            [&mut self.free_velocity, &mut self.velocity_before, &mut self.impulse, &mut self.r, &mut self.restitution]
        {
            v.resize(rows, 0.0);
        }
        self.unsure.resize(rows, false);
    }

    /// ξ_i = b_i + Σ_j G_ij Λ_j, summed in j order, over `m` rows.
    #[inline(always)]
    fn xi(&self, m: impl Count, i: usize) -> f64 {
        let m = m.get();
        let (row, impulse) = (&self.delassus[i * m..(i + 1) * m], &self.impulse[..m]);
        let mut s = self.free_velocity[i];
        for (g, l) in row.iter().zip(impulse) {
            s += g * l;
        }
        s
    }

    /// Solves for Λ; returns the number of iterations.
    pub fn solve(&mut self, laws: &[ActiveLaw], dt: f64, p: &SolverParameters) -> Result<usize, NotConverged> {
        // The rig's problems have one to four rows: their loops unrolled, the same operations.
        match self.rows {
            1 => self.solve_in(Fixed::<1>, laws, dt, p),
            2 => self.solve_in(Fixed::<2>, laws, dt, p),
            3 => self.solve_in(Fixed::<3>, laws, dt, p),
            4 => self.solve_in(Fixed::<4>, laws, dt, p),
            m => self.solve_in(m, laws, dt, p),
        }
    }

    #[inline(always)]
    fn solve_in(
        &mut self,
        rows: impl Count,
        laws: &[ActiveLaw],
        dt: f64,
        p: &SolverParameters,
    ) -> Result<usize, NotConverged> {
        let m = rows.get();
        for i in 0..m {
            let row = &self.delassus[i * m..(i + 1) * m];
            let diag = row[i];
            let off: f64 = row.iter().enumerate().filter(|&(j, _)| j != i).map(|(_, g)| g.abs()).sum();
            self.r[i] = p.r_factor / diag;
            self.unsure[i] = diag <= off;
        }
        for law in laws {
            let i = law.first_row;
            self.restitution[i] = law.law.effective_restitution(self.velocity_before[i], p.restitution_velocity_limit);
        }
        for iteration in 1..=p.max_iterations {
            for law in laws {
                let i = law.first_row;
                match law.law {
                    SetValuedLaw::UnilateralFriction { mu, .. } => {
                        let xi_n = self.xi(rows, i) + self.restitution[i] * self.velocity_before[i];
                        self.impulse[i] = prox_normal(self.impulse[i] - self.r[i] * xi_n);
                        let xi_t = self.xi(rows, i + 1);
                        let limit = mu * self.impulse[i];
                        self.impulse[i + 1] = prox_friction(self.impulse[i + 1] - self.r[i + 1] * xi_t, limit);
                    }
                    SetValuedLaw::Unilateral { .. } => {
                        let xi_n = self.xi(rows, i) + self.restitution[i] * self.velocity_before[i];
                        self.impulse[i] = prox_normal(self.impulse[i] - self.r[i] * xi_n);
                    }
                    SetValuedLaw::BilateralFriction { force_limit } => {
                        let xi_t = self.xi(rows, i);
                        self.impulse[i] = prox_friction(self.impulse[i] - self.r[i] * xi_t, force_limit * dt);
                    }
                }
            }
            match self.first_violated(rows, laws, dt, p) {
                None => return Ok(iteration),
                Some(k) if iteration == p.max_iterations => {
                    let i = laws[k].first_row;
                    return Err(NotConverged {
                        law: k,
                        iterations: iteration,
                        velocity: self.xi(rows, i),
                        impulse: self.impulse[i],
                    });
                }
                Some(_) => {}
            }
            if iteration % p.r_decrease_interval == 0 {
                for i in 0..m {
                    if self.unsure[i] {
                        self.r[i] *= 0.9;
                    }
                }
            }
        }
        Ok(p.max_iterations)
    }

    #[inline(always)]
    fn first_violated(&self, rows: impl Count, laws: &[ActiveLaw], dt: f64, p: &SolverParameters) -> Option<usize> {
        let (gd, la) = (p.velocity_tolerance, p.impulse_tolerance);
        laws.iter().position(|law| {
            let i = law.first_row;
            match law.law {
                SetValuedLaw::UnilateralFriction { mu, .. } => {
                    let xi_n = self.xi(rows, i) + self.restitution[i] * self.velocity_before[i];
                    !normal_fulfilled(xi_n, self.impulse[i], gd, la)
                        || !friction_fulfilled(self.xi(rows, i + 1), self.impulse[i + 1], mu * self.impulse[i], gd, la)
                }
                SetValuedLaw::Unilateral { .. } => {
                    let xi_n = self.xi(rows, i) + self.restitution[i] * self.velocity_before[i];
                    !normal_fulfilled(xi_n, self.impulse[i], gd, la)
                }
                SetValuedLaw::BilateralFriction { force_limit } => {
                    !friction_fulfilled(self.xi(rows, i), self.impulse[i], force_limit * dt, gd, la)
                }
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn problem(g: &[f64], b: &[f64]) -> DelassusProblem {
        let mut p = DelassusProblem::default();
        p.reset(b.len());
        p.delassus.copy_from_slice(g);
        p.free_velocity.copy_from_slice(b);
        p
    }

    #[test]
    fn sticking_contact_stops_both_velocities() {
        // Approaching at 1 m/s, sliding at 0.1 m/s, μ large enough to stick.
        let mut p = problem(&[2.0, 0.1, 0.1, 3.0], &[-1.0, 0.1]);
        let law = SetValuedLaw::UnilateralFriction { mu: 1.0, restitution: 0.0 };
        p.solve(&[ActiveLaw { law, first_row: 0 }], 1e-3, &SolverParameters::default()).unwrap();
        let xi_n = p.xi(2, 0);
        let xi_t = p.xi(2, 1);
        assert!(xi_n.abs() < 1e-10 && xi_t.abs() < 1e-10);
        // Sticking is the linear solve G Λ = −b: Λ = (3.01, −0.3)/5.99.
        let det = 2.0 * 3.0 - 0.1 * 0.1;
        let exact = [(3.0 * 1.0 - 0.1 * -0.1) / det, (2.0 * -0.1 - 0.1 * 1.0) / det];
        assert!((p.impulse[0] - exact[0]).abs() < 1e-10 && (p.impulse[1] - exact[1]).abs() < 1e-10, "{:?}", p.impulse);
    }

    #[test]
    fn sliding_contact_takes_the_coulomb_bound() {
        let mut p = problem(&[1.0, 0.0, 0.0, 1.0], &[-1.0, 5.0]);
        let law = SetValuedLaw::UnilateralFriction { mu: 0.3, restitution: 0.0 };
        p.solve(&[ActiveLaw { law, first_row: 0 }], 1e-3, &SolverParameters::default()).unwrap();
        assert!((p.impulse[0] - 1.0).abs() < 1e-12);
        assert!((p.impulse[1] + 0.3).abs() < 1e-12);
    }

    #[test]
    fn separating_contact_has_no_impulse() {
        let mut p = problem(&[1.0], &[0.5]);
        p.impulse[0] = 3.0;
        let law = SetValuedLaw::Unilateral { restitution: 0.0 };
        p.solve(&[ActiveLaw { law, first_row: 0 }], 1e-3, &SolverParameters::default()).unwrap();
        assert_eq!(p.impulse[0], 0.0);
    }

    /// A problem the iteration cannot finish within its budget is an error naming the law still
    /// violated and its state; with the default budget the same problem converges, to the
    /// sticking-or-sliding solution of the closed form.
    #[test]
    fn a_non_converging_problem_is_an_error() {
        let law = SetValuedLaw::UnilateralFriction { mu: 0.3, restitution: 0.0 };
        let laws = [ActiveLaw { law, first_row: 0 }];
        let mut p = problem(&[1.0, 0.0, 0.0, 1.0], &[-1.0, 5.0]);
        let params = SolverParameters { max_iterations: 1, r_factor: 0.1, ..Default::default() };
        let err = p.solve(&laws, 1e-3, &params).unwrap_err();
        assert_eq!((err.law, err.iterations), (0, 1));
        // After one damped step (r = 0.1) the normal impulse is 0.1 of the 1.0 it needs.
        assert!((err.impulse - 0.1).abs() < 1e-12, "{err:?}");
        assert!((err.velocity + 0.9).abs() < 1e-12, "{err:?}");
        let mut p = problem(&[1.0, 0.0, 0.0, 1.0], &[-1.0, 5.0]);
        p.solve(&laws, 1e-3, &SolverParameters { r_factor: 0.1, ..Default::default() }).unwrap();
        // G = I: Λ_N = 1 stops the approach, the slip of 5 m/s saturates friction at −μ Λ_N.
        assert!((p.impulse[0] - 1.0).abs() < 1e-9 && (p.impulse[1] + 0.3).abs() < 1e-9, "{:?}", &p.impulse[..2]);
    }

    proptest::proptest! {
        /// The unrolled solves of one to four rows take the same steps as the loop over a row
        /// count known at run time: the same iterations and the same bits of Λ, for a normal
        /// law with friction and bilateral friction rows on a diagonally dominant G.
        #[test]
        fn the_unrolled_solves_give_the_loops_bits(
            m in 1usize..=4,
            g in proptest::collection::vec(-1.0f64..1.0, 16),
            b in proptest::collection::vec(-1.0f64..1.0, 4),
            warm in proptest::collection::vec(0.0f64..0.1, 4),
        ) {
            let mut delassus: Vec<f64> = (0..m * m).map(|k| g[k] * 0.2).collect();
            for i in 0..m {
                delassus[i * m + i] = 2.0 + g[i].abs();
            }
            let friction = SetValuedLaw::UnilateralFriction { mu: 0.3, restitution: 0.0 };
            let mut laws = if m >= 2 { vec![ActiveLaw { law: friction, first_row: 0 }] } else { Vec::new() };
            let guided = SetValuedLaw::BilateralFriction { force_limit: 50.0 };
            laws.extend((laws.len() * 2..m).map(|first_row| ActiveLaw { law: guided, first_row }));
            let solved = [true, false].map(|unrolled| {
                let mut p = problem(&delassus, &b[..m]);
                p.impulse.copy_from_slice(&warm[..m]);
                let parameters = SolverParameters::default();
                let iterations = if unrolled { p.solve(&laws, 1e-3, &parameters) } else { p.solve_in(m, &laws, 1e-3, &parameters) };
                (iterations.map_err(|e| e.iterations), p.impulse.iter().map(|x| x.to_bits()).collect::<Vec<_>>())
            });
            proptest::prop_assert_eq!(&solved[0], &solved[1]);
        }
    }
}

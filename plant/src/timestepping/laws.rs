//! Steps 3, 4 and 6 of a Moreau–Jean step (docs/numerics.md): the active set at the midpoint,
//! the Delassus problem and its prox solution, and the drift projection. Everything here lives
//! on the live DOFs (the dense DOFs and the DOFs links read), indexed by their position in
//! `MoreauJean::live`: S⁻¹ w and M⁻¹ w of a row are vectors of that length.

use super::{LinkImpulse, MoreauJean, StepError};
use crate::contact::{ActiveLaw, LinkInput, SparseRow};
use crate::linalg::axpy;

/// Σ c · x[at[d]] over the row's entries, in entry order (the bits of `SparseRow::dot` on the
/// full vector).
#[inline]
fn dot_live(row: &SparseRow, x: &[f64], at: &[usize]) -> f64 {
    row.entries().fold(0.0, |s, (d, c)| s + c * x[at[d]])
}

impl MoreauJean {
    /// S⁻¹ and M⁻¹ on the live DOFs, column by column (`live × live`), from the operators.
    pub(super) fn live_operators(&mut self) {
        let (n, l) = (self.q.len(), self.live.len());
        let (s_inv, m_inv) = (self.ops.s_inv.as_slice(), self.mass_inv.as_slice());
        for (j, &dj) in self.live.iter().enumerate() {
            for (i, &di) in self.live.iter().enumerate() {
                self.s_inv_live[j * l + i] = s_inv[dj * n + di];
                self.mass_inv_live[j * l + i] = m_inv[dj * n + di];
            }
        }
    }

    /// Collects the closed links at the midpoint, builds G = Wᵀ S⁻¹ W and b, and solves for Λ.
    pub(super) fn solve_laws(&mut self, omega: f64, t_n: f64) -> Result<(), StepError> {
        let n = self.q.len();
        self.active_links.clear();
        self.laws.clear();
        self.rows.clear();
        self.rheonomic.clear();
        let input = LinkInput { q: &self.qu[..n], spin: omega };
        for (index, link) in self.links.iter().enumerate() {
            if link.gap(&input).is_some_and(|g| g > self.params.gap_tolerance) {
                self.results[index] = LinkImpulse::default();
                continue;
            }
            let c = link.constraint(&input);
            let first_row = self.rows.len();
            for r in 0..c.law.rows() {
                self.rows.push(c.rows[r]);
                self.rheonomic.push(c.rheonomic[r]);
            }
            self.active_links.push(index);
            self.laws.push(ActiveLaw { law: c.law, first_row });
        }
        let m = self.rows.len();
        if m == 0 {
            return Ok(());
        }
        self.stats.steps_with_laws += 1;
        self.problem.reset(m);
        // S⁻¹ w for each row on the live DOFs, then G and b.
        let l = self.live.len();
        for (r, row) in self.rows.iter().enumerate() {
            let out = &mut self.s_inv_w[r * l..(r + 1) * l];
            out.fill(0.0);
            for (d, c) in row.entries() {
                let at = self.live_at[d];
                axpy(out, c, &self.s_inv_live[at * l..(at + 1) * l]);
            }
        }
        for (i, row) in self.rows.iter().enumerate() {
            for j in 0..m {
                self.problem.delassus[i * m + j] = dot_live(row, &self.s_inv_w[j * l..(j + 1) * l], &self.live_at);
            }
            let w_tilde = self.rheonomic[i];
            self.problem.free_velocity[i] = row.dot(&self.u_free) + w_tilde;
            self.problem.velocity_before[i] = row.dot(&self.u) + w_tilde;
        }
        // Warm start from each link's impulses of its last active step.
        for (&index, law) in self.active_links.iter().zip(&self.laws) {
            for r in 0..law.law.rows() {
                self.problem.impulse[law.first_row + r] = self.results[index].impulse[r];
            }
        }
        let solved = self.problem.solve(&self.laws, self.params.dt, &self.params.solver);
        match solved {
            Ok(iterations) => {
                self.stats.iterations += iterations as u64;
                self.stats.max_iterations = self.stats.max_iterations.max(iterations);
            }
            Err(e) => {
                return Err(StepError::NotConverged {
                    time: t_n,
                    step: self.step,
                    link: self.links[self.active_links[e.law]].name().to_string(),
                    iterations: e.iterations,
                    velocity: e.velocity,
                    impulse: e.impulse,
                })
            }
        }
        for (&index, law) in self.active_links.iter().zip(&self.laws) {
            let mut impulse = [0.0; 2];
            for (r, value) in impulse.iter_mut().enumerate().take(law.law.rows()) {
                *value = self.problem.impulse[law.first_row + r];
            }
            self.results[index] = LinkImpulse { active: true, impulse };
        }
        Ok(())
    }

    /// Which links a projection of each link moves: `couples[a * links + b]` when M⁻¹ couples
    /// a DOF of link a to a DOF of link b (b ≠ a).
    pub(super) fn projection_couples(&self) -> Vec<bool> {
        let dofs: Vec<Vec<usize>> = self.links.iter().map(|l| l.dofs()).collect();
        let k = dofs.len();
        let mut couples = vec![false; k * k];
        for a in 0..k {
            for b in (0..k).filter(|&b| b != a) {
                couples[a * k + b] = dofs[a].iter().any(|&i| dofs[b].iter().any(|&j| self.mass_inv[(j, i)] != 0.0));
            }
        }
        couples
    }

    /// Mass-weighted projection of every penetrated unilateral link: Δq = −g M⁻¹w / (wᵀM⁻¹w),
    /// in up to three sweeps. A sweep looks again only at the links whose DOFs a projection has
    /// moved since they were last looked at. A link is not looked at again for its own
    /// projection: that is exact to second order in Δq (docs/numerics.md, "Drift projection").
    pub(super) fn project(&mut self, omega: f64) {
        let (l, k) = (self.live.len(), self.links.len());
        let mut projected = false;
        self.unchecked.fill(true);
        for _sweep in 0..3 {
            let mut any = false;
            for (a, link) in self.links.iter().enumerate() {
                if !std::mem::take(&mut self.unchecked[a]) {
                    continue;
                }
                let input = LinkInput { q: &self.q, spin: omega };
                let Some(gap) = link.gap(&input).filter(|&g| g < 0.0) else {
                    continue;
                };
                let w = link.constraint(&input).rows[0];
                // M⁻¹ w on the live DOFs.
                let m_inv_w = &mut self.m_inv_w;
                m_inv_w.fill(0.0);
                for (d, coeff) in w.entries() {
                    let at = self.live_at[d];
                    axpy(m_inv_w, coeff, &self.mass_inv_live[at * l..(at + 1) * l]);
                }
                let weight = dot_live(&w, m_inv_w, &self.live_at);
                let scale = -gap / weight;
                for (&i, &x) in self.live.iter().zip(m_inv_w.iter()) {
                    self.q[i] += scale * x;
                }
                for b in &mut self.modal {
                    b.shift(w.entries().map(|(d, coeff)| (d, scale * coeff)));
                }
                for (b, &moved) in self.projection_couples[a * k..(a + 1) * k].iter().enumerate() {
                    self.unchecked[b] |= moved;
                }
                any = true;
            }
            if !any {
                break;
            }
            projected = true;
        }
        if projected {
            self.stats.projections += 1;
        }
    }
}

//! Steps 3, 4 and 6 of a Moreau–Jean step (docs/numerics.md): the active set at the midpoint,
//! the Delassus problem and its prox solution, and the drift projection. Everything here lives
//! on the live DOFs (the dense DOFs and the DOFs links read): vectors over them, indexed by
//! their position in `MoreauJean::live` and padded with zeros to whole lanes of four
//! ([`LiveSpace`]), so that S⁻¹ w, G = Wᵀ S⁻¹ W and b are lane-wide products.

use super::gaps::{Gap, LinkSet};
use super::kernels::{axpy_lanes, dot_lanes, zero_lanes};
use super::{LinkImpulse, MoreauJean, StepError};
use crate::contact::{ActiveLaw, LinkInput};

/// Buffers over the live DOFs, each `width` long: the live DOFs rounded up to four.
#[derive(Debug, Clone, Default)]
pub(super) struct LiveSpace {
    /// Length of every vector [-].
    width: usize,
    /// S⁻¹ restricted to the live DOFs, one column of `width` per live DOF.
    s_inv: Vec<f64>,
    /// M⁻¹ restricted to the live DOFs, one column of `width` per live DOF.
    mass_inv: Vec<f64>,
    /// w of each active row, row after row.
    rows: Vec<f64>,
    /// S⁻¹ w of each active row, row after row.
    s_inv_w: Vec<f64>,
    /// u_free on the live DOFs, u_{n+1} once step 5 has added the impulses' response; u_n; W Λ.
    u_free: Vec<f64>,
    u: Vec<f64>,
    impulse: Vec<f64>,
    /// M⁻¹ w of the projected row.
    m_inv_w: Vec<f64>,
}

impl LiveSpace {
    /// Buffers for `live` DOFs and at most `rows` active rows.
    pub(super) fn new(live: usize, rows: usize) -> Self {
        let width = live.div_ceil(4) * 4;
        Self {
            width,
            s_inv: vec![0.0; live * width],
            mass_inv: vec![0.0; live * width],
            rows: vec![0.0; rows * width],
            s_inv_w: vec![0.0; rows * width],
            u_free: vec![0.0; width],
            u: vec![0.0; width],
            impulse: vec![0.0; width],
            m_inv_w: vec![0.0; width],
        }
    }

    /// Column `at` of a matrix over the live DOFs.
    fn column(matrix: &[f64], width: usize, at: usize) -> &[f64] {
        &matrix[at * width..(at + 1) * width]
    }

    /// Row `r`'s slot in `rows` or `s_inv_w`.
    fn slot(&self, r: usize) -> std::ops::Range<usize> {
        r * self.width..(r + 1) * self.width
    }
}

impl MoreauJean {
    /// S⁻¹ and M⁻¹ on the live DOFs from the operators, in the columns of the read DOFs: the
    /// only ones the laws and the projection take (their rows' entries are links' DOFs).
    pub(super) fn live_operators(&mut self) {
        let (n, w) = (self.q.len(), self.space.width);
        for &dj in &self.read {
            let j = self.live_at[dj];
            let (s_inv, m_inv) = (self.ops.s_inv.column(dj), &self.mass_inv.as_slice()[dj * n..(dj + 1) * n]);
            for (i, &di) in self.live.iter().enumerate() {
                self.space.s_inv[j * w + i] = s_inv[di];
                self.space.mass_inv[j * w + i] = m_inv[di];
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
        for (index, (link, gap)) in self.links.iter().zip(&self.gaps).enumerate() {
            if gap.at(link.as_ref(), &input).is_some_and(|g| g > self.params.gap_tolerance) {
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
        // w, S⁻¹ w of each row on the live DOFs, then G and b.
        let space = &mut self.space;
        for (&d, (uf, u)) in self.live.iter().zip(space.u_free.iter_mut().zip(space.u.iter_mut())) {
            (*uf, *u) = (self.u_free[d], self.u[d]);
        }
        let width = space.width;
        let slots = space.rows.chunks_exact_mut(width).zip(space.s_inv_w.chunks_exact_mut(width));
        for (row, (w, s_inv_w)) in self.rows.iter().zip(slots) {
            zero_lanes(w);
            zero_lanes(s_inv_w);
            for (d, c) in row.entries() {
                let at = self.live_at[d];
                w[at] += c;
                axpy_lanes(s_inv_w, c, LiveSpace::column(&space.s_inv, width, at));
            }
        }
        // Row by row over whole slots: G_ij = w_i · S⁻¹ w_j, b_i, ġ⁻_i.
        let (rows, s_inv_w) = (space.rows[..m * width].chunks_exact(width), &space.s_inv_w[..m * width]);
        let p = &mut self.problem;
        let per_row = p.delassus.chunks_exact_mut(m).zip(p.free_velocity.iter_mut().zip(p.velocity_before.iter_mut()));
        for ((w, (g_row, (b, before))), &w_tilde) in rows.zip(per_row).zip(&self.rheonomic) {
            for (g, s_inv_wj) in g_row.iter_mut().zip(s_inv_w.chunks_exact(width)) {
                *g = dot_lanes(w, s_inv_wj);
            }
            *b = dot_lanes(w, &space.u_free) + w_tilde;
            *before = dot_lanes(w, &space.u) + w_tilde;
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

    /// Which links a projection of each link moves: per link a, the unilateral links b ≠ a to
    /// whose DOFs M⁻¹ couples a DOF of a.
    pub(super) fn projection_couples(&self) -> Vec<LinkSet> {
        let dofs: Vec<Vec<usize>> = self.links.iter().map(|l| l.dofs()).collect();
        let k = dofs.len();
        let couples = |a: usize, b: usize| {
            b != a
                && self.gaps[b] != Gap::Never
                && dofs[a].iter().any(|&i| dofs[b].iter().any(|&j| self.mass_inv[(j, i)] != 0.0))
        };
        (0..k).map(|a| LinkSet::from_fn(k, |b| couples(a, b))).collect()
    }

    /// Mass-weighted projection of every penetrated unilateral link: Δq = −g M⁻¹w / (wᵀM⁻¹w),
    /// in up to three sweeps over the links in index order. A sweep looks again only at the
    /// links whose DOFs a projection has moved since they were last looked at. A link is not
    /// looked at again for its own projection: that is exact to first order, its residual
    /// O(|Δq|²/δ0) (docs/numerics.md, "Drift projection").
    pub(super) fn project(&mut self, omega: f64) {
        let mut projected = false;
        let mut unchecked = self.unilateral;
        for _sweep in 0..3 {
            let mut any = false;
            let mut from = 0;
            while let Some(a) = unchecked.take_from(from) {
                from = a + 1;
                let (link, input) = (self.links[a].as_ref(), LinkInput { q: &self.q, spin: omega });
                let Some(gap) = self.gaps[a].at(link, &input).filter(|&g| g < 0.0) else {
                    continue;
                };
                let w = link.constraint(&input).rows[0];
                // M⁻¹ w on the live DOFs.
                let space = &mut self.space;
                zero_lanes(&mut space.m_inv_w);
                for (d, coeff) in w.entries() {
                    let column = LiveSpace::column(&space.mass_inv, space.width, self.live_at[d]);
                    axpy_lanes(&mut space.m_inv_w, coeff, column);
                }
                let weight = w.entries().fold(0.0, |s, (d, c)| s + c * space.m_inv_w[self.live_at[d]]);
                let scale = -gap / weight;
                for (&i, &x) in self.live.iter().zip(&space.m_inv_w) {
                    self.q[i] += scale * x;
                }
                for b in &mut self.modal {
                    b.shift(w.entries().map(|(d, coeff)| (d, scale * coeff)));
                }
                unchecked.insert_all(self.projection_couples[a]);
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

    /// Step 5 on the live DOFs: u = u_free + Σ Λ_r S⁻¹ w_r, and W Λ into `generalised_impulse`
    /// for the modal blocks (overwritten on every live DOF).
    pub(super) fn apply_impulses(&mut self) {
        let space = &mut self.space;
        if self.rows.is_empty() {
            for &i in &self.live {
                self.u[i] = self.u_free[i];
            }
            return;
        }
        zero_lanes(&mut space.impulse);
        for r in 0..self.rows.len() {
            let lambda = self.problem.impulse[r];
            if lambda != 0.0 {
                let slot = space.slot(r);
                axpy_lanes(&mut space.u_free, lambda, &space.s_inv_w[slot.clone()]);
                axpy_lanes(&mut space.impulse, lambda, &space.rows[slot]);
            }
        }
        for (at, &i) in self.live.iter().enumerate() {
            self.u[i] = space.u_free[at];
            self.generalised_impulse[i] = space.impulse[at];
        }
    }
}

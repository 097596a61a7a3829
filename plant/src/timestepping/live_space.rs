//! Steps 3–6 of a Moreau–Jean step on the live space (docs/numerics.md): the active set at the
//! midpoint, the Delassus problem and its prox solution, the impulses' response, and the drift
//! projection. Everything here lives
//! on the live DOFs (the dense DOFs and the DOFs links read): vectors over them, indexed by
//! their position among the live DOFs and padded with zeros to whole lanes of four
//! ([`LiveSpace`]), so that S⁻¹ w, G = Wᵀ S⁻¹ W and b are lane-wide products.

use super::kernels::{axpy_lanes, dot_lanes, zero_lanes};
use super::{LinkImpulse, MoreauJean, StepError, StepOperators};
use crate::contact::{ActiveLaw, DelassusProblem, LinkInput, SparseRow};
use crate::linalg::{Count, Fixed};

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

    /// w and S⁻¹ w of each of m rows in its slot, then row by row over whole slots
    /// G_ij = w_i · S⁻¹ w_j, b_i = w_i · u_free + w̃_i and ġ⁻_i = w_i · u_n + w̃_i, the slots
    /// `lanes` lanes of four (`width`). The same operations for any counts; with constants the
    /// loops unroll and the slices' bounds are known.
    #[inline(always)]
    fn assemble(&mut self, m: impl Count, lanes: impl Count, rows: Rows, live_at: &[usize], p: &mut DelassusProblem) {
        let (m, width) = (m.get(), 4 * lanes.get());
        let slot = |r| slot(r, width);
        let (w_slots, s_inv_w_slots) = (&mut self.rows[..m * width], &mut self.s_inv_w[..m * width]);
        for (r, row) in rows.w[..m].iter().enumerate() {
            let (w, s_inv_w) = (&mut w_slots[slot(r)], &mut s_inv_w_slots[slot(r)]);
            zero_lanes(w);
            zero_lanes(s_inv_w);
            for (d, c) in row.entries() {
                let at = live_at[d];
                w[at] += c;
                axpy_lanes(s_inv_w, c, &self.s_inv[slot(at)]);
            }
        }
        let (u_free, u) = (&self.u_free[..width], &self.u[..width]);
        let (delassus, b, before) = (&mut p.delassus[..m * m], &mut p.free_velocity[..m], &mut p.velocity_before[..m]);
        for i in 0..m {
            let w = &w_slots[slot(i)];
            for j in 0..m {
                delassus[i * m + j] = dot_lanes(w, &s_inv_w_slots[slot(j)]);
            }
            b[i] = dot_lanes(w, u_free) + rows.rheonomic[i];
            before[i] = dot_lanes(w, u) + rows.rheonomic[i];
        }
    }

    /// u_free ← u_free + Σ Λ_r S⁻¹ w_r and `impulse` ← Σ Λ_r w_r over the rows with Λ_r ≠ 0, in
    /// row order, over `lanes` lanes of four (constant in the rig's case).
    #[inline(always)]
    fn add_responses(&mut self, lanes: impl Count, impulse: &[f64]) {
        let width = 4 * lanes.get();
        let (u_free, total) = (&mut self.u_free[..width], &mut self.impulse[..width]);
        zero_lanes(total);
        for (r, &lambda) in impulse.iter().enumerate() {
            if lambda != 0.0 {
                axpy_lanes(u_free, lambda, &self.s_inv_w[slot(r, width)]);
                axpy_lanes(total, lambda, &self.rows[slot(r, width)]);
            }
        }
    }

    /// M⁻¹ w on the live DOFs into `m_inv_w`, and wᵀ M⁻¹ w, over `lanes` lanes of four.
    #[inline(always)]
    fn mass_response(&mut self, lanes: impl Count, w: &SparseRow, live_at: &[usize]) -> f64 {
        let width = 4 * lanes.get();
        let m_inv_w = &mut self.m_inv_w[..width];
        zero_lanes(m_inv_w);
        for (d, coeff) in w.entries() {
            let at = live_at[d];
            axpy_lanes(m_inv_w, coeff, &self.mass_inv[slot(at, width)]);
        }
        w.entries().fold(0.0, |s, (d, c)| s + c * m_inv_w[live_at[d]])
    }
}

/// Slot `r` of vectors `width` long laid end to end: a row's w or S⁻¹ w, a live DOF's column.
#[inline(always)]
fn slot(r: usize, width: usize) -> std::ops::Range<usize> {
    r * width..(r + 1) * width
}

/// The active rows: W's rows and their rheonomic terms w̃ [m/s].
#[derive(Clone, Copy)]
struct Rows<'a> {
    w: &'a [SparseRow],
    rheonomic: &'a [f64],
}

impl StepOperators {
    /// S⁻¹ and M⁻¹ on the live DOFs from the operators, in the columns of the read DOFs: the
    /// only ones the laws and the projection take (their rows' entries are links' DOFs).
    pub(super) fn live_operators(&mut self) {
        let (n, w) = (self.mass_inv.nrows(), self.space.width);
        for &dj in &self.read {
            let j = self.live_at[dj];
            let (s_inv, m_inv) = (self.at_spin.s_inv.column(dj), &self.mass_inv.as_slice()[dj * n..(dj + 1) * n]);
            for (i, &di) in self.live.iter().enumerate() {
                self.space.s_inv[j * w + i] = s_inv[di];
                self.space.mass_inv[j * w + i] = m_inv[di];
            }
        }
    }
}

impl MoreauJean {
    /// Collects the closed links at the midpoint, builds G = Wᵀ S⁻¹ W and b, and solves for Λ.
    pub(super) fn solve_laws(&mut self, omega: f64, t_n: f64) -> Result<(), StepError> {
        let n = self.state.q.len();
        let (ops, scratch, state) = (&mut self.operators, &mut self.scratch, &mut self.state);
        scratch.active_links.clear();
        scratch.laws.clear();
        scratch.rows.clear();
        scratch.rheonomic.clear();
        let input = LinkInput { q: &scratch.qu[..n], spin: omega };
        for (index, (link, gap)) in self.links.iter().zip(&ops.gaps).enumerate() {
            if gap.at(link.as_ref(), &input).is_some_and(|g| g > self.params.gap_tolerance) {
                state.results[index] = LinkImpulse::default();
                continue;
            }
            let c = link.constraint(&input);
            let first_row = scratch.rows.len();
            for r in 0..c.law.rows() {
                scratch.rows.push(c.rows[r]);
                scratch.rheonomic.push(c.rheonomic[r]);
            }
            scratch.active_links.push(index);
            scratch.laws.push(ActiveLaw { law: c.law, first_row });
        }
        let m = scratch.rows.len();
        if m == 0 {
            return Ok(());
        }
        state.stats.steps_with_laws += 1;
        scratch.problem.reset(m);
        let space = &mut ops.space;
        for (&d, (uf, u)) in ops.live.iter().zip(space.u_free.iter_mut().zip(space.u.iter_mut())) {
            (*uf, *u) = (scratch.u_free[d], state.u[d]);
        }
        let (rows, live_at, p) =
            (Rows { w: &scratch.rows, rheonomic: &scratch.rheonomic }, &ops.live_at, &mut scratch.problem);
        // The rig's problems (one lane, one to four rows) with their counts constants.
        match (m, space.width) {
            (1, 4) => space.assemble(Fixed::<1>, Fixed::<1>, rows, live_at, p),
            (2, 4) => space.assemble(Fixed::<2>, Fixed::<1>, rows, live_at, p),
            (3, 4) => space.assemble(Fixed::<3>, Fixed::<1>, rows, live_at, p),
            (4, 4) => space.assemble(Fixed::<4>, Fixed::<1>, rows, live_at, p),
            (m, width) => space.assemble(m, width / 4, rows, live_at, p),
        }
        // Warm start from each link's impulses of its last active step.
        for (&index, law) in scratch.active_links.iter().zip(&scratch.laws) {
            for r in 0..law.law.rows() {
                scratch.problem.impulse[law.first_row + r] = state.results[index].impulse[r];
            }
        }
        let solved = scratch.problem.solve(&scratch.laws, self.params.dt, &self.params.solver);
        match solved {
            Ok(iterations) => {
                state.stats.iterations += iterations as u64;
                state.stats.max_iterations = state.stats.max_iterations.max(iterations);
            }
            Err(e) => {
                return Err(StepError::NotConverged {
                    time: t_n,
                    step: state.step,
                    link: self.links[scratch.active_links[e.law]].name().to_string(),
                    iterations: e.iterations,
                    velocity: e.velocity,
                    impulse: e.impulse,
                })
            }
        }
        for (&index, law) in scratch.active_links.iter().zip(&scratch.laws) {
            let mut impulse = [0.0; 2];
            for (r, value) in impulse.iter_mut().enumerate().take(law.law.rows()) {
                *value = scratch.problem.impulse[law.first_row + r];
            }
            state.results[index] = LinkImpulse { active: true, impulse };
        }
        Ok(())
    }

    /// Mass-weighted projection of every penetrated unilateral link: Δq = −g M⁻¹w / (wᵀM⁻¹w),
    /// in up to three sweeps over the links in index order. A sweep looks again only at the
    /// links whose DOFs a projection has moved since they were last looked at. A link is not
    /// looked at again for its own projection: that is exact to first order, its residual
    /// O(|Δq|²/δ0) (docs/numerics.md, "Drift projection").
    pub(super) fn project(&mut self, omega: f64) {
        let ops = &mut self.operators;
        let mut projected = false;
        let mut unchecked = ops.unilateral;
        for _sweep in 0..3 {
            let mut any = false;
            let mut from = 0;
            while let Some(a) = unchecked.take_from(from) {
                from = a + 1;
                let (link, input) = (self.links[a].as_ref(), LinkInput { q: &self.state.q, spin: omega });
                let Some(gap) = ops.gaps[a].at(link, &input).filter(|&g| g < 0.0) else {
                    continue;
                };
                let w = link.constraint(&input).rows[0];
                let space = &mut ops.space;
                let weight = match space.width {
                    4 => space.mass_response(Fixed::<1>, &w, &ops.live_at),
                    width => space.mass_response(width / 4, &w, &ops.live_at),
                };
                let scale = -gap / weight;
                for (&i, &x) in ops.live.iter().zip(&space.m_inv_w) {
                    self.state.q[i] += scale * x;
                }
                for b in self.flight.blocks_mut() {
                    b.shift(w.entries().map(|(d, coeff)| (d, scale * coeff)));
                }
                unchecked.insert_all(ops.projection_couples[a]);
                any = true;
            }
            if !any {
                break;
            }
            projected = true;
        }
        if projected {
            self.state.stats.projections += 1;
        }
    }

    /// Step 5 on the live DOFs: u = u_free + Σ Λ_r S⁻¹ w_r, and W Λ into `generalised_impulse`
    /// for the modal blocks (overwritten on every live DOF).
    pub(super) fn apply_impulses(&mut self) {
        let (ops, scratch, state) = (&mut self.operators, &mut self.scratch, &mut self.state);
        let space = &mut ops.space;
        if scratch.rows.is_empty() {
            for &i in &ops.live {
                state.u[i] = scratch.u_free[i];
            }
            return;
        }
        let impulse = &scratch.problem.impulse[..scratch.rows.len()];
        match space.width {
            4 => space.add_responses(Fixed::<1>, impulse),
            width => space.add_responses(width / 4, impulse),
        }
        for (at, &i) in ops.live.iter().enumerate() {
            state.u[i] = space.u_free[at];
            scratch.generalised_impulse[i] = space.impulse[at];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Bits of every vector the live-space kernels write.
    fn written(space: &LiveSpace, p: &DelassusProblem) -> Vec<u64> {
        let vectors = [&space.rows, &space.s_inv_w, &space.u_free, &space.impulse, &space.m_inv_w];
        let problem = [&p.delassus, &p.free_velocity, &p.velocity_before];
        vectors.into_iter().chain(problem).flat_map(|v| v.iter().map(|x| x.to_bits())).collect()
    }

    proptest! {
        /// The live-space kernels with their counts constants (one lane, one to four rows, the
        /// rig's dispatch in `solve_laws`, `apply_impulses` and `project`) write the bits of the
        /// same kernels over counts known at run time: rows of up to four entries on four live
        /// DOFs in any order, G, b, ġ⁻, the impulses' responses and a projection's M⁻¹ w.
        #[test]
        fn the_unrolled_kernels_give_the_loops_bits(
            m in 1usize..=4,
            matrices in proptest::collection::vec(-1.0f64..1.0, 32),
            vectors in proptest::collection::vec(-1.0f64..1.0, 12),
            entries in proptest::collection::vec(proptest::collection::vec((0..4usize, -1.0f64..1.0), 1..=4), 4),
            lambda in proptest::collection::vec(prop_oneof![Just(0.0), -1.0f64..1.0], 4),
        ) {
            let rows: Vec<SparseRow> = entries[..m].iter().map(|e| SparseRow::new(e)).collect();
            let live_at = [2, 0, 3, 1];
            let written_by = |unrolled: bool| {
                let mut space = LiveSpace::new(4, 4);
                space.s_inv.copy_from_slice(&matrices[..16]);
                space.mass_inv.copy_from_slice(&matrices[16..]);
                space.u_free.copy_from_slice(&vectors[..4]);
                space.u.copy_from_slice(&vectors[4..8]);
                let mut p = DelassusProblem::default();
                p.reset(m);
                let active = Rows { w: &rows, rheonomic: &vectors[8..8 + m] };
                let weight = if unrolled {
                    match m {
                        1 => space.assemble(Fixed::<1>, Fixed::<1>, active, &live_at, &mut p),
                        2 => space.assemble(Fixed::<2>, Fixed::<1>, active, &live_at, &mut p),
                        3 => space.assemble(Fixed::<3>, Fixed::<1>, active, &live_at, &mut p),
                        _ => space.assemble(Fixed::<4>, Fixed::<1>, active, &live_at, &mut p),
                    }
                    space.add_responses(Fixed::<1>, &lambda[..m]);
                    space.mass_response(Fixed::<1>, &rows[0], &live_at)
                } else {
                    space.assemble(m, 1, active, &live_at, &mut p);
                    space.add_responses(1, &lambda[..m]);
                    space.mass_response(1, &rows[0], &live_at)
                };
                let mut bits = written(&space, &p);
                bits.push(weight.to_bits());
                bits
            };
            prop_assert_eq!(written_by(true), written_by(false));
            // G against scalar loops in the documented order: S⁻¹ w summed entry by entry from
            // zero, each dot as (p0 + p1) + (p2 + p3) over the live positions.
            let dense = |row: &SparseRow, matrix: &[f64]| {
                let mut v = [0.0; 4];
                for (d, c) in row.entries() {
                    for (k, x) in v.iter_mut().enumerate() {
                        *x += c * matrix[4 * live_at[d] + k];
                    }
                }
                v
            };
            let identity: Vec<f64> = (0..16).map(|k| if k % 5 == 0 { 1.0 } else { 0.0 }).collect();
            let dot = |a: [f64; 4], b: [f64; 4]| (a[0] * b[0] + a[1] * b[1]) + (a[2] * b[2] + a[3] * b[3]);
            let mut space = LiveSpace::new(4, 4);
            space.s_inv.copy_from_slice(&matrices[..16]);
            let mut p = DelassusProblem::default();
            p.reset(m);
            space.assemble(m, 1, Rows { w: &rows, rheonomic: &vectors[8..8 + m] }, &live_at, &mut p);
            for i in 0..m {
                for j in 0..m {
                    let (w, s_inv_w) = (dense(&rows[i], &identity), dense(&rows[j], &matrices[..16]));
                    prop_assert_eq!(p.delassus[i * m + j].to_bits(), dot(w, s_inv_w).to_bits(), "G[{}, {}]", i, j);
                }
            }
        }
    }
}

//! The free-flight map of a block of coupled DOFs in its modal coordinates (docs/numerics.md,
//! "Free flight in modal coordinates"). The block's state (q, u) lives as modal coordinates.
//! The physical values are rebuilt only at the DOFs a link or a force reads, and in full on request.

use nalgebra::{Complex, DMatrix, DVector};

use super::kernels::{add_terms_finite, dot, dot2, Rotation};
use super::modal::Decompositions;
use crate::linalg::axpy;

type C64 = Complex<f64>;

/// The DOFs of each block of the system: DOFs joined by a nonzero entry of M, C, G or K, each
/// block ascending, blocks ordered by their first DOF.
pub fn coupled_blocks(matrices: &[&DMatrix<f64>]) -> Vec<Vec<usize>> {
    fn find(root: &mut [usize], mut i: usize) -> usize {
        while root[i] != i {
            root[i] = root[root[i]];
            i = root[i];
        }
        i
    }
    let n = matrices[0].nrows();
    let mut root: Vec<usize> = (0..n).collect();
    for m in matrices {
        for j in 0..n {
            for i in 0..n {
                if m[(i, j)] != 0.0 {
                    let (a, b) = (find(&mut root, i), find(&mut root, j));
                    root[a.max(b)] = a.min(b);
                }
            }
        }
    }
    let mut blocks: Vec<Vec<usize>> = Vec::new();
    let mut block_of = vec![usize::MAX; n];
    for i in 0..n {
        let r = find(&mut root, i);
        if block_of[r] == usize::MAX {
            block_of[r] = blocks.len();
            blocks.push(Vec::new());
        }
        blocks[block_of[r]].push(i);
    }
    blocks
}

/// An input's coefficients over the modal coordinates, interleaved as the state is: (Re, Im) per mode.
fn input(values: impl Iterator<Item = C64>) -> Vec<f64> {
    values.flat_map(|z| [z.re, z.im]).collect()
}

/// An output's coefficients interleaved against the state: Re(c w) = Re c · ξ − Im c · η.
fn output(values: impl Iterator<Item = C64>) -> Vec<f64> {
    values.flat_map(|z| [z.re, -z.im]).collect()
}

/// Rows as a matrix, for [`gemv_acc`].
fn rows_matrix(rows: &[&[f64]], columns: usize) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), columns, |i, j| rows[i][j])
}

/// What a block's map is built from: the dense operators, of which the block takes its slices.
pub struct BlockOperators<'a> {
    /// The block's DOFs, ascending.
    pub dofs: &'a [usize],
    /// The DOFs of the block that links or forces read, ascending.
    pub read: &'a [usize],
    /// The full free-flight map P (n × 2n).
    pub free_map: &'a DMatrix<f64>,
    /// S⁻¹ (n × n).
    pub s_inv: &'a DMatrix<f64>,
    /// M⁻¹ (n × n).
    pub mass_inv: &'a DMatrix<f64>,
    /// Δt S⁻¹ b of each excitation column (n each).
    pub excitation: &'a [DVector<f64>],
    /// Δt [s].
    pub dt: f64,
}

/// A response table of a block and an entry of it.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Response {
    /// `impulse[i]`: a generalised impulse on a read DOF.
    Impulse(usize),
    /// `shift[i]`: the projection's position shift on a read DOF.
    Shift(usize),
}

/// One block's modal state w_k = ξ_k + i η_k with its inputs and outputs.
#[derive(Debug, Clone)]
pub struct ModalBlock {
    /// Plant DOFs of the block, ascending.
    pub dofs: Vec<usize>,
    /// λ_k against the interleaved state.
    rotation: Rotation,
    /// The modal coordinates interleaved: (ξ_k, η_k) per mode (η ≡ 0 for a real mode).
    state: Vec<f64>,
    /// Im λ = 0: a real mode, whose η stays zero.
    real: Vec<bool>,
    /// Rows of V⁻¹: z-space (q of the block's DOFs, then u) to modal coordinates.
    rows: DMatrix<C64>,
    /// Reconstruction of each z entry (q of the block's DOFs, then u), interleaved against the state.
    outputs: Vec<Vec<f64>>,
    /// Response to each excitation column's amplitude (its Δt S⁻¹ b enters u, Δt/2 of it q).
    excitation: Vec<Vec<f64>>,
    /// Response to a generalised impulse on each read DOF, in `read_list` order (S⁻¹ e_d into
    /// u, Δt/2 of it into q).
    impulse: Vec<Vec<f64>>,
    /// Response to a position shift M⁻¹ e_d on each read DOF, in `read_list` order (the drift
    /// projection).
    shift: Vec<Vec<f64>>,
    /// The read DOFs, each with its position in `dofs`.
    read: Vec<(usize, usize)>,
    /// The read DOFs alone, in the order of `impulse` and `shift`.
    read_list: Vec<usize>,
    /// Position in `read_list` of each plant DOF up to the block's last (`usize::MAX` for a DOF
    /// the block does not read): a response found without a search.
    read_at: Vec<usize>,
    /// Terms (response, amplitude) taken since the last [`Self::commit`], in their order: step
    /// 5's W Λ, then the projection's shifts, added to the state in one pass at the step's end.
    pending: Vec<(Response, f64)>,
    /// ‖A − V Λ V⁻¹‖_max / ‖A‖_max of the decomposition.
    pub residual: f64,
    /// N ‖V‖ ‖V⁻¹‖ of the decomposition.
    pub condition: f64,
}

impl ModalBlock {
    /// The block's one-step map in modal coordinates, its decomposition taken from
    /// `decompositions` if made before; `None` if it does not diagonalise cleanly.
    pub fn new(ops: &BlockOperators, decompositions: &Decompositions) -> Option<Self> {
        let (dofs, n, m, h) = (ops.dofs, ops.s_inv.nrows(), ops.dofs.len(), ops.dt);
        let pq = DMatrix::from_fn(m, m, |i, j| ops.free_map[(dofs[i], dofs[j])]);
        let pu = DMatrix::from_fn(m, m, |i, j| ops.free_map[(dofs[i], n + dofs[j])]);
        let eye = DMatrix::<f64>::identity(m, m);
        // u⁺ = Pq q + (I + Pu + Δt/2 Pq) u;  q⁺ = q_M + Δt/2 u⁺ with q_M = q + Δt/2 u.
        // Balanced as z̃ = (q, Δt u), so that the decomposition's tolerance means the same for
        // every entry.
        let uu = &eye + &pu + &pq * (0.5 * h);
        let mut balanced = DMatrix::zeros(2 * m, 2 * m);
        balanced.view_mut((0, 0), (m, m)).copy_from(&(&eye + &pq * (0.5 * h)));
        balanced.view_mut((0, m), (m, m)).copy_from(&((&eye + &uu) * 0.5));
        balanced.view_mut((m, 0), (m, m)).copy_from(&(&pq * h));
        balanced.view_mut((m, m), (m, m)).copy_from(&uu);
        let mut form = decompositions.of(&balanced)?;
        let modes = form.modes();
        form.rows.view_mut((0, m), (modes, m)).iter_mut().for_each(|z| *z *= h);
        form.columns.view_mut((m, 0), (m, modes)).iter_mut().for_each(|z| *z /= h);
        let project = |z: DVector<f64>| {
            input((0..modes).map(|k| {
                let w: C64 = form.rows.row(k).iter().zip(z.iter()).map(|(r, &x)| r * x).sum();
                if form.im[k] == 0.0 {
                    C64::new(w.re, 0.0)
                } else {
                    w
                }
            }))
        };
        let into_u = |v: DVector<f64>| {
            let mut z = DVector::zeros(2 * m);
            z.rows_mut(0, m).copy_from(&(&v * (0.5 * h)));
            z.rows_mut(m, m).copy_from(&v);
            z
        };
        let column = |mat: &DMatrix<f64>, d: usize| DVector::from_fn(m, |i, _| mat[(dofs[i], d)]);
        let excitation =
            ops.excitation.iter().map(|b| project(into_u(DVector::from_fn(m, |i, _| b[dofs[i]])))).collect();
        let impulse = ops.read.iter().map(|&d| project(into_u(column(ops.s_inv, d)))).collect();
        let shift = ops
            .read
            .iter()
            .map(|&d| {
                let mut z = DVector::zeros(2 * m);
                z.rows_mut(0, m).copy_from(&column(ops.mass_inv, d));
                project(z)
            })
            .collect();
        let outputs: Vec<Vec<f64>> = (0..2 * m).map(|i| output(form.columns.row(i).iter().copied())).collect();
        let at: Vec<usize> = ops.read.iter().map(|d| dofs.binary_search(d).expect("a read DOF of the block")).collect();
        Some(Self {
            dofs: dofs.to_vec(),
            rotation: Rotation::new(&form.re, &form.im),
            state: vec![0.0; 2 * modes],
            real: form.im.iter().map(|&im| im == 0.0).collect(),
            rows: form.rows,
            outputs,
            excitation,
            impulse,
            shift,
            read: ops.read.iter().copied().zip(at).collect(),
            read_list: ops.read.to_vec(),
            read_at: {
                let mut read_at = vec![usize::MAX; dofs.last().map_or(0, |&d| d + 1)];
                ops.read.iter().enumerate().for_each(|(i, &d)| read_at[d] = i);
                read_at
            },
            pending: Vec::with_capacity(4 * ops.read.len()),
            residual: form.residual,
            condition: form.condition,
        })
    }

    /// Number of modal coordinates.
    pub fn modes(&self) -> usize {
        self.real.len()
    }

    /// Sets the modal state from the block's physical (q, u), taken from the full vectors.
    pub fn set_state(&mut self, q: &[f64], u: &[f64]) {
        let m = self.dofs.len();
        let z: Vec<f64> = self.dofs.iter().map(|&d| q[d]).chain(self.dofs.iter().map(|&d| u[d])).collect();
        for k in 0..self.modes() {
            let w: C64 = (0..2 * m).fold(C64::new(0.0, 0.0), |s, i| s + self.rows[(k, i)] * z[i]);
            self.state[2 * k] = w.re;
            self.state[2 * k + 1] = if self.real[k] { 0.0 } else { w.im };
        }
    }

    /// q of one of the block's DOFs at the current state, `None` if it is not the block's.
    pub fn position(&self, dof: usize) -> Option<f64> {
        self.dofs.binary_search(&dof).ok().map(|i| dot(&self.outputs[i], &self.state))
    }

    /// The rows of C (over all plant DOFs) composed with the block's position reconstruction:
    /// Σ_j C_ij q_j over the block's DOFs, one output row per row of C.
    pub fn compose(&self, c: &DMatrix<f64>) -> DMatrix<f64> {
        let rows: Vec<Vec<f64>> = (0..c.nrows())
            .map(|i| {
                let mut row = vec![0.0; self.state.len()];
                for (j, &d) in self.dofs.iter().enumerate() {
                    axpy(&mut row, c[(i, d)], &self.outputs[j]);
                }
                row
            })
            .collect();
        rows_matrix(&rows.iter().map(Vec::as_slice).collect::<Vec<_>>(), self.state.len())
    }

    /// The modal coordinates w, interleaved (ξ_k, η_k): what rows from [`Self::compose`] read.
    pub fn coordinates(&self) -> &[f64] {
        &self.state
    }

    /// u of the read DOFs into the full vector (two at a time in one pass over the modes).
    pub fn read_velocity(&self, u: &mut [f64]) {
        let m = self.dofs.len();
        let mut pairs = self.read.chunks_exact(2);
        for pair in &mut pairs {
            let [(d0, i0), (d1, i1)] = [pair[0], pair[1]];
            (u[d0], u[d1]) = dot2(&self.outputs[m + i0], &self.outputs[m + i1], &self.state);
        }
        for &(d, i) in pairs.remainder() {
            u[d] = dot(&self.outputs[m + i], &self.state);
        }
    }

    /// Every DOF's q and u into the full vectors.
    pub fn reconstruct(&self, q: &mut [f64], u: &mut [f64]) {
        let m = self.dofs.len();
        for (i, &d) in self.dofs.iter().enumerate() {
            q[d] = dot(&self.outputs[i], &self.state);
            u[d] = dot(&self.outputs[m + i], &self.state);
        }
    }

    /// w ← Λ w + Σ a_e x_e: the free step with the excitation columns `inputs` (column e,
    /// amplitude a_e) added in their order, in one pass over the modes.
    #[inline]
    pub fn advance(&mut self, inputs: &[(usize, f64)]) {
        let mut terms: [(&[f64], f64); 4] = [(&[], 0.0); 4];
        if inputs.len() <= terms.len() {
            for (t, &(e, a)) in terms.iter_mut().zip(inputs) {
                *t = (&self.excitation[e], a);
            }
            self.rotation.advance(&mut self.state, &terms[..inputs.len()]);
        } else {
            let terms: Vec<(&[f64], f64)> = inputs.iter().map(|&(e, a)| (&self.excitation[e][..], a)).collect();
            self.rotation.advance(&mut self.state, &terms);
        }
    }

    /// Position of a read DOF among the block's read DOFs, `None` if the block does not read it.
    fn read_position(&self, dof: usize) -> Option<usize> {
        self.read_at.get(dof).copied().filter(|&i| i != usize::MAX)
    }

    /// Adds a generalised impulse p [N s] on read DOF `dof`; false if the block does not read it.
    pub fn impulse(&mut self, dof: usize, p: f64) -> bool {
        let response = self.read_position(dof);
        if let Some(i) = response {
            axpy(&mut self.state, p, &self.impulse[i]);
        }
        response.is_some()
    }

    /// Takes the nonzero generalised impulses p [N s] on the block's read DOFs out of
    /// `impulse` (over all plant DOFs, left zero there), to be added in DOF order by
    /// [`Self::commit`].
    pub fn take_impulses(&mut self, impulse: &mut [f64]) {
        for (i, &d) in self.read_list.iter().enumerate() {
            let p = std::mem::take(&mut impulse[d]);
            if p != 0.0 {
                self.pending.push((Response::Impulse(i), p));
            }
        }
    }

    /// Shifts the positions by Σ a M⁻¹ e_dof over (DOF, a) (the projection's Δq on the block's
    /// read DOFs), added by [`Self::commit`] after the terms taken before.
    pub fn shift(&mut self, terms: impl IntoIterator<Item = (usize, f64)>) {
        for (d, a) in terms {
            if let Some(i) = self.read_position(d) {
                self.pending.push((Response::Shift(i), a));
            }
        }
    }

    /// Adds the pending terms in their order in one pass over the modes (the bits of successive
    /// axpys); whether every modal coordinate is then finite.
    pub fn commit(&mut self) -> bool {
        let (impulse, shift) = (&self.impulse, &self.shift);
        let response = |r: Response| match r {
            Response::Impulse(i) => impulse[i].as_slice(),
            Response::Shift(i) => shift[i].as_slice(),
        };
        let mut terms: [(&[f64], f64); 8] = [(&[], 0.0); 8];
        let finite = if self.pending.len() <= terms.len() {
            for (t, &(r, a)) in terms.iter_mut().zip(&self.pending) {
                *t = (response(r), a);
            }
            add_terms_finite(&mut self.state, &terms[..self.pending.len()])
        } else {
            let terms: Vec<(&[f64], f64)> = self.pending.iter().map(|&(r, a)| (response(r), a)).collect();
            add_terms_finite(&mut self.state, &terms)
        };
        self.pending.clear();
        finite
    }
}

//! The per-step kernels of a modal block on its interleaved state (ξ_k, η_k per mode), four
//! lanes at a time. Every lane does the IEEE operations a scalar loop would do, in the same
//! order: the bits do not depend on the lane width, and the tests below hold each kernel to its
//! scalar form. The kernels of the modal passes run through [`simd::run`], with AVX where the
//! CPU has it; the one-lane kernels of the live space use `wide`'s lanes (portable SIMD in safe
//! code) directly.

use nalgebra::DMatrix;
use wide::f64x4;

use super::simd::{self, Kernel, Lanes};

/// Lanes of four of a slice and its tail of fewer than four.
#[inline(always)]
fn lanes(x: &[f64]) -> (&[[f64; 4]], &[f64]) {
    x.as_chunks::<4>()
}

/// Σ a_j b_j as four interleaved partial sums s_{j mod 4}, combined as (s0 + s1) + (s2 + s3),
/// plus the tail (fewer than four terms) summed in order.
#[inline]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    simd::run(Dot { a, b })
}

struct Dot<'a> {
    a: &'a [f64],
    b: &'a [f64],
}

impl Kernel for Dot<'_> {
    type Output = f64;
    #[inline(always)]
    fn run<L: Lanes>(self) -> f64 {
        let ((ca, ta), (cb, tb)) = (lanes(self.a), lanes(self.b));
        let tail: f64 = ta.iter().zip(tb).fold(0.0, |t, (x, y)| t + x * y);
        let s = ca.iter().zip(cb).fold(L::ZERO, |s, (x, y)| s + L::load(x) * L::load(y)).store();
        (s[0] + s[1]) + (s[2] + s[3]) + tail
    }
}

/// (a · x, b · x) in one pass over x, each summed as [`dot`] sums it.
#[inline]
pub fn dot2(a: &[f64], b: &[f64], x: &[f64]) -> (f64, f64) {
    simd::run(Dot2 { a, b, x })
}

struct Dot2<'a> {
    a: &'a [f64],
    b: &'a [f64],
    x: &'a [f64],
}

impl Kernel for Dot2<'_> {
    type Output = (f64, f64);
    #[inline(always)]
    fn run<L: Lanes>(self) -> (f64, f64) {
        let ((ca, ta), (cb, tb), (cx, tx)) = (lanes(self.a), lanes(self.b), lanes(self.x));
        let tail = |t: &[f64]| t.iter().zip(tx).fold(0.0, |s, (p, q)| s + p * q);
        let (tail_a, tail_b) = (tail(ta), tail(tb));
        let (mut s, mut t) = (L::ZERO, L::ZERO);
        for ((p, q), y) in ca.iter().zip(cb).zip(cx) {
            let y = L::load(y);
            s += L::load(p) * y;
            t += L::load(q) * y;
        }
        let (s, t) = (s.store(), t.store());
        ((s[0] + s[1]) + (s[2] + s[3]) + tail_a, (t[0] + t[1]) + (t[2] + t[3]) + tail_b)
    }
}

/// The eigenvalues λ_k = a_k + i b_k laid out against the interleaved state: `diagonal` holds
/// (a_k, a_k), `cross` holds (−b_k, b_k), so (Λ w)_k = diagonal ∘ w + cross ∘ swap(w).
#[derive(Debug, Clone)]
pub struct Rotation {
    diagonal: Vec<f64>,
    cross: Vec<f64>,
}

impl Rotation {
    /// From the eigenvalues' real and imaginary parts.
    pub fn new(re: &[f64], im: &[f64]) -> Self {
        Self { diagonal: re.iter().flat_map(|&a| [a, a]).collect(), cross: im.iter().flat_map(|&b| [-b, b]).collect() }
    }

    /// w ← Λ w + Σ a_i x_i over the terms (x_i, a_i), added in their order:
    /// ξ ← (a ξ − b η) + …, η ← (a η + b ξ) + ….
    #[inline]
    pub fn advance(&self, state: &mut [f64], terms: &[(&[f64], f64)]) {
        simd::run(Advance { rotation: self, state, terms });
    }
}

struct Advance<'a> {
    rotation: &'a Rotation,
    state: &'a mut [f64],
    terms: &'a [(&'a [f64], f64)],
}

impl Kernel for Advance<'_> {
    type Output = ();
    #[inline(always)]
    fn run<L: Lanes>(self) {
        let Self { rotation, state, terms } = self;
        let whole = state.len() - state.len() % 4;
        let (d4, c4) = (lanes(&rotation.diagonal).0, lanes(&rotation.cross).0);
        let modes = state.as_chunks_mut::<4>().0.iter_mut().zip(d4).zip(c4);
        match *terms {
            [] => modes.for_each(|((w, d), c)| *w = rotated::<L>(w, d, c).store()),
            [(x0, a0), (x1, a1)] => {
                let (a0, a1) = (L::splat(a0), L::splat(a1));
                for ((((w, d), c), x0), x1) in modes.zip(lanes(x0).0).zip(lanes(x1).0) {
                    *w = (rotated::<L>(w, d, c) + a0 * L::load(x0) + a1 * L::load(x1)).store();
                }
            }
            _ => {
                for (k, ((w, d), c)) in modes.enumerate() {
                    let add = |s: L, &(x, a): &(&[f64], f64)| s + L::splat(a) * L::load(&lanes(x).0[k]);
                    *w = terms.iter().fold(rotated::<L>(w, d, c), add).store();
                }
            }
        }
        // An odd number of modes leaves one (ξ, η) pair.
        for k in (whole..state.len()).step_by(2) {
            let (x, y) = (state[k], state[k + 1]);
            let (a, b) = (rotation.diagonal[k], rotation.cross[k + 1]);
            state[k] = terms.iter().fold(a * x - b * y, |s, &(v, amp)| s + amp * v[k]);
            state[k + 1] = terms.iter().fold(a * y + b * x, |s, &(v, amp)| s + amp * v[k + 1]);
        }
    }
}

/// diagonal ∘ w + cross ∘ swap(w) on two modes: (a ξ + (−b) η, a η + b ξ), which are
/// a ξ − b η and b ξ + a η bit for bit.
#[inline(always)]
fn rotated<L: Lanes>(w: &[f64; 4], d: &[f64; 4], c: &[f64; 4]) -> L {
    L::load(d) * L::load(w) + L::load(c) * L::swapped(w)
}

/// y ← y + A x with each yᵢ summed over j = 0, 1, … strictly in order: a fixed summation order
/// (no fast-math needed to vectorise), the same bits as the plain column loop. Four columns are
/// taken per pass so y is loaded and stored a quarter as often.
#[inline]
pub fn gemv_acc(y: &mut [f64], a: &DMatrix<f64>, x: &[f64]) {
    assert_eq!(y.len(), a.nrows());
    assert_eq!(x.len(), a.ncols());
    if a.nrows() < 4 {
        // Fewer rows than a lane (the ring's two axes): each yᵢ summed over j in order, the
        // same bits without the blocked loop's set-up, which costs more than the products.
        for (column, xj) in a.as_slice().chunks_exact(a.nrows()).zip(x) {
            for (yi, aij) in y.iter_mut().zip(column) {
                *yi += aij * xj;
            }
        }
        return;
    }
    simd::run(Gemv { y, a, x });
}

struct Gemv<'a> {
    y: &'a mut [f64],
    a: &'a DMatrix<f64>,
    x: &'a [f64],
}

impl Kernel for Gemv<'_> {
    type Output = ();
    /// Plain loops over the rows, which the compiler vectorises for the lanes' instructions
    /// (`L` picks them: the body is compiled once per lane type).
    #[inline(always)]
    fn run<L: Lanes>(self) {
        let Self { y, a, x } = self;
        let n = a.nrows();
        let data = a.as_slice();
        let mut blocks = x.chunks_exact(4);
        let mut j = 0;
        for xs in &mut blocks {
            let c0 = &data[j * n..(j + 1) * n];
            let c1 = &data[(j + 1) * n..(j + 2) * n];
            let c2 = &data[(j + 2) * n..(j + 3) * n];
            let c3 = &data[(j + 3) * n..(j + 4) * n];
            for i in 0..n {
                y[i] = y[i] + c0[i] * xs[0] + c1[i] * xs[1] + c2[i] * xs[2] + c3[i] * xs[3];
            }
            j += 4;
        }
        for &xj in blocks.remainder() {
            let col = &data[j * n..(j + 1) * n];
            for (yi, &aij) in y.iter_mut().zip(col) {
                *yi += aij * xj;
            }
            j += 1;
        }
    }
}

/// y ← y + a x over whole lanes of four (both lengths a multiple of four).
#[inline]
pub fn axpy_lanes(y: &mut [f64], a: f64, x: &[f64]) {
    let a = f64x4::splat(a);
    match (y.as_chunks_mut::<4>().0, x.as_chunks::<4>().0) {
        // One lane (up to four live DOFs, the rig's case) without the loop.
        ([y], [x]) => *y = (f64x4::from(*y) + a * f64x4::from(*x)).to_array(),
        (y, x) => {
            for (y, x) in y.iter_mut().zip(x) {
                *y = (f64x4::from(*y) + a * f64x4::from(*x)).to_array();
            }
        }
    }
}

/// y ← 0 over whole lanes of four (its length a multiple of four). One lane, the rig's case, is
/// one store: a `fill` of a length the compiler does not know is a call to `memset`, ten of
/// them a step.
#[inline]
pub fn zero_lanes(y: &mut [f64]) {
    match y.as_chunks_mut::<4>().0 {
        [y] => *y = [0.0; 4],
        y => y.fill([0.0; 4]),
    }
}

/// [`dot`] of two vectors over whole lanes of four (both lengths a multiple of four).
#[inline]
pub fn dot_lanes(a: &[f64], b: &[f64]) -> f64 {
    let s = match (a.as_chunks::<4>().0, b.as_chunks::<4>().0) {
        ([x], [y]) => f64x4::from(*x) * f64x4::from(*y),
        (a, b) => a.iter().zip(b).fold(f64x4::ZERO, |s, (x, y)| s + f64x4::from(*x) * f64x4::from(*y)),
    }
    .to_array();
    (s[0] + s[1]) + (s[2] + s[3])
}

/// y ← y + Σ a_i x_i over the terms (x_i, a_i) in their order, element by element (the bits of
/// successive axpys), in one pass; whether every new y is finite: Σ 0·y stays zero unless some
/// y is NaN or infinite.
#[inline]
pub fn add_terms_finite(y: &mut [f64], terms: &[(&[f64], f64)]) -> bool {
    simd::run(AddTerms { y, terms })
}

struct AddTerms<'a> {
    y: &'a mut [f64],
    terms: &'a [(&'a [f64], f64)],
}

impl Kernel for AddTerms<'_> {
    type Output = bool;
    #[inline(always)]
    fn run<L: Lanes>(self) -> bool {
        let Self { y, terms } = self;
        let whole = y.len() - y.len() % 4;
        let mut check = L::ZERO;
        let mut store = |w: &mut [f64; 4], sum: L| {
            check += L::ZERO * sum;
            *w = sum.store();
        };
        let ys = y.as_chunks_mut::<4>().0.iter_mut();
        let term = |i: usize| (L::splat(terms[i].1), lanes(terms[i].0).0);
        // The rig's cases (nothing; W Λ or a shift on the aux node's x and y; both) without a loop
        // over the terms.
        match terms.len() {
            0 => ys.for_each(|w| store(w, L::load(w))),
            2 => {
                let ((a0, x0), (a1, x1)) = (term(0), term(1));
                for ((w, x0), x1) in ys.zip(x0).zip(x1) {
                    store(w, L::load(w) + a0 * L::load(x0) + a1 * L::load(x1));
                }
            }
            4 => {
                let ((a0, x0), (a1, x1), (a2, x2), (a3, x3)) = (term(0), term(1), term(2), term(3));
                for ((((w, x0), x1), x2), x3) in ys.zip(x0).zip(x1).zip(x2).zip(x3) {
                    let sum = L::load(w) + a0 * L::load(x0) + a1 * L::load(x1);
                    store(w, sum + a2 * L::load(x2) + a3 * L::load(x3));
                }
            }
            _ => {
                for (k, w) in ys.enumerate() {
                    let add = |s: L, &(x, a): &(&[f64], f64)| s + L::splat(a) * L::load(&lanes(x).0[k]);
                    store(w, terms.iter().fold(L::load(w), add));
                }
            }
        }
        let mut tail = 0.0;
        for k in whole..y.len() {
            y[k] = terms.iter().fold(y[k], |s, &(x, a)| s + a * x[k]);
            tail += 0.0 * y[k];
        }
        let c = check.store();
        (c[0] + c[1] + c[2] + c[3] + tail) == 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    fn values(len: usize) -> impl Strategy<Value = Vec<f64>> {
        prop::collection::vec(-1e3f64..1e3, len)
    }

    proptest! {
        #[test]
        fn dot_sums_four_interleaved_partial_sums(a in values(23), b in values(23)) {
            let mut s = [0.0; 4];
            for j in 0..20 {
                s[j % 4] += a[j] * b[j];
            }
            let tail = (20..23).fold(0.0, |t, j| t + a[j] * b[j]);
            let scalar = ((s[0] + s[1]) + (s[2] + s[3]) + tail).to_bits();
            prop_assert_eq!(dot(&a, &b).to_bits(), scalar);
            prop_assert_eq!(Dot { a: &a, b: &b }.run::<f64x4>().to_bits(), scalar);
            let (p, q) = dot2(&a, &b, &b);
            prop_assert_eq!((p.to_bits(), q.to_bits()), (dot(&a, &b).to_bits(), dot(&b, &b).to_bits()));
            let (p, q) = Dot2 { a: &a, b: &b, x: &b }.run::<f64x4>();
            prop_assert_eq!((p.to_bits(), q.to_bits()), (dot(&a, &b).to_bits(), dot(&b, &b).to_bits()));
        }

        #[test]
        fn advance_is_the_scalar_complex_multiply_then_the_inputs(
            w in values(14), re in values(7), im in values(7), x0 in values(14), x1 in values(14), a0 in -1.0f64..1.0, a1 in -1.0f64..1.0,
        ) {
            let mut scalar = w.clone();
            for k in 0..7 {
                let (x, y) = (w[2 * k], w[2 * k + 1]);
                scalar[2 * k] = (re[k] * x - im[k] * y) + a0 * x0[2 * k] + a1 * x1[2 * k];
                scalar[2 * k + 1] = (im[k] * x + re[k] * y) + a0 * x0[2 * k + 1] + a1 * x1[2 * k + 1];
            }
            let mut lanes = w.clone();
            Rotation::new(&re, &im).advance(&mut lanes, &[(&x0, a0), (&x1, a1)]);
            prop_assert_eq!(bits(&lanes), bits(&scalar));
            let mut baseline = w.clone();
            let rotation = Rotation::new(&re, &im);
            Advance { rotation: &rotation, state: &mut baseline, terms: &[(&x0, a0), (&x1, a1)] }.run::<f64x4>();
            prop_assert_eq!(bits(&baseline), bits(&scalar));
            let mut three = w.clone();
            Rotation::new(&re, &im).advance(&mut three, &[(&x0, a0), (&x1, a1), (&x1, 0.0)]);
            let plus_zero: Vec<f64> = scalar.iter().zip(&x1).map(|(s, x)| s + 0.0 * x).collect();
            prop_assert_eq!(bits(&three), bits(&plus_zero));
            let mut free = w.clone();
            Rotation::new(&re, &im).advance(&mut free, &[]);
            let rotated: Vec<f64> = (0..14)
                .map(|j| {
                    let (k, x, y) = (j / 2, w[j - j % 2], w[j - j % 2 + 1]);
                    if j % 2 == 0 { re[k] * x - im[k] * y } else { im[k] * x + re[k] * y }
                })
                .collect();
            prop_assert_eq!(bits(&free), bits(&rotated));
        }

        #[test]
        fn lane_kernels_are_the_general_ones_on_whole_lanes(
            a in values(12), b in values(12), s in -1.0f64..1.0, lanes in 1usize..=3,
        ) {
            let (a, b) = (&a[..4 * lanes], &b[..4 * lanes]);
            prop_assert_eq!(dot_lanes(a, b).to_bits(), dot(a, b).to_bits());
            let mut y = a.to_vec();
            axpy_lanes(&mut y, s, b);
            let scalar: Vec<f64> = a.iter().zip(b).map(|(y, x)| y + s * x).collect();
            prop_assert_eq!(bits(&y), bits(&scalar));
            zero_lanes(&mut y);
            prop_assert_eq!(bits(&y), vec![0; 4 * lanes]);
        }

        #[test]
        fn the_terms_add_as_successive_axpys_with_the_finiteness_of_the_result(
            y in values(11), x in prop::collection::vec(values(11), 0..6), a in values(6), bad in 0usize..12,
        ) {
            let terms: Vec<(&[f64], f64)> = x.iter().zip(&a).map(|(x, &a)| (x.as_slice(), a * 1e-3)).collect();
            let mut scalar = y.clone();
            for &(x, a) in &terms {
                scalar.iter_mut().zip(x).for_each(|(s, v)| *s += a * v);
            }
            let mut fused = y.clone();
            prop_assert!(add_terms_finite(&mut fused, &terms));
            prop_assert_eq!(bits(&fused), bits(&scalar));
            let mut baseline = y.clone();
            let finite = AddTerms { y: &mut baseline, terms: &terms }.run::<f64x4>();
            prop_assert!(finite);
            prop_assert_eq!(bits(&baseline), bits(&scalar));
            if bad < 11 {
                let mut broken = y.clone();
                broken[bad] = f64::NAN;
                prop_assert!(!add_terms_finite(&mut broken, &terms));
            }
        }
    }

    #[test]
    fn blocked_gemv_gives_the_bits_of_the_plain_column_loop() {
        for (rows, cols) in [(7, 13), (32, 64), (5, 3), (2, 4), (3, 9), (1, 2)] {
            let a = DMatrix::from_fn(rows, cols, |i, j| ((i * 31 + j * 17) as f64).sin() * 1e3);
            let x: Vec<f64> = (0..cols).map(|j| (j as f64 * 0.7).cos()).collect();
            let mut plain = vec![0.25; rows];
            for (j, &xj) in x.iter().enumerate() {
                for i in 0..rows {
                    plain[i] += a[(i, j)] * xj;
                }
            }
            let mut y = vec![0.25; rows];
            gemv_acc(&mut y, &a, &x);
            assert_eq!(bits(&y), bits(&plain));
            let mut baseline = vec![0.25; rows];
            Gemv { y: &mut baseline, a: &a, x: &x }.run::<f64x4>();
            assert_eq!(bits(&baseline), bits(&plain));
        }
    }

    #[test]
    fn a_nan_or_an_infinity_anywhere_is_not_finite() {
        let mut x = vec![1.0; 9];
        assert!(add_terms_finite(&mut x, &[]));
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for at in [2, 7] {
                let mut y = x.clone();
                y[at] = bad;
                assert!(!add_terms_finite(&mut y, &[]), "{bad} at {at}");
            }
        }
        x[7] = f64::MAX;
        assert!(add_terms_finite(&mut x, &[]));
    }
}

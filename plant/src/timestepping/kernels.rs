//! The per-step kernels of a modal block on its interleaved state (ξ_k, η_k per mode), four
//! lanes at a time with `wide` (portable SIMD in safe code). Every lane does the IEEE operations
//! a scalar loop would do, in the same order: the bits do not depend on the lane width, and the
//! tests below hold each kernel to its scalar form.

use wide::f64x4;

/// Four values from a chunk of four.
#[inline(always)]
fn load(x: &[f64]) -> f64x4 {
    let x: [f64; 4] = x.try_into().expect("a chunk of four");
    f64x4::from(x)
}

/// Σ a_j b_j as four interleaved partial sums s_{j mod 4}, combined as (s0 + s1) + (s2 + s3),
/// plus the tail (fewer than four terms) summed in order.
#[inline]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ca.remainder().iter().zip(cb.remainder()).fold(0.0, |t, (x, y)| t + x * y);
    let mut s = f64x4::ZERO;
    for (x, y) in ca.zip(cb) {
        s += load(x) * load(y);
    }
    let s = s.to_array();
    (s[0] + s[1]) + (s[2] + s[3]) + tail
}

/// (a · x, b · x) in one pass over x, each summed as [`dot`] sums it.
#[inline]
pub fn dot2(a: &[f64], b: &[f64], x: &[f64]) -> (f64, f64) {
    let (ca, cb, cx) = (a.chunks_exact(4), b.chunks_exact(4), x.chunks_exact(4));
    let tail = |c: &[f64]| c.iter().zip(cx.remainder()).fold(0.0, |t, (p, q)| t + p * q);
    let (tail_a, tail_b) = (tail(ca.remainder()), tail(cb.remainder()));
    let (mut s, mut t) = (f64x4::ZERO, f64x4::ZERO);
    for ((p, q), y) in ca.zip(cb).zip(cx) {
        let y = load(y);
        s += load(p) * y;
        t += load(q) * y;
    }
    let (s, t) = (s.to_array(), t.to_array());
    ((s[0] + s[1]) + (s[2] + s[3]) + tail_a, (t[0] + t[1]) + (t[2] + t[3]) + tail_b)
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
        let n = state.len();
        let whole = n - n % 4;
        let (w4, d4, c4) =
            (state[..whole].chunks_exact_mut(4), self.diagonal.chunks_exact(4), self.cross.chunks_exact(4));
        let modes = w4.zip(d4).zip(c4);
        match *terms {
            [] => modes.for_each(|((w, d), c)| w.copy_from_slice(&rotated(w, d, c).to_array())),
            [(x0, a0), (x1, a1)] => {
                let (a0, a1) = (f64x4::splat(a0), f64x4::splat(a1));
                for ((((w, d), c), x0), x1) in modes.zip(x0.chunks_exact(4)).zip(x1.chunks_exact(4)) {
                    let next = rotated(w, d, c) + a0 * load(x0) + a1 * load(x1);
                    w.copy_from_slice(&next.to_array());
                }
            }
            _ => {
                for (k, ((w, d), c)) in modes.enumerate() {
                    let at = 4 * k;
                    let next =
                        terms.iter().fold(rotated(w, d, c), |s, &(x, a)| s + f64x4::splat(a) * load(&x[at..at + 4]));
                    w.copy_from_slice(&next.to_array());
                }
            }
        }
        // An odd number of modes leaves one (ξ, η) pair.
        for k in (whole..n).step_by(2) {
            let (x, y) = (state[k], state[k + 1]);
            let (a, b) = (self.diagonal[k], self.cross[k + 1]);
            state[k] = terms.iter().fold(a * x - b * y, |s, &(v, amp)| s + amp * v[k]);
            state[k + 1] = terms.iter().fold(a * y + b * x, |s, &(v, amp)| s + amp * v[k + 1]);
        }
    }
}

/// diagonal ∘ w + cross ∘ swap(w) on two modes: (a ξ + (−b) η, a η + b ξ), which are
/// a ξ − b η and b ξ + a η bit for bit.
#[inline(always)]
fn rotated(w: &[f64], d: &[f64], c: &[f64]) -> f64x4 {
    let swapped = f64x4::from([w[1], w[0], w[3], w[2]]);
    load(d) * load(w) + load(c) * swapped
}

/// y ← y + a0 x0 + a1 x1, element by element (the bits of two successive axpys).
#[inline]
pub fn axpy2(y: &mut [f64], a0: f64, x0: &[f64], a1: f64, x1: &[f64]) {
    let n = y.len();
    let whole = n - n % 4;
    let (s0, s1) = (f64x4::splat(a0), f64x4::splat(a1));
    let chunks = y[..whole].chunks_exact_mut(4).zip(x0.chunks_exact(4)).zip(x1.chunks_exact(4));
    for ((y, x0), x1) in chunks {
        let next = load(y) + s0 * load(x0) + s1 * load(x1);
        y.copy_from_slice(&next.to_array());
    }
    for k in whole..n {
        y[k] = y[k] + a0 * x0[k] + a1 * x1[k];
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

/// Whether every value is finite: Σ 0·x stays zero unless some x is NaN or infinite.
#[inline]
pub fn all_finite(x: &[f64]) -> bool {
    let chunks = x.chunks_exact(4);
    let tail = chunks.remainder().iter().fold(0.0, |s, v| s + 0.0 * v);
    let lanes = chunks.fold(f64x4::ZERO, |s, v| s + f64x4::ZERO * load(v)).to_array();
    (lanes[0] + lanes[1] + lanes[2] + lanes[3] + tail) == 0.0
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
            prop_assert_eq!(dot(&a, &b).to_bits(), ((s[0] + s[1]) + (s[2] + s[3]) + tail).to_bits());
            let (p, q) = dot2(&a, &b, &b);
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
            let mut three = w.clone();
            Rotation::new(&re, &im).advance(&mut three, &[(&x0, a0), (&x1, a1), (&x1, 0.0)]);
            let plus_zero: Vec<f64> = scalar.iter().zip(&x1).map(|(s, x)| s + 0.0 * x).collect();
            prop_assert_eq!(bits(&three), bits(&plus_zero));
        }

        #[test]
        fn axpy2_is_two_axpys(y in values(11), x0 in values(11), x1 in values(11), a0 in -1.0f64..1.0, a1 in -1.0f64..1.0) {
            let scalar: Vec<f64> = (0..11).map(|k| y[k] + a0 * x0[k] + a1 * x1[k]).collect();
            let mut lanes = y.clone();
            axpy2(&mut lanes, a0, &x0, a1, &x1);
            prop_assert_eq!(bits(&lanes), bits(&scalar));
        }
    }

    #[test]
    fn a_nan_or_an_infinity_anywhere_is_not_finite() {
        let mut x = vec![1.0; 9];
        assert!(all_finite(&x));
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            x[7] = bad;
            assert!(!all_finite(&x));
        }
        x[7] = f64::MAX;
        assert!(all_finite(&x));
    }
}

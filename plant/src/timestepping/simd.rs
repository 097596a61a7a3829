//! Lanes of four f64 for the per-step kernels, and the run-time choice of their instructions
//! (docs/numerics.md, "SIMD"): a kernel written once over [`Lanes`] runs as AVX code (one
//! 256-bit operation a lane) where the CPU has AVX, detected at run time, and as the x86-64
//! baseline's otherwise (two 128-bit SSE2 operations, `wide`'s portable lanes elsewhere).
//!
//! Either way every lane does the same IEEE operations in the same order and nothing is fused
//! (no FMA is enabled): the two give the same bits, and a binary built on one machine runs on
//! any x86-64. This module holds the crate's only `unsafe` code: the AVX instructions, which
//! may run only on a CPU that has them.
#![allow(unsafe_code)]

use std::ops::{Add, AddAssign, Mul};

use wide::f64x4;

/// Four f64 lanes, each operation lane by lane (IEEE, unfused).
pub trait Lanes: Copy + Add<Output = Self> + Mul<Output = Self> + AddAssign {
    /// Four zeros.
    const ZERO: Self;
    /// `a` in every lane.
    fn splat(a: f64) -> Self;
    /// The four values of `a`.
    fn load(a: &[f64; 4]) -> Self;
    /// `a` with each pair swapped: (a₁, a₀, a₃, a₂).
    fn swapped(a: &[f64; 4]) -> Self;
    /// The four lanes.
    fn store(self) -> [f64; 4];
}

impl Lanes for f64x4 {
    const ZERO: Self = f64x4::ZERO;

    #[inline(always)]
    fn splat(a: f64) -> Self {
        f64x4::splat(a)
    }

    #[inline(always)]
    fn load(a: &[f64; 4]) -> Self {
        f64x4::from(*a)
    }

    #[inline(always)]
    fn swapped(a: &[f64; 4]) -> Self {
        f64x4::from([a[1], a[0], a[3], a[2]])
    }

    #[inline(always)]
    fn store(self) -> [f64; 4] {
        self.to_array()
    }
}

/// A kernel over lanes: its arguments, and its body for any [`Lanes`].
pub trait Kernel {
    /// What the kernel returns.
    type Output;
    /// The body, inlined into the code of each lane type.
    fn run<L: Lanes>(self) -> Self::Output;
}

/// Runs `kernel` with AVX instructions where the CPU has them, with the baseline's otherwise.
#[inline]
pub fn run<K: Kernel>(kernel: K) -> K::Output {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU has AVX, detected just above; that is `with_avx`'s only requirement.
        return unsafe { avx::with_avx(kernel) };
    }
    kernel.run::<f64x4>()
}

#[cfg(target_arch = "x86_64")]
mod avx {
    use std::arch::x86_64::{
        __m256d, _mm256_add_pd, _mm256_loadu_pd, _mm256_mul_pd, _mm256_permute_pd, _mm256_set1_pd, _mm256_storeu_pd,
    };
    use std::ops::{Add, AddAssign, Mul};

    use super::{Kernel, Lanes};

    /// Four lanes in an AVX register. Private to this module and only made inside
    /// [`with_avx`], which runs on a CPU with AVX alone: every use of its instructions below
    /// runs there.
    #[derive(Clone, Copy)]
    pub(super) struct Avx(__m256d);

    /// The kernel compiled with AVX: its body, inlined here, takes AVX's 256-bit instructions.
    #[target_feature(enable = "avx")]
    pub(super) fn with_avx<K: Kernel>(kernel: K) -> K::Output {
        kernel.run::<Avx>()
    }

    impl Add for Avx {
        type Output = Self;
        #[inline(always)]
        fn add(self, o: Self) -> Self {
            // SAFETY: an `Avx` exists on a CPU with AVX only (the type's doc).
            Self(unsafe { _mm256_add_pd(self.0, o.0) })
        }
    }

    impl AddAssign for Avx {
        #[inline(always)]
        fn add_assign(&mut self, o: Self) {
            *self = *self + o;
        }
    }

    impl Mul for Avx {
        type Output = Self;
        #[inline(always)]
        fn mul(self, o: Self) -> Self {
            // SAFETY: as in `add`.
            Self(unsafe { _mm256_mul_pd(self.0, o.0) })
        }
    }

    impl Lanes for Avx {
        // SAFETY: `__m256d` is four f64 in 32 bytes, and every bit pattern of them is one.
        const ZERO: Self = Self(unsafe { std::mem::transmute::<[f64; 4], __m256d>([0.0; 4]) });

        #[inline(always)]
        fn splat(a: f64) -> Self {
            // SAFETY: as in `add`.
            Self(unsafe { _mm256_set1_pd(a) })
        }

        #[inline(always)]
        fn load(a: &[f64; 4]) -> Self {
            // SAFETY: `a` is four readable f64 (unaligned loads); AVX as in `add`.
            Self(unsafe { _mm256_loadu_pd(a.as_ptr()) })
        }

        #[inline(always)]
        fn swapped(a: &[f64; 4]) -> Self {
            // SAFETY: as in `load`. Imm 0b0101 takes lane 1 for 0, 0 for 1, 3 for 2, 2 for 3.
            Self(unsafe { _mm256_permute_pd::<0b0101>(_mm256_loadu_pd(a.as_ptr())) })
        }

        #[inline(always)]
        fn store(self) -> [f64; 4] {
            let mut a = [0.0; 4];
            // SAFETY: `a` is four writable f64 (unaligned stores); AVX as in `add`.
            unsafe { _mm256_storeu_pd(a.as_mut_ptr(), self.0) };
            a
        }
    }
}

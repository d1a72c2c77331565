//! A small seeded generator usable in `no_std`: xoshiro256++ seeded through
//! SplitMix64, with Gaussian draws by the Box–Muller transform.
//!
//! The same `(seed, stream)` always gives the same sequence on every
//! platform, which is what makes noisy runs and M-CBDCS reproducible.

use crate::lanes::{Bits, Simd};
use crate::math;

/// xoshiro256++ (Blackman & Vigna), 2²⁵⁶ − 1 period.
#[derive(Debug, Clone, PartialEq)]
pub struct Rng {
    s: [u64; 4],
    /// The second Box–Muller value, kept for the next `normal()` call.
    spare: Option<f64>,
}

fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl Rng {
    /// The generator for `seed`.
    pub fn new(seed: u64) -> Self {
        Rng::stream(seed, 0)
    }

    /// An independent stream `stream` of `seed` (one per community, per
    /// noise source…), so that parallel users never share a sequence.
    pub fn stream(seed: u64, stream: u64) -> Self {
        let mut sm = seed ^ stream.wrapping_mul(0xD1B5_4A32_D192_ED03);
        let s = [splitmix64(&mut sm), splitmix64(&mut sm), splitmix64(&mut sm), splitmix64(&mut sm)];
        Rng { s, spare: None }
    }

    /// The next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        xoshiro256pp(&mut self.s)
    }

    /// The generator's state (what the batch engine's lanes step, one
    /// generator per lane, with [`xoshiro256pp`]).
    pub fn state(&self) -> [u64; 4] {
        self.s
    }

    /// Uniform in [0, 1), 53 bits.
    #[inline]
    pub fn uniform(&mut self) -> f64 {
        unit::<f64>(self.next_u64())
    }

    /// Uniform in [lo, hi).
    #[inline]
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// Uniform integer in 0..n (n > 0), by Lemire's multiply-shift.
    #[inline]
    pub fn below(&mut self, n: usize) -> usize {
        ((self.next_u64() as u128 * n as u128) >> 64) as usize
    }

    /// Standard normal N(0, 1).
    pub fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        // u1 in (0, 1] so that ln(u1) is finite.
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        let r = libm::sqrt(-2.0 * libm::log(u1));
        let (s, c) = libm::sincos(core::f64::consts::TAU * u2);
        self.spare = Some(r * s);
        r * c
    }

    /// Two independent N(0, 1) draws, the same Box–Muller transform as
    /// [`Rng::normal`] of the same two uniforms (so the pair is what two
    /// `normal()` calls return, to 1e-14) but through the hot path's own ln
    /// and sine and cosine of a turn ([`math`]): no branch, and 1.1× as fast
    /// as two `normal()` calls (BENCHMARKS.md §13); the sensor noise draws
    /// three pairs a step.
    /// Leaves any spare of [`Rng::normal`] alone.
    #[inline]
    pub fn normal_pair(&mut self) -> (f64, f64) {
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        box_muller(u1, u2, libm::sqrt)
    }
}

/// One step of xoshiro256++ on state `s`: the next 64 bits (`u64`, or
/// one generator per lane: [`LaneBits`](crate::lanes::LaneBits)).
#[inline(always)]
pub fn xoshiro256pp<B: Bits>(s: &mut [B; 4]) -> B {
    let result = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
    let t = s[1] << 17;
    s[2] = s[2] ^ s[0];
    s[3] = s[3] ^ s[1];
    s[1] = s[1] ^ s[2];
    s[0] = s[0] ^ s[3];
    s[2] = s[2] ^ t;
    s[3] = s[3].rotate_left(45);
    result
}

/// 64 random bits as a uniform in [0, 1), 53 bits: (bits >> 11)·2⁻⁵³.
#[inline(always)]
pub fn unit<F: Simd>(bits: F::Bits) -> F {
    F::int(bits >> 11) * F::splat(1.0 / (1u64 << 53) as f64)
}

/// The Box–Muller pair of [`Rng::normal_pair`] for u1 ∈ (0, 1] and u2 ∈ [0, 1),
/// with `sqrt` a correctly rounded square root (libm's, or the CPU's on lanes).
#[inline(always)]
pub fn box_muller<F: Simd>(u1: F, u2: F, sqrt: impl Fn(F) -> F) -> (F, F) {
    let r = sqrt(F::splat(-2.0) * math::ln_normal(u1));
    let (s, c) = math::sincos_turn(u2);
    (r * c, r * s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_sequence_and_streams_differ() {
        let mut a = Rng::stream(7, 3);
        let mut b = Rng::stream(7, 3);
        let mut c = Rng::stream(7, 4);
        let va: [u64; 8] = core::array::from_fn(|_| a.next_u64());
        let vb: [u64; 8] = core::array::from_fn(|_| b.next_u64());
        let vc: [u64; 8] = core::array::from_fn(|_| c.next_u64());
        assert_eq!(va, vb);
        assert_ne!(va, vc);
    }

    #[test]
    fn normal_has_unit_moments() {
        let mut r = Rng::new(1);
        let n = 200_000;
        let (mut m1, mut m2) = (0.0, 0.0);
        for _ in 0..n {
            let z = r.normal();
            m1 += z;
            m2 += z * z;
        }
        m1 /= n as f64;
        m2 /= n as f64;
        assert!(m1.abs() < 0.01, "mean {m1}");
        assert!((m2 - 1.0).abs() < 0.01, "variance {m2}");
    }

    #[test]
    fn a_normal_pair_is_two_normal_draws_to_1e_14() {
        let (mut a, mut b) = (Rng::new(5), Rng::new(5));
        let mut worst: f64 = 0.0;
        for _ in 0..200_000 {
            let (z0, z1) = a.normal_pair();
            let (n0, n1) = (b.normal(), b.normal());
            worst = worst.max((z0 - n0).abs()).max((z1 - n1).abs());
        }
        assert!(worst <= 1e-14, "{worst}");
        assert_eq!(a.next_u64(), b.next_u64(), "the same uniforms consumed");
    }

    #[test]
    fn uniform_and_below_stay_in_range() {
        let mut r = Rng::new(2);
        for _ in 0..10_000 {
            let u = r.uniform();
            assert!((0.0..1.0).contains(&u));
            assert!(r.below(5) < 5);
        }
    }
}

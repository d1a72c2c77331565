//! Structure-of-arrays lanes: `L` independent closed loops side by side, one
//! run per lane, what the batch engine (`qtra_sim::lanes`) steps together.
//!
//! [`Lanes`] is `[f64; L]` with element-wise arithmetic: every operation is a
//! loop over the lanes that the compiler turns into SIMD (two lanes per SSE2
//! instruction on baseline x86-64, four with AVX2 where the engine
//! dispatches to it). Each lane computes exactly what the scalar loop
//! computes for its run — the same IEEE operations in the same order (Rust
//! never fuses a multiply and an add, with FMA available or not) — so a
//! run's result is the same bits in a lane as alone. A law that flies in
//! lanes implements [`LaneLaw`] in its own file, beside its scalar
//! [`Controller`] impl; the batch engine's tests (`qtra_sim::lanes`) check
//! every run of every paper case against the scalar loop's, bit for bit, and
//! the tests below the kernels of `math` and `rng` lane by lane.
//!
//! [`Simd`] and [`Bits`] are what the branch-free kernels of [`crate::math`]
//! and [`crate::rng`] need of a number: `f64`/`u64` and [`Lanes`]/[`LaneBits`]
//! implement them, so one source is the scalar function and its lane
//! version (LLVM does not vectorise a loop of scalar calls that mix integer
//! and float work; written on lanes, each operation is one instruction).
//!
//! Here: the lane type, the nominal model of eq (12) on lanes
//! ([`ModelLanes`], the controllers' f(ω) and Γ⁻¹ and the plant's
//! dynamics), RK4 on lanes ([`NominalLanes`]), and the fault rule of
//! [`Output::commit`](crate::controller::Output::commit) on lanes ([`OutputLanes`]).

// Lane loops index several arrays at once; an index reads clearest.
#![allow(clippy::needless_range_loop)]
use core::ops::{Add, BitAnd, BitOr, BitXor, Div, Mul, Neg, Not, Shl, Shr, Sub};

use crate::controller::{Controller, HOLD_STEPS};
use crate::model::NominalModel;

/// A float for [`crate::math`]'s kernels: `f64`, or one per lane.
pub trait Simd:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self>
{
    /// Its bit pattern's type.
    type Bits: Bits;
    /// `x` (in every lane).
    fn splat(x: f64) -> Self;
    /// The IEEE bits.
    fn to_bits(self) -> Self::Bits;
    /// From IEEE bits.
    fn from_bits(b: Self::Bits) -> Self;
    /// Where `self > other`: `then`, else `otherwise`.
    fn gt_select(self, other: Self, then: Self, otherwise: Self) -> Self;
    /// n as a float, exactly, for n < 2⁵³ (`n as f64`; on lanes by
    /// arithmetic on the bits, as AVX2 has no 64-bit integer conversion).
    fn int(n: Self::Bits) -> Self;
    /// For 0 ≤ x < 2⁵¹: trunc(x), as a float and as an integer's bits.
    fn trunc(self) -> (Self, Self::Bits);
}

/// 2⁵²: n + 2⁵² for an integer n < 2⁵² has n as its mantissa bits.
const TWO52: f64 = 4_503_599_627_370_496.0;
/// 1.5·2⁵²: adding it rounds a float below 2⁵¹ to an integer, which then
/// sits in the low bits of the sum's mantissa.
const SHIFT: f64 = 6_755_399_441_055_744.0;

/// 64-bit words: `u64`, or one per lane (wrapping arithmetic).
pub trait Bits:
    Copy
    + BitAnd<Output = Self>
    + BitOr<Output = Self>
    + BitXor<Output = Self>
    + Not<Output = Self>
    + Shl<u32, Output = Self>
    + Shr<u32, Output = Self>
{
    /// `x` (in every lane).
    fn splat(x: u64) -> Self;
    /// a + b mod 2⁶⁴.
    fn wrapping_add(self, other: Self) -> Self;
    /// −a mod 2⁶⁴ (0 → 0, 1 → all ones).
    fn wrapping_neg(self) -> Self;
    /// The bits rotated left by `k`, 0 < k < 64.
    #[inline(always)]
    fn rotate_left(self, k: u32) -> Self {
        (self << k) | (self >> (64 - k))
    }
}

impl Simd for f64 {
    type Bits = u64;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn to_bits(self) -> u64 {
        f64::to_bits(self)
    }
    #[inline(always)]
    fn from_bits(b: u64) -> Self {
        f64::from_bits(b)
    }
    #[inline(always)]
    fn gt_select(self, other: Self, then: Self, otherwise: Self) -> Self {
        if self > other {
            then
        } else {
            otherwise
        }
    }
    #[inline(always)]
    fn int(n: u64) -> Self {
        n as f64
    }
    #[inline(always)]
    fn trunc(self) -> (Self, u64) {
        let q = self as u64;
        (q as f64, q)
    }
}

impl Bits for u64 {
    #[inline(always)]
    fn splat(x: u64) -> Self {
        x
    }
    #[inline(always)]
    fn wrapping_add(self, other: Self) -> Self {
        u64::wrapping_add(self, other)
    }
    #[inline(always)]
    fn wrapping_neg(self) -> Self {
        u64::wrapping_neg(self)
    }
    #[inline(always)]
    fn rotate_left(self, k: u32) -> Self {
        u64::rotate_left(self, k)
    }
}

/// `L` 64-bit words, one per run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(C, align(32))]
pub struct LaneBits<const L: usize>(pub [u64; L]);

impl<const L: usize> LaneBits<L> {
    #[inline(always)]
    fn map(self, f: impl Fn(u64) -> u64) -> Self {
        let mut out = self.0;
        for v in out.iter_mut() {
            *v = f(*v);
        }
        LaneBits(out)
    }
    #[inline(always)]
    fn zip(self, other: Self, f: impl Fn(u64, u64) -> u64) -> Self {
        let mut out = self.0;
        for (v, o) in out.iter_mut().zip(other.0) {
            *v = f(*v, o);
        }
        LaneBits(out)
    }
}

macro_rules! bits_op {
    ($trait:ident, $f:ident, $op:tt) => {
        impl<const L: usize> $trait for LaneBits<L> {
            type Output = LaneBits<L>;
            #[inline(always)]
            fn $f(self, o: LaneBits<L>) -> LaneBits<L> {
                self.zip(o, |a, b| a $op b)
            }
        }
    };
}
bits_op!(BitAnd, bitand, &);
bits_op!(BitOr, bitor, |);
bits_op!(BitXor, bitxor, ^);

impl<const L: usize> Not for LaneBits<L> {
    type Output = LaneBits<L>;
    #[inline(always)]
    fn not(self) -> LaneBits<L> {
        self.map(|a| !a)
    }
}

impl<const L: usize> Shl<u32> for LaneBits<L> {
    type Output = LaneBits<L>;
    #[inline(always)]
    fn shl(self, k: u32) -> LaneBits<L> {
        self.map(|a| a << k)
    }
}

impl<const L: usize> Shr<u32> for LaneBits<L> {
    type Output = LaneBits<L>;
    #[inline(always)]
    fn shr(self, k: u32) -> LaneBits<L> {
        self.map(|a| a >> k)
    }
}

impl<const L: usize> Bits for LaneBits<L> {
    #[inline(always)]
    fn splat(x: u64) -> Self {
        LaneBits([x; L])
    }
    #[inline(always)]
    fn wrapping_add(self, other: Self) -> Self {
        self.zip(other, u64::wrapping_add)
    }
    #[inline(always)]
    fn wrapping_neg(self) -> Self {
        self.map(u64::wrapping_neg)
    }
}

impl<const L: usize> Simd for Lanes<L> {
    type Bits = LaneBits<L>;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        Lanes([x; L])
    }
    #[inline(always)]
    fn to_bits(self) -> LaneBits<L> {
        let mut out = [0u64; L];
        for (o, v) in out.iter_mut().zip(self.0) {
            *o = v.to_bits();
        }
        LaneBits(out)
    }
    #[inline(always)]
    fn from_bits(b: LaneBits<L>) -> Self {
        let mut out = [0.0; L];
        for (o, v) in out.iter_mut().zip(b.0) {
            *o = f64::from_bits(v);
        }
        Lanes(out)
    }
    #[inline(always)]
    fn int(n: LaneBits<L>) -> Self {
        // Two halves below 2²⁶ and 2²⁷, each exact by the 2⁵² shift; their
        // sum, an integer below 2⁵³, is exact too.
        let half = |b: LaneBits<L>| Lanes::from_bits(b | LaneBits::splat(TWO52.to_bits())) - Lanes::splat(TWO52);
        half(n >> 26) * Lanes::splat(67_108_864.0) + half(n & LaneBits::splat(0x3ff_ffff))
    }
    #[inline(always)]
    fn trunc(self) -> (Self, LaneBits<L>) {
        // The nearest integer, one less where that is above x.
        let near = (self + Lanes::splat(SHIFT)) - Lanes::splat(SHIFT);
        let q = near.gt_select(self, near - Lanes::splat(1.0), near);
        (q, (q + Lanes::splat(SHIFT)).to_bits() & LaneBits::splat(0xffff_ffff))
    }
    #[inline(always)]
    fn gt_select(self, other: Self, then: Self, otherwise: Self) -> Self {
        let mut out = otherwise.0;
        for l in 0..L {
            if self.0[l] > other.0[l] {
                out[l] = then.0[l];
            }
        }
        Lanes(out)
    }
}

/// `L` values, one per run.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(32))]
pub struct Lanes<const L: usize>(pub [f64; L]);

/// A per-channel vector on lanes (roll, pitch, yaw).
pub type V3<const L: usize> = [Lanes<L>; 3];
/// The 6-state `[φ, φ̇, θ, θ̇, ψ, ψ̇]` on lanes.
pub type S6<const L: usize> = [Lanes<L>; 6];

impl<const L: usize> Lanes<L> {
    /// `x` in every lane.
    #[inline(always)]
    pub fn splat(x: f64) -> Self {
        Lanes([x; L])
    }

    /// `f(l)` into lane `l`.
    #[inline(always)]
    pub fn gather(f: impl Fn(usize) -> f64) -> Self {
        // A loop, not `array::from_fn`: its closure may stay out of line,
        // compiled without the AVX2 of the engine's group loop.
        let mut out = [0.0; L];
        for (l, o) in out.iter_mut().enumerate() {
            *o = f(l);
        }
        Lanes(out)
    }

    /// `f` on every lane.
    #[inline(always)]
    pub fn map(self, f: impl Fn(f64) -> f64) -> Self {
        let mut out = self.0;
        for v in out.iter_mut() {
            *v = f(*v);
        }
        Lanes(out)
    }

    /// `f` on every pair of lanes.
    #[inline(always)]
    pub fn zip(self, other: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        let mut out = self.0;
        for (v, o) in out.iter_mut().zip(other.0) {
            *v = f(*v, o);
        }
        Lanes(out)
    }

    /// Per lane, all ones where `f(a, b)`, else zero.
    #[inline(always)]
    fn mask(self, other: Self, f: impl Fn(f64, f64) -> bool) -> LaneBits<L> {
        let mut out = [0u64; L];
        for l in 0..L {
            out[l] = if f(self.0[l], other.0[l]) { !0 } else { 0 };
        }
        LaneBits(out)
    }

    /// self < other, per lane.
    #[inline(always)]
    pub fn lt(self, other: Self) -> LaneBits<L> {
        self.mask(other, |a, b| a < b)
    }

    /// self > other, per lane.
    #[inline(always)]
    pub fn gt(self, other: Self) -> LaneBits<L> {
        self.mask(other, |a, b| a > b)
    }

    /// self ≤ other, per lane.
    #[inline(always)]
    pub fn le(self, other: Self) -> LaneBits<L> {
        self.mask(other, |a, b| a <= b)
    }

    /// self ≥ other, per lane.
    #[inline(always)]
    pub fn ge(self, other: Self) -> LaneBits<L> {
        self.mask(other, |a, b| a >= b)
    }

    /// self ≠ other, per lane (NaN ≠ anything).
    #[inline(always)]
    pub fn ne(self, other: Self) -> LaneBits<L> {
        self.mask(other, |a, b| a != b)
    }

    /// NaN, per lane.
    #[inline(always)]
    pub fn is_nan(self) -> LaneBits<L> {
        self.ne(self)
    }

    /// Finite, per lane.
    #[inline(always)]
    pub fn finite(self) -> LaneBits<L> {
        self.abs().lt(Lanes::splat(f64::INFINITY))
    }

    /// |x| per lane.
    #[inline(always)]
    pub fn abs(self) -> Self {
        self.map(f64::abs)
    }

    /// √x per lane, correctly rounded (IEEE: `libm::sqrt`'s bits) by the
    /// CPU's instruction, inlined: a call out to libm from the AVX2 group
    /// loop spills every live register around it (stsmc's lane kernel ran
    /// 2.86 M steps/s a thread under AVX2 with it, 13.50 without:
    /// BENCHMARKS.md §14).
    #[inline(always)]
    pub fn sqrt(self) -> Self {
        let mut out = self.0;
        // Pairs by SSE2 on x86-64; the rest (all lanes elsewhere) by libm.
        #[cfg(target_arch = "x86_64")]
        let l = {
            use core::arch::x86_64::{_mm_cvtsd_f64, _mm_set_pd, _mm_sqrt_pd, _mm_unpackhi_pd};
            let mut l = 0;
            while l + 1 < L {
                // SAFETY: SSE2 is part of the x86-64 baseline: every CPU this
                // code runs on has these instructions.
                let r = unsafe { _mm_sqrt_pd(_mm_set_pd(out[l + 1], out[l])) };
                (out[l], out[l + 1]) = unsafe { (_mm_cvtsd_f64(r), _mm_cvtsd_f64(_mm_unpackhi_pd(r, r))) };
                l += 2;
            }
            l
        };
        #[cfg(not(target_arch = "x86_64"))]
        let l = 0;
        for v in &mut out[l..] {
            *v = libm::sqrt(*v);
        }
        Lanes(out)
    }

    /// `f64::clamp` per lane (NaN stays NaN), bounds `lo ≤ hi` lane by lane.
    #[inline(always)]
    pub fn clamp(self, lo: Self, hi: Self) -> Self {
        let mut out = self.0;
        for ((v, lo), hi) in out.iter_mut().zip(lo.0).zip(hi.0) {
            // f64::clamp's order: below first, then above.
            if *v < lo {
                *v = lo;
            }
            if *v > hi {
                *v = hi;
            }
        }
        Lanes(out)
    }
}

impl<const L: usize> LaneBits<L> {
    /// Where this mask is set, `a`, else `b`.
    #[inline(always)]
    pub fn select(self, a: Lanes<L>, b: Lanes<L>) -> Lanes<L> {
        Lanes::from_bits((self & a.to_bits()) | (!self & b.to_bits()))
    }

    /// Every lane set.
    #[inline(always)]
    pub fn all(self) -> bool {
        self.0.iter().fold(!0u64, |m, v| m & v) == !0
    }

    /// Lane `l` set.
    #[inline(always)]
    pub fn lane(self, l: usize) -> bool {
        self.0[l] != 0
    }

    /// The mask of `f(l)`.
    #[inline(always)]
    pub fn gather(f: impl Fn(usize) -> bool) -> Self {
        let mut out = [0u64; L];
        for (l, o) in out.iter_mut().enumerate() {
            *o = if f(l) { !0 } else { 0 };
        }
        LaneBits(out)
    }
}

/// Every component of every lane finite.
#[inline(always)]
pub fn all_finite<const L: usize>(values: &[Lanes<L>]) -> bool {
    let mut ok = LaneBits::splat(!0);
    for v in values {
        ok = ok & v.finite();
    }
    ok.all()
}

macro_rules! lane_op {
    ($trait:ident, $f:ident, $op:tt) => {
        impl<const L: usize> $trait for Lanes<L> {
            type Output = Lanes<L>;
            #[inline(always)]
            fn $f(self, o: Lanes<L>) -> Lanes<L> {
                self.zip(o, |a, b| a $op b)
            }
        }
    };
}
lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);
lane_op!(Div, div, /);

impl<const L: usize> Neg for Lanes<L> {
    type Output = Lanes<L>;
    #[inline(always)]
    fn neg(self) -> Lanes<L> {
        self.map(|a| -a)
    }
}

/// [`crate::math::exp`] per lane: its branch-free kernel on every lane at
/// once when each lies in its normal range or underflows to +0, else lane by
/// lane.
#[inline(always)]
pub fn exp<const L: usize>(x: Lanes<L>) -> Lanes<L> {
    let zero = x.lt(Lanes::splat(crate::math::EXP_UNDERFLOW));
    if (zero | (x.gt(Lanes::splat(-708.39)) & x.lt(Lanes::splat(709.0)))).all() {
        zero.select(Lanes::splat(0.0), crate::math::exp_normal(x))
    } else {
        x.map(crate::math::exp)
    }
}

/// [`crate::controller::sgn`] per lane (sgn(0) = sgn(NaN) = 0).
#[inline(always)]
pub fn sgn<const L: usize>(x: Lanes<L>) -> Lanes<L> {
    let zero = Lanes::splat(0.0);
    x.gt(zero).select(Lanes::splat(1.0), x.lt(zero).select(Lanes::splat(-1.0), zero))
}

/// Element-wise `a ⊙ b` of two lane vectors.
#[inline(always)]
pub fn mul3<const L: usize>(a: &V3<L>, b: &V3<L>) -> V3<L> {
    [a[0] * b[0], a[1] * b[1], a[2] * b[2]]
}

/// `a + b`.
#[inline(always)]
pub fn add3<const L: usize>(a: &V3<L>, b: &V3<L>) -> V3<L> {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// `a − b`.
#[inline(always)]
pub fn sub3<const L: usize>(a: &V3<L>, b: &V3<L>) -> V3<L> {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// Angles of the lane 6-state ([`crate::model::angles`]).
#[inline(always)]
pub fn angles<const L: usize>(x: &S6<L>) -> V3<L> {
    [x[0], x[2], x[4]]
}

/// Rates of the lane 6-state ([`crate::model::rates`]).
#[inline(always)]
pub fn rates<const L: usize>(x: &S6<L>) -> V3<L> {
    [x[1], x[3], x[5]]
}

/// A 3-vector per lane, gathered from `f(lane)`.
#[inline(always)]
pub fn gather3<const L: usize>(f: impl Fn(usize) -> [f64; 3]) -> V3<L> {
    let mut out = [Lanes::splat(0.0); 3];
    for l in 0..L {
        let v = f(l);
        for c in 0..3 {
            out[c].0[l] = v[c];
        }
    }
    out
}

/// A 3-vector in every lane.
#[inline(always)]
pub fn splat3<const L: usize>(v: [f64; 3]) -> V3<L> {
    [Lanes::splat(v[0]), Lanes::splat(v[1]), Lanes::splat(v[2])]
}

/// Lane `l` of a lane vector.
#[inline(always)]
pub fn lane3<const L: usize>(v: &V3<L>, l: usize) -> [f64; 3] {
    [v[0].0[l], v[1].0[l], v[2].0[l]]
}

/// The five non-zeros of a matrix with the inertia pattern (xx, xz, yy, zx,
/// zz), per lane: `docs/MODEL.md` §1.
#[derive(Debug, Clone, Copy)]
struct XzLanes<const L: usize>([Lanes<L>; 5]);

impl<const L: usize> XzLanes<L> {
    fn gather(m: impl Fn(usize) -> crate::Mat3) -> Self {
        let at = |(i, j): (usize, usize)| Lanes::gather(|l| m(l)[(i, j)]);
        XzLanes([at((0, 0)), at((0, 2)), at((1, 1)), at((2, 0)), at((2, 2))])
    }

    /// Lane `l` becomes `m`.
    fn set(&mut self, l: usize, m: &crate::Mat3) {
        for (v, (i, j)) in self.0.iter_mut().zip([(0, 0), (0, 2), (1, 1), (2, 0), (2, 2)]) {
            v.0[l] = m[(i, j)];
        }
    }

    /// m·v in `model::xz_times`'s order.
    #[inline(always)]
    fn times(&self, v: &V3<L>) -> V3<L> {
        let m = &self.0;
        [m[0] * v[0] + m[1] * v[2], m[2] * v[1], m[3] * v[0] + m[4] * v[2]]
    }
}

/// A [`NominalModel`] per lane: the inertia tensor I and Γ = I⁻¹.
#[derive(Debug, Clone, Copy)]
pub struct ModelLanes<const L: usize> {
    tensor: XzLanes<L>,
    gamma: XzLanes<L>,
}

impl<const L: usize> ModelLanes<L> {
    /// Lane `l` is `model(l)`.
    pub fn gather(model: impl Fn(usize) -> NominalModel) -> Self {
        ModelLanes { tensor: XzLanes::gather(|l| *model(l).tensor()), gamma: XzLanes::gather(|l| *model(l).gamma()) }
    }

    /// Lane `l` becomes `model` (a lane's new episode).
    pub fn set(&mut self, l: usize, model: &NominalModel) {
        self.tensor.set(l, model.tensor());
        self.gamma.set(l, model.gamma());
    }

    /// I·v ([`NominalModel::inertia_times`]).
    #[inline(always)]
    pub fn inertia_times(&self, v: &V3<L>) -> V3<L> {
        self.tensor.times(v)
    }

    /// Γ·v ([`NominalModel::gamma_times`]).
    #[inline(always)]
    pub fn gamma_times(&self, v: &V3<L>) -> V3<L> {
        self.gamma.times(v)
    }

    /// f(ω) = −I⁻¹(ω × Iω) ([`NominalModel::f`]; nalgebra's cross product order).
    #[inline(always)]
    pub fn f(&self, w: &V3<L>) -> V3<L> {
        let iw = self.inertia_times(w);
        let cross = [w[1] * iw[2] - w[2] * iw[1], w[2] * iw[0] - w[0] * iw[2], w[0] * iw[1] - w[1] * iw[0]];
        let g = self.gamma_times(&cross);
        [-g[0], -g[1], -g[2]]
    }
}

/// The nominal plant ([`crate::plant::NominalPlant`]) on lanes: each lane its
/// own model (inertia mismatch) and state, RK4 as [`crate::integrate::rk4_step`].
#[derive(Debug, Clone, Copy)]
pub struct NominalLanes<const L: usize> {
    /// The plants' models.
    pub model: ModelLanes<L>,
    /// The states x_k.
    pub x: S6<L>,
}

impl<const L: usize> NominalLanes<L> {
    /// ẋ of eq (12) at `x` for torque `u` and disturbance `d`
    /// ([`crate::model::AttitudeDynamics`]).
    #[inline(always)]
    fn derivative(&self, x: &S6<L>, u: &V3<L>, d: &V3<L>) -> S6<L> {
        let m = &self.model;
        let acc = add3(&add3(&m.f(&rates(x)), &m.gamma_times(u)), d);
        [x[1], acc[0], x[3], acc[1], x[5], acc[2]]
    }

    /// One RK4 step of `h` with `u` held and ℜ at t, t + h/2, t + h
    /// (`stages`, what [`crate::plant::Plant::step`] is handed).
    #[inline(always)]
    pub fn step(&mut self, u: &V3<L>, h: f64, stages: &[V3<L>; 3]) {
        let x = self.x;
        let half = 0.5 * h;
        let at = |k: &S6<L>, w: f64| -> S6<L> {
            let mut out = x;
            for i in 0..6 {
                out[i] = x[i] + k[i] * Lanes::splat(w);
            }
            out
        };
        let k1 = self.derivative(&x, u, &stages[0]);
        let k2 = self.derivative(&at(&k1, half), u, &stages[1]);
        let k3 = self.derivative(&at(&k2, half), u, &stages[1]);
        let k4 = self.derivative(&at(&k3, h), u, &stages[2]);
        let (two, sixth) = (Lanes::splat(2.0), Lanes::splat(h / 6.0));
        for i in 0..6 {
            self.x[i] = x[i] + (k1[i] + (k2[i] + k3[i]) * two + k4[i]) * sixth;
        }
    }
}

/// [`Output`](crate::controller::Output)'s fault rule on lanes: the last
/// committed torque and the count of consecutive faulty updates, per lane.
#[derive(Debug, Clone, Copy)]
pub struct OutputLanes<const L: usize> {
    /// Last committed torque per lane.
    pub u: V3<L>,
    faulty_steps: [u32; L],
}

impl<const L: usize> Default for OutputLanes<L> {
    fn default() -> Self {
        OutputLanes { u: [Lanes::splat(0.0); 3], faulty_steps: [0; L] }
    }
}

impl<const L: usize> OutputLanes<L> {
    /// Where the last update committed (no faulty update pending).
    #[inline(always)]
    pub fn fresh(&self) -> LaneBits<L> {
        LaneBits::gather(|l| self.faulty_steps[l] == 0)
    }

    /// [`Output::commit`](crate::controller::Output::commit) lane by lane:
    /// returns the torques and the mask of the lanes where `u` was
    /// committed (the caller then commits its own state there).
    #[inline(always)]
    pub fn commit(&mut self, ok: LaneBits<L>, u: V3<L>) -> (V3<L>, LaneBits<L>) {
        let committed = ok & u[0].finite() & u[1].finite() & u[2].finite();
        if committed.all() {
            self.u = u;
            self.faulty_steps = [0; L];
            return (u, committed);
        }
        // A fault in some lane: the rare path, lane by lane.
        for l in 0..L {
            if committed.lane(l) {
                self.faulty_steps[l] = 0;
                for c in 0..3 {
                    self.u[c].0[l] = u[c].0[l];
                }
            } else {
                self.faulty_steps[l] = self.faulty_steps[l].saturating_add(1);
                if self.faulty_steps[l] > HOLD_STEPS {
                    for c in 0..3 {
                        self.u[c].0[l] = 0.0;
                    }
                }
            }
        }
        (self.u, committed)
    }
}

/// The reference r, ṙ, r̈ of each lane.
#[derive(Debug, Clone, Copy)]
pub struct RefLanes<const L: usize> {
    /// r.
    pub r: V3<L>,
    /// ṙ.
    pub rd: V3<L>,
    /// r̈.
    pub rdd: V3<L>,
}

/// [`crate::controller::inputs_ok`] per lane (`h` is the same in every lane).
#[inline(always)]
pub fn inputs_ok<const L: usize>(y: &S6<L>, r: &RefLanes<L>, h: f64) -> LaneBits<L> {
    let mut ok = LaneBits::splat(if h.is_finite() && h > 0.0 { !0 } else { 0 });
    for v in y {
        ok = ok & v.finite();
    }
    for v in r.r.iter().chain(&r.rd).chain(&r.rdd) {
        ok = ok & v.finite();
    }
    ok
}

/// The sliding surface and equivalent control of every lane
/// ([`crate::controller::Surface`], the same operations).
#[derive(Debug, Clone, Copy)]
pub struct SurfaceLanes<const L: usize> {
    /// e = y_angle − r.
    pub e: V3<L>,
    /// ė = y_rate − ṙ.
    pub e_dot: V3<L>,
    /// s = c⊙e + ė.
    pub s: V3<L>,
    /// −c⊙ė + r̈ − f(y).
    pub v_eq: V3<L>,
}

impl<const L: usize> SurfaceLanes<L> {
    /// Evaluates the surface at measurement `y`.
    #[inline(always)]
    pub fn new(model: &ModelLanes<L>, c: &V3<L>, y: &S6<L>, r: &RefLanes<L>) -> Self {
        let rate = rates(y);
        let e = sub3(&angles(y), &r.r);
        let e_dot = sub3(&rate, &r.rd);
        let s = add3(&mul3(c, &e), &e_dot);
        let v_eq = sub3(&sub3(&r.rdd, &mul3(c, &e_dot)), &model.f(&rate));
        SurfaceLanes { e, e_dot, s, v_eq }
    }
}

/// A control law flying `L` runs side by side, lane `l` computing exactly
/// what its scalar law `Self::Scalar` computes for run `l` (the batch
/// engine's tests compare whole runs bit for bit), on the nominal plant: no actuator
/// saturation is fed back ([`Controller::set_saturation`] is never called
/// there).
pub trait LaneLaw<const L: usize>: Sized {
    /// The scalar law it gathers.
    type Scalar: Controller;
    /// The laws of `L` runs (each as built, before any update), lane `l` =
    /// `laws(l)`.
    fn gather(laws: &[&Self::Scalar; L]) -> Self;
    /// [`Controller::update`] in every lane, with the same `h` in all.
    fn update(&mut self, y: &S6<L>, r: &RefLanes<L>, h: f64) -> V3<L>;
}

/// The gains of a law gathered across lanes: `field` of law `l` in lane `l`.
#[inline]
pub fn gather_gains<const L: usize, S>(laws: &[&S; L], field: impl Fn(&S) -> crate::Vec3) -> V3<L> {
    gather3(|l| field(laws[l]).into())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{ln_normal, sincos_turn};
    use crate::rng::{box_muller, unit, xoshiro256pp, Rng};

    const L: usize = 4;

    fn each5(v: Lanes<5>, f: impl Fn(usize, f64)) {
        for (l, x) in v.0.iter().enumerate() {
            f(l, *x);
        }
    }

    fn each(v: Lanes<L>, f: impl Fn(usize, f64)) {
        for (l, x) in v.0.iter().enumerate() {
            f(l, *x);
        }
    }

    #[test]
    fn the_kernels_on_lanes_are_the_scalar_functions_lane_by_lane() {
        let mut rng = Rng::new(21);
        let mut state = [LaneBits([0; L]); 4];
        let mut scalar: [[u64; 4]; L] = core::array::from_fn(|l| Rng::stream(5, l as u64).state());
        for (j, s) in state.iter_mut().enumerate() {
            *s = LaneBits(core::array::from_fn(|l| scalar[l][j]));
        }
        for _ in 0..50_000 {
            // xoshiro256++ and its uniforms, one generator per lane.
            let bits = xoshiro256pp(&mut state);
            let u: Lanes<L> = unit(bits);
            for l in 0..L {
                let b = xoshiro256pp(&mut scalar[l]);
                assert_eq!(bits.0[l], b);
                assert_eq!(u.0[l].to_bits(), unit::<f64>(b).to_bits());
            }
            // ln and the turn's sine and cosine, over (0, 1] and [0, 1),
            // and the integer conversions over all 53 bits.
            let x = Lanes::<L>(core::array::from_fn(|_| 1.0 - rng.uniform()));
            each(ln_normal(x), |l, v| assert_eq!(v.to_bits(), ln_normal(x.0[l]).to_bits(), "ln {}", x.0[l]));
            let (s, c) = sincos_turn(x - Lanes::splat(1e-17));
            each(s, |l, v| assert_eq!(v.to_bits(), sincos_turn(x.0[l] - 1e-17).0.to_bits()));
            each(c, |l, v| assert_eq!(v.to_bits(), sincos_turn(x.0[l] - 1e-17).1.to_bits()));
            let n = LaneBits::<L>(core::array::from_fn(|_| rng.next_u64() >> 11));
            each(Lanes::int(n), |l, v| assert_eq!(v, n.0[l] as f64));
            let (z0, z1) = box_muller(x, u, |v: Lanes<L>| v.map(libm::sqrt));
            for l in 0..L {
                let (a, b) = box_muller(x.0[l], u.0[l], libm::sqrt);
                assert_eq!((z0.0[l].to_bits(), z1.0[l].to_bits()), (a.to_bits(), b.to_bits()));
            }
        }
        // The quadrant boundaries, where the truncation's select decides.
        let edges = Lanes::<L>([0.0, 0.125, 0.375, 0.625]);
        let (s, _) = sincos_turn(edges);
        each(s, |l, v| assert_eq!(v.to_bits(), sincos_turn(edges.0[l]).0.to_bits()));
    }

    #[test]
    fn exp_on_lanes_is_the_scalar_exp_lane_by_lane() {
        // Every mix of the normal range, +0 underflow, the subnormal band
        // (the lane-by-lane path) and the special values.
        let u = crate::math::EXP_UNDERFLOW;
        let values = [-3.0, -40.0, -1e5, f64::NEG_INFINITY, u, u.next_up(), -720.0, 709.5, f64::NAN, 0.0];
        let mut rng = Rng::new(23);
        for _ in 0..20_000 {
            let x = Lanes::<L>(core::array::from_fn(|_| values[(rng.uniform() * values.len() as f64) as usize]));
            each(exp(x), |l, v| {
                let want = crate::math::exp(x.0[l]);
                assert!(v.to_bits() == want.to_bits() || (v.is_nan() && want.is_nan()), "exp({})", x.0[l]);
            });
        }
    }

    #[test]
    fn masks_select_and_clamp_as_the_scalar_comparisons() {
        let a = Lanes::<L>([1.0, f64::NAN, -0.0, f64::INFINITY]);
        let b = Lanes::<L>([2.0, 0.0, 0.0, 1.0]);
        assert_eq!(a.lt(b).0, [!0, 0, 0, 0]);
        assert_eq!(a.ne(b).0, [!0, !0, 0, !0]);
        assert_eq!(a.is_nan().0, [0, !0, 0, 0]);
        assert_eq!(a.finite().0, [!0, 0, !0, 0]);
        assert_eq!(a.gt(b).select(a, b).0.map(f64::to_bits), [2.0f64, 0.0, 0.0, f64::INFINITY].map(f64::to_bits));
        let c = a.clamp(Lanes::splat(-1.0), Lanes::splat(1.5));
        each(c, |l, v| {
            let want = a.0[l].clamp(-1.0, 1.5);
            assert!(v.to_bits() == want.to_bits() || (v.is_nan() && want.is_nan()));
        });
        assert!(!all_finite(&[a]) && all_finite(&[b]));
        let mut rng = Rng::new(22);
        for _ in 0..10_000 {
            let x = Lanes::<5>(core::array::from_fn(|_| rng.range(0.0, 1e3) * rng.uniform()));
            each5(x.sqrt(), |l, v| assert_eq!(v.to_bits(), libm::sqrt(x.0[l]).to_bits()));
        }
        assert!(Lanes::<2>([-1.0, f64::NAN]).sqrt().0.iter().all(|v| v.is_nan()));
    }
}

//! The elementary functions of the closed loop's hot path, in `f64`: eˣ for
//! the Gaussian units of eq (27) (and Case 4's reference), ln and the sine and cosine of a turn for
//! the Box–Muller draws of the sensor noise, and sine and cosine for the
//! scenarios' references and disturbances (`docs/MODEL.md` §6).
//!
//! `libm`'s versions branch on the argument's range and divide; these are a
//! range reduction and a polynomial with no branch for the arguments the loop
//! passes (so that one day they can run lane by lane), each within a stated
//! bound of `libm`'s, checked over its whole domain by the tests below. Only
//! IEEE operations in a fixed order (Rust never fuses a multiply and an add),
//! so every platform computes the same bits: the MCU build equals the host.
//! The branch-free ones are generic over [`Simd`] (`f64`, or
//! [`Lanes`](crate::lanes::Lanes) in the batch engine): one source for the
//! scalar function and its lane version, lane for lane the same bits.

/// ln 2 = LN2_HI + LN2_LO (fdlibm's split): LN2_HI has 32 trailing zero
/// bits, so k·LN2_HI is exact for the |k| < 2¹¹ of a double's exponent.
use crate::lanes::{Bits, Simd};

const LN2_HI: f64 = 6.931_471_803_691_238e-1;
const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;

/// eˣ, within 1 ulp of `libm::exp` (itself within 1 ulp of eˣ), with a
/// 1.4× shorter latency and about the same throughput (BENCHMARKS.md §13):
/// an annsmc update evaluates twelve Gaussian units.
///
/// x = k·ln 2 + r with k = round(x/ln 2) and |r| ≤ ln 2 / 2 (Cody–Waite:
/// ln 2 split so that k·ln2_hi is exact), eʳ by its Taylor polynomial to
/// r¹³/13! (truncation ≤ 6e-18 relative) evaluated by Estrin's scheme (a
/// short dependency chain: the units of a layer overlap), then scaled by 2ᵏ
/// exactly. No branch on the way for results in the normal range; below
/// [`EXP_UNDERFLOW`] +0, as `libm::exp` returns there; between it and e⁻⁷⁰⁸
/// (subnormal results), from e⁷⁰⁹ and for NaN it is `libm::exp`.
#[inline]
pub fn exp(x: f64) -> f64 {
    // Outside (−708.39, 709) eˣ or 2ᵏ leaves the normal range; NaN fails both.
    if !(x > -708.39 && x < 709.0) {
        // A Gaussian unit far from its centre lands here on most steps
        // (tuned widths are narrow): its +0 needs no call.
        if x < EXP_UNDERFLOW {
            return 0.0;
        }
        return libm::exp(x);
    }
    exp_normal(x)
}

/// Below this x, eˣ rounds to +0: the bound of `libm::exp`'s own test (fdlibm's
/// −745.13321910194110842, the same double).
pub const EXP_UNDERFLOW: f64 = -745.133_219_101_941_1;

/// [`exp`] for −708.39 < x < 709 (results in the normal range), with no
/// branch (`F`: `f64` or [`Lanes`](crate::lanes::Lanes)); for other x the
/// result is meaningless.
#[inline(always)]
pub fn exp_normal<F: Simd>(x: F) -> F {
    // 1/n!, n = 2 … 13.
    const Q: [f64; 12] = [
        1.0 / 2.0,
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 120.0,
        1.0 / 720.0,
        1.0 / 5040.0,
        1.0 / 40320.0,
        1.0 / 362_880.0,
        1.0 / 3_628_800.0,
        1.0 / 39_916_800.0,
        1.0 / 479_001_600.0,
        1.0 / 6_227_020_800.0,
    ];
    // 1.5·2⁵²: adding it rounds to an integer k, kept in the low mantissa bits.
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    let c = F::splat;
    let shifted = x * c(core::f64::consts::LOG2_E) + c(SHIFT);
    let kf = shifted - c(SHIFT);
    let r = (x - kf * c(LN2_HI)) - kf * c(LN2_LO);
    let r2 = r * r;
    let r4 = r2 * r2;
    let r8 = r4 * r4;
    // eʳ = 1 + (r + r²·q(r)), q = Σ Q[i]·rⁱ by Estrin's scheme: the two
    // roundings at the scale of the result come last.
    let a = |i: usize| c(Q[i]) + c(Q[i + 1]) * r;
    let q = ((a(0) + a(2) * r2) + (a(4) + a(6) * r2) * r4) + (a(8) + a(10) * r2) * r8;
    let p = c(1.0) + (r + r2 * q);
    // 2ᵏ: k + 1023 ∈ [1, 2046] is the biased exponent; the low 12 bits of
    // the shifted sum plus 1023 are exactly it.
    p * F::from_bits(shifted.to_bits().wrapping_add(F::Bits::splat(1023)) << 52)
}

/// ln x for x > 0, within 1 ulp of `libm::log` (itself within 1 ulp of ln x);
/// `libm::log` for 0, negative, subnormal, infinite and NaN x.
///
/// x = m·2ᵉ with m ∈ [√½, √2), f = m − 1 (exact), s = f/(2 + f), and
/// ln(1 + f) = 2·atanh s = f − (f²/2 − s·(f²/2 + R(s²))) with
/// R(z) = Σₖ 2zᵏ/(2k + 1), k = 1 … 10 (fdlibm's form, with the Taylor
/// coefficients: truncated below 1e-19 relative for |s| ≤ 0.172), plus
/// e·ln 2 in two parts.
#[inline]
pub fn ln(x: f64) -> f64 {
    if !(f64::MIN_POSITIVE..=f64::MAX).contains(&x) {
        return libm::log(x);
    }
    ln_normal(x)
}

/// [`ln`] for a positive normal finite x, with no branch at all (what a
/// uniform draw in (0, 1] always is: Box–Muller, also on lanes: `F` is
/// `f64` or [`Lanes`](crate::lanes::Lanes)); for other x the result is
/// meaningless.
#[inline(always)]
pub fn ln_normal<F: Simd>(x: F) -> F {
    // 2/(2k + 1), k = 1 … 10.
    const R: [f64; 10] = [
        2.0 / 3.0,
        2.0 / 5.0,
        2.0 / 7.0,
        2.0 / 9.0,
        2.0 / 11.0,
        2.0 / 13.0,
        2.0 / 15.0,
        2.0 / 17.0,
        2.0 / 19.0,
        2.0 / 21.0,
    ];
    let c = F::splat;
    let bits = x.to_bits();
    // m ∈ [1, 2), then into [√½, √2), where f is smallest (a select, not a jump).
    let m = F::from_bits((bits & F::Bits::splat(0x000f_ffff_ffff_ffff)) | F::Bits::splat(0x3ff0_0000_0000_0000));
    let sqrt2 = c(core::f64::consts::SQRT_2);
    // The exponent e (an integer, exact in either form).
    let ef = (F::int(bits >> 52) - c(1023.0)) + m.gt_select(sqrt2, c(1.0), c(0.0));
    let m = m.gt_select(sqrt2, c(0.5) * m, m);
    let f = m - c(1.0);
    let s = f / (c(2.0) + f);
    let z = s * s;
    let z2 = z * z;
    let z4 = z2 * z2;
    let a = |i: usize| c(R[i]) + c(R[i + 1]) * z;
    let r = z * (((a(0) + a(2) * z2) + (a(4) + a(6) * z2) * z4) + a(8) * (z4 * z4));
    // ln(1 + f) = f − (f²/2 − s·(f²/2 + R)), summed with e·ln 2 so that
    // the large terms meet last (fdlibm's order: the error stays < 1 ulp
    // where e·ln 2 and ln m nearly cancel, x just below √½).
    let hfsq = c(0.5) * f * f;
    ef * c(LN2_HI) - ((hfsq - (s * (hfsq + r) + ef * c(LN2_LO))) - f)
}

/// (sin 2πu, cos 2πu) for u ∈ [0, 1) (what a uniform draw gives), each
/// within 1e-15 of the exact value (`libm::sincos(2π·u)` is within 9e-16:
/// rounding 2π·u alone moves the angle by up to half an ulp of 2π); `F` is
/// `f64` or [`Lanes`](crate::lanes::Lanes).
///
/// The turn is reduced without π: v = 8u, q = round(v/2) (the quadrant),
/// w = v − 2q ∈ [−1, 1] exactly, θ = w·π/4, then sin θ and cos θ by their
/// Taylor polynomials (to θ¹⁵ and θ¹⁶: truncation below 6e-17 for
/// |θ| ≤ π/4) and q quarter turns.
#[inline(always)]
pub fn sincos_turn<F: Simd>(u: F) -> (F, F) {
    let c = F::splat;
    let v = c(8.0) * u;
    // q = round(v/2) by truncation: v ≥ 0 for u ∈ [0, 1).
    let (qf, q) = (c(0.5) * v + c(0.5)).trunc();
    let w = v - c(2.0) * qf;
    quadrant(kernel(w * c(core::f64::consts::FRAC_PI_4)), q)
}

/// (sin x, cos x), each within 2.3e-16 (2 ulp of a value near 1) of
/// `libm::sincos(x)` for |x| ≤ 8e5 (the scenarios' ω·t: a turbulence cut at
/// its default 100/τ = 250 rad/s for τ = 0.4 s stays below it for 53
/// minutes); `libm`'s beyond, and for infinite and NaN x. sin(−0) is +0.
///
/// x = q·π/2 + r by Cody–Waite with π/2 in three 33-bit parts and a tail
/// (fdlibm's constants: each q·part is exact for |q| < 2²⁰, so r keeps its
/// accuracy even where x is near a multiple of π/2), then the polynomials of
/// [`sincos_turn`] and q quarter turns.
#[inline]
pub fn sincos(x: f64) -> (f64, f64) {
    // π/2 = P1 + P2 + P3 + P3T (e_rem_pio2.c's pio2_1, pio2_2, pio2_3, pio2_3t).
    const P1: f64 = f64::from_bits(0x3FF9_21FB_5440_0000);
    const P2: f64 = f64::from_bits(0x3DD0_B461_1A60_0000);
    const P3: f64 = f64::from_bits(0x3BA3_198A_2E00_0000);
    const P3T: f64 = f64::from_bits(0x397B_839A_2520_49C1);
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    if x.is_nan() || x.abs() > 8e5 {
        return libm::sincos(x);
    }
    let shifted = x * core::f64::consts::FRAC_2_PI + SHIFT;
    let qf = shifted - SHIFT;
    let r = (((x - qf * P1) - qf * P2) - qf * P3) - qf * P3T;
    quadrant(kernel(r), shifted.to_bits())
}

/// sin x alone ([`sincos`]'s first value).
#[inline]
pub fn sin(x: f64) -> f64 {
    sincos(x).0
}

/// cos x alone ([`sincos`]'s second value).
#[inline]
pub fn cos(x: f64) -> f64 {
    sincos(x).1
}

/// sin θ and cos θ for |θ| ≤ π/4 (a little beyond is fine) by their Taylor
/// polynomials to θ¹⁵ and θ¹⁶ (truncation below 6e-17), Estrin's scheme.
#[inline(always)]
fn kernel<F: Simd>(theta: F) -> (F, F) {
    // (−1)ᵏ/(2k + 1)! and (−1)ᵏ/(2k)!, k = 1 … 7 and 1 … 8.
    const S: [f64; 7] = [
        -1.0 / 6.0,
        1.0 / 120.0,
        -1.0 / 5040.0,
        1.0 / 362_880.0,
        -1.0 / 39_916_800.0,
        1.0 / 6_227_020_800.0,
        -1.0 / 1_307_674_368_000.0,
    ];
    const C: [f64; 8] = [
        -1.0 / 2.0,
        1.0 / 24.0,
        -1.0 / 720.0,
        1.0 / 40320.0,
        -1.0 / 3_628_800.0,
        1.0 / 479_001_600.0,
        -1.0 / 87_178_291_200.0,
        1.0 / 20_922_789_888_000.0,
    ];
    let (s, c) = (|i: usize| F::splat(S[i]), |i: usize| F::splat(C[i]));
    let t2 = theta * theta;
    let t4 = t2 * t2;
    let t8 = t4 * t4;
    let ps = (s(0) + s(1) * t2) + (s(2) + s(3) * t2) * t4 + ((s(4) + s(5) * t2) + s(6) * t4) * t8;
    let pc = (c(0) + c(1) * t2) + (c(2) + c(3) * t2) * t4 + ((c(4) + c(5) * t2) + (c(6) + c(7) * t2) * t4) * t8;
    (theta + theta * (t2 * ps), F::splat(1.0) + t2 * pc)
}

/// (sin, cos) of θ + q·π/2 from those of θ, q in the low bits of `q` (two's
/// complement): an odd q swaps the two, and the signs follow the quadrant
/// (bit masks, not jumps): sin's flips with bit 1 of q, cos's with bit 1 of
/// q + 1, i.e. bit 1 xor bit 0.
#[inline(always)]
fn quadrant<F: Simd>((sin, cos): (F, F), q: F::Bits) -> (F, F) {
    let one = F::Bits::splat(1);
    let swap = (q & one).wrapping_neg();
    let (sb, cb) = (sin.to_bits(), cos.to_bits());
    let (s, c) = ((sb & !swap) | (cb & swap), (cb & !swap) | (sb & swap));
    let sign = |bit: F::Bits| (bit & one) << 63;
    (F::from_bits(s ^ sign(q >> 1)), F::from_bits(c ^ sign((q >> 1) ^ q)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    /// |a − b| in units of b's last place.
    fn ulps(a: f64, b: f64) -> f64 {
        let ulp = f64::from_bits(b.abs().to_bits() + 1) - b.abs();
        ((a - b) / ulp).abs()
    }

    #[test]
    fn sincos_turns_quadrant_is_the_truncation_of_v_over_2() {
        let mut rng = Rng::new(17);
        for _ in 0..200_000 {
            let bits = rng.next_u64();
            assert_eq!(crate::rng::unit::<f64>(bits), (bits >> 11) as f64 * (1.0 / (1u64 << 53) as f64));
            // sincos_turn's quadrant: trunc(v/2 + 1/2) for v = 8u.
            let u = crate::rng::unit::<f64>(bits);
            let (s, c) = sincos_turn(u);
            let q = (4.0 * u + 0.5) as i64;
            let w = 8.0 * u - 2.0 * q as f64;
            assert_eq!((s.to_bits(), c.to_bits()), {
                let (s, c) = quadrant(kernel(w * core::f64::consts::FRAC_PI_4), q as u64);
                (s.to_bits(), c.to_bits())
            });
        }
        for k in 0..=64u64 {
            let u = k as f64 / 64.0 - if k == 64 { 1e-17 } else { 0.0 };
            let q = (4.0 * u + 0.5) as i64;
            let (s, c) = quadrant(kernel((8.0 * u - 2.0 * q as f64) * core::f64::consts::FRAC_PI_4), q as u64);
            assert_eq!(sincos_turn(u), (s, c), "u = {u}: the ties round as truncation does");
        }
    }

    #[test]
    fn exp_is_within_1_ulp_of_libm_everywhere() {
        let (mut wide, mut near) = (Rng::new(11), Rng::new(12));
        let mut worst: f64 = 0.0;
        // Uniform over the whole range, dense over the Gaussian units'
        // (−40, 0], and the points where k changes.
        let points = (0..400_000)
            .map(|_| wide.range(-745.0, 709.7))
            .chain((0..400_000).map(|_| near.range(-40.0, 0.0)))
            .chain((-1100..1100).map(|i| i as f64 * core::f64::consts::LN_2 * 0.5))
            .chain([0.0, -0.0, 1e-300, -1e-300, 708.99, 709.5, -708.0, -708.395]);
        for x in points {
            let (a, b) = (exp(x), libm::exp(x));
            if b.is_normal() {
                let e = ulps(a, b);
                worst = worst.max(e);
                assert!(e <= 1.0, "exp({x:e}) = {a:e}, libm {b:e}: {e} ulp");
            } else {
                assert_eq!(a.to_bits(), b.to_bits(), "x = {x:e}");
            }
        }
        assert!(worst > 0.0, "identical to libm everywhere: not the fast path");
        // Below e⁻⁷⁰⁸: libm's subnormal results, and its +0 from the
        // underflow bound down (the shortcut's side of it).
        let u = EXP_UNDERFLOW;
        let below = (0..100_000).map(|_| wide.range(-760.0, -708.4)).chain([u, u.next_up(), u.next_down(), -1e300]);
        for x in below.chain([f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 710.0, -746.0, -708.5]) {
            let (a, b) = (exp(x), libm::exp(x));
            assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()), "x = {x}");
        }
        assert!(exp(-745.0) > 0.0 && exp(u.next_down()) == 0.0, "the bound is where libm's results reach +0");
        assert_eq!(exp(0.0), 1.0);
    }

    #[test]
    fn ln_is_within_1_ulp_of_libm_everywhere() {
        let mut rng = Rng::new(13);
        let mut worst: f64 = 0.0;
        // Box–Muller's u ∈ (0, 1], every binade, and around √2 and 1.
        let points = (0..400_000)
            .map(|_| 1.0 - rng.uniform())
            .chain((0..200_000).map(|i| f64::from_bits(0x0010_0000_0000_0000 + i * 0x0000_28f5_c28f_5c28)))
            .chain((0..2000).map(|i| core::f64::consts::SQRT_2 * (1.0 + (i as f64 - 1000.0) * 1e-16)))
            .chain((0..2000).map(|i| 1.0 + (i as f64 - 1000.0) * 1e-16))
            .chain([1.0, 2.0, 0.5, f64::MIN_POSITIVE, f64::MAX, 1.0 / (1u64 << 53) as f64]);
        for x in points {
            let (a, b) = (ln(x), libm::log(x));
            if b == 0.0 {
                assert_eq!(a, 0.0, "ln({x:e})");
                continue;
            }
            let e = ulps(a, b);
            worst = worst.max(e);
            assert!(e <= 1.0, "ln({x:e}) = {a:e}, libm {b:e}: {e} ulp");
        }
        assert!(worst > 0.0, "identical to libm everywhere: not the fast path");
        for x in [0.0, -1.0, f64::NAN, f64::INFINITY, 1e-310] {
            let (a, b) = (ln(x), libm::log(x));
            assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()), "x = {x}");
        }
    }

    #[test]
    fn sincos_turn_is_within_1e_15_of_the_exact_values() {
        let mut rng = Rng::new(14);
        // The exact angle's sine: sin(2π·u) with 2π·u rounded differs from
        // it by up to |cos|·ulp(2π)/2; libm's value plus that slack is a
        // reference good to 1.1e-16 beyond it.
        let points = (0..400_000)
            .map(|_| rng.uniform())
            .chain((0..=64).map(|i| i as f64 / 64.0 - if i == 64 { 1e-17 } else { 0.0 }))
            .chain([0.0, 0.125 - 1e-17, 0.125, 0.375, 0.625, 0.875, 1.0 - f64::EPSILON / 2.0]);
        let (mut worst_s, mut worst_c): (f64, f64) = (0.0, 0.0);
        for u in points {
            let (s, c) = sincos_turn(u);
            let (ls, lc) = libm::sincos(core::f64::consts::TAU * u);
            worst_s = worst_s.max((s - ls).abs());
            worst_c = worst_c.max((c - lc).abs());
            assert!((s - ls).abs() <= 1e-15 && (c - lc).abs() <= 1e-15, "u = {u}: ({s}, {c}) against ({ls}, {lc})");
            assert!((s * s + c * c - 1.0).abs() <= 4.5e-16, "u = {u}: not on the unit circle");
        }
        assert!(worst_s > 0.0 && worst_c > 0.0);
        assert_eq!(sincos_turn(0.0), (0.0, 1.0));
        assert_eq!(sincos_turn(0.25), (1.0, 0.0));
        assert_eq!(sincos_turn(0.5).1, -1.0);
    }

    #[test]
    fn sincos_is_within_2_ulp_of_libm_where_the_scenarios_evaluate_it() {
        let (mut small, mut wide) = (Rng::new(15), Rng::new(16));
        let mut worst: f64 = 0.0;
        // A stage grid's ω·t, wide arguments, and the multiples of π/2
        // (where the reduction cancels most).
        let points = (0..300_000)
            .map(|i| core::f64::consts::PI * (i as f64 * 5e-4))
            .chain((0..300_000).map(|_| small.range(-50.0, 50.0)))
            .chain((0..300_000).map(|_| wide.range(-8e5, 8e5)))
            .chain((-2000..2000).map(|q| q as f64 * core::f64::consts::FRAC_PI_2))
            .chain([0.0, -0.0, 1e-300, 8e5, -8e5, core::f64::consts::FRAC_PI_4]);
        for x in points {
            let (s, c) = sincos(x);
            let (ls, lc) = libm::sincos(x);
            let e = (s - ls).abs().max((c - lc).abs());
            worst = worst.max(e);
            assert!(e <= 2.3e-16, "x = {x:e}: ({s:e}, {c:e}) against libm ({ls:e}, {lc:e})");
        }
        assert!(worst > 0.0, "identical to libm everywhere: not the fast path");
        assert_eq!(sincos(0.0), (0.0, 1.0));
        assert_eq!((sin(0.0), cos(0.0)), (0.0, 1.0));
        for x in [9e5, -1e300, f64::INFINITY, f64::NAN] {
            let (s, c) = sincos(x);
            let (ls, lc) = libm::sincos(x);
            assert!(
                (s.to_bits(), c.to_bits()) == (ls.to_bits(), lc.to_bits()) || (s.is_nan() && ls.is_nan()),
                "x = {x}"
            );
        }
    }
}

//! The attitude reference r(t), ṙ(t), r̈(t) (`docs/MODEL.md` §6).
//!
//! Built-in shapes are analytic in t, so that ṙ and r̈ are exact; a
//! [`RefTable`] carries user data, one [`RefSample`] per control step,
//! borrowed from the caller (no allocation here).

// Per-channel loops index several arrays at once; an index reads clearest.
#![allow(clippy::needless_range_loop)]

use core::f64::consts::TAU;

use crate::error::{finite, finite_all, non_negative, non_negative_all, positive, Error};
use crate::math;
use crate::{Real, Vec3, Vec3Of};

/// Most sine components of a [`Reference::Multisine`] (fixed, so the shape
/// needs no heap).
pub const MULTISINE_MAX: usize = 8;

/// r, ṙ, r̈ at one instant, per channel (rad, rad/s, rad/s²).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RefSample<T: Real = f64> {
    /// r.
    pub r: Vec3Of<T>,
    /// ṙ.
    pub rd: Vec3Of<T>,
    /// r̈.
    pub rdd: Vec3Of<T>,
}

impl RefSample {
    /// The sample in the scalar `T`, rounded to nearest (the identity for `f64`).
    #[inline]
    pub fn cast<T: Real>(&self) -> RefSample<T> {
        RefSample { r: self.r.cast(), rd: self.rd.cast(), rdd: self.rdd.cast() }
    }
}

/// A reference given as data: `samples[k]` is r, ṙ, r̈ at the control step
/// t_k = k·`dt`. A run must have exactly `samples.len()` steps of `dt`
/// (checked by [`crate::closed_loop::Simulation::new`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefTable<'a> {
    /// The control step the table was made for, s.
    pub dt: f64,
    /// One sample per control step.
    pub samples: &'a [RefSample],
}

/// One field of a built-in shape, for samplers and serialisers that address
/// parameters by name (`"omega"`, `"target"`).
#[derive(Debug, PartialEq)]
pub enum Field<'f> {
    /// A scalar parameter.
    Scalar(&'f mut f64),
    /// A per-channel parameter (roll, pitch, yaw).
    Channels(&'f mut Vec3),
}

/// The attitude reference.
#[derive(Debug, Clone, Copy, PartialEq)]
// No heap in the core: the largest variant (a turbulence realisation, the
// multisine's arrays) is stored inline; a scenario is built once per run.
#[allow(clippy::large_enum_variant)]
pub enum Reference<'a> {
    /// A step to `target` (rad) at t = 0, ṙ = r̈ = 0 (Cases 1–3).
    Step {
        /// The held attitude, rad.
        target: Vec3,
    },
    /// r = rate·(t − start) from `start` on (0 before), per channel, until
    /// |r| reaches |hold| (then held); ṙ = rate while ramping, r̈ = 0 (the
    /// corners' impulses are not represented).
    Ramp {
        /// Slope, rad/s.
        rate: Vec3,
        /// Start time, s.
        start: f64,
        /// Where each channel stops, rad (same sign as `rate`); `None`: never.
        hold: Option<Vec3>,
    },
    /// r = offset + amplitude·sin(ω t + phase), per channel.
    Sine {
        /// Amplitude, rad.
        amplitude: Vec3,
        /// ω, rad/s.
        omega: Vec3,
        /// Phase, rad.
        phase: Vec3,
        /// Offset, rad.
        offset: Vec3,
    },
    /// r = offset + Σ_{j < count} amplitude_j·sin(ω_j t + phase_j), per channel.
    Multisine {
        /// Components used (1..=[`MULTISINE_MAX`]).
        count: usize,
        /// Amplitude of component j per channel, rad.
        amplitude: [Vec3; MULTISINE_MAX],
        /// ω of component j per channel, rad/s.
        omega: [Vec3; MULTISINE_MAX],
        /// Phase of component j per channel, rad.
        phase: [Vec3; MULTISINE_MAX],
        /// Offset, rad.
        offset: Vec3,
    },
    /// A linear frequency sweep from `f0` to `f1` Hz over `sweep` seconds,
    /// r = offset + amplitude·sin φ(t), φ(t) = 2π(f0 t + (f1 − f0) t²/(2T));
    /// after T the frequency stays at f1 (φ continues linearly).
    Chirp {
        /// Amplitude, rad.
        amplitude: Vec3,
        /// Start frequency, Hz.
        f0: f64,
        /// End frequency, Hz.
        f1: f64,
        /// Sweep time T, s.
        sweep: f64,
        /// Offset, rad.
        offset: Vec3,
    },
    /// r(t) = A(1 − e^{−t/τ}) + B sin(ω1 t) + C sin(ω2 t), per channel (Case 4).
    Hybrid {
        /// A, rad.
        a: Vec3,
        /// B, rad.
        b: Vec3,
        /// C, rad.
        c: Vec3,
        /// ω1, rad/s.
        w1: f64,
        /// ω2, rad/s.
        w2: f64,
        /// τ, s.
        tau: f64,
    },
    /// User data, one sample per control step.
    Table(RefTable<'a>),
}

#[inline]
fn sin_term(a: &Vec3, w: &Vec3, p: &Vec3, t: f64, out: &mut RefSample) {
    for ch in 0..3 {
        let (s, c) = math::sincos(w[ch] * t + p[ch]);
        out.r[ch] += a[ch] * s;
        out.rd[ch] += a[ch] * w[ch] * c;
        out.rdd[ch] -= a[ch] * w[ch] * w[ch] * s;
    }
}

impl Reference<'_> {
    /// The shape's name as the Python API spells it (`"step"`, `"chirp"`…).
    pub const fn kind_name(&self) -> &'static str {
        match self {
            Reference::Step { .. } => "step",
            Reference::Ramp { .. } => "ramp",
            Reference::Sine { .. } => "sine",
            Reference::Multisine { .. } => "multisine",
            Reference::Chirp { .. } => "chirp",
            Reference::Hybrid { .. } => "hybrid",
            Reference::Table(_) => "table",
        }
    }

    /// r, ṙ, r̈ at `t` (a table: the sample nearest t on its grid).
    #[inline(always)]
    pub fn sample(&self, t: f64) -> RefSample {
        match *self {
            Reference::Step { target } => RefSample { r: target, rd: Vec3::zeros(), rdd: Vec3::zeros() },
            Reference::Ramp { rate, start, hold } => {
                let mut out = RefSample::default();
                if t > start {
                    for ch in 0..3 {
                        let r = rate[ch] * (t - start);
                        match hold {
                            Some(h) if libm::fabs(r) >= libm::fabs(h[ch]) => out.r[ch] = h[ch],
                            _ => {
                                out.r[ch] = r;
                                out.rd[ch] = rate[ch];
                            }
                        }
                    }
                }
                out
            }
            Reference::Sine { amplitude, omega, phase, offset } => {
                let mut out = RefSample { r: offset, ..RefSample::default() };
                sin_term(&amplitude, &omega, &phase, t, &mut out);
                out
            }
            Reference::Multisine { count, amplitude, omega, phase, offset } => {
                let mut out = RefSample { r: offset, ..RefSample::default() };
                for j in 0..count.min(MULTISINE_MAX) {
                    sin_term(&amplitude[j], &omega[j], &phase[j], t, &mut out);
                }
                out
            }
            Reference::Chirp { amplitude, f0, f1, sweep, offset } => {
                let k = (f1 - f0) / sweep;
                let (phi, phi_d, phi_dd) = if t <= sweep {
                    (TAU * (f0 * t + 0.5 * k * t * t), TAU * (f0 + k * t), TAU * k)
                } else {
                    (TAU * (f0 * sweep + 0.5 * k * sweep * sweep + f1 * (t - sweep)), TAU * f1, 0.0)
                };
                let (s, c) = math::sincos(phi);
                RefSample {
                    r: offset + amplitude * s,
                    rd: amplitude * (c * phi_d),
                    rdd: amplitude * (c * phi_dd - s * phi_d * phi_d),
                }
            }
            Reference::Hybrid { a, b, c, w1, w2, tau } => {
                let ex = math::exp(-t / tau);
                let (s1, c1) = math::sincos(w1 * t);
                let (s2, c2) = math::sincos(w2 * t);
                RefSample {
                    r: a * (1.0 - ex) + b * s1 + c * s2,
                    rd: a * (ex / tau) + b * (w1 * c1) + c * (w2 * c2),
                    rdd: a * (-ex / (tau * tau)) - b * (w1 * w1 * s1) - c * (w2 * w2 * s2),
                }
            }
            Reference::Table(table) => {
                let n = table.samples.len();
                if n == 0 {
                    return RefSample::default();
                }
                let k = libm::round(t / table.dt);
                let k = if k.is_nan() || k < 0.0 { 0 } else { (k as usize).min(n - 1) };
                table.samples[k]
            }
        }
    }

    /// r, ṙ, r̈ at control step `k` (time `t` = k·h): a table's k-th sample,
    /// else [`Reference::sample`] at `t`.
    #[inline]
    pub fn sample_at(&self, k: usize, t: f64) -> RefSample {
        match self {
            Reference::Table(table) if k < table.samples.len() => table.samples[k],
            _ => self.sample(t),
        }
    }

    /// The size of the step the response is judged against (rise, settling,
    /// overshoot): the target of a step, the A term of the hybrid signal, the
    /// hold value of a ramp (none: 0, no step metrics), the offset of the
    /// periodic shapes, the last sample of a table.
    pub fn step_size(&self) -> Vec3 {
        match *self {
            Reference::Step { target } => target,
            Reference::Hybrid { a, .. } => a,
            Reference::Ramp { hold, .. } => hold.unwrap_or_else(Vec3::zeros),
            Reference::Sine { offset, .. } | Reference::Multisine { offset, .. } | Reference::Chirp { offset, .. } => {
                offset
            }
            Reference::Table(t) => t.samples.last().map(|s| s.r).unwrap_or_else(Vec3::zeros),
        }
    }

    /// The shape's scalar and per-channel parameters by name (not the
    /// multisine's component arrays, nor a table's data).
    pub fn field(&mut self, name: &str) -> Option<Field<'_>> {
        use Field::{Channels, Scalar};
        Some(match (self, name) {
            (Reference::Step { target }, "target") => Channels(target),
            (Reference::Ramp { rate, .. }, "rate") => Channels(rate),
            (Reference::Ramp { start, .. }, "start") => Scalar(start),
            (Reference::Ramp { hold: Some(h), .. }, "hold") => Channels(h),
            (Reference::Sine { amplitude, .. }, "amplitude") => Channels(amplitude),
            (Reference::Sine { omega, .. }, "omega") => Channels(omega),
            (Reference::Sine { phase, .. }, "phase") => Channels(phase),
            (
                Reference::Sine { offset, .. } | Reference::Multisine { offset, .. } | Reference::Chirp { offset, .. },
                "offset",
            ) => Channels(offset),
            (Reference::Chirp { amplitude, .. }, "amplitude") => Channels(amplitude),
            (Reference::Chirp { f0, .. }, "f0") => Scalar(f0),
            (Reference::Chirp { f1, .. }, "f1") => Scalar(f1),
            (Reference::Chirp { sweep, .. }, "sweep") => Scalar(sweep),
            (Reference::Hybrid { a, .. }, "a") => Channels(a),
            (Reference::Hybrid { b, .. }, "b") => Channels(b),
            (Reference::Hybrid { c, .. }, "c") => Channels(c),
            (Reference::Hybrid { w1, .. }, "w1") => Scalar(w1),
            (Reference::Hybrid { w2, .. }, "w2") => Scalar(w2),
            (Reference::Hybrid { tau, .. }, "tau") => Scalar(tau),
            _ => return None,
        })
    }

    /// Every parameter finite and in range; a table non-empty and finite.
    pub fn validate(&self) -> Result<(), Error> {
        match self {
            Reference::Step { target } => finite_all("reference.target", target.as_slice()),
            Reference::Ramp { rate, start, hold } => {
                finite_all("reference.rate", rate.as_slice())?;
                finite("reference.start", *start)?;
                if let Some(h) = hold {
                    finite_all("reference.hold", h.as_slice())?;
                    for ch in 0..3 {
                        if h[ch] * rate[ch] < 0.0 {
                            return Err(Error::invalid_at("reference.hold", ch, "of the sign of rate", h[ch]));
                        }
                    }
                }
                Ok(())
            }
            Reference::Sine { amplitude, omega, phase, offset } => {
                finite_all("reference.amplitude", amplitude.as_slice())?;
                non_negative_all("reference.omega", omega.as_slice())?;
                finite_all("reference.phase", phase.as_slice())?;
                finite_all("reference.offset", offset.as_slice())
            }
            Reference::Multisine { count, amplitude, omega, phase, offset } => {
                if *count == 0 || *count > MULTISINE_MAX {
                    return Err(Error::OutOfRange {
                        arg: "reference.count",
                        rule: "in 1..=8 (MULTISINE_MAX components)",
                        value: *count as i64,
                    });
                }
                for j in 0..*count {
                    finite_all("reference.amplitude", amplitude[j].as_slice())?;
                    non_negative_all("reference.omega", omega[j].as_slice())?;
                    finite_all("reference.phase", phase[j].as_slice())?;
                }
                finite_all("reference.offset", offset.as_slice())
            }
            Reference::Chirp { amplitude, f0, f1, sweep, offset } => {
                finite_all("reference.amplitude", amplitude.as_slice())?;
                non_negative("reference.f0", *f0)?;
                non_negative("reference.f1", *f1)?;
                positive("reference.sweep", *sweep)?;
                finite_all("reference.offset", offset.as_slice())
            }
            Reference::Hybrid { a, b, c, w1, w2, tau } => {
                finite_all("reference.a", a.as_slice())?;
                finite_all("reference.b", b.as_slice())?;
                finite_all("reference.c", c.as_slice())?;
                non_negative("reference.w1", *w1)?;
                non_negative("reference.w2", *w2)?;
                positive("reference.tau", *tau)
            }
            Reference::Table(table) => {
                positive("reference.dt", table.dt)?;
                if table.samples.is_empty() {
                    return Err(Error::OutOfRange { arg: "reference", rule: "a table of >= 1 sample", value: 0 });
                }
                for s in table.samples {
                    finite_all("reference.r", s.r.as_slice())?;
                    finite_all("reference.rd", s.rd.as_slice())?;
                    finite_all("reference.rdd", s.rdd.as_slice())?;
                }
                Ok(())
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ṙ and r̈ of every analytic shape against central differences of r.
    #[test]
    fn every_shape_s_derivatives_are_those_of_its_r() {
        let v = |a: f64, b: f64, c: f64| Vec3::new(a, b, c);
        let mut ms_a = [Vec3::zeros(); MULTISINE_MAX];
        let mut ms_w = [Vec3::zeros(); MULTISINE_MAX];
        let ms_p = [v(0.1, 0.2, 0.3); MULTISINE_MAX];
        ms_a[0] = v(0.02, 0.01, 0.03);
        ms_a[1] = v(0.01, 0.02, 0.005);
        ms_w[0] = v(1.0, 2.0, 3.0);
        ms_w[1] = v(5.0, 7.0, 0.5);
        let shapes = [
            // Corners (roll 3.5 s, pitch 1.25 s) away from the sample times.
            Reference::Ramp { rate: v(0.1, -0.2, 0.05), start: 0.5, hold: Some(v(0.3, -0.15, 1.0)) },
            Reference::Sine {
                amplitude: v(0.1, 0.2, 0.3),
                omega: v(1.0, 2.0, 3.0),
                phase: v(0.0, 1.0, 2.0),
                offset: v(0.01, 0.0, -0.02),
            },
            Reference::Multisine { count: 2, amplitude: ms_a, omega: ms_w, phase: ms_p, offset: v(0.0, 0.1, 0.0) },
            Reference::Chirp { amplitude: v(0.05, 0.02, 0.01), f0: 0.1, f1: 2.0, sweep: 5.0, offset: Vec3::zeros() },
        ];
        let d = 1e-5;
        for shape in shapes {
            for &t in &[0.3, 1.0, 2.7, 4.9, 6.1, 9.5] {
                let (m, s, p) = (shape.sample(t - d), shape.sample(t), shape.sample(t + d));
                let rd = (p.r - m.r) / (2.0 * d);
                let rdd = (p.rd - m.rd) / (2.0 * d);
                assert!((rd - s.rd).amax() < 1e-7, "{} ṙ at {t}: {rd} vs {}", shape.kind_name(), s.rd);
                assert!((rdd - s.rdd).amax() < 1e-5, "{} r̈ at {t}: {rdd} vs {}", shape.kind_name(), s.rdd);
            }
        }
    }

    #[test]
    fn a_ramp_holds_where_it_reaches_its_hold_value() {
        let ramp =
            Reference::Ramp { rate: Vec3::new(0.1, -0.1, 0.0), start: 1.0, hold: Some(Vec3::new(0.05, -0.2, 0.0)) };
        assert_eq!(ramp.sample(0.5).r, Vec3::zeros());
        let s = ramp.sample(1.4);
        assert!((s.r - Vec3::new(0.04, -0.04, 0.0)).amax() < 1e-15);
        assert_eq!(s.rd, Vec3::new(0.1, -0.1, 0.0));
        let s = ramp.sample(2.0);
        assert_eq!((s.r[0], s.rd[0]), (0.05, 0.0), "roll held at 0.05 from t = 1.5");
        assert!((s.r[1] + 0.1).abs() < 1e-15 && s.rd[1] == -0.1, "pitch still ramping");
        assert_eq!(ramp.step_size(), Vec3::new(0.05, -0.2, 0.0));
    }

    #[test]
    fn a_chirp_sweeps_from_f0_to_f1_and_stays_there() {
        let chirp =
            Reference::Chirp { amplitude: Vec3::repeat(1.0), f0: 0.5, f1: 3.0, sweep: 4.0, offset: Vec3::zeros() };
        // The instantaneous frequency φ̇/2π, from ṙ and r at a zero crossing of cos.
        let f_at = |t: f64| {
            let k = (3.0 - 0.5) / 4.0;
            if t <= 4.0 {
                0.5 + k * t
            } else {
                3.0
            }
        };
        for &t in &[0.0, 1.0, 3.9, 4.0, 7.0] {
            let s = chirp.sample(t);
            // r² + (ṙ/φ̇)² = A² for a unit-amplitude sine of phase φ.
            let w = TAU * f_at(t);
            assert!((s.r[0].powi(2) + (s.rd[0] / w).powi(2) - 1.0).abs() < 1e-12, "t = {t}");
        }
    }

    #[test]
    fn a_table_is_read_by_step_index_and_checked() {
        let samples = [
            RefSample { r: Vec3::repeat(1.0), ..Default::default() },
            RefSample { r: Vec3::repeat(2.0), ..Default::default() },
        ];
        let table = Reference::Table(RefTable { dt: 0.01, samples: &samples });
        assert_eq!(table.sample_at(1, 0.01).r[0], 2.0);
        assert_eq!(table.sample(0.0049).r[0], 1.0);
        assert_eq!(table.sample(5.0).r[0], 2.0, "past the end: the last sample");
        assert_eq!(table.step_size(), Vec3::repeat(2.0));
        assert!(table.validate().is_ok());
        let bad = [RefSample { rd: Vec3::new(0.0, f64::NAN, 0.0), ..Default::default() }];
        let e = Reference::Table(RefTable { dt: 0.01, samples: &bad }).validate().unwrap_err();
        assert!(
            matches!(e, Error::Invalid { arg: "reference.rd", index: Some(1), value, .. } if value.is_nan()),
            "{e:?}"
        );
        let e = Reference::Table(RefTable { dt: 0.01, samples: &[] }).validate().unwrap_err();
        assert_eq!(e.arg(), "reference");
    }

    #[test]
    fn bad_parameters_are_refused_naming_them() {
        let chirp = Reference::Chirp { amplitude: Vec3::zeros(), f0: 1.0, f1: 2.0, sweep: 0.0, offset: Vec3::zeros() };
        assert_eq!(chirp.validate().unwrap_err().arg(), "reference.sweep");
        let ramp =
            Reference::Ramp { rate: Vec3::new(1.0, 0.0, 0.0), start: 0.0, hold: Some(Vec3::new(-1.0, 0.0, 0.0)) };
        assert_eq!(ramp.validate().unwrap_err().arg(), "reference.hold");
        let sine = Reference::Sine {
            amplitude: Vec3::zeros(),
            omega: Vec3::new(1.0, -1.0, 0.0),
            phase: Vec3::zeros(),
            offset: Vec3::zeros(),
        };
        assert_eq!(sine.validate().unwrap_err(), Error::invalid_at("reference.omega", 1, "finite and >= 0", -1.0));
    }
}

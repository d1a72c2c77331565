//! The external disturbance ℜ(t) (rad/s², `docs/MODEL.md` §2 and §6): a sum
//! of up to [`MAX_PARTS`] parts, each a built-in shape (the paper's Ψ(t), a
//! constant, a sine, a 1 − cos gust, seeded Dryden-type turbulence) or a
//! [`DisturbanceTable`] of user data borrowed from the caller.
//!
//! The loop needs ℜ at the RK4 stage times of each step, t_k, t_k + h/2 and
//! t_k + h ([`Stages`], `docs/MODEL.md` §4): [`Disturbance::stages`] gives
//! them, a table by its step index (so a table holds exactly what it was
//! evaluated at, with no interpolation inside the loop).

// Per-channel loops index several arrays at once; an index reads clearest.
#![allow(clippy::needless_range_loop)]

use core::f64::consts::{FRAC_PI_2, TAU};

use crate::error::{finite, finite_all, non_negative, non_negative_all, positive, Error};
use crate::math;
use crate::rng::Rng;
use crate::{Vec3, Vec3Of};

use super::reference::Field;

/// ℜ at the stage times t, t + h/2, t + h of one RK4 step.
pub type Stages<T = f64> = [Vec3Of<T>; 3];

/// No disturbance at any stage (a plant stepped outside a scenario).
pub const CALM: Stages = [Vec3::new(0.0, 0.0, 0.0); 3];

/// Most parts of one [`Disturbance`].
pub const MAX_PARTS: usize = 4;

/// Cosine components per channel of [`Turbulence`].
pub const TURBULENCE_COMPONENTS: usize = 16;

/// The generator stream of the turbulence's frequencies and phases (apart
/// from the sensor noise's stream 0 of the same seed).
pub const TURBULENCE_STREAM: u64 = 0x7475_7262;

/// The paper's Ψ(t) = a·sin(ω t) + b·1(t ≥ t_b), rad/s² (Case 3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Psi {
    /// Sine amplitude per channel, rad/s².
    pub a: Vec3,
    /// Sine frequency, rad/s.
    pub omega: f64,
    /// Step amplitude per channel, rad/s².
    pub b: Vec3,
    /// Step time, s.
    pub t_b: f64,
}

impl Psi {
    /// Case 3: a = (0.5, 0.5, 0.3), ω = π, b = (0.3, 0.3, 0.2) from 5 s.
    pub const CASE3: Psi =
        Psi { a: Vec3::new(0.5, 0.5, 0.3), omega: core::f64::consts::PI, b: Vec3::new(0.3, 0.3, 0.2), t_b: 5.0 };

    /// Ψ(t).
    #[inline]
    pub fn at(&self, t: f64) -> Vec3 {
        let step = if t >= self.t_b { self.b } else { Vec3::zeros() };
        self.a * math::sin(self.omega * t) + step
    }
}

/// Dryden-type turbulence torque, per channel a stationary Gaussian-like
/// process of standard deviation σ and correlation time τ, as a spectral sum
/// of cosines (`docs/MODEL.md` §6):
///
/// d_c(t) = σ_c·√(2/M) Σ_{i<M} cos(ω_{c,i} t + φ_{c,i}),  M = 16,
///
/// with the frequencies stratified over the first-order (Dryden) spectrum
/// S(ω) ∝ 1/(1 + ω²τ²) cut at `cutoff`: ω = tan(π q / 2)/τ at quantiles
/// q = q_c (i + u_i)/M, q_c = (2/π)·atan(cutoff·τ), u_i and the phases
/// uniform from the seed. Over seeds the variance is σ² exactly and the
/// autocorrelation σ²(e^{−|Δ|/τ} − the spectrum's tail beyond the cutoff)/q_c;
/// each realisation is a smooth function of t, evaluable at any time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Turbulence {
    sigma: Vec3,
    tau: f64,
    cutoff: f64,
    seed: u64,
    omega: [[f64; TURBULENCE_COMPONENTS]; 3],
    phase: [[f64; TURBULENCE_COMPONENTS]; 3],
}

impl Turbulence {
    /// Intensity `sigma` (rad/s² per channel), correlation time `tau` (s),
    /// spectrum cut at `cutoff` (rad/s), the realisation of `seed`.
    pub fn new(sigma: Vec3, tau: f64, cutoff: f64, seed: u64) -> Result<Self, Error> {
        non_negative_all("disturbance.sigma", sigma.as_slice())?;
        positive("disturbance.tau", tau)?;
        positive("disturbance.cutoff", cutoff)?;
        let mut rng = Rng::stream(seed, TURBULENCE_STREAM);
        let q_c = libm::atan(cutoff * tau) / FRAC_PI_2;
        let m = TURBULENCE_COMPONENTS as f64;
        let mut omega = [[0.0; TURBULENCE_COMPONENTS]; 3];
        let mut phase = [[0.0; TURBULENCE_COMPONENTS]; 3];
        for ch in 0..3 {
            for i in 0..TURBULENCE_COMPONENTS {
                let q = q_c * (i as f64 + rng.uniform()) / m;
                omega[ch][i] = libm::tan(FRAC_PI_2 * q) / tau;
                phase[ch][i] = TAU * rng.uniform();
            }
        }
        Ok(Turbulence { sigma, tau, cutoff, seed, omega, phase })
    }

    /// σ per channel, rad/s².
    pub fn sigma(&self) -> Vec3 {
        self.sigma
    }

    /// τ, s.
    pub fn tau(&self) -> f64 {
        self.tau
    }

    /// The spectrum's cutoff, rad/s.
    pub fn cutoff(&self) -> f64 {
        self.cutoff
    }

    /// The seed of the realisation.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The same turbulence with another intensity (the realisation kept).
    pub fn with_sigma(self, sigma: Vec3) -> Result<Self, Error> {
        non_negative_all("disturbance.sigma", sigma.as_slice())?;
        Ok(Turbulence { sigma, ..self })
    }

    /// The frequencies of channel `ch` (0..3), rad/s.
    pub fn frequencies(&self, ch: usize) -> &[f64; TURBULENCE_COMPONENTS] {
        &self.omega[ch % 3]
    }

    /// The phases of channel `ch` (0..3), rad.
    pub fn phases(&self, ch: usize) -> &[f64; TURBULENCE_COMPONENTS] {
        &self.phase[ch % 3]
    }

    /// The torque acceleration at `t`, rad/s².
    #[inline]
    pub fn at(&self, t: f64) -> Vec3 {
        let norm = libm::sqrt(2.0 / TURBULENCE_COMPONENTS as f64);
        let mut d = Vec3::zeros();
        for ch in 0..3 {
            if self.sigma[ch] == 0.0 {
                continue;
            }
            let mut s = 0.0;
            for i in 0..TURBULENCE_COMPONENTS {
                s += math::cos(self.omega[ch][i] * t + self.phase[ch][i]);
            }
            d[ch] = self.sigma[ch] * norm * s;
        }
        d
    }
}

/// A disturbance given as data: `stages[k]` is ℜ at t_k, t_k + h/2 and
/// t_k + h of control step k (t_k = k·`dt`), exactly the times the loop
/// integrates over. A run must have exactly `stages.len()` steps of `dt`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisturbanceTable<'a> {
    /// The control step the table was made for, s.
    pub dt: f64,
    /// One [`Stages`] per control step.
    pub stages: &'a [Stages],
}

/// One part of a [`Disturbance`].
#[derive(Debug, Clone, Copy, PartialEq)]
// No heap in the core: the largest variant (a turbulence realisation, the
// multisine's arrays) is stored inline; a scenario is built once per run.
#[allow(clippy::large_enum_variant)]
pub enum DisturbancePart<'a> {
    /// The paper's Ψ(t) (Case 3).
    Paper(Psi),
    /// A constant, rad/s².
    Constant(Vec3),
    /// amplitude·sin(ω t + phase), per channel.
    Sine {
        /// Amplitude, rad/s².
        amplitude: Vec3,
        /// ω, rad/s.
        omega: Vec3,
        /// Phase, rad.
        phase: Vec3,
    },
    /// A 1 − cos gust: (amplitude/2)·(1 − cos(2π(t − start)/duration)) for
    /// start ≤ t ≤ start + duration, 0 otherwise (peak `amplitude` mid-gust).
    Gust {
        /// Onset, s.
        start: f64,
        /// Length, s.
        duration: f64,
        /// Peak per channel, rad/s².
        amplitude: Vec3,
    },
    /// Seeded Dryden-type turbulence.
    Turbulence(Turbulence),
    /// User data at the stage times.
    Table(DisturbanceTable<'a>),
}

impl DisturbancePart<'_> {
    /// The part's name as the Python API spells it (`"gust"`…).
    pub const fn kind_name(&self) -> &'static str {
        match self {
            DisturbancePart::Paper(_) => "paper",
            DisturbancePart::Constant(_) => "constant",
            DisturbancePart::Sine { .. } => "sine",
            DisturbancePart::Gust { .. } => "gust",
            DisturbancePart::Turbulence(_) => "turbulence",
            DisturbancePart::Table(_) => "table",
        }
    }

    /// The part at `t` (a table: its stage nearest t on the half-step grid).
    #[inline]
    pub fn at(&self, t: f64) -> Vec3 {
        match self {
            DisturbancePart::Paper(p) => p.at(t),
            DisturbancePart::Constant(c) => *c,
            DisturbancePart::Sine { amplitude, omega, phase } => {
                Vec3::from_fn(|ch, _| amplitude[ch] * math::sin(omega[ch] * t + phase[ch]))
            }
            DisturbancePart::Gust { start, duration, amplitude } => {
                if t >= *start && t <= start + duration {
                    amplitude * (0.5 * (1.0 - math::cos(TAU * (t - start) / duration)))
                } else {
                    Vec3::zeros()
                }
            }
            DisturbancePart::Turbulence(tb) => tb.at(t),
            DisturbancePart::Table(table) => {
                let n = table.stages.len();
                if n == 0 {
                    return Vec3::zeros();
                }
                let j = libm::round(2.0 * t / table.dt);
                let j = if j.is_nan() || j < 0.0 { 0 } else { j as usize };
                let (k, stage) = (j / 2, j % 2);
                if k >= n {
                    table.stages[n - 1][2]
                } else {
                    table.stages[k][stage]
                }
            }
        }
    }

    /// The part at the stage times of step `k` (time `t`, step `h`).
    #[inline]
    pub fn stages(&self, k: usize, t: f64, h: f64) -> Stages {
        match self {
            DisturbancePart::Table(table) if k < table.stages.len() => table.stages[k],
            // The very expressions of `integrate::rk4_step`'s stage times.
            _ => [self.at(t), self.at(t + 0.5 * h), self.at(t + h)],
        }
    }

    /// The scalar and per-channel parameters by name (not a turbulence's
    /// realisation nor a table's data; a turbulence's σ through
    /// [`Turbulence::with_sigma`]).
    pub fn field(&mut self, name: &str) -> Option<Field<'_>> {
        use Field::{Channels, Scalar};
        Some(match (self, name) {
            (DisturbancePart::Paper(p), "a") => Channels(&mut p.a),
            (DisturbancePart::Paper(p), "b") => Channels(&mut p.b),
            (DisturbancePart::Paper(p), "omega") => Scalar(&mut p.omega),
            (DisturbancePart::Paper(p), "t_b") => Scalar(&mut p.t_b),
            (DisturbancePart::Constant(c), "value") => Channels(c),
            (DisturbancePart::Sine { amplitude, .. }, "amplitude") => Channels(amplitude),
            (DisturbancePart::Sine { omega, .. }, "omega") => Channels(omega),
            (DisturbancePart::Sine { phase, .. }, "phase") => Channels(phase),
            (DisturbancePart::Gust { start, .. }, "start") => Scalar(start),
            (DisturbancePart::Gust { duration, .. }, "duration") => Scalar(duration),
            (DisturbancePart::Gust { amplitude, .. }, "amplitude") => Channels(amplitude),
            _ => return None,
        })
    }

    /// Every parameter finite and in range; a table non-empty and finite.
    pub fn validate(&self) -> Result<(), Error> {
        match self {
            DisturbancePart::Paper(d) => {
                finite_all("disturbance.a", d.a.as_slice())?;
                finite_all("disturbance.b", d.b.as_slice())?;
                non_negative("disturbance.omega", d.omega)?;
                finite("disturbance.t_b", d.t_b)
            }
            DisturbancePart::Constant(c) => finite_all("disturbance.value", c.as_slice()),
            DisturbancePart::Sine { amplitude, omega, phase } => {
                finite_all("disturbance.amplitude", amplitude.as_slice())?;
                non_negative_all("disturbance.omega", omega.as_slice())?;
                finite_all("disturbance.phase", phase.as_slice())
            }
            DisturbancePart::Gust { start, duration, amplitude } => {
                finite("disturbance.start", *start)?;
                positive("disturbance.duration", *duration)?;
                finite_all("disturbance.amplitude", amplitude.as_slice())
            }
            DisturbancePart::Turbulence(tb) => {
                non_negative_all("disturbance.sigma", tb.sigma.as_slice())?;
                positive("disturbance.tau", tb.tau)?;
                positive("disturbance.cutoff", tb.cutoff)
            }
            DisturbancePart::Table(table) => {
                positive("disturbance.dt", table.dt)?;
                if table.stages.is_empty() {
                    return Err(Error::OutOfRange { arg: "disturbance", rule: "a table of >= 1 step", value: 0 });
                }
                for st in table.stages {
                    for s in st {
                        finite_all("disturbance", s.as_slice())?;
                    }
                }
                Ok(())
            }
        }
    }
}

/// ℜ(t): the sum of up to [`MAX_PARTS`] parts (none: no disturbance).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Disturbance<'a> {
    parts: [Option<DisturbancePart<'a>>; MAX_PARTS],
}

impl<'a> From<Psi> for Disturbance<'a> {
    fn from(p: Psi) -> Self {
        Disturbance::from(DisturbancePart::Paper(p))
    }
}

impl<'a> From<DisturbancePart<'a>> for Disturbance<'a> {
    fn from(p: DisturbancePart<'a>) -> Self {
        let mut parts = [None; MAX_PARTS];
        parts[0] = Some(p);
        Disturbance { parts }
    }
}

impl<'a> Disturbance<'a> {
    /// No disturbance.
    pub const NONE: Disturbance<'static> = Disturbance { parts: [None; MAX_PARTS] };

    /// The sum of `parts` (at most [`MAX_PARTS`]).
    pub fn sum(parts: &[DisturbancePart<'a>]) -> Result<Self, Error> {
        let mut d = Disturbance::default();
        for p in parts {
            d = d.plus(*p)?;
        }
        Ok(d)
    }

    /// This disturbance plus `part`; refused past [`MAX_PARTS`] parts.
    pub fn plus(mut self, part: DisturbancePart<'a>) -> Result<Self, Error> {
        match self.parts.iter_mut().find(|p| p.is_none()) {
            Some(slot) => {
                *slot = Some(part);
                Ok(self)
            }
            None => Err(Error::OutOfRange {
                arg: "disturbance",
                rule: "a sum of at most 4 parts (MAX_PARTS)",
                value: MAX_PARTS as i64 + 1,
            }),
        }
    }

    /// No part.
    pub fn is_none(&self) -> bool {
        self.parts.iter().all(Option::is_none)
    }

    /// The parts, in the order they were added.
    pub fn parts(&self) -> impl Iterator<Item = &DisturbancePart<'a>> + '_ {
        self.parts.iter().flatten()
    }

    /// The parts, mutable (a sampler sets their parameters).
    pub fn parts_mut(&mut self) -> impl Iterator<Item = &mut DisturbancePart<'a>> + '_ {
        self.parts.iter_mut().flatten()
    }

    /// ℜ(t) (tables: their stage nearest t, see [`DisturbancePart::at`]).
    #[inline]
    pub fn at(&self, t: f64) -> Vec3 {
        self.parts().fold(Vec3::zeros(), |acc, p| acc + p.at(t))
    }

    /// ℜ at the stage times t, t + h/2, t + h of control step `k` (t = k·h),
    /// what the plant integrates over that step.
    #[inline]
    pub fn stages(&self, k: usize, t: f64, h: f64) -> Stages {
        let mut out = [Vec3::zeros(); 3];
        let mut parts = self.parts();
        // One part (every paper case): its values as they are, so that
        // nothing is added to them (bit-identical to evaluating it alone).
        match (parts.next(), parts.next()) {
            (None, _) => {}
            (Some(p), None) => out = p.stages(k, t, h),
            _ => {
                for p in self.parts() {
                    let s = p.stages(k, t, h);
                    for i in 0..3 {
                        out[i] += s[i];
                    }
                }
            }
        }
        out
    }

    /// [`Disturbance::stages`] of step `k` given `first` = ℜ(t) computed
    /// before: the last stage of step k − 1, when its t + h is this step's t
    /// bit for bit. The closed loop carries it over, one evaluation of three
    /// saved (a sine, or 48 cosines of turbulence, per step); a table's rows
    /// are independent data, so with a table every stage is looked up.
    #[inline]
    pub fn stages_from(&self, first: Vec3, k: usize, t: f64, h: f64) -> Stages {
        if self.parts().any(|p| matches!(p, DisturbancePart::Table(_))) {
            return self.stages(k, t, h);
        }
        let mut out = [first, Vec3::zeros(), Vec3::zeros()];
        let mut parts = self.parts();
        match (parts.next(), parts.next()) {
            (None, _) => {}
            (Some(p), None) => (out[1], out[2]) = (p.at(t + 0.5 * h), p.at(t + h)),
            _ => {
                for p in self.parts() {
                    out[1] += p.at(t + 0.5 * h);
                    out[2] += p.at(t + h);
                }
            }
        }
        out
    }

    /// Every part valid.
    pub fn validate(&self) -> Result<(), Error> {
        self.parts().try_for_each(|p| p.validate())
    }
}

/// The turbulence's ensemble autocorrelation at lag `lag` (s) over its
/// σ² (per channel, the same for all): (1/q_c)·∫₀^{q_c} cos(tan(πq/2)·lag/τ) dq
/// by the stratified quadrature's expectation, computed here by Simpson's
/// rule on 2000 panels (a check for tests; e^{−|lag|/τ} when the cutoff is
/// infinite).
pub fn turbulence_correlation(tau: f64, cutoff: f64, lag: f64) -> f64 {
    let q_c = libm::atan(cutoff * tau) / FRAC_PI_2;
    let n = 2000;
    let f = |q: f64| libm::cos(libm::tan(FRAC_PI_2 * q) * lag / tau);
    let h = q_c / n as f64;
    let mut s = f(0.0) + f(q_c);
    for i in 1..n {
        s += f(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * h / 3.0 / q_c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gust_is_one_minus_cos_and_zero_outside() {
        let g = DisturbancePart::Gust { start: 2.0, duration: 1.0, amplitude: Vec3::new(1.0, -2.0, 0.5) };
        assert_eq!(g.at(1.99), Vec3::zeros());
        assert_eq!(g.at(3.01), Vec3::zeros());
        assert!((g.at(2.5) - Vec3::new(1.0, -2.0, 0.5)).amax() < 1e-15, "the peak mid-gust");
        assert!((g.at(2.25) - Vec3::new(0.5, -1.0, 0.25)).amax() < 1e-15);
    }

    #[test]
    fn a_sum_adds_its_parts_and_refuses_a_fifth() {
        let c = DisturbancePart::Constant(Vec3::new(0.1, 0.2, 0.3));
        let d = Disturbance::sum(&[c, DisturbancePart::Paper(Psi::CASE3)]).unwrap();
        let t = 5.3;
        assert!((d.at(t) - (Psi::CASE3.at(t) + Vec3::new(0.1, 0.2, 0.3))).amax() < 1e-15);
        let s = d.stages(3, t, 1e-3);
        assert_eq!(s[2], c.at(t + 1e-3) + Psi::CASE3.at(t + 1e-3));
        let e = Disturbance::sum(&[c; 5]).unwrap_err();
        assert_eq!(e.arg(), "disturbance");
        assert!(Disturbance::NONE.is_none() && Disturbance::NONE.stages(0, 0.0, 1e-3) == [Vec3::zeros(); 3]);
    }

    #[test]
    fn one_part_s_stages_are_its_own_values_bit_for_bit() {
        let d = Disturbance::from(Psi::CASE3);
        let (t, h) = (4.9995, 1e-3);
        let s = d.stages(0, t, h);
        assert_eq!(s, [Psi::CASE3.at(t), Psi::CASE3.at(t + 0.5 * h), Psi::CASE3.at(t + h)]);
    }

    #[test]
    fn stages_from_a_carried_first_stage_equal_stages_bit_for_bit() {
        let c = DisturbancePart::Constant(Vec3::new(0.1, 0.2, 0.3));
        let turbulence = DisturbancePart::Turbulence(Turbulence::new(Vec3::new(0.2, 0.1, 0.05), 0.5, 30.0, 7).unwrap());
        let h = 1e-3;
        for d in [
            Disturbance::from(Psi::CASE3),
            Disturbance::sum(&[c, DisturbancePart::Paper(Psi::CASE3), turbulence]).unwrap(),
        ] {
            let mut carried = d.stages(0, 0.0, h);
            for k in 1..2000 {
                let t = k as f64 * h;
                let fresh = d.stages(k, t, h);
                if (k - 1) as f64 * h + h == t {
                    assert_eq!(d.stages_from(carried[2], k, t, h), fresh, "step {k}");
                }
                carried = fresh;
            }
        }
        let stages = [[Vec3::repeat(1.0), Vec3::repeat(2.0), Vec3::repeat(3.0)]; 2];
        let table = Disturbance::from(DisturbancePart::Table(DisturbanceTable { dt: 0.1, stages: &stages }));
        assert_eq!(table.stages_from(Vec3::repeat(9.0), 1, 0.1, 0.1), stages[1], "a table ignores the carry");
    }

    #[test]
    fn a_table_is_read_by_step_and_stage() {
        let stages = [
            [Vec3::repeat(1.0), Vec3::repeat(2.0), Vec3::repeat(3.0)],
            [Vec3::repeat(4.0), Vec3::repeat(5.0), Vec3::repeat(6.0)],
        ];
        let p = DisturbancePart::Table(DisturbanceTable { dt: 0.1, stages: &stages });
        assert_eq!(p.stages(1, 0.1, 0.1), stages[1]);
        assert_eq!(p.at(0.05)[0], 2.0);
        assert_eq!(p.at(0.1)[0], 4.0, "t_1 is step 1's first stage");
        assert_eq!(p.at(7.0)[0], 6.0, "past the end: the last stage");
        assert!(p.validate().is_ok());
        let bad = [[Vec3::zeros(), Vec3::new(0.0, 0.0, f64::INFINITY), Vec3::zeros()]];
        let e = DisturbancePart::Table(DisturbanceTable { dt: 0.1, stages: &bad }).validate().unwrap_err();
        assert_eq!(e, Error::invalid_at("disturbance", 2, "finite", f64::INFINITY));
    }

    /// Over seeds, the turbulence has variance σ² and the autocorrelation of
    /// its (cut) first-order spectrum, e^{−Δ/τ} within the tail the cutoff
    /// removes; tolerances are 4 standard errors of the estimates.
    #[test]
    fn turbulence_has_its_variance_and_correlation_time_over_seeds() {
        let (sigma, tau) = (Vec3::new(0.2, 0.5, 1.0), 0.4);
        let cutoff = 100.0 / tau;
        let seeds = 4000;
        let (t0, lags) = (3.7, [0.0, 0.5 * tau, tau, 2.0 * tau]);
        let mut c = [[0.0; 4]; 3];
        for seed in 0..seeds {
            let tb = Turbulence::new(sigma, tau, cutoff, seed).unwrap();
            let d0 = tb.at(t0);
            for (j, lag) in lags.iter().enumerate() {
                let d1 = tb.at(t0 + lag);
                for ch in 0..3 {
                    c[ch][j] += d0[ch] * d1[ch] / (sigma[ch] * sigma[ch]);
                }
            }
        }
        // A sample covariance of N pairs has standard error ≤ √(2/N) (σ² = 1).
        let tol = 4.0 * libm::sqrt(2.0 / seeds as f64);
        for ch in 0..3 {
            for (j, lag) in lags.iter().enumerate() {
                let got = c[ch][j] / seeds as f64;
                let want = turbulence_correlation(tau, cutoff, *lag);
                assert!((got - want).abs() < tol, "channel {ch}, lag {lag}: {got} vs {want} (tol {tol})");
                // The cut spectrum is Dryden's to 1.3 % of σ².
                assert!((want - libm::exp(-lag / tau)).abs() < 0.013, "lag {lag}: {want}");
            }
        }
        // The correlation time: R(τ)/σ² = e^{−1} to the cutoff's tail.
        assert!((turbulence_correlation(tau, cutoff, tau) - (-1.0f64).exp()).abs() < 0.013);
    }

    #[test]
    fn turbulence_is_reproducible_from_its_seed_and_refuses_bad_parameters() {
        let a = Turbulence::new(Vec3::repeat(1.0), 0.5, 200.0, 7).unwrap();
        let b = Turbulence::new(Vec3::repeat(1.0), 0.5, 200.0, 7).unwrap();
        let c = Turbulence::new(Vec3::repeat(1.0), 0.5, 200.0, 8).unwrap();
        assert_eq!(a.at(1.234), b.at(1.234));
        assert_ne!(a.at(1.234), c.at(1.234));
        assert!(a.frequencies(0).iter().all(|w| *w >= 0.0 && *w <= 200.0));
        assert_eq!(Turbulence::new(Vec3::repeat(1.0), 0.0, 200.0, 0).unwrap_err().arg(), "disturbance.tau");
        assert_eq!(Turbulence::new(Vec3::new(1.0, -1.0, 0.0), 0.5, 200.0, 0).unwrap_err().arg(), "disturbance.sigma");
        assert_eq!(Turbulence::new(Vec3::repeat(1.0), 0.5, f64::NAN, 0).unwrap_err().arg(), "disturbance.cutoff");
    }
}

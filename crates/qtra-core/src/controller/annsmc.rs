//! The paper's adaptive neural-network sliding-mode controller (ANNSMC),
//! eq (22)–(23) with μ_N from one RBF network per channel, eq (27)
//! (`docs/MODEL.md` §5).
//!
//! ```text
//! u   = Γ⁻¹(−c⊙ė + r̈ − f(y) − μ_N⊙η⊙sgn(s))                    eq (23), ℜ̂ = 0
//! μ_N = clamp(Wᵀh(X), 0, μ_max),   X = [s, ṡ̂]                  eq (22), (27)
//! ```
//!
//! **ṡ estimate.** ṡ is not measured. This controller uses a first-order
//! filtered difference of s, ṡ̂ ← ṡ̂ + α((s_k − s_{k−1})/h − ṡ̂) with
//! α = h/(τ_s + h): it needs no model, so it sees everything that moves s
//! (disturbance, inertia mismatch, torque saturation, the discretisation),
//! which is exactly what the switching gain has to learn. A model
//! prediction would be blind to all of them: under eq (23) the model says
//! ṡ = −μ_N·η·sgn(s), with ℜ = 0. The filter matters because of Case 2's
//! sensor noise: σ = 3.3e-3 on angle and rate gives σ_s = σ·√(c² + 1) ≈
//! 1.7e-2 on s (c = 5), so the raw difference carries ≈ √2·σ_s/h ≈ 24 rad/s²
//! of noise at 1 kHz, ten times η; the filter brings it to ≈ σ_s/τ_s, 0.3
//! with the default τ_s = 50 ms. With τ_s = 0 the noisy X leaves the
//! centres and μ_N collapses to 0 (`BENCHMARKS.md`, design measurements).
//!
//! **Leakage by the approximation error** (the default reading of
//! `docs/MODEL.md` §5). Under eq (23), eq (18) gives ṡ = ℜ − μ_N·η·sgn(s), so
//! the disturbance the switching term must dominate is observable as the
//! residual ℜ̃ = ṡ + μ_N·η·sgn(s). Discretely, the difference s_k − s_{k−1}
//! was produced by the switching command of step k−1, so
//!
//! ```text
//! ℜ̃_k ← ℜ̃_{k−1} + α((s_k − s_{k−1})/h + μ_{N,k−1}·η·sgn(s_{k−1}) − ℜ̃_{k−1})
//! ```
//!
//! with the *same* filter as ṡ̂: filtering ṡ but not the switching term
//! leaves ±μ_N·η of raw switching in ℜ̃ and μ_N ratchets itself up. Then
//!
//! ```text
//! μ* = min((|ℜ̃| + λ|s|)/η + margin, μ_max)        ideal factor
//! ε  = μ* − μ_N                                   approximation error (eq 28 averages ε²)
//! Ẇ  = γ(ε·h(X) − κ|ε|·W),  W projected onto [0, W_max]
//! ```
//!
//! λ = 0 is exactly `docs/MODEL.md`'s default. λ > 0 (the shipped default) is
//! the project's documented extension: it asks the ideal factor for a
//! proportional reaching rate λ|s| on top of the disturbance bound (the
//! constant-plus-proportional reaching law of Gao & Hung), so the network
//! learns "large gain far from the surface, small gain on it" — fast
//! reaching without the fixed large η that makes SMC chatter. On the surface
//! λ|s| ≈ 0 and the two readings coincide. The `nn_annsmc` tests check
//! both.
//!
//! **Eq (23)'s ℜ_k** (optional, ρ > 0). `docs/MODEL.md` §5 writes the law with
//! ℜ̂ = 0; the paper's eq (23) keeps −ℜ_k in the bracket and Remark 2 says
//! the controller estimates it. The residual is that estimate, so ρ ∈ [0, 1]
//! feeds ρ·ℜ̃ forward: u = Γ⁻¹(v_eq − ρ·ℜ̃ − μ_N·η·sgn(s)). The residual
//! then adds back the whole correction commanded at k−1, so it still
//! estimates all of ℜ, and μ* asks the switching term to cover only what is
//! left, (1 − ρ)|ℜ̃|. ρ = 0 (default) is `docs/MODEL.md`'s law.
//!
//! The leakage κ|ε|W is Narendra's e-modification: it vanishes when the
//! network is exact and otherwise pulls the weights back, bounding them
//! (at a fixed X, Wᵀh ≤ ‖h‖²/κ) independently of the projection.
//!
//! **Projection.** W_j ∈ [0, W_max] and h_j > 0 give μ_N ≥ 0 at every step,
//! the condition eq (26) needs for V̇ = −μ_N·η·|s| ≤ 0; the output clamp
//! gives μ_N ≤ μ_max, and since μ* is capped at μ_max too, ε ≤ 0 while the
//! clamp binds: the weights can only come down then (no windup). Weights,
//! filters and the previous s are committed only when everything is finite
//! (the [`Output::commit`] pattern); after a fault the difference restarts
//! instead of spanning the gap.
//!
//! **Anti-windup** from the actuators' saturation feedback
//! ([`Controller::set_saturation`]): the switching part of u is −μ_N·η·sgn(s),
//! so on a channel whose torque fell short upward a larger μ_N raises u when
//! s < 0 — there (and short downward with s > 0) a weight step that would
//! raise Wᵀh is not taken: the adaptation does not learn a gain the actuators
//! cannot deliver.
//!
//! All parameters, including the M-CBDCS-tuned centres, widths and initial
//! weights (Section 3.2.1), live in one validated `Copy` struct
//! [`AnnsmcGains`], so a tuner can write a particle straight into it.

use super::{inputs_ok, sgn, Assumptions, Condition, Controller, Law, Output, ParamSet, Status, Surface};
use crate::error::Error;
use crate::lanes::{self, gather_gains, Bits, LaneBits, LaneLaw, Lanes, ModelLanes, OutputLanes, RefLanes, SurfaceLanes, S6, V3};
use crate::model::NominalModel;
use crate::params::Inertia;
use crate::rbf::{Rbf, RbfLanes, INPUTS};
use crate::scenario::RefSample;
use crate::{Real, StateOf, Vec3, Vec3Of};

crate::gains! {
    /// Parameters of [`Annsmc`], per channel (roll, pitch, yaw); `H` hidden
    /// units (the paper's 4 by default). Beyond each parameter's own rule,
    /// the initial weights lie in [0, W_max] of their channel.
    pub struct AnnsmcGains<const H: usize = 4> for Annsmc<H> {
        /// Surface slope c > 0, eq (17).
        c: Vec3, "1/s", Positive, log(0.5, 50.0);
        /// Switching gain η > 0 of eq (22) (μ_N scales it).
        eta: Vec3, "rad/s²", Positive, log(0.01, 20.0);
        /// Centres C_j in X = [s, ṡ] (rad/s, rad/s²), `[channel][unit][input]`, eq (27).
        centers: [[[f64; INPUTS]; H]; 3], "rad/s, rad/s²", Finite, lin(-0.5, 0.5; -5.0, 5.0);
        /// Widths b_j > 0, `[channel][unit]`, eq (27).
        widths: [[f64; H]; 3], "rad/s, rad/s²", Positive, log(0.02, 10.0);
        /// Initial weights W_j ∈ [0, W_max], `[channel][unit]`.
        weights: [[f64; H]; 3], "1", NonNegative, lin(0.0, 3.0);
        /// Adaptation rate γ ≥ 0.
        gamma: Vec3, "1/s", NonNegative, fixed;
        /// Leakage coefficient κ ≥ 0 of the e-modification term.
        kappa: Vec3, "1", NonNegative, fixed;
        /// Margin ≥ 0 of the ideal factor μ* over |ℜ̃|/η.
        margin: Vec3, "1", NonNegative, fixed;
        /// Proportional reaching rate λ ≥ 0 in μ* (0 = `docs/MODEL.md` default).
        lambda: Vec3, "1/s", NonNegative, fixed;
        /// Projection bound W_max > 0 of every weight.
        w_max: Vec3, "1", Positive, fixed;
        /// Upper bound μ_max > 0 of μ_N.
        mu_max: Vec3, "1", Positive, fixed;
        /// Time constant τ_s ≥ 0 of the ṡ filter (0 = raw difference).
        tau_s: Vec3, "s", NonNegative, fixed;
        /// Fraction ρ ∈ [0, 1] of the residual estimate ℜ̃ fed into the
        /// equivalent control as eq (23)'s ℜ_k (0 = `docs/MODEL.md`'s law, ℜ̂ = 0).
        rho: Vec3, "1", UnitInterval, fixed;
    }
    check = weights_within_bound;
    conditions = switching_can_dominate;
}

/// Eq (24)–(26): with |ℜ| ≤ D, V = ½s² gives V̇ ≤ −(μ_N·η − D)|s|, negative
/// once μ_N·η > D. μ_N ≥ 0 holds by construction (W ∈ [0, W_max], h > 0);
/// the adaptation can only reach a factor the bounds allow: μ_N ≤ μ_max and
/// μ_N = Wᵀh ≤ H·W_max (h_j ≤ 1), so both must let μ_N·η exceed D.
fn switching_can_dominate<const H: usize>(g: &AnnsmcGains<H>, a: &Assumptions, each: &mut dyn FnMut(Condition)) {
    const SOURCE: &str = "the paper's eq (24)–(26)";
    for k in 0..3 {
        let d = a.disturbance[k];
        each(Condition { name: "μ_max·η > D", source: SOURCE, channel: k, lhs: g.mu_max[k] * g.eta[k], rhs: d, strict: true });
        each(Condition {
            name: "H·W_max·η > D",
            source: SOURCE,
            channel: k,
            lhs: H as f64 * g.w_max[k] * g.eta[k],
            rhs: d,
            strict: true,
        });
    }
}

/// Every initial weight in [0, W_max] of its channel (the projection's box).
fn weights_within_bound<const H: usize>(g: &AnnsmcGains<H>) -> Result<(), Error> {
    for (k, w) in g.weights.iter().enumerate() {
        for (j, &wj) in w.iter().enumerate() {
            if wj > g.w_max[k] {
                return Err(Error::invalid_at("weights", k * H + j, "<= w_max of its channel", wj));
            }
        }
    }
    Ok(())
}

impl<const H: usize> AnnsmcGains<H> {
    /// The network of channel `k` (0, 1, 2) with the initial weights.
    pub fn network(&self, k: usize) -> Rbf<H> {
        Rbf { centers: self.centers[k], widths: self.widths[k], weights: self.weights[k] }
    }
}

impl<const H: usize> Default for AnnsmcGains<H> {
    /// Hand-picked on the four cases (a tuner ships better sets):
    ///
    /// - c = 5, η = 2: [`SmcGains::default`](super::SmcGains)'s, so the
    ///   chattering comparison with plain SMC is at equal c and η.
    /// - Centres evenly along the reaching diagonal from (s, ṡ) = (0.3, −2)
    ///   to (−0.3, 2) (while reaching, ṡ has the sign opposite to s and
    ///   |ṡ| ≈ μ_N·η; in sliding X ≈ 0, between the two middle units),
    ///   widths 0.7, initial weights 1.3: μ_N ≈ 1.5 at the start, slightly
    ///   above SMC's switching.
    /// - γ = 50 1/s: μ_N follows μ* with a time constant 1/(γ‖h‖²) ≈ 25 ms
    ///   near X = 0, within the ṡ filter's lag.
    /// - κ = 0.1: the e-modification bound ‖h‖²/κ ≈ 8 lies above μ_max, so
    ///   leakage damps the weights without capping μ_N in range.
    /// - margin = 0.1: on an undisturbed surface the switching amplitude is
    ///   0.1·η = 0.2 rad/s², a tenth of SMC's — the source of the chattering
    ///   reduction — with headroom for the zero-order-hold residual.
    /// - λ = 20 1/s: μ* ≈ λ|s|/η far from the surface (≈ 2.6 at the step's
    ///   first s), ≈ 0 on it: fast reaching without a large fixed η.
    /// - W_max = μ_max = 3: 3η = 6 rad/s² is above every channel's
    ///   torque-limited acceleration (≈ 2.6, 3.9, 1.4 rad/s²), so the bounds
    ///   never hold back what the actuators could deliver.
    /// - τ_s = 50 ms: the ṡ filter's noise ≈ σ_s/τ_s stays well below η in
    ///   Case 2; with 0 (raw difference) the noise case fails.
    fn default() -> Self {
        let mut centers = [[0.0; INPUTS]; H];
        for (j, cj) in centers.iter_mut().enumerate() {
            let t = if H > 1 { 2.0 * j as f64 / (H - 1) as f64 - 1.0 } else { 0.0 };
            *cj = [-0.3 * t, 2.0 * t];
        }
        AnnsmcGains {
            c: Vec3::repeat(5.0),
            eta: Vec3::repeat(2.0),
            centers: [centers; 3],
            widths: [[0.7; H]; 3],
            weights: [[1.3; H]; 3],
            gamma: Vec3::repeat(50.0),
            kappa: Vec3::repeat(0.1),
            margin: Vec3::repeat(0.1),
            lambda: Vec3::repeat(20.0),
            w_max: Vec3::repeat(3.0),
            mu_max: Vec3::repeat(3.0),
            tau_s: Vec3::repeat(0.05),
            rho: Vec3Of::zeros(),
        }
    }
}

/// What ANNSMC remembers between steps, per channel.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Memory<T: Real> {
    /// s_{k−1}; NaN before the first committed step.
    s_prev: Vec3Of<T>,
    /// ρ·ℜ̃_{k−1} + μ_{N,k−1}·η·sgn(s_{k−1}), the correction last commanded.
    switching_prev: Vec3Of<T>,
    /// Filtered ṡ estimate, rad/s².
    s_dot: Vec3Of<T>,
    /// Filtered residual ℜ̃, rad/s².
    residual: Vec3Of<T>,
}

impl<T: Real> Memory<T> {
    fn start() -> Self {
        let zero = Vec3Of::zeros();
        Memory { s_prev: Vec3Of::repeat(T::of(f64::NAN)), switching_prev: zero, s_dot: zero, residual: zero }
    }
}

/// The per-channel gains of [`AnnsmcGains`] in the scalar of the computation.
#[derive(Debug, Clone, Copy)]
struct Coefficients<T: Real> {
    c: Vec3Of<T>,
    eta: Vec3Of<T>,
    gamma: Vec3Of<T>,
    kappa: Vec3Of<T>,
    margin: Vec3Of<T>,
    lambda: Vec3Of<T>,
    w_max: Vec3Of<T>,
    mu_max: Vec3Of<T>,
    tau_s: Vec3Of<T>,
    rho: Vec3Of<T>,
}

/// Adaptive neural-network SMC, computing in `T`.
#[derive(Debug, Clone)]
pub struct Annsmc<const H: usize = 4, T: Real = f64> {
    gains: AnnsmcGains<H>,
    k: Coefficients<T>,
    model: NominalModel<T>,
    /// One network per channel; its weights are the adaptive state.
    nets: [Rbf<H, T>; 3],
    memory: Memory<T>,
    /// The last [`Controller::set_saturation`]: (upper, lower) per channel.
    saturation: ([bool; 3], [bool; 3]),
    out: Output<T>,
}

impl<const H: usize, T: Real> Annsmc<H, T> {
    /// The law with `gains` (validated) on the nominal model of `inertia`,
    /// computing in `T` ([`Law::new`] for `f64`).
    pub fn with_gains(gains: AnnsmcGains<H>, inertia: &Inertia) -> Result<Self, Error> {
        gains.validate()?;
        inertia.validate()?;
        let g = &gains;
        let k = Coefficients {
            c: g.c.cast(),
            eta: g.eta.cast(),
            gamma: g.gamma.cast(),
            kappa: g.kappa.cast(),
            margin: g.margin.cast(),
            lambda: g.lambda.cast(),
            w_max: g.w_max.cast(),
            mu_max: g.mu_max.cast(),
            tau_s: g.tau_s.cast(),
            rho: g.rho.cast(),
        };
        Ok(Annsmc {
            gains,
            k,
            model: NominalModel::new(*inertia),
            nets: Self::initial_networks(&gains),
            memory: Memory::start(),
            saturation: ([false; 3], [false; 3]),
            out: Output::default(),
        })
    }

    fn initial_networks(gains: &AnnsmcGains<H>) -> [Rbf<H, T>; 3] {
        [gains.network(0).cast(), gains.network(1).cast(), gains.network(2).cast()]
    }

    /// The current network of channel `k` (its weights have adapted).
    pub fn network(&self, k: usize) -> &Rbf<H, T> {
        &self.nets[k]
    }

    /// The filtered residual ℜ̃ (rad/s²): the composite disturbance as the
    /// switching term sees it.
    pub fn residual(&self) -> Vec3Of<T> {
        self.memory.residual
    }
}

impl<const H: usize> Law for Annsmc<H> {
    const NAME: &'static str = "annsmc";
    type Gains = AnnsmcGains<H>;
    fn new(gains: AnnsmcGains<H>, inertia: &Inertia) -> Result<Self, Error> {
        Self::with_gains(gains, inertia)
    }
    fn gains(&self) -> &AnnsmcGains<H> {
        &self.gains
    }
}

impl<const H: usize, T: Real> Controller<T> for Annsmc<H, T> {
    #[inline(always)]
    fn update(&mut self, y: &StateOf<T>, r: &RefSample<T>, h: T) -> Vec3Of<T> {
        let g = &self.k;
        let (zero, one) = (T::zero(), T::one());
        let m = &self.memory;
        let sf = Surface::new(&self.model, &g.c, y, r);
        let mut next = *m;
        let mut weights = [[zero; H]; 3];
        let mut mu = Vec3Of::zeros();
        let mut switching = Vec3Of::zeros();
        // After a fault the last committed s is several steps old and the
        // plant felt the held torque, not μ_N·η·sgn(s): restart the
        // difference rather than feed the filters a bogus slope.
        let fresh = self.out.faulty_steps == 0;
        for k in 0..3 {
            let s = sf.s[k];
            let eta = g.eta[k];
            // ṡ̂ and ℜ̃ through one first-order filter (module docs).
            if fresh && m.s_prev[k].is_finite() {
                let alpha = h / (g.tau_s[k] + h);
                let ds = (s - m.s_prev[k]) / h;
                next.s_dot[k] = m.s_dot[k] + alpha * (ds - m.s_dot[k]);
                next.residual[k] = m.residual[k] + alpha * (ds + m.switching_prev[k] - m.residual[k]);
            }
            let net = &self.nets[k];
            let hid = net.hidden(&[s, next.s_dot[k]]);
            let raw = net.output_of(&hid);
            let mu_max = g.mu_max[k];
            mu[k] = raw.clamp(zero, mu_max);
            let feed = g.rho[k] * next.residual[k];
            switching[k] = feed + mu[k] * eta * sgn(s);
            // Online adaptation with the approximation error as leakage: the
            // switching term must dominate what the feed-forward leaves.
            let left = (one - g.rho[k]) * next.residual[k].abs();
            let ideal = ((left + g.lambda[k] * s.abs()) / eta + g.margin[k]).min(mu_max);
            let err = ideal - mu[k];
            let leak = g.kappa[k] * err.abs();
            let w_max = g.w_max[k];
            for j in 0..H {
                let w = net.weights[j];
                weights[k][j] = (w + h * g.gamma[k] * (err * hid[j] - leak * w)).clamp(zero, w_max);
            }
            let into_limit = (self.saturation.0[k] && s < zero) || (self.saturation.1[k] && s > zero);
            if into_limit && weights[k].iter().zip(&hid).map(|(&w, &h)| w * h).sum::<T>() > raw {
                weights[k] = net.weights;
            }
        }
        next.s_prev = sf.s;
        next.switching_prev = switching;
        let u = self.model.inertia_times(&(sf.v_eq - switching));
        // ℜ̃ stays out of the integrator slot: under torque saturation it
        // carries the whole unmet demand, which is not a wound-up state.
        let status = Status { sliding: sf.s, sliding_rate: next.s_dot, mu, ..Status::default() };
        let ok = inputs_ok(y, r, h)
            && [next.s_dot, next.residual, switching].iter().all(|v| v.iter().all(|x| x.is_finite()))
            && weights.as_flattened().iter().all(|w| w.is_finite());
        let (u, committed) = self.out.commit(ok, u, status);
        if committed {
            self.memory = next;
            for (net, w) in self.nets.iter_mut().zip(weights) {
                net.weights = w;
            }
        }
        u
    }
    fn reset(&mut self) {
        self.nets = Self::initial_networks(&self.gains);
        self.memory = Memory::start();
        self.saturation = ([false; 3], [false; 3]);
        self.out = Output::default();
    }
    fn set_saturation(&mut self, upper: [bool; 3], lower: [bool; 3]) {
        self.saturation = (upper, lower);
    }
    fn status(&self) -> Status<T> {
        self.out.status
    }
    fn name(&self) -> &'static str {
        <Annsmc as Law>::NAME
    }
}

/// [`Annsmc`] on `L` lanes (the batch engine's), each lane its own gains,
/// networks and memory. On the nominal plant no actuator saturation is fed
/// back, so the anti-windup hold of the weights never acts here.
#[derive(Debug, Clone)]
pub struct AnnsmcLanes<const L: usize, const H: usize = 4> {
    k: [V3<L>; 10],
    model: ModelLanes<L>,
    /// One network per channel; its weights are the adaptive state.
    nets: [RbfLanes<L, H>; 3],
    /// s_{k−1}, the last correction, ṡ̂ and ℜ̃ (the scalar law's `Memory`).
    memory: [V3<L>; 4],
    out: OutputLanes<L>,
}

impl<const L: usize, const H: usize> LaneLaw<L> for AnnsmcLanes<L, H> {
    type Scalar = Annsmc<H>;
    fn gather(laws: &[&Annsmc<H>; L]) -> Self {
        let memory = |f: &dyn Fn(&Memory<f64>) -> Vec3| gather_gains(laws, |a| f(&a.memory));
        AnnsmcLanes {
            k: [
                gather_gains(laws, |a| a.k.c),
                gather_gains(laws, |a| a.k.eta),
                gather_gains(laws, |a| a.k.gamma),
                gather_gains(laws, |a| a.k.kappa),
                gather_gains(laws, |a| a.k.margin),
                gather_gains(laws, |a| a.k.lambda),
                gather_gains(laws, |a| a.k.w_max),
                gather_gains(laws, |a| a.k.mu_max),
                gather_gains(laws, |a| a.k.tau_s),
                gather_gains(laws, |a| a.k.rho),
            ],
            model: ModelLanes::gather(|l| laws[l].model),
            nets: core::array::from_fn(|k| RbfLanes::gather(|l| laws[l].nets[k])),
            memory: [
                memory(&|m| m.s_prev),
                memory(&|m| m.switching_prev),
                memory(&|m| m.s_dot),
                memory(&|m| m.residual),
            ],
            out: OutputLanes::default(),
        }
    }

    /// [`Annsmc::update`]'s operations in its order, its branches as
    /// per-lane selects.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // channel and unit index several arrays
    fn update(&mut self, y: &S6<L>, r: &RefLanes<L>, h: f64) -> V3<L> {
        let [c, eta, gamma, kappa, margin, lambda, w_max, mu_max, tau_s, rho] = self.k;
        let [s_prev, switching_prev, s_dot, residual] = self.memory;
        let (zero, one, hl) = (Lanes::splat(0.0), Lanes::splat(1.0), Lanes::splat(h));
        let sf = SurfaceLanes::new(&self.model, &c, y, r);
        let (mut next_s_dot, mut next_residual) = (s_dot, residual);
        // Not `self.nets.map`: that copies the three whole networks (a memcpy a step).
        let mut weights: [[Lanes<L>; H]; 3] = core::array::from_fn(|k| self.nets[k].weights);
        let mut switching = [zero; 3];
        let mut finite = LaneBits::splat(!0);
        let fresh = self.out.fresh();
        for k in 0..3 {
            let s = sf.s[k];
            let filter = fresh & s_prev[k].finite();
            let alpha = hl / (tau_s[k] + hl);
            let ds = (s - s_prev[k]) / hl;
            next_s_dot[k] = filter.select(s_dot[k] + alpha * (ds - s_dot[k]), s_dot[k]);
            next_residual[k] =
                filter.select(residual[k] + alpha * (ds + switching_prev[k] - residual[k]), residual[k]);
            let net = &self.nets[k];
            let hid = net.hidden(&[s, next_s_dot[k]]);
            let raw = net.output_of(&hid);
            let mu = raw.clamp(zero, mu_max[k]);
            let feed = rho[k] * next_residual[k];
            switching[k] = feed + mu * eta[k] * lanes::sgn(s);
            let left = (one - rho[k]) * next_residual[k].abs();
            let ideal = ((left + lambda[k] * s.abs()) / eta[k] + margin[k]).zip(mu_max[k], f64::min);
            let err = ideal - mu;
            let leak = kappa[k] * err.abs();
            for j in 0..H {
                let w = net.weights[j];
                weights[k][j] = (w + hl * gamma[k] * (err * hid[j] - leak * w)).clamp(zero, w_max[k]);
                finite = finite & weights[k][j].finite();
            }
            finite = finite & next_s_dot[k].finite() & next_residual[k].finite() & switching[k].finite();
        }
        let u = self.model.inertia_times(&lanes::sub3(&sf.v_eq, &switching));
        let (u, committed) = self.out.commit(lanes::inputs_ok(y, r, h) & finite, u);
        let keep = |new: &V3<L>, old: &V3<L>| -> V3<L> { core::array::from_fn(|k| committed.select(new[k], old[k])) };
        self.memory = [keep(&sf.s, &s_prev), keep(&switching, &switching_prev), keep(&next_s_dot, &s_dot), keep(&next_residual, &residual)];
        for (net, new) in self.nets.iter_mut().zip(&weights) {
            for (w, n) in net.weights.iter_mut().zip(new) {
                *w = committed.select(*n, *w);
            }
        }
        u
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::interleave;
    use crate::State;

    fn controller() -> Annsmc {
        Annsmc::new(AnnsmcGains::<4>::default(), &Inertia::default()).unwrap()
    }

    fn at(angles: Vec3, rates: Vec3) -> State {
        interleave(&angles, &rates)
    }

    #[test]
    fn all_zero_state_and_reference_give_zero_torque_and_positive_mu() {
        let mut c = controller();
        let u = c.update(&State::zeros(), &RefSample::default(), 1e-3);
        assert_eq!(u, Vec3::zeros());
        let st = c.status();
        assert_eq!(st.sliding, Vec3::zeros());
        assert_eq!(st.sliding_rate, Vec3::zeros());
        // eq (27) at X = 0 with the defaults: weights 1.3, width 0.7, centres
        // ±(−0.3, 2) and ±(−0.1, 2/3).
        let unit = |cs: f64, cd: f64| libm::exp(-0.5 * (cs * cs + cd * cd) / (0.7 * 0.7));
        let expected = 1.3 * 2.0 * (unit(0.3, 2.0) + unit(0.1, 2.0 / 3.0));
        assert!((expected - 1.6752).abs() < 1e-4); // worked by hand
        assert!(st.mu.iter().all(|m| (m - expected).abs() < 1e-12), "{:?} vs {expected}", st.mu);
        assert!(!st.fault);
    }

    #[test]
    fn sliding_rate_is_the_filtered_difference_of_s() {
        // τ_s = 0: α = 1, the raw difference.
        let g = AnnsmcGains::<4> { tau_s: Vec3::zeros(), ..Default::default() };
        let mut c = Annsmc::new(g, &Inertia::default()).unwrap();
        let h = 1e-3;
        c.update(&at(Vec3::zeros(), Vec3::repeat(0.10)), &RefSample::default(), h);
        c.update(&at(Vec3::zeros(), Vec3::repeat(0.11)), &RefSample::default(), h);
        // s = ė here, so ṡ = 0.01 / h = 10.
        assert!(c.status().sliding_rate.iter().all(|v| (v - 10.0).abs() < 1e-9));
    }

    #[test]
    fn residual_recovers_the_switching_the_plant_did_not_feel() {
        // With s frozen, the plant evidently cancelled the commanded switching
        // acceleration: ℜ̃ must converge to μ_N·η (the disturbance needed).
        let mut c = controller();
        let y = at(Vec3::repeat(0.01), Vec3::zeros());
        for _ in 0..2000 {
            c.update(&y, &RefSample::default(), 1e-3);
        }
        let st = c.status();
        let mu_eta = st.mu.component_mul(&c.gains().eta);
        for k in 0..3 {
            assert!((c.residual()[k] - mu_eta[k]).abs() < 0.05 * mu_eta[k], "{} vs {}", c.residual()[k], mu_eta[k]);
            // …and μ_N has grown to cover it: |ℜ̃|/η + margin above its start.
            assert!(st.mu[k] > 1.0);
        }
    }

    #[test]
    fn non_finite_measurement_holds_torque_weights_and_filters() {
        let mut c = controller();
        let y = at(Vec3::repeat(0.02), Vec3::repeat(0.01));
        let u0 = c.update(&y, &RefSample::default(), 1e-3);
        let w0 = c.network(2).weights;
        let m0 = c.memory;
        let mut bad = y;
        bad[4] = f64::INFINITY;
        assert_eq!(c.update(&bad, &RefSample::default(), 1e-3), u0);
        assert_eq!(c.network(2).weights, w0);
        assert_eq!(c.memory.residual, m0.residual);
        assert!(c.status().fault);
        assert_eq!(c.update(&y, &RefSample::default(), f64::NAN), u0);
    }

    #[test]
    fn first_update_after_a_fault_does_not_differentiate_across_the_gap() {
        let mut c = controller();
        let r = RefSample::default();
        c.update(&at(Vec3::zeros(), Vec3::repeat(0.01)), &r, 1e-3);
        c.update(&at(Vec3::zeros(), Vec3::repeat(0.01)), &r, 1e-3);
        let before = c.memory;
        let mut bad = State::zeros();
        bad[0] = f64::NAN;
        for _ in 0..30 {
            c.update(&bad, &r, 1e-3);
        }
        // s jumped by 0.05 while blind: not a slope of 50 rad/s².
        c.update(&at(Vec3::zeros(), Vec3::repeat(0.06)), &r, 1e-3);
        assert!(!c.status().fault);
        assert_eq!(c.memory.s_dot, before.s_dot);
        assert_eq!(c.memory.residual, before.residual);
        assert_eq!(c.memory.s_prev, Vec3::repeat(0.06));
    }

    #[test]
    fn reset_restores_weights_and_forgets_the_filters() {
        let mut c = controller();
        for k in 0..500 {
            c.update(&at(Vec3::repeat(0.01 * k as f64), Vec3::zeros()), &RefSample::default(), 1e-3);
        }
        assert_ne!(c.network(0).weights, c.gains().weights[0]);
        c.reset();
        assert_eq!(c.network(0).weights, c.gains().weights[0]);
        assert!(c.memory.s_prev.iter().all(|s| s.is_nan()));
        assert_eq!(c.memory.residual, Vec3::zeros());
    }

    #[test]
    fn invalid_gains_are_refused_by_name() {
        let mut g = AnnsmcGains::<4>::default();
        g.eta[1] = 0.0;
        assert_eq!(
            Annsmc::new(g, &Inertia::default()).unwrap_err(),
            Error::invalid_at("eta", 1, "finite and > 0", 0.0)
        );
        let mut g = AnnsmcGains::<4>::default();
        g.weights[1][2] = -0.1;
        assert_eq!(
            Annsmc::new(g, &Inertia::default()).unwrap_err(),
            Error::invalid_at("weights", 6, "finite and >= 0", -0.1)
        );
        let mut g = AnnsmcGains::<4>::default();
        g.weights[2][0] = 5.0;
        assert_eq!(
            Annsmc::new(g, &Inertia::default()).unwrap_err(),
            Error::invalid_at("weights", 8, "<= w_max of its channel", 5.0)
        );
        let mut g = AnnsmcGains::<4>::default();
        g.rho[2] = 1.5;
        assert_eq!(Annsmc::new(g, &Inertia::default()).unwrap_err(), Error::invalid_at("rho", 2, "<= 1", 1.5));
        let mut g = AnnsmcGains::<4>::default();
        g.tau_s[0] = f64::NAN;
        assert_eq!(Annsmc::new(g, &Inertia::default()).unwrap_err().arg(), "tau_s");
    }

    #[test]
    fn sixty_four_unit_network_builds_and_keeps_mu_bounded() {
        let mut c = Annsmc::<64>::new(AnnsmcGains::default(), &Inertia::default()).unwrap();
        for k in 0..1000 {
            let u =
                c.update(&at(Vec3::repeat(0.05 * (k as f64 * 0.01).sin()), Vec3::zeros()), &RefSample::default(), 1e-3);
            assert!(u.iter().all(|v| v.is_finite()));
            let mu = c.status().mu;
            assert!(mu.iter().zip(c.gains().mu_max.iter()).all(|(m, mx)| *m >= 0.0 && m <= mx));
        }
    }
}

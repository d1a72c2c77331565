//! Classical RBF-network sliding-mode control, the paper's CNNSMC baseline
//! (`docs/MODEL.md` §5): an RBF network with fixed centres and widths whose
//! weights adapt online by the gradient law Ẇ = γ·s·h(X), no leakage, no
//! tuning. Its output is the estimate ℜ̂ of the composite disturbance of
//! eq (12), fed into the equivalent control of eq (19) exactly where the
//! paper writes ℜ — the usual role of the network in RBF-compensated SMC:
//!
//! ```text
//! X = [e, ė]                      (measured, per channel)
//! ℜ̂ = Wᵀh(X)                      eq (27), fixed C_j, b_j
//! u = Γ⁻¹(−c⊙ė + r̈ − f(y) − ℜ̂ − η⊙sgn(s))          eq (19)–(21) with ℜ̂
//! Ẇ = γ·s·h(X),  projected onto |W_j| ≤ W_max
//! ```
//!
//! Why this law: with ℜ = W*ᵀh + δ, W̃ = W − W* and
//! V = ½s² + W̃ᵀW̃/(2γ), eq (18) gives ṡ = ℜ − ℜ̂ − η sgn(s) and
//! V̇ = s·δ − η|s| ≤ 0 whenever η > |δ|: the textbook Lyapunov design.
//! The network input is the measured error state [e, ė], as in that
//! literature (ANNSMC's [s, ṡ] needs an ṡ estimate CNNSMC does not have).
//!
//! The projection is not in the textbook law; it is what keeps this
//! baseline from drifting without bound (there is no leakage), so it is a
//! working controller rather than a strawman. With W_max·H ≤ η the estimate
//! can never outweigh the switching term. Weights are integrated by explicit
//! Euler after u is formed and committed only when finite. Anti-windup from
//! the actuators' saturation feedback ([`Controller::set_saturation`]): the
//! step changes ℜ̂ by ≈ hγ·s·‖h‖², with the sign of s, and u by minus that, so
//! on a channel whose torque fell short upward the weights do not move while
//! s < 0 (that would raise u further), short downward not while s > 0.

use super::{finite3, inputs_ok, sgn, Assumptions, Condition, Controller, Law, Output, ParamSet, Status, Surface};
use crate::error::Error;
use crate::lanes::{self, gather_gains, Bits, LaneBits, LaneLaw, Lanes, ModelLanes, OutputLanes, RefLanes, SurfaceLanes, S6, V3};
use crate::model::NominalModel;
use crate::params::Inertia;
use crate::rbf::{Rbf, RbfLanes, INPUTS};
use crate::scenario::RefSample;
use crate::{Real, StateOf, Vec3, Vec3Of};

crate::gains! {
    /// Parameters of [`Cnnsmc`], per channel (roll, pitch, yaw); `H` hidden
    /// units (the paper's 4 by default). Beyond each parameter's own rule,
    /// the initial weights lie inside the projection box ±W_max.
    pub struct CnnsmcGains<const H: usize = 4> for Cnnsmc<H> {
        /// Surface slope c > 0, eq (17).
        c: Vec3, "1/s", Positive, log(0.5, 50.0);
        /// Switching gain η ≥ 0, eq (20).
        eta: Vec3, "rad/s²", NonNegative, log(0.001, 20.0);
        /// Fixed centres C_j in X = [e, ė] (rad, rad/s), `[channel][unit][input]`
        /// (`docs/MODEL.md` §5: the classical network is not tuned).
        centers: [[[f64; INPUTS]; H]; 3], "rad, rad/s", Finite, fixed;
        /// Fixed widths b_j > 0, `[channel][unit]`.
        widths: [[f64; H]; 3], "rad, rad/s", Positive, fixed;
        /// Initial weights W_j, `[channel][unit]`, |W_j| ≤ `w_max`.
        weights: [[f64; H]; 3], "rad/s²", Finite, fixed;
        /// Adaptation rate γ ≥ 0 of Ẇ = γ·s·h(X).
        gamma: Vec3, "1/s", NonNegative, log(0.1, 1e4);
        /// Projection bound W_max > 0 on each |W_j|.
        w_max: Vec3, "rad/s²", Positive, log(0.001, 10.0);
    }
    check = weights_within_bound;
    conditions = switching_dominates;
}

/// The Lyapunov design of the module docs needs the switching gain to
/// dominate what the network leaves, η > |δ|; the project's projection bounds
/// the estimate by |ℜ̂| ≤ H·W_max (h_j ≤ 1), and H·W_max ≤ η is what makes
/// "the estimate can never outweigh the switching term" true, so that the
/// law stays a sliding-mode controller with a network, not a network-only
/// controller.
fn switching_dominates<const H: usize>(g: &CnnsmcGains<H>, _: &Assumptions, each: &mut dyn FnMut(Condition)) {
    for k in 0..3 {
        each(Condition {
            name: "η ≥ H·W_max",
            source: "the module's Lyapunov design, V = ½s² + W̃ᵀW̃/(2γ)",
            channel: k,
            lhs: g.eta[k],
            rhs: H as f64 * g.w_max[k],
            strict: false,
        });
    }
}

/// Every initial weight inside ±W_max of its channel (the projection's box).
fn weights_within_bound<const H: usize>(g: &CnnsmcGains<H>) -> Result<(), Error> {
    for (k, w) in g.weights.iter().enumerate() {
        for (j, &wj) in w.iter().enumerate() {
            if wj.abs() > g.w_max[k] {
                return Err(Error::invalid_at("weights", k * H + j, "within ±w_max of its channel", wj));
            }
        }
    }
    Ok(())
}

impl<const H: usize> CnnsmcGains<H> {
    /// The network of channel `k` (0, 1, 2) with the initial weights.
    pub fn network(&self, k: usize) -> Rbf<H> {
        Rbf { centers: self.centers[k], widths: self.widths[k], weights: self.weights[k] }
    }

    /// Hand-picked layout for any `H`: the centres evenly spaced along the
    /// diagonal of the operating box |e| ≤ 0.06 rad, |ė| ≤ 0.3 rad/s (the
    /// four-unit case is its two ends and two interior points), every width
    /// 0.3, which covers the whole box so that the network acts on every
    /// state the four cases visit; zero initial weights.
    pub fn layout(c: Vec3, eta: Vec3, gamma: Vec3, w_max: Vec3) -> Self {
        let mut centers = [[0.0; INPUTS]; H];
        for (j, cj) in centers.iter_mut().enumerate() {
            let t = if H > 1 { 2.0 * j as f64 / (H - 1) as f64 - 1.0 } else { 0.0 };
            *cj = [0.06 * t, 0.3 * t];
        }
        CnnsmcGains { c, eta, centers: [centers; 3], widths: [[0.3; H]; 3], weights: [[0.0; H]; 3], gamma, w_max }
    }
}

impl<const H: usize> Default for CnnsmcGains<H> {
    /// c and η of [`SmcGains::default`](super::SmcGains) (so the baseline
    /// differs from plain SMC only by the network), W_max = η/H (|ℜ̂| ≤ η),
    /// the [`CnnsmcGains::layout`] centres and widths, and γ = 2000: of
    /// γ ∈ {50, 100, 200, 500, 1000, 2000, 5000} the one with the lowest sum
    /// over the four cases' headline metrics (settling time on `step`, RMS
    /// error after 1 s on `noise`, IAE on `disturbance`, max tracking error
    /// on `tracking`, each channel normalised by plain SMC's): 9.37 against
    /// 11.29 for γ = 50 and 9.60 for γ = 5000. A strong baseline, not a
    /// strawman: at that gain the network is a fast disturbance estimator.
    fn default() -> Self {
        let eta = Vec3::repeat(2.0);
        CnnsmcGains::layout(Vec3::repeat(5.0), eta, Vec3::repeat(2000.0), eta / H as f64)
    }
}

/// Classical RBF-network SMC, computing in `T`.
#[derive(Debug, Clone)]
pub struct Cnnsmc<const H: usize = 4, T: Real = f64> {
    gains: CnnsmcGains<H>,
    /// c, η, γ, W_max in `T`.
    k: Coefficients<T>,
    model: NominalModel<T>,
    /// One network per channel; its weights are the adaptive state.
    nets: [Rbf<H, T>; 3],
    /// The last [`Controller::set_saturation`]: (upper, lower) per channel.
    saturation: ([bool; 3], [bool; 3]),
    out: Output<T>,
}

/// The per-channel gains of [`CnnsmcGains`] in the scalar of the computation.
#[derive(Debug, Clone, Copy)]
struct Coefficients<T: Real> {
    c: Vec3Of<T>,
    eta: Vec3Of<T>,
    gamma: Vec3Of<T>,
    w_max: Vec3Of<T>,
}

impl<const H: usize, T: Real> Cnnsmc<H, T> {
    /// The law with `gains` (validated) on the nominal model of `inertia`,
    /// computing in `T` ([`Law::new`] for `f64`).
    pub fn with_gains(gains: CnnsmcGains<H>, inertia: &Inertia) -> Result<Self, Error> {
        gains.validate()?;
        inertia.validate()?;
        let k = Coefficients { c: gains.c.cast(), eta: gains.eta.cast(), gamma: gains.gamma.cast(), w_max: gains.w_max.cast() };
        Ok(Cnnsmc {
            gains,
            k,
            model: NominalModel::new(*inertia),
            nets: Self::initial_networks(&gains),
            saturation: ([false; 3], [false; 3]),
            out: Output::default(),
        })
    }

    fn initial_networks(gains: &CnnsmcGains<H>) -> [Rbf<H, T>; 3] {
        [gains.network(0).cast(), gains.network(1).cast(), gains.network(2).cast()]
    }

    /// The current network of channel `k` (its weights have adapted).
    pub fn network(&self, k: usize) -> &Rbf<H, T> {
        &self.nets[k]
    }
}

impl<const H: usize> Law for Cnnsmc<H> {
    const NAME: &'static str = "cnnsmc";
    type Gains = CnnsmcGains<H>;
    fn new(gains: CnnsmcGains<H>, inertia: &Inertia) -> Result<Self, Error> {
        Self::with_gains(gains, inertia)
    }
    fn gains(&self) -> &CnnsmcGains<H> {
        &self.gains
    }
}

impl<const H: usize, T: Real> Controller<T> for Cnnsmc<H, T> {
    #[inline(always)]
    fn update(&mut self, y: &StateOf<T>, r: &RefSample<T>, h: T) -> Vec3Of<T> {
        let g = &self.k;
        let zero = T::zero();
        let sf = Surface::new(&self.model, &g.c, y, r);
        let mut estimate = Vec3Of::zeros();
        let mut next = [[zero; H]; 3];
        for k in 0..3 {
            let net = &self.nets[k];
            let hid = net.hidden(&[sf.e[k], sf.e_dot[k]]);
            estimate[k] = net.output_of(&hid);
            let (upper, lower) = (self.saturation.0[k], self.saturation.1[k]);
            let into_limit = (upper && sf.s[k] < zero) || (lower && sf.s[k] > zero);
            let step = if into_limit { zero } else { g.gamma[k] * sf.s[k] * h };
            for j in 0..H {
                next[k][j] = (net.weights[j] + step * hid[j]).clamp(-g.w_max[k], g.w_max[k]);
            }
        }
        let switching = g.eta.zip_map(&sf.s, |eta, s| eta * sgn(s));
        let u = self.model.inertia_times(&(sf.v_eq - estimate - switching));
        // The disturbance estimate ℜ̂ is logged in the integrator slot.
        let status = Status { sliding: sf.s, integrator: estimate, ..Status::default() };
        let ok = inputs_ok(y, r, h) && finite3(&estimate) && next.as_flattened().iter().all(|w| w.is_finite());
        let (u, committed) = self.out.commit(ok, u, status);
        if committed {
            for (net, w) in self.nets.iter_mut().zip(next) {
                net.weights = w;
            }
        }
        u
    }
    fn reset(&mut self) {
        self.nets = Self::initial_networks(&self.gains);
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
        <Cnnsmc as Law>::NAME
    }
}

/// [`Cnnsmc`] on `L` lanes (the batch engine's), each lane its own gains,
/// model and networks. On the nominal plant no actuator saturation is fed
/// back, so the weights' anti-windup hold never acts here.
#[derive(Debug, Clone)]
pub struct CnnsmcLanes<const L: usize, const H: usize = 4> {
    c: V3<L>,
    eta: V3<L>,
    gamma: V3<L>,
    w_max: V3<L>,
    model: ModelLanes<L>,
    nets: [RbfLanes<L, H>; 3],
    out: OutputLanes<L>,
}

impl<const L: usize, const H: usize> LaneLaw<L> for CnnsmcLanes<L, H> {
    type Scalar = Cnnsmc<H>;
    fn gather(laws: &[&Cnnsmc<H>; L]) -> Self {
        CnnsmcLanes {
            c: gather_gains(laws, |n| n.k.c),
            eta: gather_gains(laws, |n| n.k.eta),
            gamma: gather_gains(laws, |n| n.k.gamma),
            w_max: gather_gains(laws, |n| n.k.w_max),
            model: ModelLanes::gather(|l| laws[l].model),
            nets: core::array::from_fn(|k| RbfLanes::gather(|l| laws[l].nets[k])),
            out: OutputLanes::default(),
        }
    }

    /// [`Cnnsmc::update`]'s operations in its order.
    #[inline(always)]
    fn update(&mut self, y: &S6<L>, r: &RefLanes<L>, h: f64) -> V3<L> {
        let sf = SurfaceLanes::new(&self.model, &self.c, y, r);
        let mut estimate = [Lanes::splat(0.0); 3];
        let mut switching = estimate;
        let mut next = self.nets.map(|n| n.weights);
        let mut finite = LaneBits::splat(!0);
        for k in 0..3 {
            let net = &self.nets[k];
            let hid = net.hidden(&[sf.e[k], sf.e_dot[k]]);
            estimate[k] = net.output_of(&hid);
            let step = self.gamma[k] * sf.s[k] * Lanes::splat(h);
            for (j, w) in next[k].iter_mut().enumerate() {
                *w = (net.weights[j] + step * hid[j]).clamp(-self.w_max[k], self.w_max[k]);
                finite = finite & w.finite();
            }
            switching[k] = self.eta[k] * lanes::sgn(sf.s[k]);
            finite = finite & estimate[k].finite();
        }
        let u = self.model.inertia_times(&lanes::sub3(&lanes::sub3(&sf.v_eq, &estimate), &switching));
        let (u, committed) = self.out.commit(lanes::inputs_ok(y, r, h) & finite, u);
        for (net, new) in self.nets.iter_mut().zip(&next) {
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

    fn controller() -> Cnnsmc {
        Cnnsmc::new(CnnsmcGains::<4>::default(), &Inertia::default()).unwrap()
    }

    fn at(angles: Vec3, rates: Vec3) -> State {
        interleave(&angles, &rates)
    }

    #[test]
    fn all_zero_state_and_reference_give_zero_torque_and_keep_weights() {
        let mut c = controller();
        let u = c.update(&State::zeros(), &RefSample::default(), 1e-3);
        assert_eq!(u, Vec3::zeros());
        for k in 0..3 {
            assert_eq!(c.network(k).weights, [0.0; 4]);
        }
        assert_eq!(c.status().sliding, Vec3::zeros());
        assert!(!c.status().fault);
    }

    #[test]
    fn positive_sliding_raises_the_disturbance_estimate() {
        let mut c = controller();
        let y = at(Vec3::repeat(0.01), Vec3::zeros());
        c.update(&y, &RefSample::default(), 1e-3);
        let before = c.status().integrator;
        c.update(&y, &RefSample::default(), 1e-3);
        let after = c.status().integrator;
        for k in 0..3 {
            assert!(after[k] > before[k], "channel {k}: {} -> {}", before[k], after[k]);
        }
    }

    #[test]
    fn weights_never_leave_the_projection_box() {
        let mut c = controller();
        // Inside the centres' box, so that the network keeps learning.
        let y = at(Vec3::new(0.05, -0.05, 0.03), Vec3::new(0.2, -0.2, 0.1));
        for _ in 0..100_000 {
            c.update(&y, &RefSample::default(), 1e-3);
        }
        for k in 0..3 {
            let w_max = c.gains().w_max[k];
            assert!(c.network(k).weights.iter().all(|w| w.abs() <= w_max));
            // Saturated in the direction of s.
            assert!(c.network(k).weights.iter().any(|w| w.abs() == w_max));
        }
    }

    #[test]
    fn non_finite_measurement_holds_torque_and_weights() {
        let mut c = controller();
        let y = at(Vec3::repeat(0.02), Vec3::zeros());
        let u0 = c.update(&y, &RefSample::default(), 1e-3);
        let w0 = c.network(0).weights;
        let mut bad = y;
        bad[1] = f64::NAN;
        let u1 = c.update(&bad, &RefSample::default(), 1e-3);
        assert_eq!(u0, u1);
        assert_eq!(c.network(0).weights, w0);
        assert!(c.status().fault);
    }

    #[test]
    fn reset_restores_the_initial_weights() {
        let mut g = CnnsmcGains::<4>::default();
        g.weights[1] = [0.1, -0.1, 0.2, 0.0];
        let mut c = Cnnsmc::new(g, &Inertia::default()).unwrap();
        for _ in 0..100 {
            c.update(&at(Vec3::repeat(0.05), Vec3::zeros()), &RefSample::default(), 1e-3);
        }
        assert_ne!(c.network(1).weights, g.weights[1]);
        c.reset();
        assert_eq!(c.network(1).weights, g.weights[1]);
        assert!(c.status().sliding.iter().all(|s| s.is_nan()) && !c.status().fault);
    }

    #[test]
    fn initial_weight_outside_the_box_is_refused() {
        let mut g = CnnsmcGains::<4>::default();
        g.weights[2][3] = 1.0;
        let e = Cnnsmc::new(g, &Inertia::default()).unwrap_err();
        assert_eq!(e, Error::invalid_at("weights", 11, "within ±w_max of its channel", 1.0));
        let mut g = CnnsmcGains::<4>::default();
        g.widths[0][0] = -1.0;
        assert_eq!(Cnnsmc::new(g, &Inertia::default()).unwrap_err().arg(), "widths");
    }

    #[test]
    fn sixty_four_unit_network_builds_and_runs() {
        let mut c = Cnnsmc::<64>::new(CnnsmcGains::default(), &Inertia::default()).unwrap();
        let u = c.update(&at(Vec3::repeat(0.01), Vec3::zeros()), &RefSample::default(), 1e-3);
        assert!(finite3(&u));
    }
}

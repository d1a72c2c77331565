//! Tuning controllers with the optimizers: every controller's gains as a
//! box-bounded parameter vector ([`GainSpace`]), the closed-loop cost
//! ([`ClosedLoopCost`]), and one entry point ([`tune`]) that gives every
//! controller the same optimizer, the same cost and the same budget — the
//! fair comparison the paper does not make.
//!
//! ## Parameter vectors, by key
//!
//! A controller's tunables are a list of [`Tunable`]s, one per `AnyGains` key
//! (the Python API's `gains` keys): every value of the key becomes one
//! coordinate (per-channel gains: 3), searched between the key's `lo` and
//! `hi` on a linear or a log10 scale. Keys not listed keep the controller's
//! default (for instance DIPID's `i_max`). Adding a controller is one arm of
//! [`tunables`]. The ranges were widened once, after a first shipped run
//! put DIPID's kd and ki, CNNSMC's γ and some ANNSMC widths on the box's
//! edges.
//!
//! | controller | key: range (scale) |
//! |---|---|
//! | dipid | kp: 1–1e4 (log), ki: 1e-3–1e4 (log), kd: 1–1000 (log) |
//! | smc | c: 0.5–50 (log), eta: 0.001–20 (log) |
//! | smc_sat | c: 0.5–50 (log), eta: 0.01–50 (log), phi: 1e-4–1 (log) |
//! | stsmc | c: 0.5–50 (log), k1: 0.01–50 (log), k2: 0.01–50 (log) |
//! | annsmc | c: 0.5–50 (log), eta: 0.01–20 (log), centers: s ∈ ±0.5, ṡ ∈ ±5 (linear), widths: 0.02–10 (log), weights: 0–3 (linear) — 54 coordinates |
//! | cnnsmc | c: 0.5–50 (log), eta: 0.001–20 (log), gamma: 0.1–1e4 (log), w_max: 0.001–10 (log); centres and widths fixed |
//!
//! ## The closed-loop cost
//!
//! Each evaluation is one full closed-loop simulation of the core per
//! scenario (nominal plant, `docs/MODEL.md` §4, default 10 s at 1 kHz, noise seed
//! 0), through the streaming [`MetricsAccumulator`], and
//!
//! ```text
//! J = (1/S) Σ_scenarios Σ_channels [ ITAE_ch/|A_ch|  +  w_c · chattering_ch/u_max,ch  +  w_s · saturation_ch ]
//! ```
//!
//! with A the channel's step size (the A term of the tracking signal), the
//! chattering index of `docs/MODEL.md` §7 (N·m/s) over the channel's torque limit,
//! and the share of steps in which the command saturated. Defaults
//! w_c = 1e-3 s and w_s = 1 ([`CostWeights`]): ITAE leads, a sgn-law SMC's
//! ≈ 1500 limit-widths per second of chattering weighs about as much as a
//! slow step response, and a command pinned to its limit weighs as much as
//! an ITAE of one step size·s². Gains the controller refuses and runs with
//! a non-finite metric cost NaN, which the optimizers rank worst.

use qtra_core::closed_loop::{SimConfig, Simulation};
use qtra_core::controller::{keys_of, AnyGains, ControllerKind};
use qtra_core::metrics::{Metrics, MetricsAccumulator};
use qtra_core::params::Params;
use qtra_core::plant::NominalPlant;
use qtra_core::scenario::{Scenario, ScenarioKind};
use qtra_core::Error;

use crate::problem::{Bounds, Problem};
use crate::solver::{Budget, Observer, OptResult};
use crate::{minimize_observed, Method};

/// How a tunable's coordinate maps to the gain.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    /// gain = coordinate.
    Linear,
    /// gain = 10^coordinate (positive gains spanning decades).
    Log,
}

/// One tuned key: its values searched in `ranges` (gain units), value i in
/// `ranges[i % ranges.len()]` (so the RBF centres, stored `[s, ṡ]` pairs,
/// alternate an s range and an ṡ range).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tunable {
    /// The `AnyGains` key.
    pub key: &'static str,
    /// (lowest, highest) gain value, cycled over the key's values.
    pub ranges: &'static [(f64, f64)],
    /// Search scale.
    pub scale: Scale,
}

macro_rules! log {
    ($key:expr, $lo:expr, $hi:expr) => {
        Tunable { key: $key, ranges: &[($lo, $hi)], scale: Scale::Log }
    };
}

macro_rules! lin {
    ($key:expr, $($lo:expr, $hi:expr);+) => {
        Tunable { key: $key, ranges: &[$(($lo, $hi)),+], scale: Scale::Linear }
    };
}

const DIPID: &[Tunable] = &[log!("kp", 1.0, 1e4), log!("ki", 1e-3, 1e4), log!("kd", 1.0, 1000.0)];
const SMC: &[Tunable] = &[log!("c", 0.5, 50.0), log!("eta", 0.001, 20.0)];
const SMC_SAT: &[Tunable] = &[log!("c", 0.5, 50.0), log!("eta", 0.01, 50.0), log!("phi", 1e-4, 1.0)];
const STSMC: &[Tunable] = &[log!("c", 0.5, 50.0), log!("k1", 0.01, 50.0), log!("k2", 0.01, 50.0)];
/// ANNSMC: the network (Section 3.2.1's centres, widths, weights) and c, η.
/// The centre box covers the reaching diagonal of the default layout with
/// room (|s| ≤ 0.5 rad/s, |ṡ| ≤ 5 rad/s²); weights within the default
/// W_max = 3.
const ANNSMC: &[Tunable] = &[
    log!("c", 0.5, 50.0),
    log!("eta", 0.01, 20.0),
    lin!("centers", -0.5, 0.5; -5.0, 5.0),
    log!("widths", 0.02, 10.0),
    lin!("weights", 0.0, 3.0),
];
/// CNNSMC: its gains c, η, γ and W_max; the centres and widths stay the
/// fixed layout (`docs/MODEL.md` §5: the classical network is not tuned).
const CNNSMC: &[Tunable] =
    &[log!("c", 0.5, 50.0), log!("eta", 0.001, 20.0), log!("gamma", 0.1, 1e4), log!("w_max", 0.001, 10.0)];

/// The tunables of a controller (the table of the module docs).
pub fn tunables(kind: ControllerKind) -> &'static [Tunable] {
    match kind {
        ControllerKind::Dipid => DIPID,
        ControllerKind::Smc => SMC,
        ControllerKind::SmcSat => SMC_SAT,
        ControllerKind::Stsmc => STSMC,
        ControllerKind::Annsmc => ANNSMC,
        ControllerKind::Cnnsmc => CNNSMC,
    }
}

/// A controller's gains as a point of a box: which keys, how many values
/// each, and the scale, over a base set of gains that fills in the rest.
#[derive(Debug, Clone, PartialEq)]
pub struct GainSpace {
    base: AnyGains,
    /// (tunable, number of values).
    layout: Vec<(Tunable, usize)>,
    bounds: Bounds,
}

impl GainSpace {
    /// The space of `kind`'s [`tunables`] around its core defaults.
    pub fn new(kind: ControllerKind) -> Result<Self, Error> {
        GainSpace::with(AnyGains::default_for(kind), tunables(kind))
    }

    /// The space of `tunables` over `base`.
    pub fn with(base: AnyGains, tunables: &[Tunable]) -> Result<Self, Error> {
        let keys = keys_of(base.kind());
        let mut layout = Vec::new();
        let (mut lo, mut hi) = (Vec::new(), Vec::new());
        for t in tunables {
            let (_, n) = keys
                .iter()
                .find(|(k, _)| *k == t.key)
                .ok_or(Error::UnknownName { arg: "gains key", expected: base.key_list() })?;
            if t.ranges.is_empty() {
                return Err(Error::OutOfRange { arg: "tunable.ranges", rule: "at least one range", value: 0 });
            }
            for i in 0..*n {
                let (l, h) = t.ranges[i % t.ranges.len()];
                let (l, h) = match t.scale {
                    Scale::Linear => (l, h),
                    Scale::Log => {
                        qtra_core::error::positive("tunable.lo", l)?;
                        qtra_core::error::positive("tunable.hi", h)?;
                        (l.log10(), h.log10())
                    }
                };
                lo.push(l);
                hi.push(h);
            }
            layout.push((*t, *n));
        }
        Ok(GainSpace { base, layout, bounds: Bounds::new(lo, hi)? })
    }

    /// The search box (log10 units for log-scale keys).
    pub fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    /// Number of coordinates.
    pub fn dim(&self) -> usize {
        self.bounds.dim()
    }

    /// The controller.
    pub fn kind(&self) -> ControllerKind {
        self.base.kind()
    }

    /// The gains at point `x` (`x.len() == dim()`).
    pub fn decode(&self, x: &[f64]) -> Result<AnyGains, Error> {
        if x.len() != self.dim() {
            return Err(Error::Shape { arg: "x", expected: self.dim(), got: x.len() });
        }
        let mut g = self.base;
        let mut i = 0;
        let mut buf = Vec::new();
        for (t, n) in &self.layout {
            buf.clear();
            buf.extend(x[i..i + n].iter().map(|&v| match t.scale {
                Scale::Linear => v,
                Scale::Log => 10f64.powf(v),
            }));
            g.set(t.key, &buf)?;
            i += n;
        }
        Ok(g)
    }

    /// The point of `gains` (clamped into the box).
    pub fn encode(&self, gains: &AnyGains) -> Vec<f64> {
        let mut x = Vec::with_capacity(self.dim());
        for (t, _) in &self.layout {
            let v = gains.get(t.key).unwrap_or(&[]);
            x.extend(v.iter().map(|&g| match t.scale {
                Scale::Linear => g,
                Scale::Log => g.max(f64::MIN_POSITIVE).log10(),
            }));
        }
        for (i, v) in x.iter_mut().enumerate() {
            *v = v.clamp(self.bounds.lo()[i], self.bounds.hi()[i]);
        }
        x
    }
}

/// Weights of the closed-loop cost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CostWeights {
    /// w_c, on chattering/u_max (s). Default 1e-3.
    pub chattering: f64,
    /// w_s, on the saturated share of steps. Default 1.
    pub saturation: f64,
}

impl Default for CostWeights {
    fn default() -> Self {
        CostWeights { chattering: 1e-3, saturation: 1.0 }
    }
}

/// The terms of the closed-loop cost, each already averaged over scenarios
/// and summed over channels; `total` is their sum.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CostBreakdown {
    /// Σ ITAE/|A|.
    pub itae: f64,
    /// w_c · Σ chattering/u_max.
    pub chattering: f64,
    /// w_s · Σ saturation share.
    pub saturation: f64,
    /// J.
    pub total: f64,
}

/// The closed-loop cost of the module docs as a [`Problem`] over a
/// [`GainSpace`]. Batches run in parallel on rayon (one simulation is
/// milliseconds).
#[derive(Debug, Clone)]
pub struct ClosedLoopCost {
    space: GainSpace,
    scenarios: Vec<Scenario>,
    params: Params,
    config: SimConfig,
    weights: CostWeights,
}

impl ClosedLoopCost {
    /// `space` over `scenarios` (at least one) with the default parameters,
    /// 10 s at 1 kHz, noise seed 0, default weights.
    pub fn new(space: GainSpace, scenarios: &[ScenarioKind]) -> Result<Self, Error> {
        if scenarios.is_empty() {
            return Err(Error::OutOfRange { arg: "scenarios", rule: "at least one", value: 0 });
        }
        Ok(ClosedLoopCost {
            space,
            scenarios: scenarios.iter().map(|k| Scenario::new(*k)).collect(),
            params: Params::default(),
            config: SimConfig::default(),
            weights: CostWeights::default(),
        })
    }

    /// Sets the run's step, duration and noise seed.
    pub fn with_config(mut self, config: SimConfig) -> Result<Self, Error> {
        config.validate(f64::INFINITY)?;
        self.config = config;
        Ok(self)
    }

    /// Sets the weights (finite, ≥ 0).
    pub fn with_weights(mut self, weights: CostWeights) -> Result<Self, Error> {
        qtra_core::error::non_negative("weights.chattering", weights.chattering)?;
        qtra_core::error::non_negative("weights.saturation", weights.saturation)?;
        self.weights = weights;
        Ok(self)
    }

    /// The gain space.
    pub fn space(&self) -> &GainSpace {
        &self.space
    }

    /// The metrics of `gains` on each scenario.
    pub fn metrics(&self, gains: &AnyGains) -> Result<Vec<Metrics>, Error> {
        self.scenarios
            .iter()
            .map(|sc| {
                let controller = gains.build(&self.params.inertia)?;
                let plant = NominalPlant::new(&self.params, sc)?;
                let mut sim = Simulation::new(controller, plant, *sc, &self.params, self.config)?;
                let mut acc = MetricsAccumulator::new(sc, self.config.dt, sim.steps());
                sim.run(&mut acc);
                Ok(acc.finish())
            })
            .collect()
    }

    /// The cost of `gains`, term by term (NaN total if a run fails).
    pub fn breakdown(&self, gains: &AnyGains) -> CostBreakdown {
        let nan = CostBreakdown { itae: f64::NAN, chattering: f64::NAN, saturation: f64::NAN, total: f64::NAN };
        let Ok(all) = self.metrics(gains) else { return nan };
        let (mut itae, mut chat, mut sat) = (0.0, 0.0, 0.0);
        for (m, sc) in all.iter().zip(&self.scenarios) {
            let a = sc.reference.step_size();
            let (i, c, s) = (m.get("itae"), m.get("chattering"), m.get("saturation_fraction"));
            let (Some(i), Some(c), Some(s)) = (i, c, s) else { return nan };
            for ch in 0..3 {
                itae += i[ch] / a[ch].abs();
                chat += c[ch] / self.params.u_max[ch];
                sat += s[ch];
            }
        }
        let n = all.len() as f64;
        let b = CostBreakdown {
            itae: itae / n,
            chattering: self.weights.chattering * chat / n,
            saturation: self.weights.saturation * sat / n,
            total: 0.0,
        };
        let total = b.itae + b.chattering + b.saturation;
        CostBreakdown { total: if total.is_finite() { total } else { f64::NAN }, ..b }
    }
}

impl Problem for ClosedLoopCost {
    fn bounds(&self) -> &Bounds {
        self.space.bounds()
    }
    fn cost(&self, x: &[f64]) -> f64 {
        match self.space.decode(x) {
            Ok(g) => self.breakdown(&g).total,
            Err(_) => f64::NAN,
        }
    }
}

/// What [`tune`] returns.
#[derive(Debug, Clone)]
pub struct Tuned {
    /// The best gains.
    pub gains: AnyGains,
    /// Their cost, term by term.
    pub cost: CostBreakdown,
    /// The core defaults' cost under the same cost function.
    pub default_cost: CostBreakdown,
    /// The optimizer's run (history, evaluations…).
    pub run: OptResult,
}

/// Tunes `kind` on `cost`'s scenarios with `method` under `budget` from
/// `seed`. Every controller gets the same treatment; nothing here depends
/// on which controller it is except its [`tunables`].
pub fn tune<'a>(
    kind: ControllerKind,
    scenarios: &[ScenarioKind],
    method: Method,
    budget: Budget,
    seed: u64,
    threads: Option<usize>,
    observers: Vec<Box<dyn Observer + 'a>>,
) -> Result<Tuned, Error> {
    let cost = ClosedLoopCost::new(GainSpace::new(kind)?, scenarios)?;
    tune_with(&cost, method, budget, seed, threads, observers)
}

/// [`tune`] on a prepared cost (custom space, weights or run length).
pub fn tune_with<'a>(
    cost: &'a ClosedLoopCost,
    method: Method,
    budget: Budget,
    seed: u64,
    threads: Option<usize>,
    observers: Vec<Box<dyn Observer + 'a>>,
) -> Result<Tuned, Error> {
    let run = minimize_observed(cost, method, budget, seed, threads, observers)?;
    let default_cost = cost.breakdown(&AnyGains::default_for(cost.space().kind()));
    if run.x.is_empty() {
        return Err(Error::invalid("cost", "finite for at least one evaluated point", run.fun));
    }
    let gains = cost.space().decode(&run.x)?;
    Ok(Tuned { gains, cost: cost.breakdown(&gains), default_cost, run })
}

/// Which fitness a tuning run minimises (`qtra.tune(..., fitness=...)`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fitness {
    /// [`ClosedLoopCost`] over the controller's [`tunables`].
    ClosedLoop,
    /// Eq (28) over ANNSMC's networks ([`crate::supervised`]); ANNSMC only.
    Supervised,
}

impl Fitness {
    /// `"closed_loop"` or `"supervised"`.
    pub fn from_name(name: &str) -> Result<Self, Error> {
        match name {
            "closed_loop" => Ok(Fitness::ClosedLoop),
            "supervised" => Ok(Fitness::Supervised),
            _ => Err(Error::UnknownName { arg: "fitness", expected: "closed_loop, supervised" }),
        }
    }
}

/// The one entry point the front ends call: tunes `kind` with `fitness`.
/// With [`Fitness::Supervised`] (ANNSMC only) the networks of the shipped
/// ANNSMC gains are fitted to eq (28) on samples from `scenarios`, and the
/// returned costs are still the closed-loop ones, so results of both
/// fitnesses compare directly; `run` is then the eq (28) run.
#[allow(clippy::too_many_arguments)]
pub fn tune_controller<'a>(
    kind: ControllerKind,
    scenarios: &[ScenarioKind],
    fitness: Fitness,
    method: Method,
    budget: Budget,
    seed: u64,
    threads: Option<usize>,
    observers: Vec<Box<dyn Observer + 'a>>,
) -> Result<Tuned, Error> {
    match fitness {
        Fitness::ClosedLoop => tune(kind, scenarios, method, budget, seed, threads, observers),
        Fitness::Supervised => {
            if kind != ControllerKind::Annsmc {
                return Err(Error::UnknownName { arg: "fitness \"supervised\" controller", expected: "annsmc" });
            }
            let AnyGains::Annsmc(base) = crate::shipped_gains(kind) else {
                unreachable!("annsmc's shipped gains are annsmc's");
            };
            let f = crate::supervised::tune_eq28(base, scenarios, method, budget, seed, threads, observers)?;
            let cost = ClosedLoopCost::new(GainSpace::new(kind)?, scenarios)?;
            let gains = AnyGains::Annsmc(f.gains);
            Ok(Tuned {
                gains,
                cost: cost.breakdown(&gains),
                default_cost: cost.breakdown(&AnyGains::default_for(kind)),
                run: f.run,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_controller_maps_to_a_box_and_back() {
        for kind in ControllerKind::ALL {
            let s = GainSpace::new(kind).unwrap();
            let n: usize = tunables(kind).iter().map(|t| keys_of(kind).iter().find(|k| k.0 == t.key).unwrap().1).sum();
            assert_eq!(s.dim(), n, "{}", kind.name());
            let mid: Vec<f64> = s.bounds().lo().iter().zip(s.bounds().hi()).map(|(l, h)| 0.5 * (l + h)).collect();
            let g = s.decode(&mid).unwrap();
            assert!(g.validate().is_ok());
            let back = s.encode(&g);
            for (a, b) in mid.iter().zip(&back) {
                assert!((a - b).abs() < 1e-12);
            }
            // Untuned keys keep the base values.
            if kind == ControllerKind::Dipid {
                assert_eq!(g.get("i_max"), AnyGains::default_for(kind).get("i_max"));
            }
        }
    }

    #[test]
    fn supervised_fitness_is_for_annsmc_only() {
        assert_eq!(Fitness::from_name("supervised").unwrap(), Fitness::Supervised);
        assert_eq!(Fitness::from_name("itae").unwrap_err().arg(), "fitness");
        let e = tune_controller(
            ControllerKind::Smc,
            &[ScenarioKind::Step],
            Fitness::Supervised,
            Method::default(),
            Budget::evaluations(10),
            0,
            Some(1),
            Vec::new(),
        )
        .unwrap_err();
        assert!(e.to_string().contains("annsmc"), "{e}");
    }

    #[test]
    fn unknown_keys_and_wrong_lengths_are_errors() {
        let e = GainSpace::with(AnyGains::default_for(ControllerKind::Smc), &[log!("kp", 1.0, 2.0)]).unwrap_err();
        assert_eq!(e.arg(), "gains key");
        let s = GainSpace::new(ControllerKind::Smc).unwrap();
        assert_eq!(s.decode(&[0.0; 5]).unwrap_err().to_string(), "x must have 6 values, got 5");
        assert!(ClosedLoopCost::new(s, &[]).is_err());
    }

    #[test]
    fn the_cost_adds_its_terms_and_fails_as_nan() {
        let s = GainSpace::new(ControllerKind::SmcSat).unwrap();
        let cfg = SimConfig { duration: 1.0, ..SimConfig::default() };
        let c = ClosedLoopCost::new(s, &[ScenarioKind::Step]).unwrap().with_config(cfg).unwrap();
        let b = c.breakdown(&AnyGains::default_for(ControllerKind::SmcSat));
        assert!(b.total.is_finite() && b.itae > 0.0 && b.chattering > 0.0);
        assert!((b.total - (b.itae + b.chattering + b.saturation)).abs() < 1e-15);
        // c = 0 is refused by the controller: NaN, never a best.
        let mut bad = AnyGains::default_for(ControllerKind::SmcSat);
        bad.set("c", &[0.0, 1.0, 1.0]).unwrap();
        assert!(c.breakdown(&bad).total.is_nan());
    }
}

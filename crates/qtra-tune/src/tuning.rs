//! Tuning controllers with the optimizers: every controller's gains as a
//! box-bounded parameter vector ([`GainSpace`]), the closed-loop cost
//! ([`ClosedLoopCost`]), and one entry point ([`tune`]) that gives every
//! controller the same optimizer, the same cost and the same budget — the
//! fair comparison the paper does not make.
//!
//! ## Parameter vectors, by key
//!
//! A controller's tunables are the parameters its gains declare with a
//! search range ([`Param::search`], `qtra_core::controller`'s registry):
//! every value of such a key becomes one coordinate (per-channel gains: 3),
//! searched between the range's ends on a linear or a log10 scale. Keys
//! declared `fixed` keep the base gains' value (for instance DIPID's
//! `i_max`). A law outside the core gets its space the same way
//! ([`GainSpace::over`]); [`GainSpace::with`] overrides the declared ranges.
//!
//! ## The closed-loop cost
//!
//! Each evaluation is one full closed-loop simulation of the core per
//! scenario (`docs/MODEL.md` §4, default 10 s at 1 kHz, noise seed 0) on the
//! nominal plant or, with [`ClosedLoopCost::with_plant`], the rigid body
//! (§3, the fast allocator), through the streaming [`MetricsAccumulator`], and
//!
//! ```text
//! J = (1/S) Σ_scenarios Σ_channels [ ITAE_ch/|A_ch|  +  w_c · chattering_ch/u_max,ch  +  w_s · saturation_ch ]
//! ```
//!
//! with A the channel's step size (the A term of the tracking signal; a
//! scenario of your own without a step on a channel: the largest |r| of the
//! run there, 1 rad if r ≡ 0), the
//! chattering index of `docs/MODEL.md` §7 (N·m/s) over the channel's torque limit,
//! and the share of steps in which the command saturated. Defaults
//! w_c = 1e-3 s and w_s = 1 ([`CostWeights`]): ITAE leads, a sgn-law SMC's
//! ≈ 1500 limit-widths per second of chattering weighs about as much as a
//! slow step response, and a command pinned to its limit weighs as much as
//! an ITAE of one step size·s². Gains the controller refuses and runs with
//! a non-finite metric cost NaN, which the optimizers rank worst.
//!
//! ## Inside each law's stability conditions
//!
//! Every law declares the conditions of its own analysis
//! ([`ParamSet::conditions`], `docs/MODEL.md` §5), and the cost keeps to them
//! by default, for the bounds of the paper's cases
//! ([`Assumptions::paper_cases`] of the aircraft): a point outside them is
//! not flown and costs [`INFEASIBLE`]·(1 + its total violation) — above any
//! feasible cost, and ordered by how far outside it is, so the search is drawn
//! back to the feasible set (Deb's feasibility rules, as a penalty). A tuned
//! controller is then the controller its name says: a cnnsmc whose network
//! never outweighs its switching term, an smc whose η dominates the stated
//! disturbance. [`ClosedLoopCost::with_conditions`]`(None)` tunes without them.

use qtra_core::closed_loop::{SimConfig, Simulation};
use qtra_core::controller::{AnyGains, Assumptions, ControllerKind, GainSet, Param, ParamSet, Scale, Search};
use qtra_core::metrics::{Metrics, MetricsAccumulator};
use qtra_core::params::Params;
use qtra_core::plant::{NominalPlant, Plant, PlantKind, RigidBodyPlant};
use qtra_core::scenario::{Scenario, ScenarioKind};
use qtra_core::Error;
use qtra_sim::RunSpec;

use crate::problem::{Bounds, Problem};
use crate::solver::{Budget, Observer, OptResult};
use crate::{minimize_observed, Method};

/// One tuned key with its search range: a declared [`Param::search`] or an
/// override given to [`GainSpace::with`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tunable {
    /// The gains key.
    pub key: &'static str,
    /// (lowest, highest) gain value, cycled over the key's values.
    pub ranges: &'static [(f64, f64)],
    /// Search scale.
    pub scale: Scale,
}

impl Tunable {
    /// The tunable of a declared parameter, `None` for a `fixed` one.
    pub fn of(p: &Param) -> Option<Tunable> {
        p.search.map(|Search { ranges, scale }| Tunable { key: p.name, ranges, scale })
    }
}

/// The tunables of a built-in controller: its declared search ranges.
pub fn tunables(kind: ControllerKind) -> Vec<Tunable> {
    kind.params().iter().filter_map(Tunable::of).collect()
}

/// A controller's gains as a point of a box: which keys, how many values
/// each, and the scale, over a base set of gains that fills in the rest.
#[derive(Debug, Clone, PartialEq)]
pub struct GainSpace<G = AnyGains> {
    base: G,
    /// (tunable, number of values).
    layout: Vec<(Tunable, usize)>,
    bounds: Bounds,
}

impl GainSpace<AnyGains> {
    /// The space of `kind`'s declared search ranges around its core defaults.
    pub fn new(kind: ControllerKind) -> Result<Self, Error> {
        GainSpace::over(AnyGains::default_for(kind))
    }

    /// The controller.
    pub fn kind(&self) -> ControllerKind {
        self.base.kind()
    }
}

impl<G: ParamSet + Copy> GainSpace<G> {
    /// The space of the declared search ranges of `base`'s parameters, the
    /// rest fixed at `base`.
    pub fn over(base: G) -> Result<Self, Error> {
        let tunables: Vec<Tunable> = base.params().iter().filter_map(Tunable::of).collect();
        GainSpace::with(base, &tunables)
    }

    /// The space of `tunables` over `base`.
    pub fn with(base: G, tunables: &[Tunable]) -> Result<Self, Error> {
        let params = base.params();
        let mut layout = Vec::new();
        let (mut lo, mut hi) = (Vec::new(), Vec::new());
        for t in tunables {
            let p = params
                .iter()
                .find(|p| p.name == t.key)
                .ok_or(Error::UnknownKey { arg: "gains key", keys: base.key_list() })?;
            if t.ranges.is_empty() {
                return Err(Error::OutOfRange { arg: "tunable.ranges", rule: "at least one range", value: 0 });
            }
            let n = p.len();
            for i in 0..n {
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
            layout.push((*t, n));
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

    /// The gains every point starts from.
    pub fn base(&self) -> &G {
        &self.base
    }

    /// The coordinates' names, `key[i]` (`c[0]`, `centers[5]`).
    pub fn names(&self) -> Vec<String> {
        self.layout.iter().flat_map(|(t, n)| (0..*n).map(move |i| format!("{}[{i}]", t.key))).collect()
    }

    /// The gains at point `x` (`x.len() == dim()`).
    pub fn decode(&self, x: &[f64]) -> Result<G, Error> {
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
    pub fn encode(&self, gains: &G) -> Vec<f64> {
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

/// The largest step every plant of `plants` takes ([`Plant::max_dt`]).
fn max_dt(plants: &[PlantKind], params: &Params, probe: &Scenario) -> Result<f64, Error> {
    let mut dt = f64::INFINITY;
    for plant in plants {
        dt = dt.min(match plant {
            PlantKind::Nominal => NominalPlant::<f64>::new(params, probe)?.max_dt(),
            PlantKind::RigidBody => RigidBodyPlant::new(params, probe)?.max_dt(),
        });
    }
    Ok(dt)
}

/// What a point outside its law's stability conditions costs, times one plus
/// its total violation (module docs): far above any closed-loop cost (an
/// ITAE of 10 s of a π-rad error is ≈ 3e4 step sizes at the paper's 1° steps).
pub const INFEASIBLE: f64 = 1e6;

/// The closed-loop cost of the module docs as a [`Problem`] over a
/// [`GainSpace`]. Batches run in parallel on rayon (one simulation is
/// milliseconds).
#[derive(Debug, Clone)]
pub struct ClosedLoopCost<G = AnyGains> {
    space: GainSpace<G>,
    scenarios: Vec<Scenario<'static>>,
    params: Params,
    config: SimConfig,
    weights: CostWeights,
    /// Every evaluation flies each scenario on each of these (non-empty).
    plants: Vec<PlantKind>,
    conditions: Conditions,
}

/// Under which assumptions the stability conditions are kept.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Conditions {
    /// Not kept: the whole box is searched.
    Off,
    /// [`Assumptions::paper_cases`] of the flown aircraft (the default).
    PaperCases,
    /// The caller's.
    Given(Assumptions),
}

impl<G: GainSet> ClosedLoopCost<G> {
    /// `space` over `scenarios` (at least one) with the default parameters,
    /// 10 s at 1 kHz, noise seed 0, default weights.
    pub fn new(space: GainSpace<G>, scenarios: &[ScenarioKind]) -> Result<Self, Error> {
        if scenarios.is_empty() {
            return Err(Error::OutOfRange { arg: "scenarios", rule: "at least one", value: 0 });
        }
        Ok(ClosedLoopCost {
            space,
            scenarios: scenarios.iter().map(|k| Scenario::new(*k)).collect(),
            params: Params::default(),
            config: SimConfig::default(),
            weights: CostWeights::default(),
            plants: vec![PlantKind::Nominal],
            conditions: Conditions::PaperCases,
        })
    }

    /// Flies every evaluation on `plant` (default [`PlantKind::Nominal`]);
    /// the run's step is checked against the plant's limit.
    pub fn with_plant(self, plant: PlantKind) -> Result<Self, Error> {
        self.with_plants(&[plant])
    }

    /// Flies every scenario on each of `plants` and averages over all the
    /// runs: gains tuned so that they hold on the nominal model and on the
    /// rigid body at once (the shipped gains, `crates/qtra-shipped`).
    pub fn with_plants(mut self, plants: &[PlantKind]) -> Result<Self, Error> {
        if plants.is_empty() {
            return Err(Error::OutOfRange { arg: "plants", rule: "at least one", value: 0 });
        }
        self.config.validate(max_dt(plants, &self.params, &self.scenarios[0])?)?;
        self.plants = plants.to_vec();
        Ok(self)
    }

    /// Flies every evaluation on the aircraft `params` (default Table 1),
    /// its controller built on that aircraft's inertia.
    pub fn with_params(mut self, params: Params) -> Result<Self, Error> {
        params.validate()?;
        self.config.validate(max_dt(&self.plants, &params, &self.scenarios[0])?)?;
        self.params = params;
        Ok(self)
    }

    /// Keeps the search inside each law's stability conditions under
    /// `assumptions` (default: [`Assumptions::paper_cases`] of the aircraft),
    /// or, with `None`, searches the whole box.
    pub fn with_conditions(mut self, assumptions: Option<Assumptions>) -> Self {
        self.conditions = assumptions.map_or(Conditions::Off, Conditions::Given);
        self
    }

    /// The assumptions the conditions are checked under, if constrained (by
    /// default the paper cases' bounds for the aircraft flown: D holds its
    /// torque-limited accelerations).
    pub fn conditions(&self) -> Option<Assumptions> {
        match self.conditions {
            Conditions::Off => None,
            Conditions::PaperCases => Some(Assumptions::paper_cases(&self.params)),
            Conditions::Given(a) => Some(a),
        }
    }

    /// The aircraft every evaluation flies.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The plants every evaluation flies, in order.
    pub fn plants(&self) -> &[PlantKind] {
        &self.plants
    }

    /// The scenarios, in order.
    pub fn scenarios(&self) -> &[Scenario<'static>] {
        &self.scenarios
    }

    /// Flies `scenarios` (at least one, built-in shapes: `'static`) instead
    /// of the paper cases it was made with.
    pub fn with_scenarios(mut self, scenarios: Vec<Scenario<'static>>) -> Result<Self, Error> {
        if scenarios.is_empty() {
            return Err(Error::OutOfRange { arg: "scenarios", rule: "at least one", value: 0 });
        }
        for s in &scenarios {
            s.validate()?;
            s.validate_for(&self.config)?;
        }
        self.scenarios = scenarios;
        Ok(self)
    }

    /// Sets the run's step, duration and noise seed.
    pub fn with_config(mut self, config: SimConfig) -> Result<Self, Error> {
        config.validate(max_dt(&self.plants, &self.params, &self.scenarios[0])?)?;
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
    pub fn space(&self) -> &GainSpace<G> {
        &self.space
    }

    /// The metrics of `gains` on each plant and scenario, plant by plant
    /// (the scenarios in order within each).
    pub fn metrics(&self, gains: &G) -> Result<Vec<Metrics>, Error> {
        let mut all = Vec::with_capacity(self.plants.len() * self.scenarios.len());
        for plant in &self.plants {
            // A registered law with a lane kernel flies its nominal runs side
            // by side in the batch engine's lanes (the same bits as one by one).
            let any = (gains as &dyn core::any::Any).downcast_ref::<AnyGains>();
            if let (PlantKind::Nominal, Some(any)) = (plant, any) {
                let specs: Vec<RunSpec> =
                    self.scenarios.iter().map(|s| RunSpec { scenario: *s, config: self.config }).collect();
                if let Some(m) = qtra_sim::lanes::nominal_metrics(any, &self.params.inertia, &self.params, &specs) {
                    all.extend(m?);
                    continue;
                }
            }
            for sc in &self.scenarios {
                all.push(match plant {
                    PlantKind::Nominal => self.run(gains, NominalPlant::new(&self.params, sc)?, sc)?,
                    PlantKind::RigidBody => self.run(gains, RigidBodyPlant::new(&self.params, sc)?, sc)?,
                });
            }
        }
        Ok(all)
    }

    /// One scenario's run, monomorphised per plant so that the nominal cost
    /// runs the very loop it always has.
    fn run<P: Plant>(&self, gains: &G, plant: P, sc: &Scenario) -> Result<Metrics, Error> {
        let controller = gains.build(&self.params.inertia)?;
        let mut sim = Simulation::new(controller, plant, *sc, &self.params, self.config)?;
        let mut acc = MetricsAccumulator::new(sc, self.config.dt, sim.steps());
        sim.run(&mut acc);
        Ok(acc.finish())
    }

    /// The cost of `gains`, term by term (NaN total if a run fails).
    pub fn breakdown(&self, gains: &G) -> CostBreakdown {
        let nan = CostBreakdown { itae: f64::NAN, chattering: f64::NAN, saturation: f64::NAN, total: f64::NAN };
        let Ok(all) = self.metrics(gains) else { return nan };
        let (mut itae, mut chat, mut sat) = (0.0, 0.0, 0.0);
        for (m, sc) in all.iter().zip(self.scenarios.iter().cycle()) {
            let a = itae_scale(sc, &self.config);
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

/// What a scenario's ITAE is divided by, per channel: the reference's step
/// size |A| (every paper case), or, on a channel without a step (a sine, a
/// chirp around 0), the largest |r| over the run's control steps, or 1 rad
/// for a channel whose reference is 0 throughout.
fn itae_scale(sc: &Scenario, config: &SimConfig) -> qtra_core::Vec3 {
    let mut a = sc.reference.step_size();
    if a.iter().all(|v| *v != 0.0) {
        return a;
    }
    let mut peak = qtra_core::Vec3::zeros();
    for k in 0..config.steps() {
        let r = sc.reference.sample_at(k, k as f64 * config.dt).r;
        peak = peak.zip_map(&r, |p, v| p.max(v.abs()));
    }
    for ch in 0..3 {
        if a[ch] == 0.0 {
            a[ch] = if peak[ch] > 0.0 { peak[ch] } else { 1.0 };
        }
    }
    a
}

impl<G: GainSet> Problem for ClosedLoopCost<G> {
    fn bounds(&self) -> &Bounds {
        self.space.bounds()
    }
    fn cost(&self, x: &[f64]) -> f64 {
        let Ok(g) = self.space.decode(x) else { return f64::NAN };
        if let Some(a) = &self.conditions() {
            let (feasible, violation) = g.conformance(a);
            if !feasible {
                return INFEASIBLE * (1.0 + violation);
            }
        }
        self.breakdown(&g).total
    }
}

/// What [`tune`] returns.
#[derive(Debug, Clone)]
pub struct Tuned<G = AnyGains> {
    /// The best gains.
    pub gains: G,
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

/// [`tune`] on a prepared cost (custom space, weights or run length, or a
/// law outside the core); `default_cost` is the space's base gains' cost.
pub fn tune_with<'a, G: GainSet>(
    cost: &'a ClosedLoopCost<G>,
    method: Method,
    budget: Budget,
    seed: u64,
    threads: Option<usize>,
    observers: Vec<Box<dyn Observer + 'a>>,
) -> Result<Tuned<G>, Error> {
    let run = minimize_observed(cost, method, budget, seed, threads, observers)?;
    let default_cost = cost.breakdown(cost.space().base());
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
            let n: usize =
                tunables(kind).iter().map(|t| kind.params().iter().find(|p| p.name == t.key).unwrap().len()).sum();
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
        let kp = Tunable { key: "kp", ranges: &[(1.0, 2.0)], scale: Scale::Log };
        let e = GainSpace::with(AnyGains::default_for(ControllerKind::Smc), &[kp]).unwrap_err();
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

    #[test]
    fn a_cost_over_both_plants_is_the_mean_of_the_two() {
        let cfg = SimConfig { duration: 1.0, ..SimConfig::default() };
        let on = |plants: &[PlantKind]| {
            let s = GainSpace::new(ControllerKind::SmcSat).unwrap();
            let c = ClosedLoopCost::new(s, &[ScenarioKind::Step, ScenarioKind::Tracking]).unwrap();
            let c = c.with_config(cfg).unwrap().with_plants(plants).unwrap();
            c.breakdown(&AnyGains::default_for(ControllerKind::SmcSat)).total
        };
        let (n, r) = (on(&[PlantKind::Nominal]), on(&[PlantKind::RigidBody]));
        let both = on(&[PlantKind::Nominal, PlantKind::RigidBody]);
        assert!(n != r);
        assert!((both - 0.5 * (n + r)).abs() <= 1e-12 * both, "{both} vs {n}, {r}");
        let s = GainSpace::new(ControllerKind::SmcSat).unwrap();
        let err = ClosedLoopCost::new(s, &[ScenarioKind::Step]).unwrap().with_plants(&[]).unwrap_err();
        assert_eq!(err.arg(), "plants");
    }

    #[test]
    fn the_rigid_body_cost_flies_its_own_plant_and_nominal_stays_the_default() {
        let cfg = SimConfig { duration: 1.0, ..SimConfig::default() };
        let cost = |plant: Option<PlantKind>| {
            let s = GainSpace::new(ControllerKind::SmcSat).unwrap();
            let c = ClosedLoopCost::new(s, &[ScenarioKind::Step]).unwrap();
            let c = match plant {
                Some(p) => c.with_plant(p).unwrap(),
                None => c,
            };
            let c = c.with_config(cfg).unwrap();
            let x = c.space().encode(&AnyGains::default_for(ControllerKind::SmcSat));
            (c.plants()[0], c.cost(&x))
        };
        let (default_plant, default) = cost(None);
        let (_, nominal) = cost(Some(PlantKind::Nominal));
        let (rigid_plant, rigid) = cost(Some(PlantKind::RigidBody));
        assert_eq!(default_plant, PlantKind::Nominal);
        assert_eq!(rigid_plant, PlantKind::RigidBody);
        assert_eq!(default.to_bits(), nominal.to_bits());
        assert!(rigid.is_finite() && nominal.is_finite());
        assert_ne!(rigid.to_bits(), nominal.to_bits(), "the rigid body's actuators change the cost");
        // The rigid body's step limit applies to the run's dt.
        let s = GainSpace::new(ControllerKind::SmcSat).unwrap();
        let c = ClosedLoopCost::new(s, &[ScenarioKind::Step]).unwrap().with_plant(PlantKind::RigidBody).unwrap();
        assert_eq!(c.with_config(SimConfig { dt: 0.1, ..cfg }).unwrap_err().arg(), "dt");
    }

    #[test]
    fn the_tuned_cost_is_the_cost_of_the_returned_point() {
        let s = GainSpace::new(ControllerKind::SmcSat).unwrap();
        let cfg = SimConfig { duration: 0.5, ..SimConfig::default() };
        let c = ClosedLoopCost::new(s, &[ScenarioKind::Step]).unwrap().with_config(cfg).unwrap();
        let t = tune_with(&c, Method::default(), Budget::evaluations(40), 3, Some(1), Vec::new()).unwrap();
        assert_eq!(t.run.fun.to_bits(), c.cost(&t.run.x).to_bits());
        assert_eq!(t.cost.total.to_bits(), t.run.fun.to_bits());
    }
}

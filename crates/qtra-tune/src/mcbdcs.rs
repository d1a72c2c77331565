//! M-CBDCS — multi-community bidirectional-drive collaborative search, the
//! project's reading (`docs/MODEL.md` §8) of Section 3.2.1 of the paper.
//!
//! The algorithm's own paper is not available; Steps 1–11 of Section 3.2.1
//! fix its shape, and the rules below fill it in as a multi-population
//! particle swarm close to DMS-PSO-EL (Liang & Suganthan). Every rule and
//! default, by the step it implements:
//!
//! - **Step 1 (initialisation).** n particles (default 40), q communities
//!   (default 4), iteration/evaluation budget, acceleration coefficients
//!   c1 = c2 = 1.494 and an inertia w that *rises* linearly from
//!   `w_start` = 0.4 to `w_end` = 0.7 over the budget (the share of the
//!   evaluation or iteration budget spent, whichever is larger; the
//!   increasing schedule of Zheng et al., 2003), v_max half the box width.
//! - **Step 2 (communities).** Each community gets int(n/q) particles; the
//!   n mod q remaining ones are dealt, one each, to distinct communities drawn
//!   at random (coordinator stream). Community k draws every one of its random
//!   numbers from its own stream `Rng::stream(seed, k)`; the coordinator uses
//!   `Rng::stream(seed, q)`. Positions start uniform in the box.
//! - **Step 3 (fitness).** Every particle's cost through [`Problem::bulk_cost`]
//!   — eq (28) or a closed-loop cost ([`crate::tuning`]). A non-finite cost
//!   ranks worst and never becomes a personal, community or global best.
//! - **Step 4 (classification).** A community's fitness is its best personal
//!   best. Communities are ranked by it; the best m = max(1,
//!   round(`decision_threshold`·q)) are model communities (MC), the rest
//!   common communities (CC) (default threshold 0.5: the better half). This
//!   happens once, after the initial evaluation; afterwards membership only
//!   changes by the drive rules of Step 5, so there are always m MCs.
//! - **Step 5 (bidirectional drive).** Particles move by the inertia PSO rule
//!   of [`crate::swarm`]. An MC particle's social attractor is the elite: the
//!   best of all MC bests as snapshot at the last synchronisation, or its own
//!   community best once that is better (exploitation; with `elite = false`
//!   only the community best — measured worse on four of the five test
//!   functions, all but Griewank). A CC
//!   particle picks one MC exemplar per move (a
//!   community best of a uniformly drawn MC, as snapshot at the last
//!   synchronisation) and, per dimension with probability P_m
//!   (`learning_factor`, default 0.3), takes the exemplar's coordinate as its
//!   social attractor instead of its own community best — the drive MC → CC.
//!   Drive CC → MC at every synchronisation: if the best CC is strictly better
//!   than the worst MC, the CC is promoted into the MC set and the worst MC is
//!   abandoned: it becomes a CC re-seeded uniformly in the box (fresh
//!   particles, velocities, memories; its old best survives in the global
//!   record).
//!   Drive elite → MC (issue 16; the local search of DMS-L-PSO, Liang &
//!   Suganthan 2006): a CMA-ES run ([`crate::cmaes`], Hansen's defaults)
//!   centred on the global best with σ₀ = 0.3 of the box and λ = 4 + ⌊3 ln n⌋
//!   doubled for every new run (IPOP's rule) and, at the first restart,
//!   doubled `local_search_jump` (default 1) more times (10, 40, 80, 160, …
//!   at 10-D; chosen by measurement, below). The reading behind it: the
//!   first run alone solves a unimodal cost, a restart says the cost is
//!   multimodal, and there the small early populations spend budget for
//!   little. On the coordinator's side of
//!   the synchronisation, on its own stream `Rng::stream(seed, q + 1)`; each
//!   of its generations is one iteration and one `bulk_cost`, at most K per
//!   turn. Its best replaces the worst personal best of the best MC, so the
//!   MC elite and the CC exemplars carry it. It takes its turn while it has
//!   spent less than `local_search` (default 0.5) of the evaluations spent so
//!   far, or less than `local_search_max` (0.9) after a swarm window that did
//!   not better the global best, and every turn once 1 − `local_search_final`
//!   (default 0.7) of an evaluation budget is spent, while it has bettered
//!   the global best in one of its last 6 turns: the swarm explores first,
//!   the local search converges last, and a stalled local search hands the
//!   turns back (the memetic rule; chosen by measurement,
//!   `docs/optimizers.md`); `local_search = 0` is the swarm alone.
//! - **Asynchronous parallel evolution.** Between synchronisations each
//!   community evolves `sync_interval` iterations (K, default 5) as its own
//!   rayon task, seeing no other community: communities communicate only at
//!   synchronisations, and a task's work depends only on its own state and
//!   stream, so the result is bit-identical for any thread count. A
//!   community's particles are evaluated in one `bulk_cost` per iteration,
//!   which may itself go parallel (nested rayon), so 4 communities still keep
//!   any number of cores busy.
//! - **Step 6 (global best).** After each synchronisation's promotion the
//!   global best is the best of the MC bests. Any CC best better than the
//!   global best is necessarily better than the worst MC and so is promoted
//!   first: the global record equals the best cost ever evaluated, and the
//!   per-iteration history is the running minimum over all communities.
//! - **Step 7 (termination).** The [`crate::solver::Budget`]: iterations,
//!   evaluations (exact: the last synchronisation window is shortened and
//!   its evaluations dealt out to the communities in proportion to their
//!   sizes), stagnation (checked at synchronisations), target.
//! - **The local search's defaults** were chosen on the CEC-style shifted
//!   and rotated functions only (`qtra-tune compare --suite shifted`,
//!   20 000 evaluations, 10-D on seed sets 0–20 and 100–120 (and 200–220
//!   for the jump), 30-D on 0–20; docs/optimizers.md gives the variants
//!   tried and the tables on the plain functions).
//! - **Defaults of the swarm, and how they were chosen** (before the local
//!   search; measured with it off). Measured with
//!   `qtra-tune compare` (20 000 evaluations, 10-D, medians over seed sets
//!   0–30, 100–130, 200–230) against the PSO baseline of then (the
//!   clamping PSO, now `pso-absorb`) on the plain functions — chosen on the
//!   functions it is compared on, the practice issue 16 ended: the common
//!   decreasing inertia 0.9 → 0.4 and a constant 0.729 both lost to PSO on
//!   Rosenbrock and Ackley; following the MC elite instead of the community
//!   best won on Ackley by orders of magnitude; the rising 0.4 → 0.7 was the
//!   one schedule tried that beat PSO on Rosenbrock on all three seed sets
//!   (narrowly) while keeping Rastrigin and Ackley clearly better. Three MCs
//!   of four (threshold 0.75) help Rosenbrock more and hurt Rastrigin; K = 3
//!   or 10 and P_m = 0.2 or 0.5 were no better; re-seeding near the MC bests
//!   instead of uniformly lost on Rastrigin. At 30-D the same defaults
//!   beat PSO on four functions and lose on Rosenbrock (median 72 vs 27 at
//!   20 000 evaluations): the rising inertia is tuned for 10-D budgets.
//! - **Step 8.** [`crate::solver::OptResult::x`] holds the best parameters.
//! - **Steps 9–11** (the network's online adaptation from them) are the
//!   controller's own business in `qtra-core` (annsmc's leakage-driven
//!   weight law), not the optimizer's: the tuned parameters are its starting
//!   point ([`crate::tuning`]).

use qtra_core::rng::Rng;
use qtra_core::Error;
use rayon::prelude::*;

use crate::cmaes::{CmaesSettings, Run};
use crate::problem::{better, Bounds, Problem};
use crate::solver::{Solver, State};
use crate::swarm::{Boundary, Motion, Swarm};

/// Settings of [`Mcbdcs`], with the defaults of the module docs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct McbdcsSettings {
    /// Total particles n (default 40).
    pub particles: usize,
    /// Communities q (default 4), 1 ≤ q ≤ n.
    pub communities: usize,
    /// Iterations K each community runs between synchronisations (default 5).
    pub sync_interval: usize,
    /// Share of communities classified as model communities, in (0, 1]
    /// (default 0.5).
    pub decision_threshold: f64,
    /// P_m, the per-dimension probability that a CC particle learns from its
    /// MC exemplar, in [0, 1] (default 0.3).
    pub learning_factor: f64,
    /// Inertia at the start of the budget (default 0.4).
    pub w_start: f64,
    /// Inertia at the end of the budget (default 0.7).
    pub w_end: f64,
    /// Cognitive coefficient c1 (default 1.494).
    pub c1: f64,
    /// Social coefficient c2 (default 1.494).
    pub c2: f64,
    /// v_max as a fraction of the box width (default 0.5).
    pub vmax_fraction: f64,
    /// MC particles follow the best of all MCs (as snapshot at the last
    /// synchronisation, or their own community best when that is better);
    /// `false`: their community best only (default `true`).
    pub elite: bool,
    /// Abandoned communities are re-seeded (`false`: they only change
    /// class; default `true`).
    pub reseed: bool,
    /// Share of the evaluations spent so far that the elite local search
    /// always gets, in [0, 1) (default 0.5; 0: the swarm alone, the
    /// M-CBDCS of before issue 16).
    pub local_search: f64,
    /// Share it may take while the swarm's last window did not better the
    /// global best, in [local_search, 1) (default 0.9).
    pub local_search_max: f64,
    /// Extra doublings of the local search's λ at its first restart, 0–10
    /// (default 1; 0: IPOP's doubling alone).
    pub local_search_jump: u32,
    /// The last share of an evaluation budget that goes to the local search
    /// alone while it is still bettering the global best, in [0, 1) (default
    /// 0.7; 0: the shares above to the end, the M-CBDCS of before).
    pub local_search_final: f64,
}

impl Default for McbdcsSettings {
    fn default() -> Self {
        McbdcsSettings {
            particles: 40,
            communities: 4,
            sync_interval: 5,
            decision_threshold: 0.5,
            learning_factor: 0.3,
            w_start: 0.4,
            w_end: 0.7,
            c1: 1.494,
            c2: 1.494,
            vmax_fraction: 0.5,
            elite: true,
            reseed: true,
            local_search: 0.5,
            local_search_max: 0.9,
            local_search_jump: 1,
            local_search_final: 0.7,
        }
    }
}

impl McbdcsSettings {
    /// particles ≥ 1, 1 ≤ communities ≤ particles, sync_interval ≥ 1,
    /// decision_threshold in (0, 1], learning_factor in [0, 1], inertias
    /// finite, c1, c2 ≥ 0, vmax_fraction > 0, the local search's shares
    /// and jump in range.
    pub fn validate(&self) -> Result<(), Error> {
        if self.particles == 0 {
            return Err(Error::OutOfRange { arg: "particles", rule: ">= 1", value: 0 });
        }
        if self.communities == 0 {
            return Err(Error::OutOfRange { arg: "communities", rule: ">= 1", value: 0 });
        }
        if self.communities > self.particles {
            return Err(Error::OutOfRange { arg: "communities", rule: "<= particles", value: self.communities as i64 });
        }
        if self.sync_interval == 0 {
            return Err(Error::OutOfRange { arg: "sync_interval", rule: ">= 1", value: 0 });
        }
        let t = self.decision_threshold;
        if !(t.is_finite() && t > 0.0 && t <= 1.0) {
            return Err(Error::invalid("decision_threshold", "in (0, 1]", t));
        }
        let p = self.learning_factor;
        if !(p.is_finite() && (0.0..=1.0).contains(&p)) {
            return Err(Error::invalid("learning_factor", "in [0, 1]", p));
        }
        qtra_core::error::finite("w_start", self.w_start)?;
        qtra_core::error::finite("w_end", self.w_end)?;
        qtra_core::error::non_negative("c1", self.c1)?;
        qtra_core::error::non_negative("c2", self.c2)?;
        let ls = self.local_search;
        if !(ls.is_finite() && (0.0..1.0).contains(&ls)) {
            return Err(Error::invalid("local_search", "in [0, 1)", ls));
        }
        let lm = self.local_search_max;
        if !(lm.is_finite() && lm >= ls && lm < 1.0) {
            return Err(Error::invalid("local_search_max", "in [local_search, 1)", lm));
        }
        let lf = self.local_search_final;
        if !(lf.is_finite() && (0.0..1.0).contains(&lf)) {
            return Err(Error::invalid("local_search_final", "in [0, 1)", lf));
        }
        if self.local_search_jump > 10 {
            return Err(Error::OutOfRange {
                arg: "local_search_jump",
                rule: "<= 10",
                value: self.local_search_jump as i64,
            });
        }
        qtra_core::error::positive("vmax_fraction", self.vmax_fraction)
    }

    /// m, the number of model communities.
    pub fn model_communities(&self) -> usize {
        ((self.decision_threshold * self.communities as f64).round() as usize).clamp(1, self.communities)
    }
}

/// The two classes of Step 4.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Class {
    /// Model community: exploits its own best.
    Model,
    /// Common community: learns from MC exemplars with P_m.
    Common,
}

#[derive(Debug, Clone)]
struct Community {
    swarm: Swarm,
    rng: Rng,
    class: Class,
    /// Not evaluated since (re-)seeding: its first iteration is the evaluation.
    fresh: bool,
    /// MC bests as snapshot at the last synchronisation (CCs only).
    exemplars: Vec<Vec<f64>>,
    /// The global best (best MC best) at the last synchronisation.
    elite: Option<(Vec<f64>, f64)>,
}

/// What one community did in one window.
struct Window {
    /// Evaluations spent in each iteration of the window.
    evals: Vec<usize>,
    /// The community's best after each iteration.
    best: Vec<f64>,
}

impl Community {
    /// Runs `inertia.len()` iterations spending at most `allowance`
    /// evaluations; reads and writes nothing but its own state.
    fn evolve<P: Problem + ?Sized>(
        &mut self,
        problem: &P,
        s: &McbdcsSettings,
        inertia: &[f64],
        allowance: usize,
    ) -> Window {
        let bounds: &Bounds = problem.bounds();
        let mut left = allowance;
        let mut w = Window { evals: Vec::with_capacity(inertia.len()), best: Vec::with_capacity(inertia.len()) };
        for &wt in inertia {
            if self.fresh {
                self.fresh = false;
            } else {
                let m =
                    Motion { w: wt, c1: s.c1, c2: s.c2, vmax_fraction: s.vmax_fraction, boundary: Boundary::Absorb };
                let l = self.swarm.best_x().to_vec();
                let g = match &self.elite {
                    Some((x, f)) if s.elite && better(*f, self.swarm.best_f()) => x.clone(),
                    _ => l.clone(),
                };
                for i in 0..self.swarm.len() {
                    match self.class {
                        Class::Model => self.swarm.move_particle(i, &m, bounds, &mut self.rng, |d, _| g[d]),
                        Class::Common if self.exemplars.is_empty() => {
                            self.swarm.move_particle(i, &m, bounds, &mut self.rng, |d, _| l[d])
                        }
                        Class::Common => {
                            let e = &self.exemplars[self.rng.below(self.exemplars.len())];
                            let pm = s.learning_factor;
                            self.swarm.move_particle(i, &m, bounds, &mut self.rng, |d, rng| {
                                if rng.uniform() < pm {
                                    e[d]
                                } else {
                                    l[d]
                                }
                            })
                        }
                    }
                }
            }
            let n = self.swarm.evaluate(problem, left);
            left -= n;
            w.evals.push(n);
            w.best.push(self.swarm.best_f());
        }
        w
    }
}

/// The M-CBDCS solver.
#[derive(Debug, Clone)]
pub struct Mcbdcs {
    settings: McbdcsSettings,
    communities: Vec<Community>,
    coordinator: Rng,
    /// The elite local search: its CMA-ES run, its stream, what it spent,
    /// how many runs it finished (run r ≥ 1 has λ = 2^(r + jump) λ_def), and
    /// how many of its turns ago it last bettered the global best (`None`:
    /// never).
    ls: Option<Run>,
    ls_rng: Rng,
    ls_spent: usize,
    ls_runs: u32,
    ls_since_better: Option<u32>,
    /// The last swarm window did not better the global best.
    swarm_stalled: bool,
}

impl Mcbdcs {
    /// An M-CBDCS with `settings` (checked in [`Solver::init`]).
    pub fn new(settings: McbdcsSettings) -> Self {
        Mcbdcs {
            settings,
            communities: Vec::new(),
            coordinator: Rng::new(0),
            ls: None,
            ls_rng: Rng::new(0),
            ls_spent: 0,
            ls_runs: 0,
            ls_since_better: None,
            swarm_stalled: false,
        }
    }

    /// The class of each community (after `init`).
    pub fn classes(&self) -> Vec<Class> {
        self.communities.iter().map(|c| c.class).collect()
    }

    /// The size of each community (after `init`).
    pub fn sizes(&self) -> Vec<usize> {
        self.communities.iter().map(|c| c.swarm.len()).collect()
    }

    /// Inertia after `progress` ∈ [0, 1] of the budget.
    fn inertia(&self, progress: f64) -> f64 {
        let s = &self.settings;
        s.w_start + (s.w_end - s.w_start) * progress.clamp(0.0, 1.0)
    }

    /// Drive MC → CC: every CC gets a snapshot of the MC bests.
    fn share_exemplars(&mut self) {
        let mc: Vec<Vec<f64>> = self
            .communities
            .iter()
            .filter(|c| c.class == Class::Model && c.swarm.best.is_some())
            .map(|c| c.swarm.best_x().to_vec())
            .collect();
        let elite = self
            .communities
            .iter()
            .filter(|c| c.class == Class::Model && c.swarm.best.is_some())
            .min_by(|a, b| rank(a).total_cmp(&rank(b)))
            .map(|c| (c.swarm.best_x().to_vec(), c.swarm.best_f()));
        for c in self.communities.iter_mut() {
            c.elite.clone_from(&elite);
            if c.class == Class::Common {
                c.exemplars.clone_from(&mc);
            } else {
                c.exemplars.clear();
            }
        }
    }

    /// One window of `k` iterations with a total of `budget` evaluations.
    fn window<P: Problem + ?Sized>(&mut self, problem: &P, k: usize, budget: usize, state: &State) -> Vec<Window> {
        let n = self.settings.particles;
        // The inertia of each iteration, from the share of the budget spent by then.
        let inertia: Vec<f64> = (0..k)
            .map(|j| {
                let b = state.budget();
                let e = (state.evaluations + j * n) as f64 / b.evaluations as f64;
                let i =
                    if b.iterations == usize::MAX { 0.0 } else { (state.iteration + j) as f64 / b.iterations as f64 };
                self.inertia(e.max(i))
            })
            .collect();
        // Evaluations dealt out in proportion to community size, any rest in index order.
        let sizes = self.sizes();
        let want: usize = sizes.iter().map(|s| s * k).sum();
        let allowance: Vec<usize> = if budget >= want {
            sizes.iter().map(|s| s * k).collect()
        } else {
            let mut a: Vec<usize> = sizes.iter().map(|s| budget * s / n).collect();
            let mut rest = budget - a.iter().sum::<usize>();
            for (ai, s) in a.iter_mut().zip(&sizes) {
                let extra = rest.min(s * k - *ai);
                *ai += extra;
                rest -= extra;
            }
            a
        };
        let s = self.settings;
        self.communities
            .par_iter_mut()
            .zip(allowance.par_iter())
            .with_max_len(1)
            .map(|(c, &a)| c.evolve(problem, &s, &inertia, a))
            .collect()
    }

    /// Drive CC → MC: the best CC replaces the worst MC if strictly better;
    /// the abandoned MC is re-seeded as a CC.
    fn promote(&mut self, bounds: &Bounds) {
        let best_cc = self
            .communities
            .iter()
            .enumerate()
            .filter(|(_, c)| c.class == Class::Common)
            .min_by(|a, b| rank(a.1).total_cmp(&rank(b.1)))
            .map(|(i, _)| i);
        let worst_mc = self
            .communities
            .iter()
            .enumerate()
            .filter(|(_, c)| c.class == Class::Model)
            // Ties go to the higher index, so the choice is a pure function of the fitnesses.
            .max_by(|a, b| rank(a.1).total_cmp(&rank(b.1)))
            .map(|(i, _)| i);
        if let (Some(b), Some(w)) = (best_cc, worst_mc) {
            if better(self.communities[b].swarm.best_f(), self.communities[w].swarm.best_f()) {
                self.communities[b].class = Class::Model;
                self.communities[b].exemplars.clear();
                let c = &mut self.communities[w];
                c.class = Class::Common;
                if !self.settings.reseed {
                    return;
                }
                let size = c.swarm.len();
                c.swarm = Swarm::random(size, bounds, &mut c.rng);
                let c = &mut self.communities[w];
                c.fresh = true;
            }
        }
    }
}

/// Turns of the local search (K generations each) without bettering the
/// global best after which the final phase hands the turns back to the
/// swarm: 30 generations at K = 5, about CMA-ES's own TolFun window at 9-D
/// and 10-D (10 + ⌈30n/λ⌉ = 37 and 40 generations). Chosen from 1, 3 and 6 on the two
/// tuning problems (`docs/optimizers.md`).
const FINAL_PATIENCE: u32 = 6;

impl Mcbdcs {
    /// The local search runs while it is behind its share of the
    /// evaluations spent: `local_search`, or `local_search_max` after a swarm
    /// window that did not better the global best, and all of them in the
    /// last `local_search_final` of the evaluation budget while it is still
    /// bettering the global best (in one of its last [`FINAL_PATIENCE`]
    /// turns): a drive that stopped improving on the swarm's best hands the
    /// turns back to the swarm.
    fn local_search_due(&self, state: &State) -> bool {
        let s = &self.settings;
        let budget = state.evaluations.saturating_add(state.remaining_evaluations());
        let last = state.evaluations as f64 >= (1.0 - s.local_search_final) * budget as f64;
        let converging = self.ls_since_better.is_some_and(|t| t < FINAL_PATIENCE);
        let share = if s.local_search_final > 0.0 && last && converging {
            1.0
        } else if self.swarm_stalled {
            s.local_search_max
        } else {
            s.local_search
        };
        // No elite yet (nothing finite seen): nothing to search around.
        s.local_search > 0.0 && !state.best_x.is_empty() && (self.ls_spent as f64) < share * state.evaluations as f64
    }

    /// Step 5's third drive, elite → MC: up to K generations of a CMA-ES
    /// local search around the elite (each generation one iteration and one
    /// `bulk_cost`), its best handed to the best MC as a personal best.
    fn local_search<P: Problem + ?Sized>(&mut self, problem: &P, state: &mut State) {
        let bounds = problem.bounds();
        let n = bounds.dim();
        if self.ls.is_none() {
            // Centred on the elite (unit-cube coordinates), CMA-ES's own σ₀ = 0.3 and λ doubled per
            // run, `local_search_jump` times more from the first restart on.
            let (lo, hi) = (bounds.lo(), bounds.hi());
            let mean = nalgebra::DVector::from_iterator(
                n,
                (0..n).map(|i| if hi[i] > lo[i] { (state.best_x[i] - lo[i]) / (hi[i] - lo[i]) } else { 0.5 }),
            );
            let doublings = self.ls_runs + if self.ls_runs > 0 { self.settings.local_search_jump } else { 0 };
            let lambda = CmaesSettings::default_population(n) << doublings.min(20);
            let cma = CmaesSettings::default();
            self.ls = Some(Run::new(n, lambda, mean, cma.sigma0, 0, &cma));
        }
        let run = self.ls.as_mut().expect("started above");
        let k = self.settings.sync_interval.min(state.remaining_iterations()).max(1);
        let mut ended = false;
        let before = state.best_f;
        for _ in 0..k {
            if state.remaining_evaluations() == 0 {
                break;
            }
            let spent = run.generation(problem, &mut self.ls_rng, state);
            self.ls_spent += spent;
            state.end_iteration(spent, state.best_f);
            if spent < run.lambda() || run.end(&CmaesSettings::default()).is_some() {
                ended = true;
                break;
            }
        }
        // Hand the result to the best MC: it replaces that community's worst personal best.
        if let Some((x, f)) = run.best.clone() {
            if let Some(c) = self
                .communities
                .iter_mut()
                .filter(|c| c.class == Class::Model)
                .min_by(|a, b| rank(a).total_cmp(&rank(b)))
            {
                if better(f, c.swarm.best_f()) {
                    c.swarm.inject(&x, f);
                }
            }
        }
        self.ls_since_better = if better(state.best_f, before) { Some(0) } else { self.ls_since_better.map(|t| t + 1) };
        if ended {
            self.ls_runs += 1;
            self.ls = None;
        }
        self.share_exemplars();
    }
}

fn rank(c: &Community) -> f64 {
    crate::problem::rank_key(c.swarm.best_f())
}

impl Default for Mcbdcs {
    fn default() -> Self {
        Mcbdcs::new(McbdcsSettings::default())
    }
}

impl Solver for Mcbdcs {
    fn name(&self) -> &'static str {
        "mcbdcs"
    }

    fn init<P: Problem + ?Sized>(&mut self, problem: &P, state: &mut State) -> Result<(), Error> {
        let s = self.settings;
        s.validate()?;
        let q = s.communities;
        let seed = state.seed();
        self.coordinator = Rng::stream(seed, q as u64);
        self.ls_rng = Rng::stream(seed, q as u64 + 1);
        self.ls = None;
        self.ls_spent = 0;
        self.ls_runs = 0;
        self.ls_since_better = None;
        self.swarm_stalled = false;
        // Step 2: int(n/q) each, the remainder to distinct random communities.
        let mut sizes = vec![s.particles / q; q];
        let mut order: Vec<usize> = (0..q).collect();
        for i in (1..q).rev() {
            order.swap(i, self.coordinator.below(i + 1));
        }
        for &k in order.iter().take(s.particles % q) {
            sizes[k] += 1;
        }
        self.communities = sizes
            .iter()
            .enumerate()
            .map(|(k, &size)| {
                let mut rng = Rng::stream(seed, k as u64);
                let swarm = Swarm::random(size, problem.bounds(), &mut rng);
                Community { swarm, rng, class: Class::Common, fresh: true, exemplars: Vec::new(), elite: None }
            })
            .collect();
        // Step 3: the initial evaluation is iteration 0.
        let budget = state.remaining_evaluations();
        let windows = self.window(problem, 1, budget, state);
        let evals: usize = windows.iter().map(|w| w.evals[0]).sum();
        for c in &self.communities {
            if c.swarm.best.is_some() {
                state.offer(c.swarm.best_x(), c.swarm.best_f());
            }
        }
        state.end_iteration(evals, state.best_f);
        // Step 4: the best m communities are MCs (ties to the lower index).
        let mut ranked: Vec<usize> = (0..q).collect();
        ranked.sort_by(|&a, &b| rank(&self.communities[a]).total_cmp(&rank(&self.communities[b])).then(a.cmp(&b)));
        for &k in ranked.iter().take(s.model_communities()) {
            self.communities[k].class = Class::Model;
        }
        self.share_exemplars();
        Ok(())
    }

    fn next_iter<P: Problem + ?Sized>(&mut self, problem: &P, state: &mut State) {
        if self.local_search_due(state) {
            self.local_search(problem, state);
            return;
        }
        let n = self.settings.particles;
        let remaining = state.remaining_evaluations();
        // The window: K iterations, fewer if the budget ends inside it.
        let k = self.settings.sync_interval.min(state.remaining_iterations()).min(remaining.div_ceil(n)).max(1);
        let windows = self.window(problem, k, remaining, state);
        // Step 6 and the history: the running best over all communities.
        let mut best = state.best_f;
        let before = state.best_f;
        for j in 0..k {
            let evals: usize = windows.iter().map(|w| w.evals[j]).sum();
            for w in &windows {
                if better(w.best[j], best) {
                    best = w.best[j];
                }
            }
            state.end_iteration(evals, best);
        }
        // Step 5's CC → MC drive, then Step 6 from the MCs.
        self.promote(problem.bounds());
        for c in self.communities.iter().filter(|c| c.class == Class::Model) {
            if c.swarm.best.is_some() {
                state.offer(c.swarm.best_x(), c.swarm.best_f());
            }
        }
        debug_assert!(state.best_f.to_bits() == best.to_bits() || !best.is_finite());
        self.swarm_stalled = !better(state.best_f, before);
        // Step 5's MC → CC drive for the next window.
        self.share_exemplars();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::functions::TestFunction;
    use crate::solver::Budget;

    /// The local search's runs have λ = λ_def, then 2^(r + jump) λ_def
    /// (IPOP's doubling, `local_search_jump` more at the first restart).
    #[test]
    fn the_local_search_population_jumps_at_the_first_restart_then_doubles() {
        let p = TestFunction::Rastrigin.problem(10).unwrap();
        let base = CmaesSettings::default_population(10);
        for jump in [0, 1, 3] {
            let mut m = Mcbdcs::new(McbdcsSettings { local_search_jump: jump, ..McbdcsSettings::default() });
            let mut state = State::new(Budget::evaluations(200_000), 3);
            m.init(&p, &mut state).unwrap();
            let mut seen = Vec::new();
            while m.ls_runs < 3 && state.remaining_evaluations() > 0 {
                m.next_iter(&p, &mut state);
                if let Some(run) = &m.ls {
                    if seen.last() != Some(&run.lambda()) {
                        seen.push(run.lambda());
                    }
                }
            }
            assert_eq!(seen, [base, base << (1 + jump), base << (2 + jump)], "jump {jump}");
        }
    }

    /// Once 1 − `local_search_final` of the evaluation budget is spent, the
    /// swarm takes no turn while the local search bettered the global best
    /// in one of its last `FINAL_PATIENCE` turns; with 0, or on a flat cost
    /// that nothing betters, the swarm keeps its share (a fixed half here,
    /// so that it must take turns to the end).
    #[test]
    fn the_last_share_of_the_budget_goes_to_a_converging_local_search() {
        let rastrigin = TestFunction::Rastrigin.problem(10).unwrap();
        let flat = crate::problem::FnProblem::new(Bounds::new(vec![-1.0; 10], vec![1.0; 10]).unwrap(), |_: &[f64]| 1.0);
        // (swarm turns in the final phase while the local search converged,
        // all swarm turns there, the local search's share of its evaluations)
        let final_phase = |p: &dyn Fn(&mut Mcbdcs, &mut State), f: f64| {
            let budget = 6_000;
            let s = McbdcsSettings {
                local_search: 0.5,
                local_search_max: 0.5,
                local_search_final: f,
                ..Default::default()
            };
            let mut m = Mcbdcs::new(s);
            let mut state = State::new(Budget::evaluations(budget), 5);
            let (mut while_converging, mut swarm_turns, mut ls_evals, mut evals) = (0, 0, 0, 0);
            p(&mut m, &mut state);
            while state.remaining_evaluations() > 0 {
                let late = state.evaluations as f64 >= 0.3 * budget as f64;
                let converging = m.ls_since_better.is_some_and(|t| t < FINAL_PATIENCE);
                let (e0, ls0) = (state.evaluations, m.ls_spent);
                p(&mut m, &mut state);
                if late {
                    evals += state.evaluations - e0;
                    ls_evals += m.ls_spent - ls0;
                    if m.ls_spent == ls0 {
                        swarm_turns += 1;
                        while_converging += usize::from(converging);
                    }
                }
            }
            assert_eq!(state.evaluations, budget);
            (while_converging, swarm_turns, ls_evals as f64 / evals as f64)
        };
        let on_rastrigin = |m: &mut Mcbdcs, st: &mut State| step(m, &rastrigin, st);
        let on_flat = |m: &mut Mcbdcs, st: &mut State| step(m, &flat, st);
        let (while_converging, _, share) = final_phase(&on_rastrigin, 0.7);
        assert_eq!(while_converging, 0, "the swarm took a turn from a converging local search");
        assert!(share > 0.7, "the final phase gave the local search {share} of its evaluations");
        let (_, swarm_turns, share) = final_phase(&on_rastrigin, 0.0);
        assert!(swarm_turns > 0 && share < 0.7, "without a final phase the swarm keeps its share ({share})");
        let (_, swarm_turns, _) = final_phase(&on_flat, 0.7);
        assert!(swarm_turns > 0, "a local search that never bettered the best took the swarm's turns");
    }

    /// `init` on a fresh state, `next_iter` after.
    fn step<P: Problem + ?Sized>(m: &mut Mcbdcs, p: &P, state: &mut State) {
        if state.evaluations == 0 {
            m.init(p, state).unwrap();
        } else {
            m.next_iter(p, state);
        }
    }
}

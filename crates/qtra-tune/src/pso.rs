//! The baseline: a single-swarm, global-best particle swarm (Kennedy &
//! Eberhart 1995) as the literature standardised it, the one a control
//! engineer would pick:
//!
//! - w = 0.729, c1 = c2 = 1.494: the inertia-weight equivalents of Clerc &
//!   Kennedy's constriction χ = 0.7298 with φ = 4.1 (IEEE TEC 2002; χ·2.05 =
//!   1.496), the constants of Eberhart & Shi (CEC 2000) and of most
//!   packages; 40 particles;
//! - v_max = the box width (`vmax_fraction` 1): Eberhart & Shi (2000) found
//!   constriction best with V_max = X_max;
//! - boundaries: "let particles fly" (Bratton & Kennedy, IEEE SIS 2007,
//!   "Defining a standard for particle swarm optimization"): a particle
//!   outside the box moves on unhindered but is not evaluated, so it spends
//!   no evaluation and cannot become a personal best;
//! - initial positions uniform in the box, velocities (u − x)/2 with u
//!   another uniform point (SPSO 2007/2011).
//!
//! `boundary: Absorb` (clamp onto the bound, zero the velocity component)
//! is the project's earlier baseline, kept for comparison (`pso-absorb`;
//! docs/optimizers.md has both: neither wins on every function).
//!
//! Every particle is attracted to its personal best and to the best personal
//! best of the whole swarm (the update of [`crate::swarm`]), updated
//! synchronously: all particles move, then the batch is evaluated (in
//! parallel through [`Problem::bulk_cost`]), then the bests are updated. One
//! random stream, `Rng::stream(seed, 0)`, drawn in particle order on the
//! executor's thread, so the result does not depend on the number of threads.
//! The last iteration evaluates only as many particles as the evaluation
//! budget has left.

use qtra_core::rng::Rng;
use qtra_core::Error;

use crate::problem::Problem;
use crate::solver::{Solver, State};
use crate::swarm::{Boundary, Motion, Swarm};

/// Let-fly iterations with no particle inside the box before the swarm is
/// put back at its personal bests.
pub const IDLE_LIMIT: usize = 50;

/// Settings of [`Pso`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PsoSettings {
    /// Swarm size (default 40).
    pub particles: usize,
    /// Inertia w (default 0.729).
    pub w: f64,
    /// Cognitive coefficient c1 (default 1.494).
    pub c1: f64,
    /// Social coefficient c2 (default 1.494).
    pub c2: f64,
    /// v_max as a fraction of the box width (default 1: V_max = X_max,
    /// Eberhart & Shi 2000).
    pub vmax_fraction: f64,
    /// Boundary handling (default [`Boundary::Fly`], Bratton & Kennedy 2007).
    pub boundary: Boundary,
}

impl Default for PsoSettings {
    fn default() -> Self {
        PsoSettings { particles: 40, w: 0.729, c1: 1.494, c2: 1.494, vmax_fraction: 1.0, boundary: Boundary::Fly }
    }
}

impl PsoSettings {
    /// particles ≥ 1, w finite, c1, c2 ≥ 0, vmax_fraction > 0.
    pub fn validate(&self) -> Result<(), Error> {
        if self.particles == 0 {
            return Err(Error::OutOfRange { arg: "particles", rule: ">= 1", value: 0 });
        }
        qtra_core::error::finite("w", self.w)?;
        qtra_core::error::non_negative("c1", self.c1)?;
        qtra_core::error::non_negative("c2", self.c2)?;
        qtra_core::error::positive("vmax_fraction", self.vmax_fraction)
    }
}

/// Global-best PSO.
#[derive(Debug, Clone)]
pub struct Pso {
    settings: PsoSettings,
    swarm: Option<Swarm>,
    rng: Rng,
    batch: Vec<Vec<f64>>,
    /// Consecutive let-fly iterations with every particle outside the box.
    idle: usize,
}

impl Pso {
    /// A PSO with `settings` (checked in [`Solver::init`]).
    pub fn new(settings: PsoSettings) -> Self {
        Pso { settings, swarm: None, rng: Rng::new(0), batch: Vec::new(), idle: 0 }
    }
}

impl Default for Pso {
    fn default() -> Self {
        Pso::new(PsoSettings::default())
    }
}

impl Solver for Pso {
    fn name(&self) -> &'static str {
        "pso"
    }

    fn init<P: Problem + ?Sized>(&mut self, problem: &P, state: &mut State) -> Result<(), Error> {
        self.settings.validate()?;
        self.rng = Rng::stream(state.seed(), 0);
        let mut swarm = Swarm::random(self.settings.particles, problem.bounds(), &mut self.rng);
        let n = swarm.evaluate(problem, state.remaining_evaluations());
        state.offer(swarm.best_x(), swarm.best_f());
        state.end_iteration(n, state.best_f);
        self.swarm = Some(swarm);
        Ok(())
    }

    fn next_iter<P: Problem + ?Sized>(&mut self, problem: &P, state: &mut State) {
        let s = &self.settings;
        let m = Motion { w: s.w, c1: s.c1, c2: s.c2, vmax_fraction: s.vmax_fraction, boundary: s.boundary };
        let swarm = self.swarm.as_mut().expect("init ran");
        let g = swarm.best_x().to_vec();
        for i in 0..swarm.len() {
            swarm.move_particle(i, &m, problem.bounds(), &mut self.rng, |d, _| g[d]);
        }
        let n = match s.boundary {
            Boundary::Absorb => swarm.evaluate(problem, state.remaining_evaluations()),
            Boundary::Fly => swarm.evaluate_feasible(problem, state.remaining_evaluations(), &mut self.batch),
        };
        // Constriction brings flown-out particles back, but a run must end
        // even where it does not (an attractor on a zero-width side, say):
        // after IDLE_LIMIT iterations with the whole swarm outside, every
        // particle restarts at rest from its personal best (inside the box).
        self.idle = if n == 0 { self.idle + 1 } else { 0 };
        if self.idle >= IDLE_LIMIT {
            self.idle = 0;
            for i in 0..swarm.len() {
                let p = swarm.p[i].clone();
                swarm.x[i].copy_from_slice(&p);
                swarm.v[i].iter_mut().for_each(|v| *v = 0.0);
            }
        }
        state.offer(swarm.best_x(), swarm.best_f());
        state.end_iteration(n, state.best_f);
    }
}

//! Particles shared by the PSO baseline and the M-CBDCS communities.
//!
//! The velocity and position rule (Kennedy & Eberhart with inertia, Shi &
//! Eberhart 1998), per dimension d:
//!
//! ```text
//! v_d ← w·v_d + c1·r1·(p_d − x_d) + c2·r2·(g_d − x_d),   r1, r2 ~ U[0, 1)
//! v_d ← clamp(v_d, −v_max,d, v_max,d),   v_max,d = vmax_fraction·(hi_d − lo_d)
//! x_d ← x_d + v_d;  outside [lo_d, hi_d]: x_d clamped to the bound, v_d ← 0   (Boundary::Absorb)
//! x_d ← x_d + v_d;  left outside, not evaluated until it flies back     (Boundary::Fly)
//! ```
//!
//! `Fly` is Bratton & Kennedy's "let particles fly" (IEEE SIS 2007,
//! "Defining a standard for particle swarm optimization", §III.E): an
//! infeasible particle costs no evaluation and cannot update its personal
//! best, so the swarm's attractors stay feasible and pull it back.
//!
//! p is the particle's personal best, g its social attractor (the swarm best
//! for PSO, the community best or an MC exemplar for M-CBDCS). Initial
//! positions are uniform in the box, initial velocities `(u − x)/2` with u
//! another uniform point (SPSO 2011), so no particle starts outside the
//! velocity range of the box.

use qtra_core::rng::Rng;

use crate::problem::{better, rank_key, Bounds, Problem};

/// What happens to a particle that leaves the box.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Boundary {
    /// Clamped onto the bound with its velocity component zeroed.
    Absorb,
    /// Left to fly; not evaluated while outside (Bratton & Kennedy 2007).
    Fly,
}

/// The parameters of the particle update.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    /// Inertia w.
    pub w: f64,
    /// Cognitive coefficient c1.
    pub c1: f64,
    /// Social coefficient c2.
    pub c2: f64,
    /// v_max as a fraction of the box width.
    pub vmax_fraction: f64,
    /// Boundary handling.
    pub boundary: Boundary,
}

/// A set of particles with personal bests and their best.
#[derive(Debug, Clone)]
pub(crate) struct Swarm {
    pub x: Vec<Vec<f64>>,
    pub v: Vec<Vec<f64>>,
    pub p: Vec<Vec<f64>>,
    pub pf: Vec<f64>,
    cost: Vec<f64>,
    /// Index of the best personal best, `None` while none is finite.
    pub best: Option<usize>,
}

impl Swarm {
    /// `n` particles placed uniformly in `bounds`, not evaluated yet.
    pub fn random(n: usize, bounds: &Bounds, rng: &mut Rng) -> Swarm {
        let dim = bounds.dim();
        let mut x = vec![vec![0.0; dim]; n];
        let mut v = vec![vec![0.0; dim]; n];
        let mut u = vec![0.0; dim];
        for (xi, vi) in x.iter_mut().zip(v.iter_mut()) {
            bounds.sample(rng, xi);
            bounds.sample(rng, &mut u);
            for d in 0..dim {
                vi[d] = 0.5 * (u[d] - xi[d]);
            }
        }
        Swarm { p: x.clone(), x, v, pf: vec![f64::INFINITY; n], cost: vec![f64::NAN; n], best: None }
    }

    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Cost of the swarm's best (+∞ if none).
    pub fn best_f(&self) -> f64 {
        self.best.map_or(f64::INFINITY, |i| self.pf[i])
    }

    /// Position of the swarm's best (the first particle's if none yet).
    pub fn best_x(&self) -> &[f64] {
        &self.p[self.best.unwrap_or(0)]
    }

    /// Evaluates the first `count` particles at their current positions and
    /// updates personal bests and the swarm best. Returns `count`.
    pub fn evaluate<P: Problem + ?Sized>(&mut self, problem: &P, count: usize) -> usize {
        let count = count.min(self.len());
        problem.bulk_cost(&self.x[..count], &mut self.cost[..count]);
        for i in 0..count {
            let f = self.cost[i];
            if better(f, self.pf[i]) {
                self.pf[i] = f;
                self.p[i].copy_from_slice(&self.x[i]);
            }
            if better(self.pf[i], self.best_f()) {
                self.best = Some(i);
            }
        }
        count
    }

    /// Evaluates, with one `bulk_cost`, the particles inside `bounds` (the
    /// first `max` of them in index order) and updates the bests; the others
    /// keep their personal bests. Returns the number evaluated.
    pub fn evaluate_feasible<P: Problem + ?Sized>(
        &mut self,
        problem: &P,
        max: usize,
        batch: &mut Vec<Vec<f64>>,
    ) -> usize {
        let bounds = problem.bounds();
        let idx: Vec<usize> = (0..self.len()).filter(|&i| bounds.contains(&self.x[i])).take(max).collect();
        batch.resize_with(idx.len(), Vec::new);
        for (b, &i) in batch.iter_mut().zip(&idx) {
            b.clear();
            b.extend_from_slice(&self.x[i]);
        }
        problem.bulk_cost(&batch[..], &mut self.cost[..idx.len()]);
        for (j, &i) in idx.iter().enumerate() {
            let f = self.cost[j];
            if better(f, self.pf[i]) {
                self.pf[i] = f;
                self.p[i].copy_from_slice(&self.x[i]);
            }
        }
        for i in 0..self.len() {
            if better(self.pf[i], self.best_f()) {
                self.best = Some(i);
            }
        }
        idx.len()
    }

    /// Makes `(x, f)` the personal best of the particle with the worst one
    /// (a point found elsewhere, by the local search of M-CBDCS).
    pub fn inject(&mut self, x: &[f64], f: f64) {
        let worst = (0..self.len()).max_by(|&a, &b| rank_key(self.pf[a]).total_cmp(&rank_key(self.pf[b]))).unwrap_or(0);
        self.p[worst].copy_from_slice(x);
        self.pf[worst] = f;
        self.best = None;
        for i in 0..self.len() {
            if better(self.pf[i], self.best_f()) {
                self.best = Some(i);
            }
        }
    }

    /// Moves particle `i` once. `social(d, rng)` gives the social attractor's
    /// coordinate d (it may draw from `rng`, e.g. to pick an exemplar).
    pub fn move_particle(
        &mut self,
        i: usize,
        m: &Motion,
        bounds: &Bounds,
        rng: &mut Rng,
        mut social: impl FnMut(usize, &mut Rng) -> f64,
    ) {
        let (lo, hi) = (bounds.lo(), bounds.hi());
        for d in 0..bounds.dim() {
            let g = social(d, rng);
            let r1 = rng.uniform();
            let r2 = rng.uniform();
            let x = self.x[i][d];
            let vmax = m.vmax_fraction * (hi[d] - lo[d]);
            let v = (m.w * self.v[i][d] + m.c1 * r1 * (self.p[i][d] - x) + m.c2 * r2 * (g - x)).clamp(-vmax, vmax);
            let nx = x + v;
            if m.boundary == Boundary::Fly {
                self.x[i][d] = nx;
                self.v[i][d] = v;
            } else if nx < lo[d] {
                self.x[i][d] = lo[d];
                self.v[i][d] = 0.0;
            } else if nx > hi[d] {
                self.x[i][d] = hi[d];
                self.v[i][d] = 0.0;
            } else {
                self.x[i][d] = nx;
                self.v[i][d] = v;
            }
        }
    }
}

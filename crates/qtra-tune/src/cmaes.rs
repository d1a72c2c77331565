//! CMA-ES with IPOP and BIPOP restarts: the baseline a control engineer
//! would reach for when tuning gains (issue 16).
//!
//! The algorithm is Hansen's "The CMA Evolution Strategy: A Tutorial"
//! (arXiv:1604.00772, 2016), Table 1 and Fig. 6 — (μ/μ_w, λ)-CMA-ES with
//! positive recombination weights, cumulative step-size adaptation and the
//! rank-one plus rank-μ covariance update — with its default constants:
//!
//! ```text
//! λ = 4 + ⌊3 ln n⌋,  μ = ⌊λ/2⌋,  w_i ∝ ln((λ+1)/2) − ln i  (i ≤ μ, Σw = 1),  μ_eff = 1/Σw²
//! c_σ = (μ_eff + 2)/(n + μ_eff + 5),  d_σ = 1 + 2 max(0, √((μ_eff−1)/(n+1)) − 1) + c_σ
//! c_c = (4 + μ_eff/n)/(n + 4 + 2μ_eff/n),  c_1 = 2/((n+1.3)² + μ_eff)
//! c_μ = min(1 − c_1, 2(μ_eff − 2 + 1/μ_eff)/((n+2)² + μ_eff))
//! h_σ = [‖p_σ‖/√(1 − (1−c_σ)^{2(g+1)}) < (1.4 + 2/(n+1)) E‖N(0,I)‖]
//! ```
//!
//! **Active update** (`active`; Jastrebski & Arnold, CEC 2006, in the
//! tutorial's Table 1 form, as pycma's default `CMA_active`): the λ − μ worst
//! samples get negative weights w_i ∝ ln((λ+1)/2) − ln i in the rank-μ
//! update, so C shrinks along directions that did badly. Their sum is
//! −min(1 + c_1/c_μ, 1 + 2μ⁻_eff/(μ_eff + 2), (1 − c_1 − c_μ)/(n c_μ)) —
//! zero decay of C, bounded by the negative samples' μ_eff and by positive
//! definiteness — and each is scaled by n/‖C^{−1/2} y_i‖² (the tutorial's
//! w°), which bounds what one long bad step can take away. Mean and σ
//! still see only the μ best. pycma also learns C faster: its c_μ has
//! `rankmu_offset` = ¼ added to the numerator's μ_eff − 2 + 1/μ_eff. The
//! `acmaes` methods take both ([`CmaesSettings::pycma_like`]), and
//! `acmaes-transform` pycma's bound handling too (below). All three are off
//! by default: `docs/optimizers.md`'s tables and the shipped gains were
//! measured without them.
//!
//! B and D (C = B D² Bᵀ) are refreshed from C every
//! max(1, ⌊1/(10 n (c_1 + c_μ))⌋) generations (the tutorial's lazy update).
//!
//! **Coordinates and bounds.** The search runs in the unit cube
//! u = (x − lo)/(hi − lo), so that one σ fits every parameter whatever its
//! unit; each run starts from a mean drawn uniformly in the box with
//! σ₀ = 0.3 (the tutorial's advice for an optimum expected in [a, b]ⁿ:
//! x₀ uniform in [a, b]ⁿ, σ₀ = 0.3(b − a), Appendix A). A sample outside the
//! box is *repaired* by projection onto it — the repaired point is what is
//! evaluated and what may become the best — and *ranked* with the penalty
//! `spread · ‖u − repair(u)‖² / σ²`, where `spread` is the range of the
//! generation's finite costs: a sample one σ outside ranks about as badly as
//! the worst of its generation, whatever the scale of the cost (repair and
//! penalise, the tutorial's §B.3 remedy; the unrepaired sample drives the
//! update, so the distribution learns to stay inside). A non-finite cost
//! ranks last.
//!
//! [`BoundHandling::Transform`] is pycma's default instead (`BoundTransform`,
//! its `BoxConstraintsLinQuadTransformation`): every sample is mapped into
//! the box by a function that is the identity on [a, 1 − a], quadratic on
//! the margins, and mirrored and periodic beyond, with pycma's margin
//! a = max(1, |bound|)/20 = 1/20 for the unit cube's bounds 0 and 1; the
//! mapped point is evaluated and ranked by its cost alone. A bound is then
//! the image of an interior point (u = −a maps to 0), where the cost is
//! smooth in u, so a run converges onto an optimum that lies on a bound as
//! onto any other (the penalty pushes the samples inside, away from it:
//! dipid's tuning optimum has five of its nine gains on an upper bound).
//!
//! **Termination of one run** (the criteria of Hansen 2009 and of pycma,
//! whichever fires first): TolFun — the range of the best costs of the last
//! 10 + ⌈30n/λ⌉ generations and of the current generation's costs below
//! 10⁻¹²; TolX — σ·max(|p_c|, √diag C) < 10⁻¹²·σ₀; NoEffectAxis — adding
//! 0.1σ along a principal axis leaves the mean unchanged; NoEffectCoord —
//! adding 0.2σ√C_ii leaves coordinate i unchanged; ConditionCov —
//! cond(C) > 10¹⁴; TolUpSigma — σ·max D > 10²⁰·σ₀; Stagnation — after
//! 120 + 30n/λ generations the median of the last 20 generations' best and
//! median costs no better than the median of the 20 generations 30 % of the
//! run ago; MaxIter — 100 + 50(n+3)²/√λ generations.
//!
//! **Restarts.**
//! - `Ipop` (Auger & Hansen, CEC 2005, "A restart CMA evolution strategy
//!   with increasing population size"): every restart doubles λ and starts
//!   from a new uniform mean with σ₀.
//! - `Bipop` (Hansen, GECCO 2009 BBOB workshop, "Benchmarking a
//!   BI-population CMA-ES on the BBOB-2009 function testbed"): the first run
//!   (default λ) opens the *large* regime; then each restart goes to the
//!   regime that has spent fewer evaluations so far. A large run uses
//!   λ = 2^i λ_def (i-th large restart) and σ₀; a small run uses
//!   λ_s = ⌊λ_def · max(1, λ_l/(2λ_def))^{U²}⌋ (λ_l the last large λ) and
//!   σ₀·10^{−2U}, U ~ U[0, 1], and may spend at most half the evaluations of
//!   the last large run.
//! - `None`: one run; when it terminates, the solver keeps restarting with the
//!   same λ (so the budget is always spent, as every solver here does).
//!
//! **Budget, parallelism, determinism.** One iteration is one generation;
//! its λ candidates are evaluated with one [`Problem::bulk_cost`] call, the
//! last generation only as many as the budget has left (that generation does
//! no update). Every random draw comes from `Rng::stream(seed, 0)` on the
//! executor's thread, so the result is the same bit for bit on any number of
//! threads.

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use qtra_core::rng::Rng;
use qtra_core::Error;

use crate::problem::{rank_key, Problem};
use crate::solver::{Solver, State};

/// The restart strategy of [`Cmaes`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Restarts {
    /// Restart with the same population.
    None,
    /// Double the population at every restart (Auger & Hansen 2005).
    Ipop,
    /// Interleave large-population and small-population runs (Hansen 2009).
    Bipop,
}

/// Settings of [`Cmaes`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CmaesSettings {
    /// λ of the first run; `None`: 4 + ⌊3 ln n⌋.
    pub population: Option<usize>,
    /// σ₀ as a fraction of the box width (default 0.3).
    pub sigma0: f64,
    /// Restart strategy (default IPOP).
    pub restarts: Restarts,
    /// TolFun (default 1e-12).
    pub tol_fun: f64,
    /// TolX relative to σ₀ (default 1e-12).
    pub tol_x: f64,
    /// The active covariance update, negative weights for the λ − μ worst
    /// samples (default `false`).
    pub active: bool,
    /// o in c_μ's numerator o + μ_eff − 2 + 1/μ_eff, ≥ 0 (default 0, the
    /// 2016 tutorial's; pycma's `rankmu_offset` is 0.25).
    pub rankmu_offset: f64,
    /// How samples outside the box are treated (default
    /// [`BoundHandling::Penalty`]).
    pub bounds: BoundHandling,
}

/// How [`Cmaes`] keeps its samples inside the box (module docs:
/// *Coordinates and bounds*).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BoundHandling {
    /// Projection onto the box, ranked with a penalty for the distance
    /// (the tutorial's §B.3).
    Penalty,
    /// pycma's linear-quadratic transformation of the unit cube, margin 1/20.
    Transform,
}

impl Default for CmaesSettings {
    fn default() -> Self {
        CmaesSettings {
            population: None,
            sigma0: 0.3,
            restarts: Restarts::Ipop,
            tol_fun: 1e-12,
            tol_x: 1e-12,
            active: false,
            rankmu_offset: 0.0,
            bounds: BoundHandling::Penalty,
        }
    }
}

impl CmaesSettings {
    /// population ≥ 2 when set, sigma0 > 0 and finite, tolerances and
    /// rankmu_offset ≥ 0.
    pub fn validate(&self) -> Result<(), Error> {
        if let Some(p) = self.population {
            if p < 2 {
                return Err(Error::OutOfRange { arg: "population", rule: ">= 2", value: p as i64 });
            }
        }
        qtra_core::error::positive("sigma0", self.sigma0)?;
        qtra_core::error::non_negative("tol_fun", self.tol_fun)?;
        qtra_core::error::non_negative("tol_x", self.tol_x)?;
        qtra_core::error::non_negative("rankmu_offset", self.rankmu_offset)
    }

    /// The `acmaes` methods' settings: pycma's covariance learning, the
    /// active update and its c_μ (`restarts` as given; the bounds as by
    /// default).
    pub fn pycma_like(restarts: Restarts) -> Self {
        CmaesSettings { restarts, active: true, rankmu_offset: 0.25, ..CmaesSettings::default() }
    }

    /// The default λ in `dim` dimensions: 4 + ⌊3 ln n⌋.
    pub fn default_population(dim: usize) -> usize {
        4 + (3.0 * (dim as f64).ln()).floor() as usize
    }
}

/// Why a run ended (kept for tests and diagnostics).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunEnd {
    /// Still running (or cut by the budget).
    Running,
    /// TolFun / EqualFunValues.
    TolFun,
    /// TolX.
    TolX,
    /// NoEffectAxis.
    NoEffectAxis,
    /// NoEffectCoord.
    NoEffectCoord,
    /// ConditionCov.
    ConditionCov,
    /// TolUpSigma.
    TolUpSigma,
    /// Stagnation.
    Stagnation,
    /// MaxIter.
    MaxIter,
    /// The BIPOP small-regime evaluation cap.
    Budget,
}

/// One finished or running CMA-ES run, as recorded by [`Cmaes::runs`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunRecord {
    /// Population λ.
    pub population: usize,
    /// Initial step size (unit-cube coordinates).
    pub sigma0: f64,
    /// BIPOP regime: `true` for large (IPOP and single runs: always `true`).
    pub large: bool,
    /// Evaluations spent by the run.
    pub evaluations: usize,
    /// Generations done.
    pub generations: usize,
    /// Why it ended.
    pub end: RunEnd,
}

/// pycma's margin for the unit cube's bounds: max(1, |bound|)/20.
const LINQUAD_MARGIN: f64 = 0.05;

/// pycma's `BoxConstraintsLinQuadTransformation` of the unit cube, one
/// coordinate: shifted by its period 2(1 + 2a) and mirrored at −a and 1 + a
/// into [−a, 1 + a], then (u + a)²/4a on [−a, a], u on [a, 1 − a] and
/// 1 − (u − 1 − a)²/4a on [1 − a, 1 + a]: continuous with its first
/// derivative, and inside [0, 1].
pub(crate) fn linquad(u: f64) -> f64 {
    let a = LINQUAD_MARGIN;
    let mut u = u;
    // pycma shifts only points far outside; the mirrors below handle the rest.
    if !(-2.0 * a - 0.5..=1.5 + 2.0 * a).contains(&u) {
        let period = 2.0 * (1.0 + 2.0 * a);
        let start = -2.0 * a - 0.5;
        u -= period * ((u - start) / period).floor();
    }
    if u > 1.0 + a {
        u -= 2.0 * (u - 1.0 - a);
    }
    if u < -a {
        u += 2.0 * (-a - u);
    }
    // pycma's operations in pycma's order, for its bits.
    if u < a {
        (u + a).powi(2) / 4.0 / a
    } else if u < 1.0 - a {
        u
    } else {
        1.0 - (u - (1.0 + a)).powi(2) / 4.0 / a
    }
}

/// The state of one CMA-ES run, in unit-cube coordinates.
#[derive(Debug, Clone)]
pub(crate) struct Run {
    n: usize,
    lambda: usize,
    mu: usize,
    weights: Vec<f64>,
    /// The active update's weights of ranks μ+1 … λ (all ≤ 0; empty: the
    /// positive-weight update).
    negative: Vec<f64>,
    mueff: f64,
    cs: f64,
    ds: f64,
    cc: f64,
    c1: f64,
    cmu: f64,
    chin: f64,
    eigen_every: usize,
    bounds: BoundHandling,
    sigma0: f64,
    max_evals: usize,
    mean: DVector<f64>,
    sigma: f64,
    c: DMatrix<f64>,
    b: DMatrix<f64>,
    d: DVector<f64>,
    ps: DVector<f64>,
    pc: DVector<f64>,
    g: usize,
    last_eigen: usize,
    pub(crate) evals: usize,
    /// The run's best evaluated point (problem coordinates) and cost.
    pub(crate) best: Option<(Vec<f64>, f64)>,
    best_hist: Vec<f64>,
    median_hist: Vec<f64>,
    // Per-generation work space.
    z: Vec<DVector<f64>>,
    y: Vec<DVector<f64>>,
    u: Vec<DVector<f64>>,
    xs: Vec<Vec<f64>>,
    f: Vec<f64>,
    pen: Vec<f64>,
    order: Vec<usize>,
}

impl Run {
    pub(crate) fn new(
        n: usize,
        lambda: usize,
        mean: DVector<f64>,
        sigma0: f64,
        max_evals: usize,
        s: &CmaesSettings,
    ) -> Run {
        let mu = lambda / 2;
        let raw = |i: usize| ((lambda as f64 + 1.0) / 2.0).ln() - (i as f64).ln();
        let total: f64 = (1..=mu).map(raw).sum();
        let weights: Vec<f64> = (1..=mu).map(|i| raw(i) / total).collect();
        let mueff = 1.0 / weights.iter().map(|w| w * w).sum::<f64>();
        let nf = n as f64;
        let cs = (mueff + 2.0) / (nf + mueff + 5.0);
        let ds = 1.0 + 2.0 * (((mueff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + cs;
        let cc = (4.0 + mueff / nf) / (nf + 4.0 + 2.0 * mueff / nf);
        let c1 = 2.0 / ((nf + 1.3).powi(2) + mueff);
        let cmu = (1.0 - c1).min(2.0 * (s.rankmu_offset + mueff - 2.0 + 1.0 / mueff) / ((nf + 2.0).powi(2) + mueff));
        let chin = nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf));
        let eigen_every = ((1.0 / (10.0 * nf * (c1 + cmu))).floor() as usize).max(1);
        let mut negative: Vec<f64> = if s.active { (mu + 1..=lambda).map(raw).collect() } else { Vec::new() };
        let total: f64 = negative.iter().map(|w| w.abs()).sum();
        if total > 0.0 {
            let mueff_neg = total * total / negative.iter().map(|w| w * w).sum::<f64>();
            let sum = (1.0 + c1 / cmu).min(1.0 + 2.0 * mueff_neg / (mueff + 2.0)).min((1.0 - c1 - cmu) / (nf * cmu));
            for w in &mut negative {
                *w *= sum / total;
            }
        }
        Run {
            n,
            lambda,
            mu,
            weights,
            negative,
            mueff,
            cs,
            ds,
            cc,
            c1,
            cmu,
            chin,
            eigen_every,
            bounds: s.bounds,
            sigma0,
            max_evals,
            mean,
            sigma: sigma0,
            c: DMatrix::identity(n, n),
            b: DMatrix::identity(n, n),
            d: DVector::from_element(n, 1.0),
            ps: DVector::zeros(n),
            pc: DVector::zeros(n),
            g: 0,
            last_eigen: 0,
            evals: 0,
            best: None,
            best_hist: Vec::new(),
            median_hist: Vec::new(),
            z: vec![DVector::zeros(n); lambda],
            y: vec![DVector::zeros(n); lambda],
            u: vec![DVector::zeros(n); lambda],
            xs: vec![vec![0.0; n]; lambda],
            f: vec![0.0; lambda],
            pen: vec![0.0; lambda],
            order: (0..lambda).collect(),
        }
    }

    /// Samples, evaluates (one `bulk_cost`), offers, and — when the whole
    /// generation was evaluated — updates. Returns the evaluations spent.
    pub(crate) fn generation<P: Problem + ?Sized>(&mut self, problem: &P, rng: &mut Rng, state: &mut State) -> usize {
        let (lo, hi) = (problem.bounds().lo(), problem.bounds().hi());
        let n = self.n;
        for k in 0..self.lambda {
            for i in 0..n {
                self.z[k][i] = rng.normal();
            }
            // y = B D z
            let dz = self.z[k].component_mul(&self.d);
            self.y[k].gemv(1.0, &self.b, &dz, 0.0);
            let mut d2 = 0.0;
            for i in 0..n {
                let u = self.mean[i] + self.sigma * self.y[k][i];
                self.u[k][i] = u;
                // The penalty's squared distance outside; a transformed sample is ranked by its cost alone.
                let (r, outside) = match self.bounds {
                    BoundHandling::Penalty => {
                        let r = u.clamp(0.0, 1.0);
                        (r, (u - r) * (u - r))
                    }
                    BoundHandling::Transform => (linquad(u), 0.0),
                };
                d2 += outside;
                // The repaired point, in problem coordinates (and inside the box for sure).
                self.xs[k][i] = (lo[i] + r * (hi[i] - lo[i])).clamp(lo[i], hi[i]);
            }
            self.pen[k] = d2;
        }
        let count = self.lambda.min(state.remaining_evaluations());
        problem.bulk_cost(&self.xs[..count], &mut self.f[..count]);
        for k in 0..count {
            state.offer(&self.xs[k], self.f[k]);
            if crate::problem::better(self.f[k], self.best.as_ref().map_or(f64::INFINITY, |b| b.1)) {
                self.best = Some((self.xs[k].clone(), self.f[k]));
            }
        }
        self.evals += count;
        if count < self.lambda {
            return count;
        }
        // Ranking with the repair penalty.
        let finite: Vec<f64> = self.f.iter().copied().filter(|v| v.is_finite()).collect();
        let spread = if finite.is_empty() {
            0.0
        } else {
            finite.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                - finite.iter().copied().fold(f64::INFINITY, f64::min)
        };
        let s2 = self.sigma * self.sigma;
        let key: Vec<f64> = (0..self.lambda)
            .map(|k| {
                let f = rank_key(self.f[k]);
                if spread > 0.0 {
                    f + spread * self.pen[k] / s2
                } else {
                    // Equal costs: only the distance outside tells them apart.
                    f + self.pen[k]
                }
            })
            .collect();
        for (k, o) in self.order.iter_mut().enumerate() {
            *o = k;
        }
        self.order.sort_by(|&a, &b| key[a].total_cmp(&key[b]).then(a.cmp(&b)));

        // Recombination.
        let old = self.mean.clone();
        let mut yw = DVector::zeros(n);
        for (j, &k) in self.order.iter().take(self.mu).enumerate() {
            yw.axpy(self.weights[j], &self.y[k], 1.0);
        }
        self.mean = &old + self.sigma * &yw;

        // Step-size path: C^{-1/2} y_w = B D^{-1} Bᵀ y_w.
        let bty = self.b.tr_mul(&yw);
        let dinv = bty.component_div(&self.d);
        let cinv_y = &self.b * dinv;
        self.ps = (1.0 - self.cs) * &self.ps + (self.cs * (2.0 - self.cs) * self.mueff).sqrt() * cinv_y;
        let psn = self.ps.norm();
        let gens = (self.g + 1) as f64;
        let hsig = psn / (1.0 - (1.0 - self.cs).powf(2.0 * gens)).sqrt() / self.chin < 1.4 + 2.0 / (n as f64 + 1.0);
        let h = if hsig { 1.0 } else { 0.0 };
        self.pc = (1.0 - self.cc) * &self.pc + h * (self.cc * (2.0 - self.cc) * self.mueff).sqrt() * &yw;

        // Covariance: rank-one and rank-μ (Σw = 1 + the negative weights' sum).
        let dh = (1.0 - h) * self.cc * (2.0 - self.cc);
        let sum_w = 1.0 + self.negative.iter().sum::<f64>();
        self.c *= 1.0 - self.c1 - self.cmu * sum_w + self.c1 * dh;
        self.c.ger(self.c1, &self.pc, &self.pc, 1.0);
        for (j, &k) in self.order.iter().take(self.mu).enumerate() {
            let yk = self.y[k].clone();
            self.c.ger(self.cmu * self.weights[j], &yk, &yk, 1.0);
        }
        for (j, &k) in self.order.iter().skip(self.mu).enumerate().take(self.negative.len()) {
            // w° = w·n/‖C^{−1/2} y‖², and ‖C^{−1/2} y‖ = ‖D⁻¹ Bᵀ y‖ (B is orthogonal).
            let m2: f64 = self.b.tr_mul(&self.y[k]).iter().zip(self.d.iter()).map(|(a, d)| (a / d).powi(2)).sum();
            if m2 > 0.0 && m2.is_finite() {
                let yk = self.y[k].clone();
                self.c.ger(self.cmu * self.negative[j] * n as f64 / m2, &yk, &yk, 1.0);
            }
        }
        // Step size (the exponent capped at 1, as pycma does, against a blow-up
        // on the first generations of a run started far from anything).
        self.sigma *= ((self.cs / self.ds) * (psn / self.chin - 1.0)).min(1.0).exp();

        self.g += 1;
        if self.g - self.last_eigen >= self.eigen_every {
            self.refresh_eigen();
        }
        // Histories for TolFun and Stagnation.
        let mut sorted: Vec<f64> = self.f.iter().map(|v| rank_key(*v)).collect();
        sorted.sort_by(f64::total_cmp);
        self.best_hist.push(sorted[0]);
        self.median_hist.push(sorted[sorted.len() / 2]);
        count
    }

    /// λ.
    pub(crate) fn lambda(&self) -> usize {
        self.lambda
    }

    fn refresh_eigen(&mut self) {
        self.last_eigen = self.g;
        // Enforce symmetry (the updates keep it up to rounding).
        let c = (&self.c + self.c.transpose()) * 0.5;
        self.c = c;
        let e = SymmetricEigen::new(self.c.clone());
        let mut ok = true;
        for v in e.eigenvalues.iter() {
            if !(v.is_finite() && *v > 0.0) {
                ok = false;
            }
        }
        if ok {
            self.b = e.eigenvectors;
            self.d = e.eigenvalues.map(f64::sqrt);
        } else {
            // A degenerate C ends the run through ConditionCov.
            self.d = DVector::from_element(self.n, 0.0);
        }
    }

    /// The first termination criterion that holds, if any.
    pub(crate) fn end(&self, s: &CmaesSettings) -> Option<RunEnd> {
        let n = self.n;
        if self.max_evals > 0 && self.evals >= self.max_evals {
            return Some(RunEnd::Budget);
        }
        let dmax = self.d.max();
        let dmin = self.d.min();
        // A NaN or non-positive axis, or an axis ratio past 1e7, ends the run.
        if dmin.is_nan() || dmin <= 0.0 || (dmax / dmin).powi(2) > 1e14 {
            return Some(RunEnd::ConditionCov);
        }
        let hist = 10 + (30.0 * n as f64 / self.lambda as f64).ceil() as usize;
        if self.best_hist.len() >= hist {
            let recent = &self.best_hist[self.best_hist.len() - hist..];
            let mut hi = recent.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let mut lo = recent.iter().copied().fold(f64::INFINITY, f64::min);
            for v in &self.f {
                let v = rank_key(*v);
                hi = hi.max(v);
                lo = lo.min(v);
            }
            if hi.is_finite() && hi - lo < s.tol_fun {
                return Some(RunEnd::TolFun);
            }
        }
        let tolx = s.tol_x * self.sigma0;
        if (0..n).all(|i| self.sigma * self.pc[i].abs().max(self.c[(i, i)].sqrt()) < tolx) {
            return Some(RunEnd::TolX);
        }
        if self.sigma * dmax > 1e20 * self.sigma0 {
            return Some(RunEnd::TolUpSigma);
        }
        let axis = self.g % n;
        if (0..n).all(|i| self.mean[i] == self.mean[i] + 0.1 * self.sigma * self.d[axis] * self.b[(i, axis)]) {
            return Some(RunEnd::NoEffectAxis);
        }
        if (0..n).any(|i| self.mean[i] == self.mean[i] + 0.2 * self.sigma * self.c[(i, i)].sqrt()) {
            return Some(RunEnd::NoEffectCoord);
        }
        let g = self.best_hist.len();
        let stag = 120 + (30.0 * n as f64 / self.lambda as f64) as usize;
        if g > stag && g >= 40 {
            let back = (g as f64 * 0.3) as usize;
            if back >= 20 && g - back >= 20 {
                let med = |v: &[f64]| {
                    let mut w = v.to_vec();
                    w.sort_by(f64::total_cmp);
                    w[w.len() / 2]
                };
                let (old_b, new_b) = (med(&self.best_hist[g - back - 20..g - back]), med(&self.best_hist[g - 20..]));
                let (old_m, new_m) =
                    (med(&self.median_hist[g - back - 20..g - back]), med(&self.median_hist[g - 20..]));
                if new_b >= old_b && new_m >= old_m {
                    return Some(RunEnd::Stagnation);
                }
            }
        }
        let maxiter = 100.0 + 50.0 * ((n + 3) as f64).powi(2) / (self.lambda as f64).sqrt();
        if self.g as f64 >= maxiter {
            return Some(RunEnd::MaxIter);
        }
        None
    }
}

/// CMA-ES with restarts.
#[derive(Debug, Clone)]
pub struct Cmaes {
    settings: CmaesSettings,
    rng: Rng,
    run: Option<Run>,
    runs: Vec<RunRecord>,
    lambda_def: usize,
    large_restarts: u32,
    last_large_lambda: usize,
    last_large_evals: usize,
    large_evals: usize,
    small_evals: usize,
    current_large: bool,
}

impl Cmaes {
    /// A CMA-ES with `settings` (checked in [`Solver::init`]).
    pub fn new(settings: CmaesSettings) -> Self {
        Cmaes {
            settings,
            rng: Rng::new(0),
            run: None,
            runs: Vec::new(),
            lambda_def: 0,
            large_restarts: 0,
            last_large_lambda: 0,
            last_large_evals: 0,
            large_evals: 0,
            small_evals: 0,
            current_large: true,
        }
    }

    /// Every run so far, the current one last.
    pub fn runs(&self) -> &[RunRecord] {
        &self.runs
    }

    fn start_run<P: Problem + ?Sized>(&mut self, problem: &P) {
        let n = problem.bounds().dim();
        let s = self.settings;
        let first = self.runs.is_empty();
        let (lambda, sigma0, large, cap) = match s.restarts {
            _ if first => (self.lambda_def, s.sigma0, true, 0),
            Restarts::None => (self.lambda_def, s.sigma0, true, 0),
            Restarts::Ipop => {
                self.large_restarts += 1;
                (self.lambda_def << self.large_restarts.min(40), s.sigma0, true, 0)
            }
            Restarts::Bipop => {
                if self.small_evals < self.large_evals {
                    let u = self.rng.uniform();
                    let ratio = (self.last_large_lambda as f64 / (2.0 * self.lambda_def as f64)).max(1.0);
                    let lambda = ((self.lambda_def as f64) * ratio.powf(u * u)).floor() as usize;
                    let sigma = s.sigma0 * 10f64.powf(-2.0 * self.rng.uniform());
                    (lambda.max(2), sigma, false, (self.last_large_evals / 2).max(1))
                } else {
                    self.large_restarts += 1;
                    (self.lambda_def << self.large_restarts.min(40), s.sigma0, true, 0)
                }
            }
        };
        let mean = DVector::from_iterator(n, (0..n).map(|_| self.rng.uniform()));
        self.run = Some(Run::new(n, lambda, mean, sigma0, cap, &s));
        self.current_large = large;
        self.runs.push(RunRecord {
            population: lambda,
            sigma0,
            large,
            evaluations: 0,
            generations: 0,
            end: RunEnd::Running,
        });
    }

    fn finish_run(&mut self, end: RunEnd) {
        let run = self.run.take().expect("a run");
        if let Some(r) = self.runs.last_mut() {
            r.end = end;
        }
        if self.current_large {
            self.large_evals += run.evals;
            self.last_large_evals = run.evals;
            self.last_large_lambda = run.lambda;
        } else {
            self.small_evals += run.evals;
        }
    }
}

impl Default for Cmaes {
    fn default() -> Self {
        Cmaes::new(CmaesSettings::default())
    }
}

impl Solver for Cmaes {
    fn name(&self) -> &'static str {
        crate::Method::Cmaes(self.settings).name()
    }

    fn init<P: Problem + ?Sized>(&mut self, problem: &P, state: &mut State) -> Result<(), Error> {
        self.settings.validate()?;
        let n = problem.bounds().dim();
        self.rng = Rng::stream(state.seed(), 0);
        self.runs.clear();
        self.large_restarts = 0;
        self.large_evals = 0;
        self.small_evals = 0;
        self.lambda_def = self.settings.population.unwrap_or_else(|| CmaesSettings::default_population(n));
        self.last_large_lambda = self.lambda_def;
        self.start_run(problem);
        // Iteration 0 is the first generation.
        self.next_iter(problem, state);
        Ok(())
    }

    fn next_iter<P: Problem + ?Sized>(&mut self, problem: &P, state: &mut State) {
        if self.run.is_none() {
            self.start_run(problem);
        }
        let run = self.run.as_mut().expect("a run");
        let spent = run.generation(problem, &mut self.rng, state);
        let (evals, gens) = (run.evals, run.g);
        let end = if spent == run.lambda { run.end(&self.settings) } else { None };
        if let Some(r) = self.runs.last_mut() {
            r.evaluations = evals;
            r.generations = gens;
        }
        state.end_iteration(spent, state.best_f);
        if let Some(e) = end {
            self.finish_run(e);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_constants_are_the_tutorials() {
        // n = 10: λ = 10, μ = 5 (Hansen's Table 1).
        assert_eq!(CmaesSettings::default_population(10), 10);
        assert_eq!(CmaesSettings::default_population(2), 6);
        let r = Run::new(10, 10, DVector::zeros(10), 0.3, 0, &CmaesSettings::default());
        assert_eq!(r.mu, 5);
        assert!((r.weights.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        assert!(r.weights.windows(2).all(|w| w[0] > w[1]));
        // μ_eff for λ = 10 is 3.1672 (pycma prints mu_eff 3.2 for 10-D).
        assert!((r.mueff - 3.167_299).abs() < 1e-5, "{}", r.mueff);
        assert!(r.cmu + r.c1 < 1.0);
        assert!(r.negative.is_empty());
    }

    #[test]
    fn linquad_is_pycmas_transformation() {
        // pycma 4.6.0: cma.transformations.BoxConstraintsLinQuadTransformation([[0, 1]]) at these points.
        let pycma = [
            (-7.3, 0.5999999999999991),
            (-1.2, 0.9875),
            (-0.6, 0.4999999999999999),
            (-0.05, 0.0),
            (-0.03, 0.002000000000000001),
            (0.0, 0.012500000000000002),
            (0.02, 0.0245),
            (0.05, 0.05),
            (0.3, 0.3),
            (0.97, 0.968),
            (1.0, 0.9874999999999999),
            (1.04, 0.9994999999999999),
            (1.08, 0.9954999999999999),
            (1.6, 0.5),
            (2.35, 0.1499999999999999),
            (9.81, 0.9919999999999999),
        ];
        for (u, x) in pycma {
            assert_eq!(linquad(u), x, "linquad({u}) against pycma's");
        }
    }

    #[test]
    fn linquad_maps_into_the_box_continuously_and_reaches_the_bounds() {
        let a = LINQUAD_MARGIN;
        let mut last = linquad(-3.0);
        for k in 1..=600_000 {
            let u = -3.0 + k as f64 * 1e-5;
            let x = linquad(u);
            assert!((0.0..=1.0).contains(&x), "linquad({u}) = {x}");
            // Slope at most 1: no jump anywhere, at the junctions, mirrors and period shifts included.
            assert!((x - last).abs() <= 1e-5 * (1.0 + 1e-9), "a jump at {u}: {last} -> {x}");
            last = x;
        }
        for u in [0.05, 0.3, 0.5, 0.95] {
            assert_eq!(linquad(u), u, "the identity inside [a, 1 - a]");
        }
        assert_eq!(linquad(-a), 0.0);
        assert_eq!(linquad(1.0 + a), 1.0);
        // C¹ at the junction a: the quadratic's slope (u + a)/2a is 1 there.
        let h = 1e-7;
        let slope = (linquad(a) - linquad(a - h)) / h;
        assert!((slope - 1.0).abs() < 1e-5, "slope {slope} below a");
        assert!(linquad(f64::NAN).is_nan());
    }

    #[test]
    fn active_weights_are_the_tutorials() {
        let active = CmaesSettings { active: true, ..CmaesSettings::default() };
        // Default λ = 10 in 10-D: the five worst ranks weigh in, decreasing,
        // and their sum is −(1 + c_1/c_μ), so C does not decay (pycma: "the
        // latter two conditions do not change the weights with default
        // population size").
        let r = Run::new(10, 10, DVector::zeros(10), 0.3, 0, &active);
        assert_eq!(r.negative.len(), 5);
        assert!(r.negative.iter().all(|&w| w < 0.0));
        assert!(r.negative.windows(2).all(|w| w[0] > w[1]));
        let sum: f64 = r.negative.iter().sum();
        assert!((r.c1 + r.cmu * (1.0 + sum)).abs() < 1e-15, "c1 + cmu·Σw = {}", r.c1 + r.cmu * (1.0 + sum));
        // A large population in 2-D: c_μ → 1 − c_1, and the positive
        // definiteness bound (1 − c_1 − c_μ)/(n c_μ) is the one that binds.
        let r = Run::new(2, 200, DVector::zeros(2), 0.3, 0, &active);
        let posdef = (1.0 - r.c1 - r.cmu) / (2.0 * r.cmu);
        assert!(posdef < 1.0 + r.c1 / r.cmu);
        assert!((r.negative.iter().sum::<f64>() + posdef).abs() < 1e-15);
        // λ = 3: μ = 1, rank 2's raw weight ln 2 − ln 2 is 0 and rank 3 alone is negative.
        let r = Run::new(2, 3, DVector::zeros(2), 0.3, 0, &active);
        assert_eq!(r.negative[0], 0.0);
        assert!(r.negative[1] < 0.0);
    }
}

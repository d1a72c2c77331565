//! # qtra-alloc
//!
//! Constrained control allocation of the quad tilt-rotor on clarabel: the
//! second-order-cone program behind `qtra.allocate(method="socp")`, with the
//! no-heap fast allocator of [`qtra_core::allocation`] as its fallback.
//!
//! Variables v = [X_0..X_3, Y_0..Y_3] (vertical and horizontal thrust of each
//! rotor, N); B the effectiveness of `qtra_core::allocation` (eq (3)
//! generalised to one tilt per rotor, with the rotors' reaction torque), B₄
//! its rows [Fz, Mx, My, Mz]:
//!
//! ```text
//! minimise   (B₄v − w)ᵀ Q (B₄v − w) + ε ‖v − v_p‖²
//! subject to Σ Y_i = 0                          (no net horizontal force)
//!            ‖(X_i, Y_i)‖ ≤ T_max               (second-order cone)
//!            X_i ≥ T_min,  |Y_i| ≤ tan(γ_max)·X_i
//!            X_f = Y_f = 0                      (a failed rotor f)
//! ```
//!
//! Q = diag(q_Fz, q_Mx, q_My, q_Mz) puts roll and pitch first and yaw last
//! (the fast allocator's priorities); the small effort term ε, about the same
//! preferred point v_p as the fast allocator, makes the optimum unique.
//!
//! The problem is set up once per rotor configuration. A failed rotor's
//! X_f = Y_f = 0 is substituted (clarabel sees 6 variables, not 8 with two
//! equality rows), and Σ Y_i = 0 is its one zero-cone row. Between solves
//! only q changes (q = −2(B₄ᵀQw + εv_p)), written in place with clarabel's
//! `update_q` (which needs presolve off): nothing is rebuilt or allocated
//! for the problem data per solve. Equilibration and iterative refinement
//! are off (measured: ≈ 2.2× faster, the same answers; see the settings in
//! [`SocpAllocator::with_fast`]). Verbose is off, iterations and time
//! are limited, and the solver's status goes through an allow-list
//! (`Solved`, `AlmostSolved`); anything else, or a solution outside the limits
//! by more than 1e-7 N, falls back to the fast allocator and says so
//! ([`AllocStatus::Fallback`]). A non-finite wrench is refused with a typed
//! error before it reaches clarabel.
//!
//! The plain functions [`allocate`] and [`effectiveness`] are what the Python
//! binding exposes as `qtra.allocate` and `qtra.effectiveness`.

#![warn(missing_docs)]

use std::cell::RefCell;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use clarabel::timers::Timers;
use nalgebra::{DMatrix, DVector, SMatrix, Vector4};
use qtra_core::allocation::{
    check_wrench, AllocStatus, Allocation, Effectiveness, FastAllocator, Limits, Vars, Wrench, PITCH_SIGN, ROLL_SIGN,
    ROTORS, ROWS, SPIN, VARS,
};
use qtra_core::error::{positive, positive_all};
use qtra_core::params::Params;
pub use qtra_core::Error;

/// Solver statuses whose solution is used.
pub const ALLOWED_STATUSES: [SolverStatus; 2] = [SolverStatus::Solved, SolverStatus::AlmostSolved];

/// Largest limit violation (N) accepted from the solver before falling back.
pub const ACCEPT_VIOLATION: f64 = 1e-7;

/// Settings of the SOCP allocator, with documented defaults and a
/// [`SocpSettings::validate`] step (the Clarabel.rs habit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SocpSettings {
    /// Q = diag of the wrench error weights [Fz, Mx, My, Mz], 1/N² and
    /// 1/(N·m)². Default [1, 100, 100, 10]: roll and pitch first, yaw last.
    pub weights: [f64; 4],
    /// ε, the weight of ‖v − v_p‖², 1/N². Default 1e-4: the optimum misses a
    /// deliverable wrench by ≈ ε·|v − v_p|/q (~1e-4 N near hover), and the
    /// curvature it adds keeps the optimum well conditioned, so that the
    /// interior-point answer is accurate to ~1e-8 N.
    pub effort: f64,
    /// Iteration limit. Default 50 (near hover a solve takes a median of 6
    /// iterations and at most 8, with rotor 0 failed 8 and at most 21, over
    /// `benches/alloc.rs`' 20 000 wrenches).
    pub max_iter: u32,
    /// Time limit, s. Default 1 ms, one control period at 1 kHz.
    pub time_limit: f64,
    /// clarabel's gap and feasibility tolerances. Default 1e-10, which leaves
    /// the active limits within ~1e-3 N, where the polish step (below) picks
    /// them up and takes the answer the rest of the way.
    pub tolerance: f64,
}

impl Default for SocpSettings {
    fn default() -> Self {
        SocpSettings { time_limit: 1e-3, ..SocpSettings::OFFLINE }
    }
}

impl SocpSettings {
    /// The defaults with a 100 ms time limit: what [`allocate`] (and
    /// Python's `qtra.allocate`) use, outside any control loop, so that a busy
    /// machine does not turn an answer into a fallback.
    pub const OFFLINE: SocpSettings = SocpSettings {
        weights: [1.0, 100.0, 100.0, 10.0],
        effort: 1e-4,
        max_iter: 50,
        time_limit: 0.1,
        tolerance: 1e-10,
    };

    /// Weights and ε > 0, iteration limit ≥ 1, time limit and tolerance > 0.
    pub fn validate(&self) -> Result<(), Error> {
        positive_all("weights", &self.weights)?;
        positive("effort", self.effort)?;
        if self.max_iter == 0 {
            return Err(Error::OutOfRange { arg: "max_iter", rule: ">= 1", value: 0 });
        }
        positive("time_limit", self.time_limit)?;
        positive("tolerance", self.tolerance)
    }
}

/// How the last SOCP solve went, for logging and the benchmarks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveInfo {
    /// clarabel's status.
    pub status: SolverStatus,
    /// Interior-point iterations.
    pub iterations: u32,
    /// clarabel's own solve time, s.
    pub solve_time: f64,
}

/// The SOCP allocator: one clarabel solver per rotor configuration, its q
/// rewritten in place for each wrench.
pub struct SocpAllocator {
    fast: FastAllocator,
    settings: SocpSettings,
    /// 2·B₄ᵀQ (8×4): q = −(this)·w − 2ε v_p.
    bq2: SMatrix<f64, VARS, 4>,
    /// The wrench-independent part of q, −2ε v_p.
    q0: Vars,
    /// P/2 = B₄ᵀQB₄ + εI: the objective's quadratic form.
    hessian: SMatrix<f64, VARS, VARS>,
    /// The components of v that are clarabel's variables: X then Y of the
    /// working rotors (a failed rotor's are zero and left out).
    columns: Vec<usize>,
    q: Vec<f64>,
    solver: DefaultSolver<f64>,
    info: SolveInfo,
}

impl std::fmt::Debug for SocpAllocator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SocpAllocator").field("failed", &self.fast.failed()).field("settings", &self.settings).finish()
    }
}

impl SocpAllocator {
    /// The allocator of aircraft `params` with rotor `failed` (if any) removed.
    pub fn new(params: &Params, failed: Option<usize>, settings: SocpSettings) -> Result<Self, Error> {
        let fast = FastAllocator::new(Effectiveness::from_params(params)?, Limits::from_params(params)?, failed)?;
        SocpAllocator::with_fast(fast, settings)
    }

    /// The SOCP over the effectiveness, limits and failed rotor of `fast`,
    /// which is also its fallback.
    pub fn with_fast(fast: FastAllocator, settings: SocpSettings) -> Result<Self, Error> {
        settings.validate()?;
        let b4 = fast.matrix().fixed_rows::<4>(0).into_owned();
        let qm = SMatrix::<f64, 4, 4>::from_diagonal(&Vector4::from(settings.weights));
        let hessian = b4.transpose() * qm * b4 + SMatrix::<f64, VARS, VARS>::identity() * settings.effort;
        let bq2 = b4.transpose() * qm * 2.0;
        let q0 = fast.preferred() * (-2.0 * settings.effort);
        let columns = solver_columns(&fast);
        let (p, a, b, cones) = problem(&fast, &hessian, &columns);
        let q: Vec<f64> = columns.iter().map(|&j| q0[j]).collect();
        // Presolve off (and no zero dropping) so that q can be rewritten in
        // place; chordal decomposition exists only with the "sdp" feature, off.
        //
        // Equilibration and iterative refinement off: measured on 2000
        // wrenches near hover (`benches/alloc.rs`' set), the problem is
        // small and well scaled, Ruiz scaling only made the central path
        // longer (median 9 → 6 interior-point iterations without it), and
        // refinement (up to 10 extra solves with the 33×33 KKT factor per
        // step, to 1e-13) was a third of the time and changed no answer: the
        // convergence tests below still use clarabel's exact residuals, and
        // the polish step solves the active set's KKT system exactly. The
        // answers match the independent barrier solution to < 1e-7
        // (`crates/qtra-alloc/tests/alloc_socp.rs`, which asks for 1e-6).
        let s = DefaultSettings::<f64> {
            verbose: false,
            presolve_enable: false,
            input_sparse_dropzeros: false,
            equilibrate_enable: false,
            iterative_refinement_enable: false,
            max_iter: settings.max_iter,
            time_limit: settings.time_limit,
            tol_gap_abs: settings.tolerance,
            tol_gap_rel: settings.tolerance,
            tol_feas: settings.tolerance,
            ..DefaultSettings::default()
        };
        let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, s)
            .map_err(|_| Error::invalid("socp problem", "accepted by clarabel", f64::NAN))?;
        // clarabel 0.11 checks its time limit against the sum of every
        // top-level timer — "setup" and whatever accumulates over earlier
        // solves (measured: ~130 ns a solve, so after ~7600 solves every
        // solve stopped at iteration 0 with MaxTime) — not against the solve
        // alone: fresh timers before every solve (see `allocate`).
        solver.timers = Some(Timers::default());
        if !solver.is_data_update_allowed() {
            return Err(Error::invalid("socp problem", "updatable in place (presolve off)", f64::NAN));
        }
        Ok(SocpAllocator {
            fast,
            settings,
            bq2,
            q0,
            hessian,
            columns,
            q,
            solver,
            info: SolveInfo { status: SolverStatus::Unsolved, iterations: 0, solve_time: 0.0 },
        })
    }

    /// The fallback (and its effectiveness, limits, failed rotor).
    pub fn fast(&self) -> &FastAllocator {
        &self.fast
    }

    /// The settings.
    pub fn settings(&self) -> &SocpSettings {
        &self.settings
    }

    /// How the last solve went.
    pub fn info(&self) -> &SolveInfo {
        &self.info
    }

    /// The SOCP's objective (B₄v − w)ᵀQ(B₄v − w) + ε‖v − v_p‖² at `v`.
    pub fn objective(&self, v: &Vars, wrench: &Wrench) -> f64 {
        let e = self.fast.effectiveness().wrench(v) - wrench;
        let q = Vector4::from(self.settings.weights);
        let dv = v - self.fast.preferred();
        e.component_mul(&e).dot(&q) + self.settings.effort * dv.norm_squared()
    }

    /// Allocates `wrench` = [Fz, Mx, My, Mz]: the SOCP optimum, or the fast
    /// allocator's answer with status `Fallback`. Refuses a non-finite wrench.
    pub fn allocate(&mut self, wrench: &Wrench) -> Result<Allocation, Error> {
        check_wrench(wrench)?;
        let q = self.q0 - self.bq2 * wrench;
        for (qk, &j) in self.q.iter_mut().zip(&self.columns) {
            *qk = q[j];
        }
        if self.solver.update_q(&self.q).is_err() {
            return self.fallback(wrench);
        }
        self.solver.timers = Some(Timers::default());
        self.solver.solve();
        let sol = &self.solver.solution;
        self.info = SolveInfo { status: sol.status, iterations: sol.iterations, solve_time: sol.solve_time };
        if !ALLOWED_STATUSES.contains(&sol.status)
            || sol.x.len() != self.columns.len()
            || !sol.x.iter().all(|x| x.is_finite())
        {
            return self.fallback(wrench);
        }
        let mut v = Vars::zeros();
        for (&x, &j) in sol.x.iter().zip(&self.columns) {
            v[j] = x;
        }
        if self.fast.violation(&v) > ACCEPT_VIOLATION {
            return self.fallback(wrench);
        }
        // What is returned without a polish: the answer snapped onto the
        // limits. The polish must beat that, not the unsnapped answer, which
        // may sit up to 1e-7 N outside a limit and gain from it.
        let mut snapped = v;
        self.snap(&mut snapped);
        let reference = self.objective(&snapped, wrench);
        if let Some(p) = self.polish(&v, wrench, reference) {
            v = p;
        } else {
            v = snapped;
        }
        // Never worse than the real-time allocator on this problem's own
        // objective: a reduced-accuracy answer (AlmostSolved) can be.
        let fast = self.fast.allocate(wrench)?;
        if self.objective(&fast.v, wrench) < self.objective(&v, wrench) {
            return Ok(Allocation { status: AllocStatus::Fallback, ..fast });
        }
        let achieved = self.fast.effectiveness().wrench(&v);
        let undelivered = wrench - achieved;
        // A deliverable wrench is missed only by the effort term's bias
        // (~ε/q of the move, far below 1e-4 of the wrench).
        let tol = 1e-4 * (1.0 + wrench.amax());
        let status = if undelivered.amax() <= tol { AllocStatus::Solved } else { AllocStatus::Saturated };
        Ok(Allocation { v, achieved, undelivered, status })
    }

    fn fallback(&self, wrench: &Wrench) -> Result<Allocation, Error> {
        let mut a = self.fast.allocate(wrench)?;
        a.status = AllocStatus::Fallback;
        Ok(a)
    }

    /// Active-set polish (OSQP's idea, extended to the cones): an
    /// interior-point answer stops ~1e-6 short of its active limits, and in
    /// the directions only ε curves that is ~1e-3 N off the optimum. Taking
    /// the limits within `NEAR` of active as equalities (each active cone
    /// linearised at the current point, n·(X, Y) = T_max, with its curvature
    /// times its multiplier in the Lagrangian's Hessian: six SQP steps), the
    /// KKT system of the equality-constrained QP is solved exactly. Limits
    /// whose multiplier has the wrong sign are dropped and it is solved
    /// again; a limit the answer breaks is added. The answer is kept only if
    /// it is feasible to 1e-8 N and, snapped onto the limits, no worse (to
    /// 1e-12 of the objective, its rounding) than `reference`, the solver's
    /// answer snapped the same way. Comparing with the unsnapped answer, as
    /// this did first, refused polishes that were right: that answer may sit
    /// up to 1e-7 N outside a limit and gain from it (measured on 20 000
    /// wrenches, half of them saturated, all five rotor configurations: 270
    /// refused polishes with the settings of [`SocpAllocator::with_fast`],
    /// 38 with clarabel's defaults; now 4, and there the polished point is
    /// worse than the solver's by 1e-11 of the objective at most).
    fn polish(&self, v0: &Vars, wrench: &Wrench, reference: f64) -> Option<Vars> {
        const NEAR: f64 = 1e-2;
        let lim = *self.fast.limits();
        let t = lim.tan_tilt();
        let failed = self.fast.failed();
        // Candidate active inequalities: (rotor, kind) with kind 0 X ≥ T_min,
        // 1 tX − Y ≥ 0, 2 tX + Y ≥ 0, 3 ‖(X, Y)‖ ≤ T_max.
        let mut active: Vec<(usize, u8)> = vec![];
        for i in (0..ROTORS).filter(|&i| Some(i) != failed) {
            let (x, y) = (v0[i], v0[ROTORS + i]);
            for (kind, slack) in [(0, x - lim.t_min), (1, t * x - y), (2, t * x + y), (3, lim.t_max - x.hypot(y))] {
                if slack < NEAR {
                    active.push((i, kind));
                }
            }
        }
        let b4 = self.fast.matrix().fixed_rows::<4>(0).into_owned();
        let qw = Vector4::from(self.settings.weights);
        let eps = self.settings.effort;
        let vp = *self.fast.preferred();
        let grad = |v: &Vars| -> Vars {
            let r = b4 * v - wrench;
            b4.transpose() * r.component_mul(&qw) * 2.0 + (v - vp) * (2.0 * eps)
        };
        for _round in 0..8 {
            let mut v = *v0;
            let mut lambda = DVector::<f64>::zeros(0);
            // With an active cone, pass 0 only estimates the multipliers (its
            // step ignores the cones' curvature and may go far) and passes
            // 1..7 are SQP steps; without one the problem is a QP and its
            // one KKT solve is exact.
            let has_cone = active.iter().any(|&(_, kind)| kind == 3);
            for pass in 0..if has_cone { 7 } else { 1 } {
                // Rows a·v = c: Fx, the failed rotor, the active limits.
                let mut rows: Vec<(Vars, f64)> = vec![];
                let mut fx = Vars::zeros();
                for i in (0..ROTORS).filter(|&i| Some(i) != failed) {
                    fx[ROTORS + i] = 1.0;
                }
                rows.push((fx, 0.0));
                if let Some(f) = failed {
                    rows.push((Vars::from_fn(|k, _| if k == f { 1.0 } else { 0.0 }), 0.0));
                    rows.push((Vars::from_fn(|k, _| if k == ROTORS + f { 1.0 } else { 0.0 }), 0.0));
                }
                for &(i, kind) in &active {
                    let mut a = Vars::zeros();
                    let c = match kind {
                        0 => {
                            a[i] = 1.0;
                            lim.t_min
                        }
                        1 | 2 => {
                            a[i] = t;
                            a[ROTORS + i] = if kind == 1 { -1.0 } else { 1.0 };
                            0.0
                        }
                        _ => {
                            let n = v[i].hypot(v[ROTORS + i]);
                            a[i] = -v[i] / n;
                            a[ROTORS + i] = -v[ROTORS + i] / n;
                            -lim.t_max
                        }
                    };
                    rows.push((a, c));
                }
                let m = rows.len();
                let dim = VARS + m;
                let mut kkt = DMatrix::<f64>::zeros(dim, dim);
                let mut rhs = DVector::<f64>::zeros(dim);
                let g = grad(&v);
                for r in 0..VARS {
                    for c in 0..VARS {
                        kkt[(r, c)] = 2.0 * self.hessian[(r, c)];
                    }
                    rhs[r] = -g[r];
                }
                // The Lagrangian's Hessian: the cones' curvature,
                // ∇²(T − ‖(X, Y)‖) = −(I − nnᵀ)/‖(X, Y)‖, times their multipliers.
                let first = rows.len() - active.len();
                if lambda.len() == rows.len() {
                    for (k, &(i, kind)) in active.iter().enumerate() {
                        if kind == 3 {
                            let (x, y) = (v[i], v[ROTORS + i]);
                            let r = x.hypot(y);
                            let (nx, ny) = (x / r, y / r);
                            let l = -lambda[first + k] / r;
                            let (xi, yi) = (i, ROTORS + i);
                            kkt[(xi, xi)] += l * (1.0 - nx * nx);
                            kkt[(yi, yi)] += l * (1.0 - ny * ny);
                            kkt[(xi, yi)] -= l * nx * ny;
                            kkt[(yi, xi)] -= l * nx * ny;
                        }
                    }
                }
                for (k, (a, c)) in rows.iter().enumerate() {
                    for j in 0..VARS {
                        kkt[(VARS + k, j)] = a[j];
                        kkt[(j, VARS + k)] = a[j];
                    }
                    rhs[VARS + k] = c - a.dot(&v);
                }
                let sol = kkt.lu().solve(&rhs)?;
                if !sol.iter().all(|x| x.is_finite()) {
                    return None;
                }
                if pass > 0 || !has_cone {
                    v += Vars::from_fn(|k, _| sol[k]);
                }
                lambda = sol.rows(VARS, m).into_owned();
            }
            // ∇f + Aᵀλ = 0: an active g ≥ 0 needs λ ≤ 0.
            let first = 1 + if failed.is_some() { 2 } else { 0 };
            let scale = 1e-9 * (1.0 + lambda.amax());
            let wrong: Vec<usize> = (0..active.len()).filter(|&k| lambda[first + k] > scale).collect();
            if wrong.is_empty() {
                // A limit left out may now be broken: add the worst and go on.
                let mut worst: Option<((usize, u8), f64)> = None;
                for i in (0..ROTORS).filter(|&i| Some(i) != failed) {
                    let (x, y) = (v[i], v[ROTORS + i]);
                    for (kind, slack) in
                        [(0, x - lim.t_min), (1, t * x - y), (2, t * x + y), (3, lim.t_max - x.hypot(y))]
                    {
                        if slack < -1e-9 && !active.contains(&(i, kind)) && worst.is_none_or(|(_, s)| slack < s) {
                            worst = Some(((i, kind), slack));
                        }
                    }
                }
                match worst {
                    Some((c, _)) => {
                        active.push(c);
                        continue;
                    }
                    None => {
                        // Both sides snapped onto the limits, the comparison
                        // to the objective's rounding (1e-12 of it).
                        let feasible = self.fast.violation(&v) <= 1e-8;
                        self.snap(&mut v);
                        let better = self.objective(&v, wrench) <= reference + 1e-12 * (1.0 + reference.abs());
                        return (feasible && better).then_some(v);
                    }
                }
            }
            // Drop the worst offender and solve again.
            let worst =
                *wrong.iter().max_by(|&&a, &&b| lambda[first + a].total_cmp(&lambda[first + b])).expect("non-empty");
            active.remove(worst);
        }
        None
    }

    /// Moves the solver's interior-point answer, inside the limits to its
    /// tolerance, onto them exactly (changes of ≤ 1e-7 N), so the actuator
    /// commands never exceed a limit.
    fn snap(&self, v: &mut Vars) {
        let lim = self.fast.limits();
        for i in 0..ROTORS {
            if Some(i) == self.fast.failed() {
                v[i] = 0.0;
                v[ROTORS + i] = 0.0;
                continue;
            }
            let (mut x, mut y) = (v[i], v[ROTORS + i]);
            let n = x.hypot(y);
            if n > lim.t_max {
                x *= lim.t_max / n;
                y *= lim.t_max / n;
            }
            x = x.max(lim.t_min);
            let ymax = lim.tan_tilt() * x;
            y = y.clamp(-ymax, ymax);
            v[i] = x;
            v[ROTORS + i] = y;
        }
    }

    /// P/2, the quadratic form of the objective (for reference solvers).
    pub fn hessian(&self) -> &SMatrix<f64, VARS, VARS> {
        &self.hessian
    }
}

/// The components of v that clarabel solves for: X then Y of every working
/// rotor. A failed rotor's X_f = Y_f = 0 is substituted rather than posed
/// as two equality rows: the same problem with a KKT system of 25 rows
/// instead of 35.
fn solver_columns(fast: &FastAllocator) -> Vec<usize> {
    let working: Vec<usize> = (0..ROTORS).filter(|&i| Some(i) != fast.failed()).collect();
    working.iter().copied().chain(working.iter().map(|&i| ROTORS + i)).collect()
}

/// P (upper triangle), A, b and the cones of the SOCP (module docs), in
/// clarabel's form  Ax + s = b, s ∈ K, over the variables x = v[columns].
fn problem(
    fast: &FastAllocator,
    hessian: &SMatrix<f64, VARS, VARS>,
    columns: &[usize],
) -> (CscMatrix<f64>, CscMatrix<f64>, Vec<f64>, Vec<SupportedConeT<f64>>) {
    let n = columns.len();
    let (mut pi, mut pj, mut pv) = (vec![], vec![], vec![]);
    for b in 0..n {
        for a in 0..=b {
            pi.push(a);
            pj.push(b);
            pv.push(2.0 * hessian[(columns[a], columns[b])]);
        }
    }
    let p = CscMatrix::new_from_triplets(n, n, pi, pj, pv);

    let lim = fast.limits();
    let t = lim.tan_tilt();
    let (mut ai, mut aj, mut av, mut b) = (vec![], vec![], vec![], vec![]);
    let mut row = 0;
    let mut put = |r: usize, c: usize, x: f64| {
        ai.push(r);
        aj.push(c);
        av.push(x);
    };
    // Working rotor k (in `columns` order) has X at column k, Y at nw + k.
    let nw = n / 2;
    // Zero cone: Fx = −ΣY = 0 (sign irrelevant).
    for k in 0..nw {
        put(row, nw + k, 1.0);
    }
    b.push(0.0);
    row += 1;
    let zeros = row;
    // Nonnegative cone: s = b − Ax ≥ 0.
    for k in 0..nw {
        let (x, y) = (k, nw + k);
        put(row, x, -1.0); // X_i − T_min ≥ 0
        put(row + 1, x, -t); // tX_i − Y_i ≥ 0
        put(row + 1, y, 1.0);
        put(row + 2, x, -t); // tX_i + Y_i ≥ 0
        put(row + 2, y, -1.0);
        b.extend([-lim.t_min, 0.0, 0.0]);
        row += 3;
    }
    let nonneg = row - zeros;
    // Second-order cones: s = (T_max, X_i, Y_i).
    for k in 0..nw {
        put(row + 1, k, -1.0);
        put(row + 2, nw + k, -1.0);
        b.extend([lim.t_max, 0.0, 0.0]);
        row += 3;
    }
    let a = CscMatrix::new_from_triplets(row, n, ai, aj, av);
    let mut cones = vec![SupportedConeT::ZeroConeT(zeros), SupportedConeT::NonnegativeConeT(nonneg)];
    cones.extend((0..nw).map(|_| SupportedConeT::SecondOrderConeT(3)));
    (p, a, b, cones)
}

/// Which allocator `allocate` uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Method {
    /// The SOCP on clarabel (constrained optimum).
    Socp,
    /// The no-heap pseudo-inverse with priority desaturation (the real-time path).
    Fast,
}

impl Method {
    /// The name used by the Python API (`method=`).
    pub const fn name(self) -> &'static str {
        match self {
            Method::Socp => "socp",
            Method::Fast => "fast",
        }
    }

    /// The method of a name: `"socp"` or `"fast"`.
    pub fn from_name(name: &str) -> Result<Self, Error> {
        match name {
            "socp" => Ok(Method::Socp),
            "fast" => Ok(Method::Fast),
            _ => Err(Error::UnknownName { arg: "allocation method", expected: "socp, fast" }),
        }
    }
}

/// What `qtra.allocate` returns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AllocationResult {
    /// Thrust T_i of each rotor, N.
    pub thrusts: [f64; ROTORS],
    /// Tilt γ_i of each rotor, rad.
    pub tilts: [f64; ROTORS],
    /// The wrench [Fz, Mx, My, Mz] actually produced.
    pub achieved: [f64; 4],
    /// Wanted minus achieved.
    pub undelivered: [f64; 4],
    /// "solved", "saturated" or "fallback".
    pub status: AllocStatus,
    /// The allocation variables [X_0..X_3, Y_0..Y_3], N.
    pub components: [f64; 8],
}

impl From<Allocation> for AllocationResult {
    fn from(a: Allocation) -> Self {
        AllocationResult {
            thrusts: a.thrusts(),
            tilts: a.tilts(),
            achieved: a.achieved.into(),
            undelivered: a.undelivered.into(),
            status: a.status,
            components: a.v.into(),
        }
    }
}

/// A failed-rotor index as Python passes it (any integer) checked into 0–3.
pub fn failed_rotor_index(failed: Option<i64>) -> Result<Option<usize>, Error> {
    match failed {
        None => Ok(None),
        Some(i) if (0..ROTORS as i64).contains(&i) => Ok(Some(i as usize)),
        Some(i) => Err(Error::OutOfRange { arg: "failed_rotor", rule: "a rotor index 0-3", value: i }),
    }
}

thread_local! {
    /// One SOCP allocator per failed-rotor configuration of the default
    /// aircraft, built on first use: repeated calls reuse the solver.
    static DEFAULT_SOCP: RefCell<[Option<SocpAllocator>; ROTORS + 1]> = const { RefCell::new([None, None, None, None, None]) };
}

/// `qtra.allocate(wrench, method=..., failed_rotor=...)` for the default
/// aircraft (`Params::default()`). Typed errors: a non-finite wrench, a
/// failed rotor outside 0–3.
pub fn allocate(wrench: [f64; 4], method: Method, failed_rotor: Option<i64>) -> Result<AllocationResult, Error> {
    let failed = failed_rotor_index(failed_rotor)?;
    let w = Wrench::from(wrench);
    check_wrench(&w)?;
    match method {
        Method::Fast => {
            let fast = FastAllocator::new(
                Effectiveness::from_params(&Params::default())?,
                Limits::from_params(&Params::default())?,
                failed,
            )?;
            Ok(fast.allocate(&w)?.into())
        }
        Method::Socp => DEFAULT_SOCP.with(|cell| {
            let mut cache = cell.borrow_mut();
            let slot = &mut cache[failed.map_or(ROTORS, |i| i)];
            if slot.is_none() {
                *slot = Some(SocpAllocator::new(&Params::default(), failed, SocpSettings::OFFLINE)?);
            }
            Ok(slot.as_mut().expect("just built").allocate(&w)?.into())
        }),
    }
}

/// [`allocate`] for any aircraft (limits from its rotor speed range and tilt
/// range; inconsistent ranges are typed errors).
pub fn allocate_with(
    params: &Params,
    wrench: [f64; 4],
    method: Method,
    failed_rotor: Option<i64>,
) -> Result<AllocationResult, Error> {
    let failed = failed_rotor_index(failed_rotor)?;
    let w = Wrench::from(wrench);
    check_wrench(&w)?;
    let fast = FastAllocator::new(Effectiveness::from_params(params)?, Limits::from_params(params)?, failed)?;
    match method {
        Method::Fast => Ok(fast.allocate(&w)?.into()),
        Method::Socp => Ok(SocpAllocator::with_fast(fast, SocpSettings::OFFLINE)?.allocate(&w)?.into()),
    }
}

/// What `qtra.effectiveness()` returns: the matrix, the rotor geometry and
/// the limits allocation uses.
#[derive(Debug, Clone, PartialEq)]
pub struct EffectivenessInfo {
    /// B, rows [Fz, Mx, My, Mz, Fx], columns [X_0..X_3, Y_0..Y_3].
    pub matrix: [[f64; VARS]; ROWS],
    /// Row names.
    pub rows: [&'static str; ROWS],
    /// Column names.
    pub columns: [&'static str; VARS],
    /// Rotor positions in the body frame (X forward, Y left, Z up), m.
    pub positions: [[f64; 3]; ROTORS],
    /// Spin direction of each rotor, +1 counter-clockwise about its axis.
    pub spin: [f64; ROTORS],
    /// Roll lever signs σx (eq (3) row 1).
    pub roll_sign: [f64; ROTORS],
    /// Pitch lever signs σy (eq (3) row 2).
    pub pitch_sign: [f64; ROTORS],
    /// What tilt does.
    pub tilt_axis: &'static str,
    /// Arms L_x, L_y, L_z, m.
    pub arm: [f64; 3],
    /// κ = k_Q/k_T, m.
    pub torque_ratio: f64,
    /// T_min = k_T ω_min², N.
    pub thrust_min: f64,
    /// T_max = k_T ω_max², N.
    pub thrust_max: f64,
    /// γ_max, rad.
    pub tilt_max: f64,
    /// Servo rate limit, rad/s.
    pub tilt_rate_max: f64,
    /// Rotor speed range, rad/s.
    pub rotor_speed_range: [f64; 2],
    /// k_T, N/(rad/s)².
    pub k_thrust: f64,
    /// k_Q, N·m/(rad/s)².
    pub k_torque: f64,
    /// Motor and servo time constants, s.
    pub time_constants: [f64; 2],
    /// The preferred point v_p of both allocators, N.
    pub preferred: [f64; VARS],
}

/// `qtra.effectiveness()` of the default aircraft.
pub fn effectiveness() -> EffectivenessInfo {
    effectiveness_with(&Params::default()).expect("the default parameters are valid")
}

/// The effectiveness, geometry and limits of aircraft `params`.
pub fn effectiveness_with(params: &Params) -> Result<EffectivenessInfo, Error> {
    let eff = Effectiveness::from_params(params)?;
    let lim = Limits::from_params(params)?;
    let fast = FastAllocator::new(eff, lim, None)?;
    let m = eff.matrix();
    Ok(EffectivenessInfo {
        matrix: std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)])),
        rows: ["Fz", "Mx", "My", "Mz", "Fx"],
        columns: ["X0", "X1", "X2", "X3", "Y0", "Y1", "Y2", "Y3"],
        positions: std::array::from_fn(|i| eff.position(i).into()),
        spin: SPIN,
        roll_sign: ROLL_SIGN,
        pitch_sign: PITCH_SIGN,
        tilt_axis: "each rotor tilts about the body Y axis; gamma > 0 tilts its thrust aft (-X)",
        arm: params.arm.into(),
        torque_ratio: eff.torque_ratio,
        thrust_min: lim.t_min,
        thrust_max: lim.t_max,
        tilt_max: lim.tilt_max,
        tilt_rate_max: params.tilt_rate_max,
        rotor_speed_range: [params.rotor_speed_min, params.rotor_speed_max],
        k_thrust: params.k_thrust,
        k_torque: params.k_torque,
        time_constants: [params.motor_tau, params.servo_tau],
        preferred: (*fast.preferred()).into(),
    })
}

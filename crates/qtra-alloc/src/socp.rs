//! The SOCP allocator: the constrained optimum of the allocation problem on
//! clarabel, with the fast allocator of [`qtra_core::allocation`] as its fallback.
//!
//! Variables v = [X_0..X_3, Y_0..Y_3] (vertical and horizontal thrust of each
//! rotor, N); B the effectiveness of `qtra_core::allocation` (eq (3)
//! generalised to one tilt per rotor, with the rotors' reaction torque), B₄
//! its rows [Fz, Mx, My, Mz]; C the limits:
//!
//! ```text
//! C:  Σ Y_i = 0                          (no net horizontal force)
//!     ‖(X_i, Y_i)‖ ≤ T_max               (second-order cone)
//!     X_i ≥ T_min,  |Y_i| ≤ tan(γ_max)·X_i
//!     X_f = Y_f = 0                      (a failed rotor f)
//! ```
//!
//! # Two stages: the wrench first, then the effort
//!
//! ```text
//! stage 1   minimise (B₄v − w)ᵀ Q (B₄v − w) + ε ‖v − v_p‖²   over C
//! stage 2   minimise ‖v − v_p‖²  subject to B₄v = w           over C
//! ```
//!
//! Q = diag(q_Fz, q_Mx, q_My, q_Mz) puts roll and pitch first and yaw last
//! (the fast allocator's priorities); the small effort term ε, about the same
//! preferred point v_p as the fast allocator, makes stage 1's optimum unique
//! and well conditioned. But ε also trades wrench for effort: on a wrench
//! that C can deliver, stage 1 stops short of it by about ε·|v − v_p|/q. So
//! when stage 1 comes within [`TRY_EXACT`] of the wrench, stage 2 asks for
//! it exactly: the least effort among the points that deliver w. Stage 2 is
//! solved by the active-set polish below, started from stage 1's answer and
//! its nearly active limits, with the four rows B₄v = w as equalities. Its
//! answer is taken only at a KKT point — feasible to 1e-11 N, every active
//! limit's multiplier of the right sign, w delivered to [`EXACT`] of its
//! size — and stage 2 is convex, so a KKT point is its global optimum: the
//! wrench is delivered, to rounding, and no point of C that delivers it
//! spends less effort. No effort weight enters stage 2, so none can move a
//! deliverable optimum. When stage 2 has no such point (w is not
//! deliverable, or only on the edge of what C delivers, where the active
//! limits are degenerate), the answer is stage 1's.
//!
//! So the SOCP is never worse than the fast allocator, in this order: a
//! wrench either allocator delivers, the SOCP delivers (with no more
//! effort); otherwise stage 1's answer is compared with the fast
//! allocator's on stage 1's objective and the better one returned (the fast
//! one flagged [`AllocStatus::Fallback`]).
//!
//! # The solver
//!
//! Stage 1 is set up once per rotor configuration. A failed rotor's
//! X_f = Y_f = 0 is substituted (clarabel sees 6 variables, not 8 with two
//! equality rows), and Σ Y_i = 0 is its one zero-cone row. Between solves
//! only q changes (q = −2(B₄ᵀQw + εv_p)), written in place with clarabel's
//! `update_q` (which needs presolve off): nothing is rebuilt or allocated
//! for the problem data per solve. Equilibration and iterative refinement
//! are off (why: the settings in [`SocpAllocator::with_fast`]; what it
//! saves: `BENCHMARKS.md` §6). Verbose is off, iterations and time
//! are limited, and the solver's status goes through an allow-list
//! (`Solved`, `AlmostSolved`); anything else, or a solution outside the limits
//! by more than 1e-7 N, falls back to the fast allocator and says so
//! ([`AllocStatus::Fallback`]). A non-finite wrench is refused with a typed
//! error before it reaches clarabel.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use clarabel::timers::Timers;
use nalgebra::{SMatrix, Vector4};
use qtra_core::allocation::{
    check_wrench, AllocStatus, Allocation, Allocator, Effectiveness, FastAllocator, Limits, Vars, Wrench, ROTORS, VARS,
};
use qtra_core::error::{positive, positive_all};
use qtra_core::params::Params;
use qtra_core::Error;

/// Solver statuses whose solution is used.
pub const ALLOWED_STATUSES: [SolverStatus; 2] = [SolverStatus::Solved, SolverStatus::AlmostSolved];

/// Largest limit violation (N) accepted from the solver before falling back.
pub const ACCEPT_VIOLATION: f64 = 1e-7;

/// Stage 2 is tried when stage 1 misses the wrench by at most this, relative
/// to its size (1 + max |w|): far above the effort term's bias on a
/// deliverable wrench, so that none is left to stage 1.
pub const TRY_EXACT: f64 = 1e-3;

/// How closely (relative to 1 + max |w|) stage 2 must deliver the wrench.
pub const EXACT: f64 = 1e-10;

/// Which problem the polish step solves.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Stage {
    /// Stage 1, the prioritised wrench error plus ε‖v − v_p‖²; its answer
    /// must be no worse than `reference`.
    Penalised {
        /// The objective of the solver's answer, snapped onto the limits.
        reference: f64,
    },
    /// Stage 2, least ‖v − v_p‖² delivering the wrench exactly.
    Exact,
}

/// Settings of the SOCP allocator, with documented defaults and a
/// [`SocpSettings::validate`] step (the Clarabel.rs habit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SocpSettings {
    /// Q = diag of the wrench error weights [Fz, Mx, My, Mz], 1/N² and
    /// 1/(N·m)². Default [1, 100, 100, 10]: roll and pitch first, yaw last.
    pub weights: [f64; 4],
    /// ε, the weight of ‖v − v_p‖² in stage 1, 1/N². Default 1e-4: the
    /// curvature it adds keeps stage 1's optimum unique and well conditioned;
    /// the wrench it gives up on a deliverable wrench (about ε·|v − v_p|/q)
    /// stage 2 takes back (module docs).
    pub effort: f64,
    /// Iteration limit. Default 50, several times what a solve takes
    /// (`BENCHMARKS.md` §6 has the counts).
    pub max_iter: u32,
    /// Time limit, s. Default 1 ms, one control period at 1 kHz.
    pub time_limit: f64,
    /// clarabel's gap and feasibility tolerances. Default 1e-10: close
    /// enough to the active limits for the polish step to pick them up and
    /// take the answer the rest of the way.
    pub tolerance: f64,
}

impl Default for SocpSettings {
    fn default() -> Self {
        SocpSettings { time_limit: 1e-3, ..SocpSettings::OFFLINE }
    }
}

impl SocpSettings {
    /// The defaults with a 100 ms time limit: what Python's `qtra.allocate`
    /// uses, outside any control loop, so that a busy machine does not turn
    /// an answer into a fallback.
    pub const OFFLINE: SocpSettings = SocpSettings {
        weights: [1.0, 100.0, 100.0, 10.0],
        effort: 1e-4,
        max_iter: 50,
        time_limit: 0.1,
        tolerance: 1e-10,
    };

    /// What a simulated closed loop flies: the defaults bounded by the
    /// iteration limit, not by wall-clock time (a 10 s limit no solve
    /// reaches), so that a run's answers do not depend on how busy the
    /// machine is.
    pub const SIMULATION: SocpSettings = SocpSettings { time_limit: 10.0, ..SocpSettings::OFFLINE };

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
        // Equilibration and iterative refinement off: the problem is small
        // and well scaled, Ruiz scaling only makes the central path longer,
        // and refinement (extra solves with the KKT factor per step) costs
        // time and changes no answer: the convergence tests still use
        // clarabel's exact residuals, and the polish step solves the active
        // set's KKT system exactly (`BENCHMARKS.md` §6 has the figures; the
        // answers are checked against an independent barrier solution in
        // `crates/qtra-alloc/tests/alloc_socp.rs`).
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
        // solves, until every solve stops at iteration 0 with MaxTime — not
        // against the solve alone: fresh timers before every solve (see
        // `allocate`).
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
        // Stage 2: a wrench stage 1 all but delivers is asked for exactly, at
        // least effort (module docs). Its KKT point, if one is found, proves
        // the wrench deliverable and is the answer.
        let scale = 1.0 + wrench.amax();
        if (self.fast.effectiveness().wrench(&v) - wrench).amax() <= TRY_EXACT * scale {
            if let Some(exact) = self.polish(&v, wrench, Stage::Exact) {
                let achieved = self.fast.effectiveness().wrench(&exact);
                return Ok(Allocation {
                    v: exact,
                    achieved,
                    undelivered: wrench - achieved,
                    status: AllocStatus::Solved,
                });
            }
        }
        // What is returned without a polish: the answer snapped onto the
        // limits. The polish must beat that, not the unsnapped answer, which
        // may sit up to 1e-7 N outside a limit and gain from it.
        let mut snapped = v;
        self.snap(&mut snapped);
        let reference = self.objective(&snapped, wrench);
        if let Some(p) = self.polish(&v, wrench, Stage::Penalised { reference }) {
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
        // Stage 2 found no exact answer: unless the wrench is met anyway to
        // the fast allocator's micro-newton, a limit stopped part of it.
        let status = if undelivered.amax() <= 1e-6 * scale { AllocStatus::Solved } else { AllocStatus::Saturated };
        Ok(Allocation { v, achieved, undelivered, status })
    }

    fn fallback(&self, wrench: &Wrench) -> Result<Allocation, Error> {
        let mut a = self.fast.allocate(wrench)?;
        a.status = AllocStatus::Fallback;
        Ok(a)
    }

    /// Active-set polish (OSQP's idea, extended to the cones): an
    /// interior-point answer stops short of its active limits, and in the
    /// directions only ε curves that leaves it visibly off the optimum. Taking
    /// the limits within `NEAR` of active as equalities (each active cone
    /// linearised at the current point, n·(X, Y) = T_max, with its curvature
    /// times its multiplier in the Lagrangian's Hessian: six SQP steps), the
    /// KKT system of the equality-constrained QP is solved exactly. Limits
    /// whose multiplier has the wrong sign are dropped and it is solved
    /// again; a limit the answer breaks is added. The answer is kept only if
    /// it is feasible to 1e-8 N and, snapped onto the limits, no worse (to
    /// 1e-12 of the objective, its rounding) than `reference`, the solver's
    /// answer snapped the same way: the unsnapped answer may sit up to
    /// 1e-7 N outside a limit and gain from it, which would refuse polishes
    /// that are right.
    ///
    /// With [`Stage::Exact`] the same active-set method solves stage 2
    /// instead: least ‖v − v_p‖² with B₄v = w as four more equality rows.
    /// Its answer is kept only if it is feasible to 1e-11 N and, snapped onto
    /// the limits, delivers w to 1e-10 of its size; there is nothing to
    /// compare it with (every other point misses w or spends more effort).
    // The KKT matrix's rows and columns share their indices with v's
    // components and the rows': a range loop says that best.
    #[allow(clippy::needless_range_loop)]
    fn polish(&self, v0: &Vars, wrench: &Wrench, stage: Stage) -> Option<Vars> {
        let exact = stage == Stage::Exact;
        // A limit broken by more than this is added to the active set.
        let broken = if exact { 1e-11 } else { 1e-9 };
        const NEAR: f64 = 1e-2;
        let lim = *self.fast.limits();
        let t = lim.tan_tilt();
        let failed = self.fast.failed();
        let slack_of = |v: &Vars, (i, kind): (usize, u8)| {
            let (x, y) = (v[i], v[ROTORS + i]);
            [x - lim.t_min, t * x - y, t * x + y, lim.t_max - x.hypot(y)][kind as usize]
        };
        let limits = || (0..ROTORS).filter(move |&i| Some(i) != failed).flat_map(|i| (0..4u8).map(move |k| (i, k)));
        // Candidate active inequalities: (rotor, kind) with kind 0 X ≥ T_min,
        // 1 tX − Y ≥ 0, 2 tX + Y ≥ 0, 3 ‖(X, Y)‖ ≤ T_max. Each appears at
        // most once, so MAX_ACTIVE holds them all.
        let mut active = Fixed::<(usize, u8), MAX_ACTIVE>::new((0, 0));
        for c in limits().filter(|&c| slack_of(v0, c) < NEAR) {
            active.push(c);
        }
        let b4 = self.fast.matrix().fixed_rows::<4>(0).into_owned();
        let qw = Vector4::from(self.settings.weights);
        let eps = self.settings.effort;
        let vp = *self.fast.preferred();
        let grad = |v: &Vars| -> Vars {
            if exact {
                return (v - vp) * 2.0;
            }
            let r = b4 * v - wrench;
            b4.transpose() * r.component_mul(&qw) * 2.0 + (v - vp) * (2.0 * eps)
        };
        for _round in 0..8 {
            let mut v = *v0;
            // The multiplier of each active limit (0 for one left out as
            // dependent), from the last KKT solve, if there was one.
            let mut lambda: Option<[f64; MAX_ACTIVE]> = None;
            let mut left_out = [false; MAX_ACTIVE];
            // With an active cone, pass 0 only estimates the multipliers (its
            // step ignores the cones' curvature and may go far) and passes
            // 1..7 are SQP steps; without one the problem is a QP and its
            // one KKT solve is exact.
            let has_cone = active.iter().any(|&(_, kind)| kind == 3);
            for pass in 0..if has_cone { 7 } else { 1 } {
                // Rows a·v = c: Fx, the failed rotor, (stage 2) the wrench,
                // the active limits.
                let mut rows = Fixed::<(Vars, f64), MAX_ROWS>::new((Vars::zeros(), 0.0));
                let mut fx = Vars::zeros();
                for i in (0..ROTORS).filter(|&i| Some(i) != failed) {
                    fx[ROTORS + i] = 1.0;
                }
                rows.push((fx, 0.0));
                if let Some(f) = failed {
                    rows.push((Vars::from_fn(|k, _| if k == f { 1.0 } else { 0.0 }), 0.0));
                    rows.push((Vars::from_fn(|k, _| if k == ROTORS + f { 1.0 } else { 0.0 }), 0.0));
                }
                if exact {
                    for r in 0..4 {
                        rows.push((b4.row(r).transpose(), wrench[r]));
                    }
                }
                // An orthonormal basis of the rows so far: an active limit
                // whose row depends on them (a vertex where more limits meet
                // than there are free directions) is left out of the KKT
                // system, which would be singular with it, and only checked.
                let mut basis = Fixed::<Vars, MAX_ROWS>::new(Vars::zeros());
                let mut independent = |a: &Vars| {
                    let mut r = *a;
                    for b in basis.iter() {
                        r -= b * b.dot(&r);
                    }
                    let n = r.norm();
                    let keep = n > 1e-9 * (1.0 + a.norm());
                    if keep {
                        basis.push(r / n);
                    }
                    keep
                };
                for (a, _) in rows.iter() {
                    independent(a);
                }
                // Row of each active limit in the KKT system, if kept.
                let mut row_of = [None; MAX_ACTIVE];
                for (k, &(i, kind)) in active.iter().enumerate() {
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
                    if independent(&a) {
                        row_of[k] = Some(rows.len());
                        rows.push((a, c));
                    }
                }
                let dim = VARS + rows.len();
                let mut kkt = [[0.0; MAX_KKT]; MAX_KKT];
                let mut rhs = [0.0; MAX_KKT];
                let g = grad(&v);
                for r in 0..VARS {
                    for c in 0..VARS {
                        kkt[r][c] = if !exact {
                            2.0 * self.hessian[(r, c)]
                        } else if r == c {
                            2.0
                        } else {
                            0.0
                        };
                    }
                    rhs[r] = -g[r];
                }
                // The Lagrangian's Hessian: the cones' curvature,
                // ∇²(T − ‖(X, Y)‖) = −(I − nnᵀ)/‖(X, Y)‖, times their multipliers.
                if let Some(lambda) = &lambda {
                    for (k, &(i, kind)) in active.iter().enumerate() {
                        if kind == 3 {
                            let (x, y) = (v[i], v[ROTORS + i]);
                            let r = x.hypot(y);
                            let (nx, ny) = (x / r, y / r);
                            let l = -lambda[k] / r;
                            let (xi, yi) = (i, ROTORS + i);
                            kkt[xi][xi] += l * (1.0 - nx * nx);
                            kkt[yi][yi] += l * (1.0 - ny * ny);
                            kkt[xi][yi] -= l * nx * ny;
                            kkt[yi][xi] -= l * nx * ny;
                        }
                    }
                }
                for (k, (a, c)) in rows.iter().enumerate() {
                    for j in 0..VARS {
                        kkt[VARS + k][j] = a[j];
                        kkt[j][VARS + k] = a[j];
                    }
                    rhs[VARS + k] = c - a.dot(&v);
                }
                solve_dense(&mut kkt, &mut rhs, dim)?;
                let sol = &rhs;
                if pass > 0 || !has_cone {
                    v += Vars::from_fn(|k, _| sol[k]);
                }
                let mut l = [0.0; MAX_ACTIVE];
                for k in 0..active.len() {
                    l[k] = row_of[k].map_or(0.0, |r| sol[VARS + r]);
                    left_out[k] = row_of[k].is_none();
                }
                lambda = Some(l);
            }
            let lambda = lambda.unwrap_or([0.0; MAX_ACTIVE]);
            let lambda = &lambda[..active.len()];
            // A limit left out as dependent but broken: the kept ones it
            // depends on are the wrong choice; keep it first instead.
            if let Some(k) = (0..active.len()).find(|&k| left_out[k] && slack_of(&v, active.get(k)) < -broken) {
                let c = active.remove(k);
                active.insert(0, c);
                continue;
            }
            // ∇f + Aᵀλ = 0: an active g ≥ 0 needs λ ≤ 0.
            let scale = 1e-9 * (1.0 + lambda.iter().fold(0.0_f64, |m, l| m.max(l.abs())));
            let wrong =
                (0..active.len()).filter(|&k| lambda[k] > scale).max_by(|&a, &b| lambda[a].total_cmp(&lambda[b]));
            if let Some(worst) = wrong {
                // Drop the worst offender and solve again.
                active.remove(worst);
                continue;
            }
            // A limit left out may now be broken: add the worst and go on.
            let worst = limits()
                .filter(|c| !active.contains(c))
                .map(|c| (c, slack_of(&v, c)))
                .filter(|&(_, s)| s < -broken)
                .min_by(|a, b| a.1.total_cmp(&b.1));
            if let Some((c, _)) = worst {
                active.push(c);
                continue;
            }
            let Stage::Penalised { reference } = stage else {
                let feasible = self.fast.violation(&v) <= broken;
                self.snap(&mut v);
                let miss = (self.fast.effectiveness().wrench(&v) - wrench).amax();
                return (feasible && miss <= EXACT * (1.0 + wrench.amax())).then_some(v);
            };
            // Both sides snapped onto the limits, the comparison to the
            // objective's rounding (1e-12 of it).
            let feasible = self.fast.violation(&v) <= 1e-8;
            self.snap(&mut v);
            let better = self.objective(&v, wrench) <= reference + 1e-12 * (1.0 + reference.abs());
            return (feasible && better).then_some(v);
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

/// Active limits the polish can hold: four per rotor.
const MAX_ACTIVE: usize = 4 * ROTORS;
/// Equality rows of the polish: Fx, a failed rotor's two, the wrench's four,
/// the active limits.
const MAX_ROWS: usize = 1 + 2 + 4 + MAX_ACTIVE;
/// The polish's largest KKT system.
const MAX_KKT: usize = VARS + MAX_ROWS;

/// A list of at most `N` items on the stack: the polish's working sets,
/// so that a solve allocates nothing beyond what clarabel does.
#[derive(Clone, Copy)]
struct Fixed<T: Copy, const N: usize> {
    items: [T; N],
    len: usize,
}

impl<T: Copy + PartialEq, const N: usize> Fixed<T, N> {
    fn new(fill: T) -> Self {
        Fixed { items: [fill; N], len: 0 }
    }
    fn len(&self) -> usize {
        self.len
    }
    fn iter(&self) -> core::slice::Iter<'_, T> {
        self.items[..self.len].iter()
    }
    fn get(&self, k: usize) -> T {
        self.items[..self.len][k]
    }
    fn contains(&self, x: &T) -> bool {
        self.iter().any(|y| y == x)
    }
    /// Appends `x`; the callers never hold more than `N` (each limit is
    /// active at most once, the rows are counted in `MAX_ROWS`).
    fn push(&mut self, x: T) {
        self.items[self.len] = x;
        self.len += 1;
    }
    fn remove(&mut self, k: usize) -> T {
        let x = self.items[k];
        self.items.copy_within(k + 1..self.len, k);
        self.len -= 1;
        x
    }
    fn insert(&mut self, k: usize, x: T) {
        self.items.copy_within(k..self.len, k + 1);
        self.items[k] = x;
        self.len += 1;
    }
}

/// Solves the leading `n`×`n` system a·x = b in place (x in `b`) by Gaussian
/// elimination with partial pivoting; `None` if a pivot is zero or the
/// answer is not finite.
fn solve_dense(a: &mut [[f64; MAX_KKT]; MAX_KKT], b: &mut [f64; MAX_KKT], n: usize) -> Option<()> {
    for col in 0..n {
        let p = (col..n).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[p][col] == 0.0 {
            return None;
        }
        a.swap(col, p);
        b.swap(col, p);
        let pivot = a[col];
        for r in col + 1..n {
            let m = a[r][col] / pivot[col];
            if m != 0.0 {
                for (x, p) in a[r][col..n].iter_mut().zip(&pivot[col..n]) {
                    *x -= m * p;
                }
                b[r] -= m * b[col];
            }
        }
    }
    for r in (0..n).rev() {
        let mut s = b[r];
        for c in r + 1..n {
            s -= a[r][c] * b[c];
        }
        b[r] = s / a[r][r];
    }
    b[..n].iter().all(|x| x.is_finite()).then_some(())
}

/// The SOCP as the plant's allocator. Changing the effectiveness, the
/// limits or the failed rotor sets the solver up again (the problem's size
/// and data change): a configuration step, not a per-step cost.
impl Allocator for SocpAllocator {
    fn set_effectiveness(&mut self, eff: Effectiveness, limits: Limits) -> Result<(), Error> {
        let fast = FastAllocator::new(eff, limits, self.fast.failed())?;
        *self = SocpAllocator::with_fast(fast, self.settings)?;
        Ok(())
    }

    fn set_failed(&mut self, failed: Option<usize>) -> Result<(), Error> {
        if failed == self.fast.failed() {
            return qtra_core::allocation::check_failed(failed);
        }
        let mut fast = self.fast;
        fast.set_failed(failed)?;
        *self = SocpAllocator::with_fast(fast, self.settings)?;
        Ok(())
    }

    fn effectiveness(&self) -> &Effectiveness {
        self.fast.effectiveness()
    }

    fn limits(&self) -> &Limits {
        self.fast.limits()
    }

    fn failed(&self) -> Option<usize> {
        self.fast.failed()
    }

    fn allocate(&mut self, wrench: &Wrench) -> Result<Allocation, Error> {
        SocpAllocator::allocate(self, wrench)
    }
}

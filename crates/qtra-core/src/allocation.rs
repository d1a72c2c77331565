//! Control allocation of the tilt-rotor: from a wanted wrench to four thrusts
//! and four tilts (`docs/MODEL.md` §3), and the real-time allocator.
//!
//! # Rotor geometry (project choice, eq (3) generalised to one tilt per rotor)
//!
//! Body frame X^b forward, Y^b left, Z^b up (`docs/MODEL.md` §1). Rotor i sits in
//! the plane of the centre of mass at
//!
//! ```text
//! (x_i, y_i, 0) = (−σy_i·L_y, σx_i·L_x, 0)
//! σx = [+1, −1, −1, +1]   (roll lever sign: rotors 0, 3 on the left)
//! σy = [+1, +1, −1, −1]   (pitch lever sign: rotors 0, 1 aft)
//! s  = [+1, −1, +1, −1]   (spin: +1 counter-clockwise about the rotor axis)
//! ```
//!
//! so rotor 0 is aft-left, 1 aft-right, 2 forward-right, 3 forward-left, and
//! the diagonal pairs (0, 2) and (1, 3) spin the same way. Tilt γ_i turns
//! rotor i about the body Y axis; γ_i > 0 tilts its thrust aft, axis
//! a_i = (−sin γ_i, 0, cos γ_i). This sign makes eq (3)'s rows hold as printed.
//!
//! # Effectiveness
//!
//! With the per-rotor vertical and horizontal components
//! X_i = T_i cos γ_i, Y_i = T_i sin γ_i, and κ = k_Q/k_T (m) the reaction
//! torque ratio, the wrench is linear in v = [X_0..X_3, Y_0..Y_3]:
//!
//! ```text
//! Fz = Σ X_i
//! Mx = Σ σx_i L_x X_i + s_i κ Y_i        eq (3) row 1, + reaction torque
//! My = Σ σy_i L_y X_i                    eq (3) row 2
//! Mz = Σ σx_i L_z Y_i − s_i κ X_i        eq (3) row 3, + reaction torque
//! Fx = −Σ Y_i  = 0                       net horizontal force, kept at zero
//! ```
//!
//! (the reaction torque −s_i·k_Q·ω_i²·a_i is what the spinning rotor puts on the
//! body; the paper's separate yaw arm L_z is kept, it equals L_x by default,
//! where the row is exactly r_i × F_i). Rotor gyroscopic and spin-up torques
//! are not modelled.
//!
//! # Limits, per rotor
//!
//! ```text
//! ‖(X_i, Y_i)‖ ≤ T_max       second-order cone (T ≤ k_T·ω_max²)
//! X_i ≥ T_min                 (T ≥ k_T·ω_min²)
//! |Y_i| ≤ tan(γ_max)·X_i      (|γ| ≤ γ_max)
//! ```
//!
//! Each rotor's feasible set is convex, so along any line the feasible
//! parameters form an interval with closed-form ends; the allocator is built on
//! that.
//!
//! # The fast allocator (no heap, the real-time path)
//!
//! 1. Weighted pseudo-inverse about a preferred point v_p (every working rotor
//!    at X = (T_min + T_max)/2, no tilt): v = v_p + G(w − B v_p), G = Bᵀ(BBᵀ)⁻¹.
//!    If v is inside every limit it is returned: the wrench is delivered
//!    exactly (status [`AllocStatus::Solved`]).
//! 2. Otherwise sequential priority desaturation, as PX4's
//!    `ControlAllocationSequentialDesaturation` orders it: starting from v_p
//!    (always feasible), move towards the wanted roll and pitch torques
//!    (keeping Fx = 0, Fz and Mz free), then towards the wanted Fz (keeping
//!    roll, pitch), then towards the wanted Mz (keeping all the others). Each
//!    move goes as far along its direction as the limits allow (the interval
//!    end above); when a rotor blocks it, that rotor is frozen and the rest of
//!    the move is redistributed over the others (the redistributed
//!    pseudo-inverse). Every point visited is feasible, so no limit is ever
//!    exceeded; the wrench not delivered is reported.
//!
//! The pseudo-inverses depend only on B, the failed rotor and which rotors
//! are still free, so all of them — three moves × 16 sets of free rotors —
//! are computed at construction and on [`FastAllocator::set_failed`]
//! (≈ 25 µs); an allocation only looks them up: no factorisation, no
//! square root or division for a rotor that blocks nothing. On the
//! saturated path that is ≈ 9× faster than solving each redistributed
//! system on the fly (`BENCHMARKS.md` §6).

use nalgebra::{ArrayStorage, SMatrix, SVector, Vector4};

use crate::error::{finite_all, Error};
use crate::params::Params;
use crate::Vec3;

/// Number of rotors (and of tilt servos).
pub const ROTORS: usize = 4;
/// Allocation variables v = [X_0..X_3, Y_0..Y_3].
pub const VARS: usize = 2 * ROTORS;
/// Wrench rows of the effectiveness: [Fz, Mx, My, Mz, Fx].
pub const ROWS: usize = 5;

/// A wanted or achieved wrench [Fz, Mx, My, Mz] (N, N·m, N·m, N·m).
pub type Wrench = Vector4<f64>;
/// The allocation variables [X_0..X_3, Y_0..Y_3], N.
pub type Vars = SVector<f64, VARS>;
/// The effectiveness matrix B, rows [Fz, Mx, My, Mz, Fx], columns [X, Y].
pub type EffMatrix = SMatrix<f64, ROWS, VARS>;

/// Roll lever sign σx of each rotor (module docs).
pub const ROLL_SIGN: [f64; ROTORS] = [1.0, -1.0, -1.0, 1.0];
/// Pitch lever sign σy of each rotor.
pub const PITCH_SIGN: [f64; ROTORS] = [1.0, 1.0, -1.0, -1.0];
/// Spin direction s of each rotor, +1 counter-clockwise about its axis.
pub const SPIN: [f64; ROTORS] = [1.0, -1.0, 1.0, -1.0];

/// Index of row Fx (the net horizontal force, always wanted zero).
const FX: usize = 4;

/// Rotor geometry and the effectiveness matrix it gives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Effectiveness {
    /// Arms L_x, L_y, L_z of eq (3), m.
    pub arm: Vec3,
    /// κ = k_Q/k_T, the reaction torque per newton of thrust, m.
    pub torque_ratio: f64,
    matrix: EffMatrix,
}

impl Effectiveness {
    /// The geometry of the module docs with arms `arm` (m) and reaction torque
    /// ratio κ = k_Q/k_T (m).
    pub fn new(arm: Vec3, torque_ratio: f64) -> Result<Self, Error> {
        crate::error::positive_all("arm", arm.as_slice())?;
        crate::error::non_negative("torque_ratio", torque_ratio)?;
        let mut b = EffMatrix::zeros();
        for i in 0..ROTORS {
            let (x, y) = (i, ROTORS + i);
            b[(0, x)] = 1.0;
            b[(1, x)] = ROLL_SIGN[i] * arm[0];
            b[(1, y)] = SPIN[i] * torque_ratio;
            b[(2, x)] = PITCH_SIGN[i] * arm[1];
            b[(3, x)] = -SPIN[i] * torque_ratio;
            b[(3, y)] = ROLL_SIGN[i] * arm[2];
            b[(FX, y)] = -1.0;
        }
        Ok(Effectiveness { arm, torque_ratio, matrix: b })
    }

    /// The aircraft of `params`: its arms and k_Q/k_T.
    pub fn from_params(params: &Params) -> Result<Self, Error> {
        params.validate()?;
        Effectiveness::new(params.arm, params.k_torque / params.k_thrust)
    }

    /// B, rows [Fz, Mx, My, Mz, Fx], columns [X_0..X_3, Y_0..Y_3].
    #[inline]
    pub fn matrix(&self) -> &EffMatrix {
        &self.matrix
    }

    /// The wrench [Fz, Mx, My, Mz] of `v` (the Fx row is left out: see
    /// [`Effectiveness::horizontal_force`]).
    #[inline]
    pub fn wrench(&self, v: &Vars) -> Wrench {
        let full = self.matrix * v;
        Wrench::new(full[0], full[1], full[2], full[3])
    }

    /// Fx = −Σ Y_i, N.
    #[inline]
    pub fn horizontal_force(&self, v: &Vars) -> f64 {
        -(v[4] + v[5] + v[6] + v[7])
    }

    /// Rotor i's position in the body frame, m.
    pub fn position(&self, i: usize) -> Vec3 {
        Vec3::new(-PITCH_SIGN[i] * self.arm[1], ROLL_SIGN[i] * self.arm[0], 0.0)
    }
}

/// The actuator limits of every rotor, as thrust components.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Lower bound on X_i (and so on T_i), N.
    pub t_min: f64,
    /// Upper bound on ‖(X_i, Y_i)‖ = T_i, N.
    pub t_max: f64,
    /// Tilt limit γ_max, rad.
    pub tilt_max: f64,
    tan_tilt: f64,
}

impl Limits {
    /// Validated limits: 0 ≤ t_min < t_max finite, 0 < tilt_max < π/2.
    pub fn new(t_min: f64, t_max: f64, tilt_max: f64) -> Result<Self, Error> {
        crate::error::non_negative("limits.t_min", t_min)?;
        crate::error::positive("limits.t_max", t_max)?;
        if t_min >= t_max {
            return Err(Error::invalid("limits.t_min", "< limits.t_max", t_min));
        }
        crate::error::positive("limits.tilt_max", tilt_max)?;
        if tilt_max >= core::f64::consts::FRAC_PI_2 {
            return Err(Error::invalid("limits.tilt_max", "< pi/2 rad", tilt_max));
        }
        Ok(Limits { t_min, t_max, tilt_max, tan_tilt: libm::tan(tilt_max) })
    }

    /// The rotors of `params`: T = k_T·ω² over the speed range, ±γ_max.
    pub fn from_params(params: &Params) -> Result<Self, Error> {
        params.validate()?;
        let k = params.k_thrust;
        Limits::new(
            k * params.rotor_speed_min * params.rotor_speed_min,
            k * params.rotor_speed_max * params.rotor_speed_max,
            params.tilt_max,
        )
    }

    /// tan γ_max.
    #[inline]
    pub fn tan_tilt(&self) -> f64 {
        self.tan_tilt
    }

    /// How far (X, Y) is outside this rotor's limits, N (0 inside).
    #[inline]
    pub fn violation(&self, x: f64, y: f64) -> f64 {
        let a = self.t_min - x;
        let b = libm::fabs(y) - self.tan_tilt * x;
        let c = libm::sqrt(x * x + y * y) - self.t_max;
        a.max(b).max(c).max(0.0)
    }

    /// min(β, the largest step keeping (X, Y) + step·(dX, dY) inside the
    /// limits), for a start inside them (a start outside by rounding gives 0
    /// unless the move heads back in). This runs for every free rotor at
    /// every desaturation step, and most rotors block nothing: when the
    /// point at β is inside every limit, so is the whole step (the set is
    /// convex) and nothing is solved; otherwise a limit is solved for (a
    /// division, a square root for the cone) only when the point at β is
    /// past it.
    #[inline]
    fn step_limit(&self, x: f64, y: f64, dx: f64, dy: f64, beta: f64) -> f64 {
        let t = self.tan_tilt;
        let (ex, ey) = (x + beta * dx, y + beta * dy);
        if ex >= self.t_min && libm::fabs(ey) <= t * ex && ex * ex + ey * ey <= self.t_max * self.t_max {
            return beta;
        }
        let mut beta = beta;
        // g + β·h ≥ 0 for the three half-planes; crossed before β only if
        // heading out (h < 0) and g + β·h < 0.
        for (g, h) in [(x - self.t_min, dx), (t * x - y, t * dx - dy), (t * x + y, t * dx + dy)] {
            if h < 0.0 && g + beta * h < 0.0 {
                beta = beta.min((-g / h).max(0.0));
            }
        }
        // (x + β dx)² + (y + β dy)² ≤ T²: a β² + 2 b β + c ≤ 0, convex in β
        // with c ≤ 0 at the start, so the cone is crossed before β exactly
        // when the point at β is outside it.
        let (px, py) = (x + beta * dx, y + beta * dy);
        let a = dx * dx + dy * dy;
        if px * px + py * py > self.t_max * self.t_max && a > 0.0 {
            let b = x * dx + y * dy;
            let c = x * x + y * y - self.t_max * self.t_max;
            let disc = b * b - a * c;
            let root = if disc < 0.0 {
                0.0
            } else {
                let sq = libm::sqrt(disc);
                // The larger root, in the form that does not cancel.
                if b <= 0.0 {
                    (-b + sq) / a
                } else {
                    -c / (b + sq)
                }
            };
            beta = beta.min(root.max(0.0));
        }
        beta
    }
}

/// How an allocation ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum AllocStatus {
    /// The wanted wrench is delivered (the SOCP: its optimum, with the wrench
    /// met to the effort term's bias).
    Solved,
    /// A limit stopped part of the wrench: see the undelivered wrench.
    Saturated,
    /// The constrained solver failed or was refused; the fast allocator's
    /// answer is returned instead.
    Fallback,
}

impl AllocStatus {
    /// The name used by the Python API and the logs.
    pub const fn name(self) -> &'static str {
        match self {
            AllocStatus::Solved => "solved",
            AllocStatus::Saturated => "saturated",
            AllocStatus::Fallback => "fallback",
        }
    }
}

/// The outcome of one allocation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Allocation {
    /// The allocation variables [X_0..X_3, Y_0..Y_3], N.
    pub v: Vars,
    /// Wrench [Fz, Mx, My, Mz] produced by `v`.
    pub achieved: Wrench,
    /// Wanted minus achieved.
    pub undelivered: Wrench,
    /// How it ended.
    pub status: AllocStatus,
}

impl Allocation {
    /// Thrust T_i = ‖(X_i, Y_i)‖ of each rotor, N.
    pub fn thrusts(&self) -> [f64; ROTORS] {
        core::array::from_fn(|i| libm::hypot(self.v[i], self.v[ROTORS + i]))
    }

    /// Tilt γ_i = atan2(Y_i, X_i) of each rotor, rad (0 for a stopped rotor).
    pub fn tilts(&self) -> [f64; ROTORS] {
        core::array::from_fn(|i| {
            let (x, y) = (self.v[i], self.v[ROTORS + i]);
            if x == 0.0 && y == 0.0 {
                0.0
            } else {
                libm::atan2(y, x)
            }
        })
    }
}

/// Checks a wanted wrench: four finite numbers.
pub fn check_wrench(wrench: &Wrench) -> Result<(), Error> {
    finite_all("wrench", wrench.as_slice())
}

/// Checks a failed-rotor index.
pub fn check_failed(failed: Option<usize>) -> Result<(), Error> {
    match failed {
        Some(i) if i >= ROTORS => {
            Err(Error::OutOfRange { arg: "failed_rotor", rule: "a rotor index 0-3", value: i as i64 })
        }
        _ => Ok(()),
    }
}

/// The weighted pseudo-inverse with priority desaturation. `Copy`, no heap:
/// everything that depends only on the effectiveness and the failed rotor is
/// precomputed at construction (and on [`FastAllocator::set_failed`]), so an
/// allocation does no matrix factorisation at all.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FastAllocator {
    eff: Effectiveness,
    limits: Limits,
    failed: Option<usize>,
    /// Bit i set: rotor i works.
    working: u8,
    /// B with the failed rotor's columns zeroed.
    b: EffMatrix,
    /// Its rows, each contiguous (B is column-major).
    b_rows: [[f64; VARS]; ROWS],
    /// Preferred point v_p.
    preferred: Vars,
    /// [Fz, Mx, My, Mz] of v_p (its Fx is 0: v_p has no tilt).
    preferred_wrench: Wrench,
    /// The pseudo-inverse of all five rows, its Fx column left out: the
    /// first pass asks for Fx = 0 from a v_p with Fx = 0, so that column
    /// always multiplies zero.
    g_all: SMatrix<f64, VARS, 4>,
    /// The redistributed pseudo-inverse of every desaturation move for
    /// every set of still-free rotors (indexed by its bit mask): a move
    /// that freezes a rotor only looks the next one up.
    moves: [[MoveSolve; 1 << ROTORS]; 3],
}

/// One desaturation move's pseudo-inverse G for one set of free rotors,
/// kept only where the move uses it: Δ is zero outside the driven rows, so
/// G Δ needs only G's driven columns.
#[derive(Debug, Clone, Copy, PartialEq)]
struct MoveSolve {
    /// G's columns of the driven rows: the move is Σ_c Δ_c g_c.
    g: [Vars; 2],
    /// (B G − I)'s driven columns on the rows the move constrains (0 on
    /// the free rows): Σ_c Δ_c miss_c is how far the move misses Δ. Zero to
    /// rounding while the free rotors keep the constrained rows independent;
    /// large when frozen rotors made them dependent and Δ may be out of reach.
    miss: [SVector<f64, ROWS>; 2],
    /// `miss` is rounding for every Δ: the check can be skipped.
    exact: bool,
}

impl MoveSolve {
    const ZERO: MoveSolve = MoveSolve {
        g: [Vars::from_array_storage(ArrayStorage([[0.0; VARS]; 1])); 2],
        miss: [SVector::<f64, ROWS>::from_array_storage(ArrayStorage([[0.0; ROWS]; 1])); 2],
        exact: false,
    };
}

/// One desaturation move: the rows driven towards the wanted wrench (one
/// or two: `driven[..count]`), and the rows constrained (driven, or held
/// where they are). Rows in neither are free to change (a later move deals
/// with them).
struct Move {
    driven: [usize; 2],
    count: usize,
    rows: [bool; ROWS],
}

/// The three desaturation moves, in priority order.
const MOVES: [Move; 3] = [
    // roll & pitch, Fx held at zero; Fz and Mz free
    Move { driven: [1, 2], count: 2, rows: [false, true, true, false, true] },
    // Fz; roll, pitch and Fx held; Mz free
    Move { driven: [0, 0], count: 1, rows: [true, true, true, false, true] },
    // Mz; everything else held
    Move { driven: [3, 0], count: 1, rows: [true, true, true, true, true] },
];

impl FastAllocator {
    /// An allocator for the effectiveness and limits given, with rotor
    /// `failed` (if any) removed from the effectiveness.
    pub fn new(eff: Effectiveness, limits: Limits, failed: Option<usize>) -> Result<Self, Error> {
        check_failed(failed)?;
        let mut a = FastAllocator {
            eff,
            limits,
            failed: None,
            working: 0,
            b: *eff.matrix(),
            b_rows: [[0.0; VARS]; ROWS],
            preferred: Vars::zeros(),
            preferred_wrench: Wrench::zeros(),
            g_all: SMatrix::zeros(),
            moves: [[MoveSolve::ZERO; 1 << ROTORS]; 3],
        };
        a.set_failed(failed)?;
        Ok(a)
    }

    /// The aircraft of `params`, all rotors working.
    pub fn from_params(params: &Params) -> Result<Self, Error> {
        FastAllocator::new(Effectiveness::from_params(params)?, Limits::from_params(params)?, None)
    }

    /// Removes rotor `failed` from the effectiveness (or restores all four),
    /// and precomputes the pseudo-inverses of every desaturation step
    /// (48 small Cholesky factorisations, a few µs).
    pub fn set_failed(&mut self, failed: Option<usize>) -> Result<(), Error> {
        check_failed(failed)?;
        let mut b = *self.eff.matrix();
        let x_mid = 0.5 * (self.limits.t_min + self.limits.t_max);
        let mut preferred = Vars::zeros();
        for i in 0..ROTORS {
            if Some(i) == failed {
                b.column_mut(i).fill(0.0);
                b.column_mut(ROTORS + i).fill(0.0);
            } else {
                preferred[i] = x_mid;
            }
        }
        let working = mask_bits(&core::array::from_fn(|i| Some(i) != failed));
        let rank_error = |x: f64| Error::invalid("effectiveness", "of full row rank", x);
        let g_all = pinv(&b, &[true; ROWS], &rotor_mask(working), false).ok_or(rank_error(f64::NAN))?;
        // The pseudo-inverse must really invert B (full row rank).
        let check = b * g_all - SMatrix::<f64, ROWS, ROWS>::identity();
        if check.amax().is_nan() || check.amax() > 1e-9 {
            return Err(rank_error(check.amax()));
        }
        let mut moves = [[MoveSolve::ZERO; 1 << ROTORS]; 3];
        for (table, mv) in moves.iter_mut().zip(&MOVES) {
            for (free, solve) in table.iter_mut().enumerate() {
                let active = rotor_mask(free as u8 & working);
                *solve = move_solve(&b, mv, &active);
            }
        }
        // Each move's first try, with every working rotor free, must have
        // its exact pseudo-inverse (as the first pass does).
        for mv in &MOVES {
            pinv(&b, &mv.rows, &rotor_mask(working), false).ok_or(rank_error(f64::NAN))?;
        }
        let preferred_full = b * preferred;
        *self = FastAllocator {
            failed,
            working,
            b,
            b_rows: core::array::from_fn(|r| core::array::from_fn(|j| b[(r, j)])),
            preferred,
            preferred_wrench: preferred_full.fixed_rows::<4>(0).into_owned(),
            g_all: g_all.fixed_columns::<4>(0).into_owned(),
            moves,
            ..*self
        };
        Ok(())
    }

    /// The failed rotor, if any.
    pub fn failed(&self) -> Option<usize> {
        self.failed
    }

    /// The effectiveness (all rotors).
    pub fn effectiveness(&self) -> &Effectiveness {
        &self.eff
    }

    /// The limits.
    pub fn limits(&self) -> &Limits {
        &self.limits
    }

    /// The preferred point v_p (and the desaturation's feasible start).
    pub fn preferred(&self) -> &Vars {
        &self.preferred
    }

    /// B with the failed rotor removed.
    pub fn matrix(&self) -> &EffMatrix {
        &self.b
    }

    /// The largest violation of any limit by `v` over the working rotors
    /// (and the failed rotor's distance from zero thrust), N.
    pub fn violation(&self, v: &Vars) -> f64 {
        let mut worst = 0.0_f64;
        for i in 0..ROTORS {
            let (x, y) = (v[i], v[ROTORS + i]);
            let vi =
                if Some(i) == self.failed { libm::fabs(x).max(libm::fabs(y)) } else { self.limits.violation(x, y) };
            worst = worst.max(vi);
        }
        worst.max(libm::fabs(self.eff.horizontal_force(v)))
    }

    /// Allocates `wrench` = [Fz, Mx, My, Mz]. Fails only on a non-finite wrench.
    #[inline]
    pub fn allocate(&self, wrench: &Wrench) -> Result<Allocation, Error> {
        check_wrench(wrench)?;
        // 1. the pseudo-inverse solution, exact when inside the limits
        let v = self.preferred + self.g_all * (wrench - self.preferred_wrench);
        if self.inside(&v) {
            return Ok(self.finish(v, wrench));
        }
        // 2. sequential desaturation from the feasible preferred point
        let want = SVector::<f64, ROWS>::new(wrench[0], wrench[1], wrench[2], wrench[3], 0.0);
        let mut v = self.preferred;
        // A move is done once what it still wants is below this.
        let done = 1e-12 * (1.0 + max_abs(want.as_slice()));
        // One copy of the move loop per move (a const parameter): its rows
        // and their count are constants there.
        self.desaturating_move::<0>(&mut v, &want, done);
        self.desaturating_move::<1>(&mut v, &want, done);
        self.desaturating_move::<2>(&mut v, &want, done);
        Ok(self.finish(v, wrench))
    }

    /// `violation(v) == 0` for every working rotor, short-circuited: each
    /// comparison is exact as written (the sign of a rounded difference is
    /// the sign of the difference), so this is the same test.
    fn inside(&self, v: &Vars) -> bool {
        let lim = &self.limits;
        (0..ROTORS).all(|i| {
            let (x, y) = (v[i], v[ROTORS + i]);
            Some(i) == self.failed
                || (x >= lim.t_min && libm::fabs(y) <= lim.tan_tilt * x && libm::sqrt(x * x + y * y) <= lim.t_max)
        })
    }

    fn finish(&self, v: Vars, wrench: &Wrench) -> Allocation {
        let achieved = self.eff.wrench(&v);
        let undelivered = wrench - achieved;
        // Rounding leaves ~1e-12 of any exact solution: anything above a
        // micro-newton (-metre) is a real shortfall.
        let tol = 1e-6 * (1.0 + max_abs(wrench.as_slice()));
        let status = if max_abs(undelivered.as_slice()) <= tol { AllocStatus::Solved } else { AllocStatus::Saturated };
        Allocation { v, achieved, undelivered, status }
    }

    /// Row `r` of B times `v` (B's rows kept contiguous for this).
    #[inline]
    fn row_times(&self, r: usize, v: &Vars) -> f64 {
        let row = &self.b_rows[r];
        let mut s = 0.0;
        for j in 0..VARS {
            s += row[j] * v[j];
        }
        s
    }

    /// Moves `v` towards `want` on move `k`'s driven rows, holding its other
    /// constrained rows where they are (the rest are free). Stays feasible:
    /// each step goes as far as the first blocking rotor allows, that rotor
    /// is frozen and the rest of the step is redistributed over the others.
    #[inline]
    fn desaturating_move<const K: usize>(&self, v: &mut Vars, want: &SVector<f64, ROWS>, done: f64) {
        let (k, mv) = (K, &MOVES[K]);
        let mut free = self.working;
        for _attempt in 0..ROTORS {
            // Δ is zero on the held rows; on the driven ones it is what is
            // still wanted.
            let mut delta = [0.0_f64; 2];
            let mut size = 0.0_f64;
            for (dc, &r) in delta.iter_mut().zip(&mv.driven[..mv.count]) {
                *dc = want[r] - self.row_times(r, v);
                size = size.max(libm::fabs(*dc));
            }
            if size <= done {
                return;
            }
            let solve = &self.moves[k][free as usize];
            // With rotors frozen the constrained rows may have become
            // dependent: a move that cannot reach Δ (to 1e-9 of its size)
            // has gone as far as it can.
            if !solve.exact {
                let miss = solve.miss[0] * delta[0] + solve.miss[1] * delta[1];
                if max_abs(miss.as_slice()) > 1e-9 * (1.0 + size) {
                    return;
                }
            }
            let d = if mv.count == 2 { solve.g[0] * delta[0] + solve.g[1] * delta[1] } else { solve.g[0] * delta[0] };
            let mut beta = 1.0_f64;
            let mut blocking = None;
            for i in 0..ROTORS {
                if free & (1 << i) == 0 {
                    continue;
                }
                let bi = self.limits.step_limit(v[i], v[ROTORS + i], d[i], d[ROTORS + i], beta);
                if bi < beta {
                    beta = bi;
                    blocking = Some(i);
                }
            }
            *v += d * beta;
            match blocking {
                None => return,
                Some(i) => free &= !(1 << i),
            }
        }
    }
}

/// max |x_i| (0 for none): nalgebra's `amax` goes through simba's generic
/// SIMD comparisons, several times the cost on this path.
#[inline]
fn max_abs(x: &[f64]) -> f64 {
    x.iter().fold(0.0_f64, |m, &v| m.max(libm::fabs(v)))
}

/// The rotors of bit mask `bits` as flags.
fn rotor_mask(bits: u8) -> [bool; ROTORS] {
    core::array::from_fn(|i| bits & (1 << i) != 0)
}

/// The bit mask of rotor flags.
fn mask_bits(active: &[bool; ROTORS]) -> u8 {
    (0..ROTORS).filter(|&i| active[i]).fold(0, |m, i| m | (1 << i))
}

/// Move `mv`'s pseudo-inverse over the rotors `active`: exact (undamped)
/// when that reaches every Δ the runtime check would accept, otherwise
/// damped (rows made dependent by frozen rotors), the runtime check then
/// deciding per Δ whether the move can go on — the choice the allocator
/// made per call when it solved these systems on the fly.
///
/// Entries below 1e-13 of their column's largest are set to zero. The
/// aircraft's symmetry makes many of them zero exactly (the thrust move
/// tilts nothing, for one); the inverse leaves ~1e-17 of noise there, and a
/// rotor sitting on a tilt limit then looks as if that noise pushed it out:
/// it stops a step at β = 0 and is frozen for nothing, which cost later,
/// lower-priority moves (measured on 10⁵ saturated wrenches). A real entry
/// that small moves the wrench by < 1e-13 of Δ, far inside the 1e-9 the
/// move is held to; the miss is computed from the cleaned columns.
fn move_solve(b: &EffMatrix, mv: &Move, active: &[bool; ROTORS]) -> MoveSolve {
    let columns = |g: &SMatrix<f64, VARS, ROWS>| {
        let mut s = MoveSolve::ZERO;
        for c in 0..mv.count {
            let r = mv.driven[c];
            let col = g.column(r);
            let scale = max_abs(col.as_slice());
            s.g[c] = col.map(|x| if libm::fabs(x) <= 1e-13 * scale { 0.0 } else { x });
            let reached = b * s.g[c];
            s.miss[c] = SVector::<f64, ROWS>::from_fn(|row, _| {
                if mv.rows[row] {
                    reached[row] - if row == r { 1.0 } else { 0.0 }
                } else {
                    0.0
                }
            });
        }
        s
    };
    // |Σ_c Δ_c miss_c| ≤ count·max|miss|·|Δ|: below 1e-9·|Δ| for every Δ.
    let exact = pinv(b, &mv.rows, active, false).map(|g| columns(&g)).filter(|s| {
        let worst = s.miss.iter().fold(0.0_f64, |m, c| m.max(max_abs(c.as_slice())));
        worst * mv.count as f64 <= 1e-9
    });
    match exact {
        Some(s) => MoveSolve { exact: true, ..s },
        // The damped system is positive definite: it always factorises.
        None => pinv(b, &mv.rows, active, true).map_or(MoveSolve::ZERO, |g| columns(&g)),
    }
}

/// Weight of the horizontal components Y in the pseudo-inverse, relative to
/// X. Tilting is the yaw lever (arm L_z); its only other effect, the reaction
/// torque of a tilted rotor on roll (κ ≈ 0.017 m), is weak, and an unweighted
/// minimum-norm solution would spend tilt range on it. 10 keeps yaw on the tilts
/// (the X route to yaw, via κ, costs ~15× more) and roll and pitch on thrust.
pub const TILT_WEIGHT: f64 = 10.0;

/// B with the rows outside `rows` and the rotors outside `active` zeroed,
/// its weighted transpose W⁻¹B_mᵀ, and M = B_m W⁻¹ B_mᵀ (+ λ on the kept rows,
/// 1 on the others, so that M stays invertible).
// Masks and matrix rows share one index: a range loop says that best.
#[allow(clippy::needless_range_loop)]
fn masked_normal(
    b: &EffMatrix,
    rows: &[bool; ROWS],
    active: &[bool; ROTORS],
    damped: bool,
) -> (SMatrix<f64, VARS, ROWS>, SMatrix<f64, ROWS, ROWS>) {
    let mut bm = *b;
    for r in 0..ROWS {
        if !rows[r] {
            bm.row_mut(r).fill(0.0);
        }
    }
    for i in 0..ROTORS {
        if !active[i] {
            bm.column_mut(i).fill(0.0);
            bm.column_mut(ROTORS + i).fill(0.0);
        }
    }
    let mut bw = bm.transpose();
    for i in 0..ROTORS {
        bw.row_mut(ROTORS + i).scale_mut(1.0 / TILT_WEIGHT);
    }
    let mut m = bm * bw;
    let lambda = if damped { 1e-12 * (1.0 + m.diagonal().amax()) } else { 0.0 };
    for r in 0..ROWS {
        m[(r, r)] += if rows[r] { lambda } else { 1.0 };
    }
    (bw, m)
}

/// G = W⁻¹B_mᵀ(B_m W⁻¹B_mᵀ + λI)⁻¹ for the rows `rows` and the rotors
/// `active` of `b`, W = diag(1, …, TILT_WEIGHT, …): G Δ is the weighted
/// minimum-norm v with (B v)_rows = Δ_rows whenever Δ is reachable. With
/// `damped` (λ = 1e-12 of the scale, else 0) it also works when the rows are
/// dependent (frozen rotors), at ~1e-11 of exactness. Callers check that
/// B G Δ meets Δ.
fn pinv(b: &EffMatrix, rows: &[bool; ROWS], active: &[bool; ROTORS], damped: bool) -> Option<SMatrix<f64, VARS, ROWS>> {
    let (bw, m) = masked_normal(b, rows, active, damped);
    Some(bw * m.cholesky()?.inverse())
}

/// Commanded rotor speeds (rad/s) and tilts (rad) of an allocation, for
/// thrust coefficient `k_thrust`; the speeds are clamped to `[w_min, w_max]`
/// (they are inside already unless the rotor is failed, which gets 0).
pub fn actuator_commands(
    alloc: &Allocation,
    k_thrust: f64,
    speed_range: (f64, f64),
    failed: Option<usize>,
) -> ([f64; ROTORS], [f64; ROTORS]) {
    let t = alloc.thrusts();
    let g = alloc.tilts();
    let speeds = core::array::from_fn(|i| {
        if Some(i) == failed {
            0.0
        } else {
            libm::sqrt(t[i] / k_thrust).clamp(speed_range.0, speed_range.1)
        }
    });
    (speeds, g)
}

#[cfg(test)]
mod tests {
    use super::*;

    const HOVER: f64 = 6.25 * 9.81;

    fn fast(failed: Option<usize>) -> FastAllocator {
        let mut a = FastAllocator::from_params(&Params::default()).unwrap();
        a.set_failed(failed).unwrap();
        a
    }

    #[test]
    fn zero_wrench_is_refused_nowhere_and_stays_inside() {
        let a = fast(None);
        let r = a.allocate(&Wrench::zeros()).unwrap();
        // Fz = 0 is below 4·T_min: not deliverable, but inside every limit.
        assert_eq!(r.status, AllocStatus::Saturated);
        assert!(a.violation(&r.v) <= 1e-12);
    }

    #[test]
    fn hover_is_four_equal_untilted_thrusts() {
        let r = fast(None).allocate(&Wrench::new(HOVER, 0.0, 0.0, 0.0)).unwrap();
        assert_eq!(r.status, AllocStatus::Solved);
        for i in 0..ROTORS {
            assert!((r.thrusts()[i] - HOVER / 4.0).abs() < 1e-9);
            assert!(r.tilts()[i].abs() < 1e-12);
        }
    }

    #[test]
    fn effectiveness_rows_follow_eq_3_and_the_geometry() {
        let eff = Effectiveness::from_params(&Params::default()).unwrap();
        for i in 0..ROTORS {
            // r_i × F_i for F_i = (−Y, 0, X) gives Mx = y X, My = −x X, Mz = y Y.
            let r = eff.position(i);
            let mut v = Vars::zeros();
            v[i] = 1.0;
            let w = eff.wrench(&v);
            assert!((w[1] - r[1]).abs() < 1e-15 && (w[2] + r[0]).abs() < 1e-15);
            let mut v = Vars::zeros();
            v[ROTORS + i] = 1.0;
            let w = eff.wrench(&v);
            assert!((w[3] - r[1]).abs() < 1e-15);
        }
    }

    #[test]
    fn pitch_and_roll_limited_by_rotor_failure_are_reported_undelivered() {
        let a = fast(Some(0));
        let r = a.allocate(&Wrench::new(HOVER, 0.0, 0.0, 0.0)).unwrap();
        // With rotor 0 out, Mx + My = −2 L X_2 + κ(tilt terms) ≤ ≈ −2 L T_min:
        // zero roll and pitch torque is ≈ 0.16 N·m per axis out of reach (the
        // tilted rotors' reaction torque wins back a little of it).
        assert_eq!(r.status, AllocStatus::Saturated);
        let lx = 0.4;
        let t_min = 4.0e-5 * 100.0 * 100.0;
        for axis in [1, 2] {
            let short = r.undelivered[axis];
            assert!(short > 0.95 * lx * t_min && short <= lx * t_min + 1e-9, "{short}");
        }
        assert!(r.undelivered[0].abs() < 1e-9 && r.undelivered[3].abs() < 1e-9);
        assert_eq!(r.v[0], 0.0);
        assert_eq!(r.v[ROTORS], 0.0);
    }

    #[test]
    fn nan_wrench_and_bad_failed_rotor_are_typed_errors() {
        let a = fast(None);
        let e = a.allocate(&Wrench::new(HOVER, f64::NAN, 0.0, 0.0)).unwrap_err();
        assert!(matches!(e, Error::Invalid { arg: "wrench", index: Some(1), .. }));
        let e = FastAllocator::from_params(&Params::default()).unwrap().set_failed(Some(4)).unwrap_err();
        assert!(matches!(e, Error::OutOfRange { arg: "failed_rotor", value: 4, .. }));
    }

    #[test]
    fn precomputed_moves_are_the_fresh_solves_of_every_free_set() {
        for failed in [None, Some(0), Some(3)] {
            let a = fast(failed);
            let working = a.working;
            for (k, mv) in MOVES.iter().enumerate() {
                for free in 0..(1u8 << ROTORS) {
                    let active = rotor_mask(free & working);
                    let s = &a.moves[k][free as usize];
                    let g = pinv(a.matrix(), &mv.rows, &active, !s.exact).unwrap();
                    for c in 0..mv.count {
                        let fresh = g.column(mv.driven[c]);
                        assert!((s.g[c] - fresh).amax() <= 1e-12 * (1.0 + fresh.amax()), "move {k} free {free:04b}");
                        // A frozen (or failed) rotor does not move.
                        for i in (0..ROTORS).filter(|&i| !active[i]) {
                            assert_eq!((s.g[c][i], s.g[c][ROTORS + i]), (0.0, 0.0));
                        }
                    }
                    // Exact means it reaches every Δ; with all working rotors
                    // free every move is exact.
                    if s.exact || free & working == working {
                        assert!(s.exact, "move {k} free {free:04b}");
                        assert!(s.miss.iter().all(|m| m.amax() <= 1e-12), "move {k} free {free:04b}");
                    }
                }
            }
        }
    }

    #[test]
    fn the_thrust_move_tilts_nothing_exactly() {
        // By symmetry the Fz move of all four rotors changes X only; the
        // inverse's ~1e-17 of noise in the Y entries is cleaned to zero so
        // that a rotor on its tilt limit is not stopped by it.
        let a = fast(None);
        let g = &a.moves[1][0b1111].g[0];
        for i in 0..ROTORS {
            assert_eq!(g[ROTORS + i], 0.0);
            assert!((g[i] - 0.25).abs() < 1e-15);
        }
        // And a wrench that needs more thrust than the rotors give: every
        // rotor ends at T_max, untilted, exactly on the limit.
        let r = a.allocate(&Wrench::new(200.0, 0.0, 0.0, 0.0)).unwrap();
        assert_eq!(r.status, AllocStatus::Saturated);
        for i in 0..ROTORS {
            assert!((r.thrusts()[i] - a.limits().t_max).abs() < 1e-12, "{:?}", r.thrusts());
            assert_eq!(r.v[ROTORS + i], 0.0);
        }
    }

    #[test]
    fn limits_with_min_above_max_are_refused() {
        let e = Limits::new(5.0, 1.0, 0.2).unwrap_err();
        assert_eq!(e.arg(), "limits.t_min");
        assert!(Limits::new(0.0, 1.0, 1.6).is_err());
        assert!(Limits::new(f64::NAN, 1.0, 0.2).is_err());
    }
}

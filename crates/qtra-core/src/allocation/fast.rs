//! The fast allocator: the no-heap, real-time path of control allocation
//! (`docs/MODEL.md` §3).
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
//!    end of [`Limits`]); when a rotor blocks it, that rotor is frozen and the rest of
//!    the move is redistributed over the others (the redistributed
//!    pseudo-inverse). Every point visited is feasible, so no limit is ever
//!    exceeded; the wrench not delivered is reported.
//!
//! The pseudo-inverses depend only on B, the failed rotor and which rotors
//! are still free, so all of them — three moves × 16 sets of free rotors —
//! are computed at construction and on [`FastAllocator::set_failed`];
//! an allocation only looks them up: no factorisation, no square root or
//! division for a rotor that blocks nothing (what that saves on the
//! saturated path: `BENCHMARKS.md` §6).

use nalgebra::{ArrayStorage, SMatrix, SVector};

use super::{
    check_failed, check_wrench, AllocStatus, Allocation, Allocator, EffMatrix, Effectiveness, Limits, Vars, Wrench,
    ROTORS, ROWS, VARS,
};
use crate::error::Error;
use crate::params::Params;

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
    /// (48 small Cholesky factorisations).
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

impl Allocator for FastAllocator {
    fn set_effectiveness(&mut self, eff: Effectiveness, limits: Limits) -> Result<(), Error> {
        *self = FastAllocator::new(eff, limits, self.failed)?;
        Ok(())
    }

    fn set_failed(&mut self, failed: Option<usize>) -> Result<(), Error> {
        FastAllocator::set_failed(self, failed)
    }

    fn effectiveness(&self) -> &Effectiveness {
        &self.eff
    }

    fn limits(&self) -> &Limits {
        &self.limits
    }

    fn failed(&self) -> Option<usize> {
        self.failed
    }

    #[inline]
    fn allocate(&mut self, wrench: &Wrench) -> Result<Allocation, Error> {
        FastAllocator::allocate(self, wrench)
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
    fn effectiveness_columns_are_the_moments_of_unit_thrusts_at_the_documented_rotors() {
        // docs/MODEL.md §3 written out for Table 1's arms (0.4 m): rotor i at
        // (x, y) = (−σy·L, σx·L), spin s. A unit X_i (thrust along Z^b) gives
        // Fz = 1, r × F = (y, −x, 0) and the drag torque −s·κ about Z^b; a unit
        // Y_i (thrust along −X^b) gives Fx = −1, r × F = (0, 0, y) and the drag
        // torque +s·κ about X^b (κ = k_Q/k_T).
        let p = Params::default();
        let kappa = p.k_torque / p.k_thrust;
        let at = [(-0.4, 0.4), (-0.4, -0.4), (0.4, -0.4), (0.4, 0.4)]; // aft-left, aft-right, fwd-right, fwd-left
        let spin = [1.0, -1.0, 1.0, -1.0];
        let eff = Effectiveness::from_params(&p).unwrap();
        for i in 0..ROTORS {
            let (x, y) = at[i];
            assert_eq!(eff.position(i), crate::Vec3::new(x, y, 0.0));
            let mut v = Vars::zeros();
            v[i] = 1.0;
            let w = eff.wrench(&v);
            let want = [1.0, y, -x, -spin[i] * kappa];
            assert!((0..4).all(|r| (w[r] - want[r]).abs() < 1e-15), "X_{i}: {w:?} vs {want:?}");
            assert_eq!(eff.horizontal_force(&v), 0.0);
            let mut v = Vars::zeros();
            v[ROTORS + i] = 1.0;
            let w = eff.wrench(&v);
            let want = [0.0, spin[i] * kappa, 0.0, y];
            assert!((0..4).all(|r| (w[r] - want[r]).abs() < 1e-15), "Y_{i}: {w:?} vs {want:?}");
            assert_eq!(eff.horizontal_force(&v), -1.0);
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

//! The conditions under which each law's own stability analysis holds
//! (`docs/MODEL.md` §5, "Stability conditions"), declared beside the law's
//! gains table and evaluated at a gain set for stated [`Assumptions`] about
//! the plant. The tuner keeps to them (`qtra-tune`), so that a tuned
//! controller is the controller its name says.

use crate::params::Params;
use crate::scenario::Psi;
use crate::Vec3;

/// What an analysis assumes of the plant, per channel (roll, pitch, yaw).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Assumptions {
    /// D: a bound on the composite disturbance |ℜ_k| the switching term must
    /// dominate, rad/s².
    pub disturbance: Vec3,
    /// L: a bound on |dℜ_k/dt|, rad/s³ (super-twisting's Lipschitz constant).
    pub disturbance_rate: Vec3,
}

impl Assumptions {
    /// The worst of the paper's four cases, Case 3, for the aircraft `params`:
    /// D = |a| + |b| of Ψ(t) plus what the 10 % inertia mismatch makes of the
    /// largest command, (1 − 1/1.1)·u_max/I_kk (the gyroscopic part of the
    /// mismatch is second order at these rates and left out); L = |a|·ω, the
    /// slope of Ψ's sine. Ψ's step at t_b has no finite slope: no L covers
    /// it, so a super-twisting loop loses its 2-sliding there and has to
    /// re-converge — its analysis holds between the step and after it, not
    /// across it.
    pub fn paper_cases(params: &Params) -> Assumptions {
        let psi = Psi::CASE3;
        let i = params.inertia;
        let accel = Vec3::new(params.u_max[0] / i.ixx, params.u_max[1] / i.iyy, params.u_max[2] / i.izz);
        let mismatch = 1.0 - 1.0 / 1.1;
        Assumptions {
            disturbance: psi.a.abs() + psi.b.abs() + accel * mismatch,
            disturbance_rate: psi.a.abs() * psi.omega,
        }
    }
}

/// One condition at one gain set: it holds when `lhs > rhs` (`lhs ≥ rhs`
/// where the source's inequality is not strict).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Condition {
    /// What must hold, in the law's symbols (`"η > D"`).
    pub name: &'static str,
    /// Where the condition comes from.
    pub source: &'static str,
    /// The channel (0 roll, 1 pitch, 2 yaw).
    pub channel: usize,
    /// The left-hand side at these gains.
    pub lhs: f64,
    /// The right-hand side at these gains and assumptions.
    pub rhs: f64,
    /// `lhs > rhs` (true) or `lhs ≥ rhs` (false).
    pub strict: bool,
}

impl Condition {
    /// `lhs > rhs`, or `lhs ≥ rhs` when not strict (false for NaN).
    pub fn holds(&self) -> bool {
        if self.strict {
            self.lhs > self.rhs
        } else {
            self.lhs >= self.rhs
        }
    }

    /// How far it is from holding, relative to the scale of its sides: 0 when
    /// it holds, else (rhs − lhs) / max(|lhs|, |rhs|, 1e-12); +∞ when a side is not
    /// finite (NaN gains, or no gain that can satisfy it).
    pub fn violation(&self) -> f64 {
        if self.holds() {
            0.0
        } else if !(self.lhs.is_finite() && self.rhs.is_finite()) {
            f64::INFINITY
        } else {
            (self.rhs - self.lhs) / self.lhs.abs().max(self.rhs.abs()).max(1e-12)
        }
    }
}

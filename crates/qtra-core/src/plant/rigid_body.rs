//! The rigid-body tilt-rotor plant of `docs/MODEL.md` §3: what the paper's
//! small-angle model of eq (9)–(13) linearises away, as the truth the
//! controllers face.
//!
//! State (14): Euler angles (φ, θ, ψ), body rates ω = (p, q, r), rotor
//! speeds ω_1..ω_4, tilts γ_1..γ_4.
//!
//! ```text
//! φ̇ = p + (q sinφ + r cosφ) tanθ                       Euler kinematics
//! θ̇ = q cosφ − r sinφ
//! ψ̇ = (q sinφ + r cosφ) / cosθ
//! ω̇ = I⁻¹(τ − ω × Iω) + d(t)                           eq (5)–(8), full tensor
//! τ = rows Mx, My, Mz of B·v,  v = [T_i cosγ_i; T_i sinγ_i],  T_i = k_T ω_i²
//! ω̇_i = (ω_i,cmd − ω_i) / τ_motor                       motor lag
//! γ̇_i = clamp((γ_i,cmd − γ_i) / τ_servo, ±γ̇_max)        servo lag, rate limit
//! ```
//!
//! B is the effectiveness of [`crate::allocation`] (rotor geometry, eq (3)
//! with one tilt per rotor, reaction torque k_Q ω² about each tilted axis).
//! d(t) is the external disturbance (rad/s², the scenario's, passed in with
//! each step at the RK4 stage times) and I the scenario's scaled inertia, as
//! for the nominal plant.
//!
//! Each step holds the controller's torque u and turns it into actuator
//! commands through the plant's [`Allocator`] — the fast allocator (the
//! real-time path) unless another is given, e.g. `qtra-alloc`'s SOCP — with
//! the wrench
//! [Fz, u_1, u_2, u_3], Fz = m·g / (cosφ·cosθ) (altitude hold: the vertical
//! component of the thrust balances gravity; cosφ·cosθ is floored at 0.5).
//! The commands are inside the limits, so speed and angle limits hold; the
//! servo rate limit acts in the dynamics. Translation is not simulated: the
//! plant is the attitude of a hovering aircraft, and the allocation keeps the
//! net horizontal force at zero.
//!
//! **Rotor inertia** (J_r = `Params::rotor_inertia`, 0 by default): rotor i's
//! angular momentum h_i = J_r·s_i·ω_i·a_i about its tilted axis
//! a_i = (−sin γ_i, 0, cos γ_i) adds to the body's, so the torque on the body
//! gains −ω × Σh_i (gyroscopic) and −Σḣ_i, ḣ_i = J_r·s_i·(ω̇_i·a_i +
//! ω_i·γ̇_i·∂a_i/∂γ) (spin-up reaction and tilt precession), with ω̇_i and γ̇_i
//! the actuator rates of the same RK4 stage:
//!
//! ```text
//! I ω̇ = τ − ω × (Iω + Σh_i) − Σḣ_i
//! ```
//!
//! τ's drag term −s_i·k_Q·ω_i²·a_i is the aerodynamic torque on the rotor,
//! passed to the body through the motor; the motor torque itself is
//! internal. With J_r = 0 the extra term is skipped and the plant is exactly
//! the one above.
//!
//! A failed rotor (see [`RigidBodyPlant::fail_rotor`]) produces no thrust
//! from then on; the allocator is told and redistributes over the other three.
//! The scenario's [`RotorFault`] schedules one mid-flight: `Failed` is that
//! (detected) failure, `Stuck` a motor frozen at its speed and tilt that
//! nothing detects, so the allocation keeps counting on it.

use nalgebra::SVector;

use crate::allocation::{
    actuator_commands, AllocStatus, Allocator, Effectiveness, FastAllocator, Limits, Vars, Wrench, ROTORS, SPIN,
};
use crate::error::Error;
use crate::integrate::{rk4_step, Dynamics};
use crate::model::{interleave, NominalModel};
use crate::params::Params;
use crate::scenario::{RotorFault, RotorFaultKind, Scenario, Stages};
use crate::{State, Vec3};

use super::{stage_picker, Actuators, Plant};

/// The 14-state [φ, θ, ψ, p, q, r, ω_1..ω_4, γ_1..γ_4].
pub type RigidBodyState = SVector<f64, 14>;
/// Actuator commands held over a step: [ω_cmd (rad/s) ×4, γ_cmd (rad) ×4].
pub type Commands = SVector<f64, 8>;

const SPEED: usize = 6;
const TILT: usize = 10;

/// Euler rates (φ̇, θ̇, ψ̇) from body rates ω at angles φ, θ. cosθ is kept
/// away from 0 (the kinematics' singularity, far from any case here).
#[inline]
pub fn euler_rates(phi: f64, theta: f64, omega: &Vec3) -> Vec3 {
    let (sp, cp) = libm::sincos(phi);
    let ct = guard_cos(libm::cos(theta));
    let tt = libm::sin(theta) / ct;
    let (p, q, r) = (omega[0], omega[1], omega[2]);
    let a = q * sp + r * cp;
    Vec3::new(p + a * tt, q * cp - r * sp, a / ct)
}

/// Body rates ω from Euler rates: the inverse of [`euler_rates`].
#[inline]
pub fn body_rates(phi: f64, theta: f64, rates: &Vec3) -> Vec3 {
    let (sp, cp) = libm::sincos(phi);
    let (st, ct) = libm::sincos(theta);
    let (pd, td, yd) = (rates[0], rates[1], rates[2]);
    Vec3::new(pd - yd * st, td * cp + yd * sp * ct, -td * sp + yd * cp * ct)
}

#[inline]
fn guard_cos(c: f64) -> f64 {
    if libm::fabs(c) < 1e-6 {
        if c < 0.0 {
            -1e-6
        } else {
            1e-6
        }
    } else {
        c
    }
}

/// ẋ of the rigid body and its actuators, for [`rk4_step`].
pub struct RigidBodyDynamics<'a, F: Fn(f64) -> Vec3> {
    /// The plant's inertia (with any mismatch), as f and Γ.
    pub model: &'a NominalModel,
    /// Rotor geometry.
    pub eff: &'a Effectiveness,
    /// k_T, N/(rad/s)².
    pub k_thrust: f64,
    /// Motor time constant, s.
    pub motor_tau: f64,
    /// Servo time constant, s.
    pub servo_tau: f64,
    /// Servo rate limit, rad/s.
    pub tilt_rate_max: f64,
    /// A rotor that produces no thrust.
    pub failed: Option<usize>,
    /// J_r, each rotor's inertia about its spin axis, kg·m² (0: no rotor
    /// gyroscopic, spin-up or precession torque).
    pub rotor_inertia: f64,
    /// d(t), rad/s², at the RK4 stage times.
    pub disturbance: F,
}

impl<F: Fn(f64) -> Vec3> RigidBodyDynamics<'_, F> {
    /// The thrust components v = [X; Y] of state `x`.
    #[inline]
    pub fn thrust_components(&self, x: &RigidBodyState) -> Vars {
        let mut v = Vars::zeros();
        for i in 0..ROTORS {
            if Some(i) == self.failed {
                continue;
            }
            let w = x[SPEED + i];
            let t = self.k_thrust * w * w;
            let (s, c) = libm::sincos(x[TILT + i]);
            v[i] = t * c;
            v[ROTORS + i] = t * s;
        }
        v
    }

    /// The torque the spinning rotors put on the body, besides their thrust
    /// and drag (`docs/MODEL.md` §3): with h_i = J_r·s_i·ω_i·a_i(γ_i) each
    /// rotor's angular momentum in body axes,
    /// −ω × Σh_i (gyroscopic) − Σ J_r·s_i·(ω̇_i·a_i + ω_i·γ̇_i·∂a_i/∂γ)
    /// (spin-up and tilt precession), from this state's rotor speeds and
    /// tilts and their rates `dx`. A failed rotor carries no momentum.
    #[inline]
    pub fn rotor_torque(&self, x: &RigidBodyState, dx: &RigidBodyState) -> Vec3 {
        let omega = Vec3::new(x[3], x[4], x[5]);
        let mut h = Vec3::zeros();
        let mut h_dot = Vec3::zeros();
        for i in 0..ROTORS {
            if Some(i) == self.failed {
                continue;
            }
            let (sg, cg) = libm::sincos(x[TILT + i]);
            // a_i = (−sin γ, 0, cos γ); ∂a_i/∂γ = (−cos γ, 0, −sin γ).
            let axis = Vec3::new(-sg, 0.0, cg);
            let turn = Vec3::new(-cg, 0.0, -sg);
            let js = self.rotor_inertia * SPIN[i];
            let (w, w_dot, g_dot) = (x[SPEED + i], dx[SPEED + i], dx[TILT + i]);
            h += axis * (js * w);
            h_dot += axis * (js * w_dot) + turn * (js * w * g_dot);
        }
        -omega.cross(&h) - h_dot
    }
}

impl<F: Fn(f64) -> Vec3> Dynamics<14> for RigidBodyDynamics<'_, F> {
    type Input = Commands;

    #[inline]
    fn derivative(&self, t: f64, x: &RigidBodyState, cmd: &Commands) -> RigidBodyState {
        let omega = Vec3::new(x[3], x[4], x[5]);
        let angles = euler_rates(x[0], x[1], &omega);
        let mut dx = RigidBodyState::zeros();
        // The actuators first: the rotor torque needs their rates.
        for i in 0..ROTORS {
            dx[SPEED + i] = (cmd[i] - x[SPEED + i]) / self.motor_tau;
            let rate = (cmd[ROTORS + i] - x[TILT + i]) / self.servo_tau;
            dx[TILT + i] = rate.clamp(-self.tilt_rate_max, self.tilt_rate_max);
        }
        let w = self.eff.wrench(&self.thrust_components(x));
        let mut torque = Vec3::new(w[1], w[2], w[3]);
        if self.rotor_inertia != 0.0 {
            torque += self.rotor_torque(x, &dx);
        }
        let acc = self.model.angular_acceleration(&omega, &torque, &(self.disturbance)(t));
        dx[0] = angles[0];
        dx[1] = angles[1];
        dx[2] = angles[2];
        dx[3] = acc[0];
        dx[4] = acc[1];
        dx[5] = acc[2];
        dx
    }
}

/// The rigid-body tilt-rotor as a [`Plant`], its torque command allocated
/// by `A` (the fast allocator by default).
#[derive(Debug, Clone)]
pub struct RigidBodyPlant<A: Allocator = FastAllocator> {
    params: Params,
    model: NominalModel,
    eff: Effectiveness,
    allocator: A,
    /// The scenario's scheduled rotor fault.
    rotor_fault: Option<RotorFault>,
    failed: Option<usize>,
    x: RigidBodyState,
    cmd: Commands,
    last: Option<Actuators>,
    /// The scheduled rotor fault has struck (it lasts to the end of the run).
    rotor_fault_on: bool,
    /// A stuck rotor and the speed (rad/s) and tilt (rad) it is stuck at.
    stuck: Option<(usize, f64, f64)>,
}

impl RigidBodyPlant {
    /// The aircraft of `params` in `scenario`: the scenario's inertia scaling,
    /// disturbance and initial state; actuators start at the hover trim. The
    /// fast allocator flies it.
    pub fn new(params: &Params, scenario: &Scenario) -> Result<Self, Error> {
        params.validate()?;
        scenario.validate()?;
        let allocator = FastAllocator::from_params(params)?;
        RigidBodyPlant::with_allocator(params, scenario, allocator)
    }
}

impl<A: Allocator> RigidBodyPlant<A> {
    /// [`RigidBodyPlant::new`] flown by `allocator`. The plant owns the
    /// truth: an allocator set up for another aircraft is given this one's
    /// effectiveness and limits, and a failed rotor is restored.
    pub fn with_allocator(params: &Params, scenario: &Scenario, mut allocator: A) -> Result<Self, Error> {
        params.validate()?;
        scenario.validate()?;
        let inertia = params.inertia.scaled_diagonal(scenario.plant_inertia_scale);
        inertia.validate()?;
        let (eff, limits) = (Effectiveness::from_params(params)?, Limits::from_params(params)?);
        if *allocator.effectiveness() != eff || *allocator.limits() != limits {
            allocator.set_effectiveness(eff, limits)?;
        }
        if allocator.failed().is_some() {
            allocator.set_failed(None)?;
        }
        let mut plant = RigidBodyPlant {
            params: *params,
            model: NominalModel::new(inertia),
            eff: *allocator.effectiveness(),
            allocator,
            rotor_fault: scenario.rotor_fault,
            failed: None,
            x: RigidBodyState::zeros(),
            cmd: Commands::zeros(),
            last: None,
            rotor_fault_on: false,
            stuck: None,
        };
        plant.reset(&scenario.x0);
        Ok(plant)
    }

    /// Rotor `failed` stops producing thrust from now on (or, with `None`,
    /// all four work again); the allocator is told and redistributes.
    pub fn fail_rotor(&mut self, failed: Option<usize>) -> Result<(), Error> {
        self.allocator.set_failed(failed)?;
        self.failed = failed;
        Ok(())
    }

    /// The failed rotor, if any.
    pub fn failed(&self) -> Option<usize> {
        self.failed
    }

    /// The full 14-state.
    pub fn state(&self) -> &RigidBodyState {
        &self.x
    }

    /// The plant's own inertia model (with any mismatch).
    pub fn model(&self) -> &NominalModel {
        &self.model
    }

    /// The allocator that flies the plant.
    pub fn allocator(&self) -> &A {
        &self.allocator
    }

    /// Body rates ω = (p, q, r), rad/s.
    pub fn body_rates(&self) -> Vec3 {
        Vec3::new(self.x[3], self.x[4], self.x[5])
    }

    /// Rotor speeds, rad/s.
    pub fn rotor_speeds(&self) -> [f64; ROTORS] {
        core::array::from_fn(|i| self.x[SPEED + i])
    }

    /// Tilts, rad.
    pub fn tilts(&self) -> [f64; ROTORS] {
        core::array::from_fn(|i| self.x[TILT + i])
    }

    /// The wrench [Fz, Mx, My, Mz] the actuators produce now.
    pub fn wrench(&self) -> Wrench {
        self.eff.wrench(&self.dynamics(0.0, 0.0, &[Vec3::zeros(); 3]).thrust_components(&self.x))
    }

    /// The collective thrust that holds altitude at the current attitude, N.
    pub fn hover_thrust(&self) -> f64 {
        let c = (libm::cos(self.x[0]) * libm::cos(self.x[1])).max(0.5);
        self.params.mass * self.params.g / c
    }

    /// The scheduled rotor fault, if it strikes at `t`.
    fn strike(&mut self, t: f64) {
        let Some(RotorFault { kind, rotor, start }) = self.rotor_fault else { return };
        if self.rotor_fault_on || t < start {
            return;
        }
        self.rotor_fault_on = true;
        match kind {
            // The index was validated with the scenario.
            RotorFaultKind::Failed => {
                let _ = self.fail_rotor(Some(rotor));
            }
            RotorFaultKind::Stuck => self.stuck = Some((rotor, self.x[SPEED + rotor], self.x[TILT + rotor])),
        }
    }

    /// The dynamics over one step from `t` of length `h` under ℜ `stages`.
    fn dynamics<'s>(&'s self, t: f64, h: f64, stages: &'s Stages) -> RigidBodyDynamics<'s, impl Fn(f64) -> Vec3 + 's> {
        RigidBodyDynamics {
            model: &self.model,
            eff: &self.eff,
            k_thrust: self.params.k_thrust,
            motor_tau: self.params.motor_tau,
            servo_tau: self.params.servo_tau,
            tilt_rate_max: self.params.tilt_rate_max,
            failed: self.failed,
            rotor_inertia: self.params.rotor_inertia,
            disturbance: stage_picker(t, h, stages),
        }
    }

    /// Allocates wrench [Fz, u]; on success the commands change, on a
    /// non-finite u they are held.
    fn allocate(&mut self, u: &Vec3) -> Option<Actuators> {
        let wrench = Wrench::new(self.hover_thrust(), u[0], u[1], u[2]);
        let alloc = self.allocator.allocate(&wrench).ok()?;
        let p = &self.params;
        let (speeds, tilts) =
            actuator_commands(&alloc, p.k_thrust, (p.rotor_speed_min, p.rotor_speed_max), self.failed);
        for i in 0..ROTORS {
            self.cmd[i] = speeds[i];
            self.cmd[ROTORS + i] = tilts[i];
        }
        Some(Actuators {
            rotor_speed: self.rotor_speeds(),
            tilt: self.tilts(),
            rotor_speed_cmd: speeds,
            tilt_cmd: tilts,
            wrench: wrench.into(),
            undelivered: alloc.undelivered.into(),
            status: alloc.status,
        })
    }
}

impl<A: Allocator> RigidBodyPlant<A> {
    /// Advances from `t` by `h` with the actuator commands `speeds` (rad/s)
    /// and `tilts` (rad) held, bypassing the allocation (a learner flying the
    /// actuators directly, `qtra.gym`'s `action="actuators"`). Commands are
    /// clamped to the rotor-speed and tilt limits; a non-finite one holds
    /// that actuator's previous command. The lags, the servo rate limit and
    /// a scheduled rotor fault act as in [`Plant::step`]. The step's record
    /// has the wrench the commands produce once reached as `wrench`, nothing
    /// undelivered and status `Solved`: nothing was asked that they do not
    /// give.
    pub fn step_commands(
        &mut self,
        t: f64,
        speeds: &[f64; ROTORS],
        tilts: &[f64; ROTORS],
        h: f64,
        disturbance: &Stages,
    ) {
        self.strike(t);
        let p = &self.params;
        for i in 0..ROTORS {
            if speeds[i].is_finite() {
                self.cmd[i] = speeds[i].clamp(p.rotor_speed_min, p.rotor_speed_max);
            }
            if tilts[i].is_finite() {
                self.cmd[ROTORS + i] = tilts[i].clamp(-p.tilt_max, p.tilt_max);
            }
        }
        let mut reached = self.x;
        for i in 0..ROTORS {
            reached[SPEED + i] = self.cmd[i];
            reached[TILT + i] = self.cmd[ROTORS + i];
        }
        let wrench = self.eff.wrench(&self.dynamics(t, h, disturbance).thrust_components(&reached));
        self.last = Some(Actuators {
            rotor_speed: self.rotor_speeds(),
            tilt: self.tilts(),
            rotor_speed_cmd: core::array::from_fn(|i| self.cmd[i]),
            tilt_cmd: core::array::from_fn(|i| self.cmd[ROTORS + i]),
            wrench: wrench.into(),
            undelivered: [0.0; 4],
            status: AllocStatus::Solved,
        });
        self.fly(t, h, disturbance);
    }

    /// RK4 over the step with the held commands (a stuck rotor keeps its own).
    fn fly(&mut self, t: f64, h: f64, disturbance: &Stages) {
        if let Some((i, speed, tilt)) = self.stuck {
            // The motor ignores its command (the record keeps what was asked).
            self.cmd[i] = speed;
            self.cmd[ROTORS + i] = tilt;
        }
        let x = rk4_step(&self.dynamics(t, h, disturbance), t, &self.x, &self.cmd, h);
        self.x = x;
    }
}

impl<A: Allocator> Plant for RigidBodyPlant<A> {
    #[inline]
    fn attitude(&self) -> State {
        let rates = euler_rates(self.x[0], self.x[1], &self.body_rates());
        interleave(&Vec3::new(self.x[0], self.x[1], self.x[2]), &rates)
    }

    #[inline]
    fn step(&mut self, t: f64, u: &Vec3, h: f64, disturbance: &Stages) {
        self.strike(t);
        self.last = self.allocate(u).or(self.last);
        self.fly(t, h, disturbance);
    }

    /// Attitude from `x0` (Euler rates turned into body rates), actuators at
    /// the hover trim of that attitude.
    fn reset(&mut self, x0: &State) {
        if self.rotor_fault_on {
            // Undo the scheduled fault: the run starts healthy again.
            if let Some(RotorFault { kind: RotorFaultKind::Failed, .. }) = self.rotor_fault {
                let _ = self.fail_rotor(None);
            }
            self.rotor_fault_on = false;
            self.stuck = None;
        }
        let (phi, theta, psi) = (x0[0], x0[2], x0[4]);
        let omega = body_rates(phi, theta, &Vec3::new(x0[1], x0[3], x0[5]));
        self.x = RigidBodyState::zeros();
        self.x[0] = phi;
        self.x[1] = theta;
        self.x[2] = psi;
        self.x[3] = omega[0];
        self.x[4] = omega[1];
        self.x[5] = omega[2];
        self.cmd = Commands::zeros();
        let _ = self.allocate(&Vec3::zeros());
        for i in 0..ROTORS {
            self.x[SPEED + i] = self.cmd[i];
            self.x[TILT + i] = self.cmd[ROTORS + i];
        }
        self.last = None;
    }

    /// Half the faster actuator time constant (10 ms with the defaults, under
    /// the nominal plant's 20 ms): RK4 on the lag ẋ = −x/τ is stable to
    /// h = 2.78τ, but the held commands and the servo rate limit are only
    /// resolved with h ≤ τ/2.
    fn max_dt(&self) -> f64 {
        (0.5 * self.params.motor_tau.min(self.params.servo_tau)).min(0.02)
    }

    fn actuators(&self) -> Option<Actuators> {
        self.last
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{ScenarioKind, CALM};
    use proptest::prelude::*;

    fn plant() -> RigidBodyPlant {
        RigidBodyPlant::new(&Params::default(), &Scenario::new(ScenarioKind::Step)).unwrap()
    }

    #[test]
    fn at_rest_with_zero_torque_it_stays_at_rest() {
        let mut p = plant();
        for k in 0..2000 {
            p.step(k as f64 * 1e-3, &Vec3::zeros(), 1e-3, &CALM);
        }
        assert!(p.attitude().amax() < 1e-12, "{:?}", p.attitude());
    }

    #[test]
    fn hover_trim_balances_gravity_and_torque() {
        let p = plant();
        let w = p.wrench();
        assert!((w[0] - 6.25 * 9.81).abs() < 1e-9);
        assert!(w.fixed_rows::<3>(1).amax() < 1e-12);
    }

    #[test]
    fn a_roll_torque_reaches_the_body_after_the_motor_lag() {
        let mut p = plant();
        let u = Vec3::new(2.0, 0.0, 0.0);
        let tau = Params::default().motor_tau; // 20 ms
        let mut produced = [0.0; 201];
        for (k, m) in produced.iter_mut().enumerate().skip(1) {
            p.step((k - 1) as f64 * 1e-3, &u, 1e-3, &CALM);
            *m = p.wrench()[1];
        }
        // The rotor speeds follow their commands with the first-order lag τ, and
        // the torque with them: a fraction of it after one step, ≈ 1 − e⁻¹ of
        // it after τ (thrust is ∝ ω², so only roughly), all of it after 10 τ.
        assert!(produced[1] < 0.1 * 2.0, "{}", produced[1]);
        let at_tau = produced[(tau / 1e-3).round() as usize] / 2.0;
        assert!((0.5..0.75).contains(&at_tau), "{at_tau}");
        assert!(produced.windows(2).all(|w| w[1] >= w[0] - 1e-12), "not monotone");
        assert!((produced[200] - 2.0).abs() < 1e-3, "{}", produced[200]);
        assert!(p.attitude()[1] > 0.0);
    }

    #[test]
    fn a_failed_rotor_makes_no_thrust_and_the_others_take_over() {
        let mut p = plant();
        p.fail_rotor(Some(0)).unwrap();
        for k in 0..500 {
            p.step(k as f64 * 1e-3, &Vec3::new(-0.5, -0.5, 0.0), 1e-3, &CALM);
        }
        let w = p.wrench();
        // Deliverable (Mx + My ≤ −0.32 N·m): hover and the torque are met.
        // (the attitude moves, and Fz follows it through the motor lag)
        assert!((w[0] - p.hover_thrust()).abs() < 0.05, "{w:?}");
        assert!((w[1] + 0.5).abs() < 1e-3 && (w[2] + 0.5).abs() < 1e-3, "{w:?}");
        assert_eq!(p.actuators().unwrap().rotor_speed_cmd[0], 0.0);
        assert!(p.fail_rotor(Some(7)).is_err());
    }

    #[test]
    fn an_allocator_set_up_for_another_aircraft_is_given_this_one() {
        let other = Params { arm: Vec3::new(0.3, 0.3, 0.3), ..Params::default() };
        let mut allocator = FastAllocator::from_params(&other).unwrap();
        allocator.set_failed(Some(2)).unwrap();
        let p =
            RigidBodyPlant::with_allocator(&Params::default(), &Scenario::new(ScenarioKind::Step), allocator).unwrap();
        assert_eq!(*p.allocator().effectiveness(), Effectiveness::from_params(&Params::default()).unwrap());
        assert_eq!(p.allocator().failed(), None);
        // And it then flies as the plant built with its own allocator does.
        let (mut a, mut b) = (p, plant());
        for k in 0..300 {
            a.step(k as f64 * 1e-3, &Vec3::new(0.5, -0.3, 0.2), 1e-3, &CALM);
            b.step(k as f64 * 1e-3, &Vec3::new(0.5, -0.3, 0.2), 1e-3, &CALM);
        }
        assert_eq!(a.state(), b.state());
    }

    #[test]
    fn max_dt_resolves_the_actuator_lags() {
        assert_eq!(plant().max_dt(), 0.01);
    }

    proptest! {
        #[test]
        fn euler_and_body_rates_round_trip(
            phi in -1.2f64..1.2, theta in -1.2f64..1.2,
            p in -3.0f64..3.0, q in -3.0f64..3.0, r in -3.0f64..3.0,
        ) {
            let w = Vec3::new(p, q, r);
            let back = body_rates(phi, theta, &euler_rates(phi, theta, &w));
            prop_assert!((back - w).amax() < 1e-9 * (1.0 + w.amax()));
        }

        #[test]
        fn reset_reproduces_the_attitude_state(
            x in proptest::array::uniform6(-0.5f64..0.5),
        ) {
            let mut pl = plant();
            let x0 = State::from(x);
            pl.reset(&x0);
            prop_assert!((pl.attitude() - x0).amax() < 1e-12);
        }
    }
}

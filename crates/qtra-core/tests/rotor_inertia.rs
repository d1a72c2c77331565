//! The rotors' own inertia in the truth plant (`docs/MODEL.md` §3): the
//! angular momentum of body plus rotors is conserved when only internal
//! (motor) torques act, a rotor's spin-up reaction on the body is equal and
//! opposite to the torque that spins it up, and J_r = 0 is the plant without
//! the term, bit for bit.

use qtra_core::allocation::{Effectiveness, SPIN};
use qtra_core::integrate::{rk4_step, Dynamics};
use qtra_core::model::NominalModel;
use qtra_core::params::Params;
use qtra_core::plant::{RigidBodyDynamics, RigidBodyState};
use qtra_core::{Mat3, Vec3};

const J_R: f64 = 2.5e-4;

fn dynamics<'a>(
    model: &'a NominalModel,
    eff: &'a Effectiveness,
    k_thrust: f64,
    rotor_inertia: f64,
) -> RigidBodyDynamics<'a, impl Fn(f64) -> Vec3> {
    let p = Params::default();
    RigidBodyDynamics {
        model,
        eff,
        k_thrust,
        motor_tau: p.motor_tau,
        servo_tau: p.servo_tau,
        tilt_rate_max: p.tilt_rate_max,
        failed: None,
        rotor_inertia,
        disturbance: |_| Vec3::zeros(),
    }
}

/// Body → inertial rotation of the ZYX Euler angles (φ, θ, ψ).
fn rotation(phi: f64, theta: f64, psi: f64) -> Mat3 {
    let (sf, cf) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    let (ss, cs) = psi.sin_cos();
    let rz = Mat3::new(cs, -ss, 0.0, ss, cs, 0.0, 0.0, 0.0, 1.0);
    let ry = Mat3::new(ct, 0.0, st, 0.0, 1.0, 0.0, -st, 0.0, ct);
    let rx = Mat3::new(1.0, 0.0, 0.0, 0.0, cf, -sf, 0.0, sf, cf);
    rz * ry * rx
}

/// Angular momentum of body plus rotors in inertial axes.
fn momentum(x: &RigidBodyState, inertia: &Mat3, j_r: f64) -> Vec3 {
    let omega = Vec3::new(x[3], x[4], x[5]);
    let mut h = inertia * omega;
    for i in 0..4 {
        let g = x[10 + i];
        h += Vec3::new(-g.sin(), 0.0, g.cos()) * (j_r * SPIN[i] * x[6 + i]);
    }
    rotation(x[0], x[1], x[2]) * h
}

/// Drift of the total angular momentum over 2 s of rotors spinning up and
/// down and tilting while the body tumbles, with no thrust (k_T = 0, so no
/// external torque: the motors' torques are internal).
fn drift(j_r_in_dynamics: f64) -> f64 {
    let p = Params::default();
    let model = NominalModel::new(p.inertia);
    let eff = Effectiveness::from_params(&p).unwrap();
    let dyn_ = dynamics(&model, &eff, 0.0, j_r_in_dynamics);
    let mut x = RigidBodyState::zeros();
    x[0] = 0.1;
    x[1] = -0.05;
    x[3] = 0.3;
    x[4] = -0.2;
    x[5] = 0.5;
    for i in 0..4 {
        x[6 + i] = 400.0;
    }
    let h0 = momentum(&x, &p.inertia.matrix(), J_R);
    let mut worst: f64 = 0.0;
    let h = 1e-3;
    for k in 0..2000 {
        let t = k as f64 * h;
        let mut cmd = <RigidBodyDynamics<'_, fn(f64) -> Vec3> as Dynamics<14>>::Input::zeros();
        for i in 0..4 {
            // Speeds 200–800 rad/s and tilts ±0.2 rad, each rotor its own phase.
            let ph = i as f64 * 1.3;
            cmd[i] = 500.0 + 300.0 * (4.0 * t + ph).sin();
            cmd[4 + i] = 0.2 * (3.0 * t + 2.0 * ph).sin();
        }
        x = rk4_step(&dyn_, t, &x, &cmd, h);
        let d = (momentum(&x, &p.inertia.matrix(), J_R) - h0).norm();
        worst = worst.max(d);
    }
    worst / h0.norm()
}

#[test]
fn body_and_rotor_angular_momentum_is_conserved_when_the_motor_torques_are_internal() {
    let with = drift(J_R);
    assert!(with < 1e-9, "relative drift {with:e}");
    // The check can fail: leave the rotors' momentum out of the dynamics and
    // the total is far from conserved.
    let without = drift(0.0);
    assert!(without > 1e3 * with.max(1e-12), "without the rotor term: {without:e}");
}

#[test]
fn a_rotor_spinning_up_pushes_the_body_back_with_the_torque_that_spins_it() {
    let p = Params::default();
    let model = NominalModel::new(p.inertia);
    let eff = Effectiveness::from_params(&p).unwrap();
    // No thrust, so no drag: the motor torque is J_r·ω̇_i exactly.
    let dyn_ = dynamics(&model, &eff, 0.0, J_R);
    for rotor in 0..4 {
        for tilt in [0.0, 0.15, -0.2] {
            let mut x = RigidBodyState::zeros();
            let mut cmd = <RigidBodyDynamics<'_, fn(f64) -> Vec3> as Dynamics<14>>::Input::zeros();
            for i in 0..4 {
                x[6 + i] = 500.0;
                cmd[i] = 500.0;
                x[10 + i] = tilt;
                cmd[4 + i] = tilt;
            }
            cmd[rotor] = 700.0; // only this rotor accelerates
            let dx = dyn_.derivative(0.0, &x, &cmd);
            let w_dot = dx[6 + rotor];
            assert!(w_dot > 0.0);
            let motor = Vec3::new(-tilt.sin(), 0.0, tilt.cos()) * (J_R * SPIN[rotor] * w_dot);
            let body = p.inertia.matrix() * Vec3::new(dx[3], dx[4], dx[5]);
            assert!((body + motor).norm() < 1e-12 * motor.norm(), "rotor {rotor} tilt {tilt}: {body:?} vs {motor:?}");
        }
    }
}

#[test]
fn zero_rotor_inertia_is_the_plant_without_the_term_bit_for_bit() {
    let p = Params::default();
    let model = NominalModel::new(p.inertia);
    let eff = Effectiveness::from_params(&p).unwrap();
    let dyn_ = dynamics(&model, &eff, p.k_thrust, 0.0);
    let mut x = RigidBodyState::zeros();
    let mut cmd = <RigidBodyDynamics<'_, fn(f64) -> Vec3> as Dynamics<14>>::Input::zeros();
    for i in 0..4 {
        x[6 + i] = 600.0 + 10.0 * i as f64;
        cmd[i] = 650.0;
        x[10 + i] = 0.05 * i as f64;
        cmd[4 + i] = -0.1;
    }
    x[3] = 0.2;
    x[5] = -0.4;
    let dx = dyn_.derivative(0.3, &x, &cmd);
    // The term itself is ±0 at J_r = 0, so adding it could not change a bit
    // either; the plant skips it.
    let extra = dyn_.rotor_torque(&x, &dx);
    assert!(extra.iter().all(|v| *v == 0.0));
    let with_j = dynamics(&model, &eff, p.k_thrust, 1e-4).derivative(0.3, &x, &cmd);
    assert_ne!(dx, with_j, "a nonzero J_r changes the body rates");
    for i in 6..14 {
        assert_eq!(dx[i].to_bits(), with_j[i].to_bits(), "actuator rates do not depend on J_r");
    }
}

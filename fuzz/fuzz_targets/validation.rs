//! Parameter, gains, scenario and configuration validation with arbitrary
//! f64: `validate` decides without a panic; the nominal plant and the gains'
//! constructors agree with it, and the rotor geometry (allocator, rigid body)
//! never accepts what it refuses.
#![no_main]

use libfuzzer_sys::fuzz_target;
use qtra_core::allocation::FastAllocator;
use qtra_core::closed_loop::SimConfig;
use qtra_core::prelude::*;

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    let mut at = 0;
    let v: [f64; 19] = common::floats(data, &mut at);
    let p = Params {
        mass: v[0],
        g: v[1],
        inertia: Inertia { ixx: v[2], iyy: v[3], izz: v[4], ixz: v[5] },
        u_max: Vec3::new(v[6], v[7], v[8]),
        arm: Vec3::new(v[9], v[10], v[11]),
        k_thrust: v[12],
        k_torque: v[13],
        rotor_speed_min: v[14],
        rotor_speed_max: v[15],
        tilt_max: v[16],
        tilt_rate_max: v[17],
        motor_tau: v[18],
        servo_tau: v[18],
        rotor_inertia: 0.0,
    };
    let ok = p.validate().is_ok();
    let s = Scenario::new(ScenarioKind::Step);
    assert_eq!(NominalPlant::<f64>::new(&p, &s).is_ok(), ok);
    // The rotor geometry may still be refused for valid but absurd values
    // (a numerically rank-deficient effectiveness matrix): refused params
    // are always refused, and the allocator and the rigid body agree.
    let fast = FastAllocator::from_params(&p).is_ok();
    assert_eq!(RigidBodyPlant::new(&p, &s).is_ok(), fast);
    if !ok {
        assert!(!fast);
    }

    let kind = ControllerKind::ALL[common::byte(data, &mut at) as usize % ControllerKind::ALL.len()];
    let mut g = AnyGains::default_for(kind);
    for (key, n) in g.params().iter().map(|p| (p.name, p.len())) {
        if common::byte(data, &mut at) & 1 == 1 {
            let vals: [f64; 24] = common::floats(data, &mut at);
            g.set(key, &vals[..n]).unwrap();
        }
    }
    assert_eq!(g.validate().is_ok(), g.build(&Inertia::TABLE1).is_ok());

    let [dt, duration] = common::floats(data, &mut at);
    let cfg = SimConfig { dt, duration, seed: 0 };
    if cfg.validate(0.02).is_ok() {
        assert!(cfg.steps() >= 1 && cfg.steps() <= qtra_core::closed_loop::MAX_STEPS);
    }
});

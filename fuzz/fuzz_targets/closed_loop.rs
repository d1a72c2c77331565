//! Short closed-loop runs on either plant with arbitrary scenario fields and
//! step: `Simulation::new` decides without a panic, accepted runs finish
//! with finite torques and actuator commands.
#![no_main]

use libfuzzer_sys::fuzz_target;
use qtra_core::closed_loop::{Sample, SimConfig};
use qtra_core::prelude::*;
use qtra_core::scenario::{Psi, Reference, RotorFault, RotorFaultKind, SensorFault, SensorFaultKind, SensorNoise};

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    let mut at = 0;
    let sel = common::byte(data, &mut at);
    let kind = ControllerKind::ALL[sel as usize % ControllerKind::ALL.len()];
    let plant = PlantKind::ALL[(sel as usize / 8) % 2];
    let v: [f64; 16] = common::floats(data, &mut at);
    let mut s = Scenario::new(ScenarioKind::Step);
    s.x0 = State::from([v[0], v[1], v[2], v[3], v[4], v[5]]);
    s.reference = Reference::Step { target: Vec3::new(v[6], v[7], v[8]) };
    if sel & 16 != 0 {
        s.noise = Some(SensorNoise { sigma: v[9], clip: v[9] * 3.0 });
    }
    if sel & 32 != 0 {
        s.disturbance = Psi { a: Vec3::repeat(v[10]), omega: v[11], b: Vec3::repeat(v[10]), t_b: v[11] }.into();
    }
    let f = common::byte(data, &mut at);
    if f & 1 != 0 {
        let kind = if f & 2 != 0 {
            SensorFaultKind::Dropout
        } else {
            SensorFaultKind::Nan { component: (f >> 2) as usize % 8 }
        };
        s.sensor_fault = Some(SensorFault { kind, start: v[12], end: v[12] + v[13] });
    }
    if f & 128 != 0 {
        let kind = if f & 64 != 0 { RotorFaultKind::Stuck } else { RotorFaultKind::Failed };
        s.rotor_fault = Some(RotorFault { kind, rotor: (f >> 3) as usize % 6, start: v[12] });
    }
    s.plant_inertia_scale = v[14];
    let params = Params::default();
    let Ok(p) = AnyPlant::new(plant, &params, &s) else { return };
    let c = AnyGains::default_for(kind).build(&params.inertia).unwrap();
    // At most 0.2 s, so each input runs quickly.
    let dt = v[15];
    let config = SimConfig { dt, duration: (200.0 * dt).min(0.2), seed: 1 };
    let Ok(mut sim) = Simulation::new(c, p, s, &params, config) else { return };
    sim.run(&mut |smp: &Sample| {
        assert!(smp.u.iter().all(|x| x.is_finite()));
        if let Some(a) = &smp.actuators {
            assert!(a.rotor_speed_cmd.iter().chain(a.tilt_cmd.iter()).all(|x| x.is_finite()));
        }
    });
});

//! Every controller's `update` with arbitrary f64 measurement, reference and
//! step, many times in a row: no panic, and the torque is always finite.
#![no_main]

use libfuzzer_sys::fuzz_target;
use qtra_core::prelude::*;

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    let mut at = 0;
    let kind = ControllerKind::ALL[common::byte(data, &mut at) as usize % ControllerKind::ALL.len()];
    let mut c = AnyGains::default_for(kind).build(&Inertia::TABLE1).unwrap();
    while at < data.len() {
        let y: [f64; 6] = common::floats(data, &mut at);
        let r: [f64; 9] = common::floats(data, &mut at);
        let [h] = common::floats(data, &mut at);
        let reference = RefSample {
            r: Vec3::new(r[0], r[1], r[2]),
            rd: Vec3::new(r[3], r[4], r[5]),
            rdd: Vec3::new(r[6], r[7], r[8]),
        };
        let u = c.update(&State::from(y), &reference, h);
        assert!(u.iter().all(|v| v.is_finite()), "{}: {u:?}", kind.name());
        let _ = c.status();
        let flags = common::byte(data, &mut at);
        c.set_saturation(
            [flags & 1 != 0, flags & 2 != 0, flags & 4 != 0],
            [flags & 8 != 0, flags & 16 != 0, flags & 32 != 0],
        );
    }
});

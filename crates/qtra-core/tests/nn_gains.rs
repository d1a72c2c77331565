//! The RBF controllers' parameters through the API's `gains` keys (`docs/API.md`).

use qtra_core::controller::keys_of;
use qtra_core::prelude::*;

#[test]
fn controller_names_are_the_api_list_in_order() {
    let names: Vec<&str> = ControllerKind::ALL.iter().map(|k| k.name()).collect();
    assert_eq!(names, ["annsmc", "cnnsmc", "dipid", "smc", "smc_sat", "stsmc"]);
    for k in ControllerKind::ALL {
        assert_eq!(ControllerKind::from_name(k.name()), Some(k));
        assert_eq!(AnyGains::default_for(k).kind(), k);
        assert_eq!(AnyGains::default_for(k).build(&Params::default().inertia).unwrap().kind(), k);
    }
}

#[test]
fn rbf_arrays_have_the_api_shapes() {
    for kind in [ControllerKind::Annsmc, ControllerKind::Cnnsmc] {
        let g = AnyGains::default_for(kind);
        for (key, n) in [("c", 3), ("eta", 3), ("centers", 24), ("widths", 12), ("weights", 12), ("gamma", 3)] {
            assert_eq!(g.get(key).map(|v| v.len()), Some(n), "{} {key}", kind.name());
        }
        for (key, n) in keys_of(kind).iter().map(|p| (p.name, p.len())) {
            assert_eq!(g.get(key).unwrap().len(), n);
            assert!(g.key_list().to_string().contains(key));
        }
        assert_eq!(g.key_list().to_string().split(", ").count(), keys_of(kind).len());
    }
}

#[test]
fn every_key_round_trips_and_the_gains_it_sets_still_build_a_controller() {
    let inertia = Params::default().inertia;
    for kind in [ControllerKind::Annsmc, ControllerKind::Cnnsmc] {
        for (key, n) in keys_of(kind).iter().map(|p| (p.name, p.len())) {
            let mut g = AnyGains::default_for(kind);
            // Small positive values keep every rule; w_max stays above the
            // default initial weights.
            let base = if key == "w_max" { 5.0 } else { 0.05 };
            let values: Vec<f64> = (0..n).map(|i| base + 0.01 * i as f64).collect();
            g.set(key, &values).unwrap();
            assert_eq!(g.get(key).unwrap(), &values[..], "{} {key}", kind.name());
            g.validate().unwrap();
            g.build(&inertia).unwrap();
        }
    }
}

#[test]
fn centers_are_flattened_channel_unit_input() {
    let mut g = AnyGains::default_for(ControllerKind::Annsmc);
    let values: Vec<f64> = (0..24).map(|i| i as f64).collect();
    g.set("centers", &values).unwrap();
    let AnyGains::Annsmc(a) = g else { unreachable!() };
    assert_eq!(a.centers[1][2], [12.0, 13.0]); // channel 1 (pitch), unit 2
    assert_eq!(a.centers[2][3], [22.0, 23.0]);
}

#[test]
fn wrong_shapes_unknown_keys_and_bad_values_are_typed_errors() {
    let mut g = AnyGains::default_for(ControllerKind::Annsmc);
    assert_eq!(g.set("centers", &[0.0; 8]).unwrap_err(), Error::Shape { arg: "centers", expected: 24, got: 8 });
    assert_eq!(g.set("weights", &[0.0; 3]).unwrap_err(), Error::Shape { arg: "weights", expected: 12, got: 3 });
    assert!(matches!(g.set("phi", &[1.0; 3]).unwrap_err(), Error::UnknownKey { arg: "gains key", .. }));
    g.set("mu_max", &[1.0, 0.0, 1.0]).unwrap();
    let e = g.validate().unwrap_err();
    assert_eq!(e, Error::invalid_at("mu_max", 1, "finite and > 0", 0.0));
    assert_eq!(e.to_string(), "mu_max[1] must be finite and > 0, got 0");

    let mut g = AnyGains::default_for(ControllerKind::Cnnsmc);
    let mut w = [0.0; 12];
    w[5] = 10.0;
    g.set("weights", &w).unwrap();
    assert_eq!(g.build(&Params::default().inertia).unwrap_err().arg(), "weights");
}

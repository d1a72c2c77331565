use qtra_core::scenario::{Psi, RefSample, Scenario, ScenarioKind};
use qtra_core::Vec3;
use qtra_sim::owned::*;

#[test]
fn the_tables_join_the_base_and_are_borrowed() {
    let base = Scenario::new(ScenarioKind::Disturbance);
    let reference = (1e-3, vec![RefSample { r: Vec3::repeat(0.1), ..Default::default() }; 5]);
    let table = (1e-3, vec![[Vec3::repeat(1.0); 3]; 5]);
    let owned = OwnedScenario::new("mine".into(), base, Some(reference), vec![table]).unwrap();
    let s = owned.get();
    assert_eq!(s.name, "mine");
    assert_eq!(s.reference.sample_at(3, 0.003).r, Vec3::repeat(0.1));
    let stages = s.disturbance.stages(2, 0.002, 1e-3);
    assert_eq!(stages[1], Psi::CASE3.at(0.002 + 0.5e-3) + Vec3::repeat(1.0));
    assert!(owned.has_tables());
    let bad = (1e-3, vec![[Vec3::new(f64::NAN, 0.0, 0.0); 3]; 5]);
    assert_eq!(OwnedScenario::new("x".into(), base, None, vec![bad]).unwrap_err().arg(), "disturbance");
}

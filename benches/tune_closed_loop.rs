//! The closed-loop tuning cost: one evaluation (the four scenarios, 10 s at
//! 1 kHz each) per controller, and a batch of 40 evaluations on dedicated
//! pools of 1 and 2 threads (the parallel efficiency is the ratio of the
//! two batch times, halved): `cargo bench --bench tune_closed_loop`.
//! `qtra-tune speed` measures the same through a whole M-CBDCS run.

use criterion::{criterion_group, criterion_main, Criterion};
use qtra::core::controller::{AnyGains, ControllerKind};
use qtra::core::scenario::ScenarioKind;
use qtra::tune::tuning::{ClosedLoopCost, GainSpace};
use qtra::tune::Problem;

fn closed_loop(c: &mut Criterion) {
    let mut g = c.benchmark_group("closed_loop_cost_4_scenarios");
    g.sample_size(10);
    for kind in ControllerKind::ALL {
        let cost = ClosedLoopCost::new(GainSpace::new(kind).expect("tunables"), &ScenarioKind::ALL).expect("scenarios");
        let x = cost.space().encode(&AnyGains::default_for(kind));
        g.bench_function(kind.name(), |b| b.iter(|| cost.cost(&x)));
    }
    g.finish();
    let mut g = c.benchmark_group("closed_loop_batch_of_40");
    g.sample_size(10);
    let cost = ClosedLoopCost::new(GainSpace::new(ControllerKind::SmcSat).expect("tunables"), &ScenarioKind::ALL)
        .expect("scenarios");
    let x = cost.space().encode(&AnyGains::default_for(ControllerKind::SmcSat));
    let xs = vec![x; 40];
    let mut out = vec![0.0; 40];
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
        g.bench_function(format!("{threads}_threads"), |b| b.iter(|| pool.install(|| cost.bulk_cost(&xs, &mut out))));
    }
    g.finish();
}

criterion_group!(benches, closed_loop);
criterion_main!(benches);

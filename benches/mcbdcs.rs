//! One M-CBDCS synchronisation epoch on a closed-loop tuning problem, at 1
//! and 2 threads: the initial population of 40 particles in 4 communities
//! plus 5 iterations (the default synchronisation interval K), each cost a
//! 1 s / 1 kHz smc_sat run (`common::tuning_problem`). The same seed gives
//! the same result at both thread counts (the tuner's guarantee), so the
//! two times are of identical work. Curves against particles, communities
//! and threads: `benches/tune_scaling.rs`. `cargo bench --bench mcbdcs`

mod common;

use criterion::{criterion_group, criterion_main, Criterion};
use qtra::tune::{minimize, Budget, McbdcsSettings, Method};

fn epoch(c: &mut Criterion) {
    let problem = common::tuning_problem(1.0);
    let method = Method::Mcbdcs(McbdcsSettings::default());
    let budget = Budget { iterations: 5, evaluations: usize::MAX, ..Budget::default() };
    let mut group = c.benchmark_group("mcbdcs_epoch_40p_4c_1s_cost");
    group.sample_size(10);
    for threads in [1, 2] {
        group.bench_function(format!("threads_{threads}"), |b| {
            b.iter(|| minimize(&problem, method, budget, 0, Some(threads)).unwrap().fun)
        });
    }
    group.finish();
}

criterion_group!(benches, epoch);
criterion_main!(benches);

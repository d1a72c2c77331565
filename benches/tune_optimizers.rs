//! Wall time of one optimizer run on a test function (20 000 evaluations,
//! 10-D): `cargo bench --bench tune_optimizers`. The quality comparison
//! (median over seeds) is `cargo run --release -p qtra-tune --bin qtra-tune -- compare`.

use criterion::{criterion_group, criterion_main, Criterion};
use qtra::tune::functions::TestFunction;
use qtra::tune::{minimize, Budget, Method};

fn optimizers(c: &mut Criterion) {
    let mut g = c.benchmark_group("optimizer_20k_evals_10d");
    g.sample_size(10);
    for f in [TestFunction::Rastrigin, TestFunction::Rosenbrock] {
        let p = f.problem(10).expect("valid dimension");
        for m in ["mcbdcs", "pso"] {
            let method = Method::from_name(m).expect("known method");
            g.bench_function(format!("{}/{}", m, f.name()), |b| {
                b.iter(|| minimize(&p, method, Budget::evaluations(20_000), 0, Some(1)).expect("valid settings").fun)
            });
        }
    }
    g.finish();
}

criterion_group!(benches, optimizers);
criterion_main!(benches);

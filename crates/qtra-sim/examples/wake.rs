//! How soon a second thread joins a short call, after the caller was away
//! for a while: a rayon pool of two against a [`Crew`] of one helper. Each
//! call is two 10 µs items, claimed by whichever thread comes first; the
//! table gives how often the second thread took one, how long after the
//! call opened it started, and the call's time (20 µs if it never helps).
//! The last two rows repeat the first two, after the long idle rows.
//! The figures behind BENCHMARKS §12's "why the pool lost".
//!
//! `cargo run --release -p qtra-sim --example wake`

use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering::SeqCst};
use std::thread::ThreadId;
use std::time::{Duration, Instant};

use qtra_sim::crew::Crew;

const ITEM: Duration = Duration::from_micros(10);
const CALLS: usize = 400;

fn spin(d: Duration) {
    let end = Instant::now() + d;
    while Instant::now() < end {
        std::hint::spin_loop();
    }
}

/// One call's two items on whatever threads `run` offers: (ns from the call's
/// opening to the other thread's start, or None; the call's ns).
fn call(t0: Instant, caller: ThreadId, run: impl FnOnce(&(dyn Fn() + Sync))) -> (Option<u64>, u64) {
    let opened = t0.elapsed().as_nanos() as u64;
    let left = AtomicUsize::new(2);
    let other = AtomicU64::new(0);
    run(&|| {
        while left.fetch_update(SeqCst, SeqCst, |n| n.checked_sub(1)).is_ok() {
            if std::thread::current().id() != caller {
                let _ = other.compare_exchange(0, t0.elapsed().as_nanos() as u64, SeqCst, SeqCst);
            }
            spin(ITEM);
        }
    });
    let took = t0.elapsed().as_nanos() as u64 - opened;
    let o = other.load(SeqCst);
    ((o > 0).then(|| o - opened), took)
}

fn p50(v: &mut [u64]) -> String {
    if v.len() < CALLS / 10 {
        return "    -".into();
    }
    v.sort_unstable();
    format!("{:5.1}", v[v.len() / 2] as f64 / 1e3)
}

fn row(name: &str, gap: u64, mut one: impl FnMut() -> (Option<u64>, u64)) {
    let (mut starts, mut calls) = (vec![], vec![]);
    for _ in 0..CALLS {
        spin(Duration::from_micros(gap));
        let (s, c) = one();
        starts.extend(s);
        calls.push(c);
    }
    let helped = 100.0 * starts.len() as f64 / CALLS as f64;
    println!("{name:<6} {gap:>8} {helped:>9.0} % {} {}", p50(&mut starts), p50(&mut calls));
}

fn main() {
    let t0 = Instant::now();
    let me = std::thread::current().id();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().expect("a rayon pool");
    let mut crew = Crew::new(1).expect("a helper thread");
    println!("two 10 µs items a call, {CALLS} calls a row; p50 in µs");
    println!("{:<6} {:>8} {:>11} {:>5} {:>5}", "", "idle µs", "2nd helped", "start", "call");
    for gap in [0, 20, 50, 200, 1000, 10_000, 0, 20] {
        row("rayon", gap, || {
            pool.install(|| {
                call(t0, std::thread::current().id(), |job| {
                    rayon::scope(|s| {
                        s.spawn(|_| job());
                        s.spawn(|_| job());
                    })
                })
            })
        });
        row("crew", gap, || call(t0, me, |job| crew.run(&|_| job()).expect("no panic")));
    }
}

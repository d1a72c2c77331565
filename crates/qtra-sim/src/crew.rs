//! [`Crew`]: helper threads kept for their owner's life and awake for a
//! while after each call, so that a call never waits for a thread to wake —
//! the vector env's (`qtra.gym`), stepping one control step of N envs per
//! call, tens of µs each.
//!
//! Why not a rayon pool: with a pool two threads stepped 256 and 512 envs
//! slower than one (BENCHMARKS §12). Measured on this VM (`examples/wake.rs`):
//! a pool thread joins a short call 2–5 µs after it opens while calls follow
//! within 50 µs, and seldom once the caller was away 200 µs; a helper here
//! joins within 1 µs. Here the calling thread works too and, at the end,
//! waits only for the helpers that are inside the call; a helper that
//! arrives after the call closed never touches its data. A call allocates
//! nothing.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicPtr, AtomicU64, AtomicUsize, Ordering::SeqCst};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long a helper stays awake after a step for the next one: a learner's
/// policy between two steps takes tens of µs, and a parked helper joined a
/// call 13 µs after it opened (`examples/wake.rs`, 1 ms away). `docs/API.md`
/// says it (`python/tests/test_gym.py` checks).
const AWAKE: Duration = Duration::from_micros(200);

/// A call's job: `job(w)` is run once by the caller (w = 0) and by every
/// helper that arrives while the call is open (w = 1, 2, …), each taking
/// what work is left.
pub type Job<'j> = &'j (dyn Fn(usize) + Sync);

struct Shared {
    /// The call open to helpers (0: none); calls count from 1.
    open: AtomicU64,
    /// The open call's job: a pointer to a [`Job`] on the caller's stack.
    job: AtomicPtr<()>,
    /// Helpers inside a call (or checking whether it is still open).
    inside: AtomicUsize,
    /// A helper's part of a call panicked.
    panicked: AtomicBool,
    stop: AtomicBool,
}

/// Helper threads that run a job beside the calling thread, call after call.
pub struct Crew {
    shared: Arc<Shared>,
    helpers: Vec<JoinHandle<()>>,
    calls: u64,
}

impl Crew {
    /// `helpers` threads beside the caller's.
    pub fn new(helpers: usize) -> std::io::Result<Crew> {
        let shared = Arc::new(Shared {
            open: AtomicU64::new(0),
            job: AtomicPtr::new(core::ptr::null_mut()),
            inside: AtomicUsize::new(0),
            panicked: AtomicBool::new(false),
            stop: AtomicBool::new(false),
        });
        let mut crew = Crew { shared, helpers: Vec::with_capacity(helpers), calls: 0 };
        for w in 1..=helpers {
            let shared = Arc::clone(&crew.shared);
            // On failure `crew` drops here, stopping the helpers started.
            let handle = std::thread::Builder::new().name(format!("qtra-env-{w}")).spawn(move || help(&shared, w))?;
            crew.helpers.push(handle);
        }
        Ok(crew)
    }

    /// Threads working a call: the helpers and the caller.
    pub fn size(&self) -> usize {
        self.helpers.len() + 1
    }

    /// Runs `job(0)` on this thread and `job(w)` on each helper `w` that is
    /// awake for it (maybe none), and returns once no helper is inside it
    /// (even if `job` panics here). The job divides its work itself (e.g. by
    /// claiming items), so it must not count on any helper showing up.
    /// `Err` if a helper's part panicked (its panic is caught; the crew
    /// goes on working).
    pub fn run(&mut self, job: Job<'_>) -> Result<(), &'static str> {
        self.calls += 1;
        let s = &*self.shared;
        s.job.store(&job as *const Job<'_> as *mut (), SeqCst);
        s.open.store(self.calls, SeqCst);
        for h in &self.helpers {
            // Only a helper that is parked costs a system call here.
            h.thread().unpark();
        }
        /// Closes the call and waits for the helpers inside it.
        struct Close<'s>(&'s Shared);
        impl Drop for Close<'_> {
            fn drop(&mut self) {
                // A helper counts itself inside before it checks that the
                // call is open, and this thread closes before it reads the
                // count (all SeqCst): a helper that still saw the call open
                // is counted here.
                self.0.open.store(0, SeqCst);
                while self.0.inside.load(SeqCst) != 0 {
                    std::hint::spin_loop();
                }
            }
        }
        let close = Close(s);
        job(0);
        drop(close);
        if s.panicked.swap(false, SeqCst) {
            return Err("a helper thread panicked");
        }
        Ok(())
    }
}

impl Drop for Crew {
    fn drop(&mut self) {
        self.shared.stop.store(true, SeqCst);
        for h in self.helpers.drain(..) {
            h.thread().unpark();
            // A helper's panics are caught in `help`: join cannot fail.
            let _ = h.join();
        }
    }
}

/// Helper `w`'s life: the part of every open call it arrives in time for,
/// awake for [`AWAKE`] after each, parked between.
fn help(s: &Shared, w: usize) {
    let mut seen = 0;
    let mut idle_since = Instant::now();
    let mut spins = 0u32;
    while !s.stop.load(SeqCst) {
        let call = s.open.load(SeqCst);
        if call == 0 || call == seen {
            spins = spins.wrapping_add(1);
            if !spins.is_multiple_of(64) || idle_since.elapsed() < AWAKE {
                std::hint::spin_loop();
            } else {
                // `Crew::run` unparks after opening a call: an unpark that
                // comes before this park makes it return at once.
                std::thread::park();
                idle_since = Instant::now();
            }
            continue;
        }
        s.inside.fetch_add(1, SeqCst);
        if s.open.load(SeqCst) == call {
            // SAFETY: the call is open, so its caller is inside `Crew::run`
            // with `job` alive on its stack, and it does not return before
            // this helper leaves (`inside`).
            let job = unsafe { *(s.job.load(SeqCst) as *const Job<'_>) };
            if catch_unwind(AssertUnwindSafe(|| job(w))).is_err() {
                s.panicked.store(true, SeqCst);
            }
        }
        seen = call;
        s.inside.fetch_sub(1, SeqCst);
        idle_since = Instant::now();
    }
}

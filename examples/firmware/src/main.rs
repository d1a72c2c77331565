//! The firmware: on a Cortex-M4F (QEMU `mps2-an386`, semihosting) it
//!
//! 1. flies `qtra_firmware::annsmc_run` in `f64`, then in `f32`, and prints
//!    every sample's line (the host reference prints the same runs;
//!    scripts/mcu.sh diffs the two);
//! 2. times the closed loop of annsmc and smc_sat, in both scalars, with SysTick, calibrated
//!    in instructions by a loop of known length (QEMU's `-icount` makes
//!    time a count of instructions), and prints `cost …` lines;
//! 3. prints the deepest stack the runs used (`stack …`), found by painting
//!    the free RAM below the stack before the runs.
//!
//! Built only for `target_os = "none"`; on the host the `host` binary is the
//! counterpart.
#![cfg_attr(target_os = "none", no_std)]
#![cfg_attr(target_os = "none", no_main)]

#[cfg(target_os = "none")]
mod firmware {
    use core::fmt::Write;
    use core::sync::atomic::{AtomicU32, Ordering};

    use cortex_m::peripheral::syst::SystClkSource;
    use cortex_m::peripheral::SYST;
    use cortex_m_rt::{entry, exception};
    use cortex_m_semihosting::{debug, hio};
    use qtra_core::prelude::*;

    /// SysTick wraps (its counter has 24 bits).
    static WRAPS: AtomicU32 = AtomicU32::new(0);
    const RELOAD: u32 = 0x00FF_FFFF;
    const PAINT: u32 = 0x5AA5_C33C;

    #[exception]
    fn SysTick() {
        WRAPS.fetch_add(1, Ordering::Relaxed);
    }

    /// SysTick ticks since it was started, wraps included.
    fn ticks() -> u64 {
        loop {
            let w = WRAPS.load(Ordering::Relaxed);
            let c = SYST::get_current();
            if WRAPS.load(Ordering::Relaxed) == w {
                return u64::from(w) * (u64::from(RELOAD) + 1) + u64::from(RELOAD - c);
            }
        }
    }

    /// Ticks of `n` turns of a two-instruction loop (`subs`, `bne`).
    fn calibration(n: u32) -> u64 {
        let t0 = ticks();
        // SAFETY: only counts r0 down to zero; no memory, no stack.
        unsafe {
            core::arch::asm!("2:", "subs {0}, {0}, #1", "bne 2b", inout(reg) n => _, options(nomem, nostack));
        }
        ticks() - t0
    }

    /// Ticks of a whole run of `sim`, the samples kept alive but not printed.
    fn timed<T: Real, C: Controller<T>, P: Plant<T>>(mut sim: Simulation<C, P, T>) -> (usize, u64) {
        let t0 = ticks();
        while let Some(sample) = sim.step() {
            core::hint::black_box(sample);
        }
        (sim.done(), ticks() - t0)
    }

    /// Prints every sample of the annsmc run in `T`.
    fn print_run<T: Real>(out: &mut hio::HostStream) {
        let mut sim = match qtra_firmware::annsmc_run::<T>() {
            Ok(sim) => sim,
            Err(e) => fail(out, "annsmc case", &e),
        };
        while let Some(sample) = sim.step() {
            if out.write_all(qtra_firmware::line(&sample).as_str().as_bytes()).is_err() {
                debug::exit(debug::EXIT_FAILURE);
            }
        }
    }

    /// Times the annsmc and smc_sat runs in `T` and prints their `cost` lines.
    fn cost<T: Real>(out: &mut hio::HostStream, scalar: &str) {
        match qtra_firmware::annsmc_run::<T>() {
            Ok(sim) => {
                let (steps, t) = timed(sim);
                let _ = writeln!(out, "cost annsmc-{scalar} steps {steps} ticks {t}");
            }
            Err(e) => fail(out, "annsmc case", &e),
        }
        match qtra_firmware::smc_sat_run::<T>() {
            Ok(sim) => {
                let (steps, t) = timed(sim);
                let _ = writeln!(out, "cost smc_sat-{scalar} steps {steps} ticks {t}");
            }
            Err(e) => fail(out, "smc_sat case", &e),
        }
    }

    fn fail(out: &mut hio::HostStream, what: &str, e: &Error) -> ! {
        let _ = writeln!(out, "error: {what}: {e}");
        debug::exit(debug::EXIT_FAILURE);
        loop {}
    }

    extern "C" {
        static mut __sheap: u32;
        static mut _stack_start: u32;
    }

    /// Fills the free RAM between the heap start and just below the current
    /// stack pointer with `PAINT`.
    fn paint() {
        let bottom = core::ptr::addr_of_mut!(__sheap) as usize;
        let sp = cortex_m::register::msp::read() as usize - 256;
        let mut p = bottom;
        while p < sp {
            // SAFETY: [__sheap, sp - 256) is RAM nothing uses (no heap; the
            // stack grows down from above sp).
            unsafe { core::ptr::write_volatile(p as *mut u32, PAINT) };
            p += 4;
        }
    }

    /// Bytes of stack ever used: from the stack top down to the lowest
    /// word no longer holding `PAINT`.
    fn stack_used() -> usize {
        let bottom = core::ptr::addr_of_mut!(__sheap) as usize;
        let top = core::ptr::addr_of_mut!(_stack_start) as usize;
        let mut p = bottom;
        // SAFETY: reads words of RAM inside [__sheap, _stack_start).
        while p < top && unsafe { core::ptr::read_volatile(p as *const u32) } == PAINT {
            p += 4;
        }
        top - p
    }

    #[entry]
    fn main() -> ! {
        paint();
        let Ok(mut out) = hio::hstdout() else {
            debug::exit(debug::EXIT_FAILURE);
            loop {}
        };
        print_run::<f64>(&mut out);
        print_run::<f32>(&mut out);

        let Some(mut p) = cortex_m::Peripherals::take() else {
            let _ = writeln!(out, "error: peripherals taken twice");
            debug::exit(debug::EXIT_FAILURE);
            loop {}
        };
        p.SYST.set_clock_source(SystClkSource::Core);
        p.SYST.set_reload(RELOAD);
        p.SYST.clear_current();
        p.SYST.enable_interrupt();
        p.SYST.enable_counter();
        // Cleared to 0, the counter reads 0 until its first reload: start
        // counting from a loaded value.
        while SYST::get_current() == 0 {}

        const TURNS: u32 = 10_000_000;
        let _ = writeln!(out, "calibration instructions {} ticks {}", 2 * u64::from(TURNS), calibration(TURNS));
        cost::<f64>(&mut out, "f64");
        cost::<f32>(&mut out, "f32");
        let _ = writeln!(out, "stack {}", stack_used());
        debug::exit(debug::EXIT_SUCCESS);
        loop {}
    }

    #[panic_handler]
    fn panic(info: &core::panic::PanicInfo) -> ! {
        if let Ok(mut out) = hio::hstdout() {
            let _ = writeln!(out, "panic: {info}");
        }
        debug::exit(debug::EXIT_FAILURE);
        loop {}
    }
}

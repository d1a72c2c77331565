//! The run both sides fly, and the line format both print, so the firmware
//! (`src/main.rs`, Cortex-M4F under QEMU) and the host reference
//! (`src/bin/host.rs`) cannot drift apart: scripts/mcu.sh compares their
//! outputs byte for byte.
//!
//! The case: annsmc with the shipped gains ([`annsmc_gains`], constants that
//! build.rs generates from crates/qtra-shipped/tuned.json) against the
//! nominal plant on the paper's step case as the paper flies it: 10 s at
//! 1 kHz (`SimConfig::default()`), once in `f64` and once in `f32` (the
//! controller and the plant in single precision, as on an MCU whose FPU has
//! only that). smc_sat, timed for its cost only, flies its core defaults.
#![no_std]

use core::fmt::Write;

use qtra_core::prelude::*;

include!(concat!(env!("OUT_DIR"), "/shipped_annsmc.rs"));

/// annsmc's shipped gains: the core defaults overwritten by
/// [`SHIPPED_ANNSMC`], validated.
pub fn annsmc_gains() -> Result<AnnsmcGains, Error> {
    let mut gains = AnnsmcGains::default();
    let mut buf = [0.0; SHIPPED_ANNSMC_LONGEST];
    for (key, bits) in SHIPPED_ANNSMC {
        let values = &mut buf[..bits.len()];
        for (v, b) in values.iter_mut().zip(bits.iter()) {
            *v = f64::from_bits(*b);
        }
        gains.set(key, values)?;
    }
    gains.validate()?;
    Ok(gains)
}

/// The nominal parameters, the step case and its configuration.
pub fn case() -> (Params, Scenario<'static>, SimConfig) {
    (Params::default(), Scenario::new(ScenarioKind::Step), SimConfig::default())
}

/// annsmc (shipped gains) against the nominal plant on [`case`], in `T`.
pub fn annsmc_run<T: Real>() -> Result<Simulation<'static, Annsmc<4, T>, NominalPlant<T>, T>, Error> {
    let (params, scenario, config) = case();
    let controller = Annsmc::with_gains(annsmc_gains()?, &params.inertia)?;
    let plant = NominalPlant::new(&params, &scenario)?;
    Simulation::new(controller, plant, scenario, &params, config)
}

/// smc_sat (default gains) against the nominal plant on [`case`], in `T`
/// (cost only).
pub fn smc_sat_run<T: Real>() -> Result<Simulation<'static, SmcSat<T>, NominalPlant<T>, T>, Error> {
    let (params, scenario, config) = case();
    let controller = SmcSat::with_gains(SmcSatGains::default(), &params.inertia)?;
    let plant = NominalPlant::new(&params, &scenario)?;
    Simulation::new(controller, plant, scenario, &params, config)
}

/// Longest [`line`]: k, 6 state and 3 torque words of 16 hex digits, separators.
pub const LINE_MAX: usize = 12 + 9 * 17 + 1;

/// A fixed buffer `core::fmt` can write into (no heap on the firmware).
pub struct Line {
    buf: [u8; LINE_MAX],
    len: usize,
}

impl Line {
    /// The text written so far.
    pub fn as_str(&self) -> &str {
        // Only `write_str` fills the buffer, and it copies whole `&str`s.
        core::str::from_utf8(&self.buf[..self.len]).unwrap_or("")
    }
}

impl Write for Line {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        let end = self.len + s.len();
        if end > LINE_MAX {
            return Err(core::fmt::Error);
        }
        self.buf[self.len..end].copy_from_slice(s.as_bytes());
        self.len = end;
        Ok(())
    }
}

/// One sample as `k x0 … x5 u0 u1 u2\n`: the true state x_k and the applied
/// torque u_k as IEEE-754 bit patterns in hex (an `f32` widened to `f64`
/// first, which is exact), so equal text is equal bits.
pub fn line<T: Real>(sample: &Sample<T>) -> Line {
    let mut out = Line { buf: [0; LINE_MAX], len: 0 };
    // LINE_MAX fits the longest line, so the writes cannot fail.
    let _ = write!(out, "{}", sample.k);
    for v in sample.x.iter().chain(sample.u.iter()) {
        let _ = write!(out, " {:016x}", v.to_f64().to_bits());
    }
    let _ = out.write_str("\n");
    out
}

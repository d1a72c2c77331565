//! The host reference: the firmware's runs (`qtra_firmware::annsmc_run`, in
//! `f64` then `f32`) on this machine, printed in the same format to stdout, after checking that
//! the firmware's generated gains are qtra-shipped's bit for bit.
use std::io::Write;

use qtra_core::controller::{ControllerKind, ParamSet};

/// The first key whose values differ between the firmware's annsmc gains
/// and qtra-shipped's, or `None` when every bit agrees.
fn gains_differ() -> Option<String> {
    let ours = match qtra_firmware::annsmc_gains() {
        Ok(g) => g,
        Err(e) => return Some(format!("the generated gains do not validate: {e}")),
    };
    let shipped = qtra_shipped::shipped_gains(ControllerKind::Annsmc);
    for (i, p) in ours.params().iter().enumerate() {
        let same = shipped.get(p.name).is_some_and(|theirs| {
            theirs.len() == ours.values(i).len()
                && theirs.iter().zip(ours.values(i)).all(|(a, b)| a.to_bits() == b.to_bits())
        });
        if !same {
            return Some(format!("gain {} differs from qtra-shipped's", p.name));
        }
    }
    None
}

/// Prints every sample of the firmware's annsmc run in `T`; exits on error.
fn print_run<T: qtra_core::Real>(out: &mut impl Write) {
    let mut sim = match qtra_firmware::annsmc_run::<T>() {
        Ok(sim) => sim,
        Err(e) => {
            eprintln!("the firmware case does not validate: {e}");
            std::process::exit(2);
        }
    };
    while let Some(sample) = sim.step() {
        if let Err(e) = out.write_all(qtra_firmware::line(&sample).as_str().as_bytes()) {
            eprintln!("stdout: {e}");
            std::process::exit(1);
        }
    }
}

fn main() {
    if let Some(why) = gains_differ() {
        eprintln!("{why}");
        std::process::exit(2);
    }
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    // The same order as the firmware: the f64 run, then the f32 run.
    print_run::<f64>(&mut out);
    print_run::<f32>(&mut out);
    if let Err(e) = out.flush() {
        eprintln!("stdout: {e}");
        std::process::exit(1);
    }
}

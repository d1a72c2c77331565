//! The host reference: the firmware's run (`qtra_firmware::annsmc_run`) on
//! this machine, printed in the same format to stdout.
use std::io::Write;

fn main() {
    let mut sim = match qtra_firmware::annsmc_run() {
        Ok(sim) => sim,
        Err(e) => {
            eprintln!("the firmware case does not validate: {e}");
            std::process::exit(2);
        }
    };
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    while let Some(sample) = sim.step() {
        if let Err(e) = out.write_all(qtra_firmware::line(&sample).as_str().as_bytes()) {
            eprintln!("stdout: {e}");
            std::process::exit(1);
        }
    }
    if let Err(e) = out.flush() {
        eprintln!("stdout: {e}");
        std::process::exit(1);
    }
}

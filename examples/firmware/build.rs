//! Generates annsmc's shipped gains as constants (`OUT_DIR/shipped_annsmc.rs`)
//! from crates/qtra-shipped/tuned.json, parsed by the same serde_json as
//! qtra-shipped (the host reference checks the two agree bit for bit), and
//! puts memory.x where cortex-m-rt's link.x looks for it (firmware only).
use std::{env, fmt::Write, fs, path::PathBuf};

const TUNED: &str = "../../crates/qtra-shipped/tuned.json";

fn main() {
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-changed={TUNED}");
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));

    let text = fs::read_to_string(TUNED).expect("crates/qtra-shipped/tuned.json is readable");
    let file: serde_json::Value = serde_json::from_str(&text).expect("tuned.json is JSON");
    let gains = file["controllers"]["annsmc"]["gains"].as_object().expect("tuned.json has annsmc's gains");
    let mut code = String::from("/// annsmc's gains in crates/qtra-shipped/tuned.json: key, f64 bit patterns.\n");
    code.push_str("pub const SHIPPED_ANNSMC: &[(&str, &[u64])] = &[\n");
    let mut longest = 0;
    for (key, values) in gains {
        let values = values.as_array().expect("each gain is an array");
        longest = longest.max(values.len());
        write!(code, "    ({key:?}, &[").expect("writes to a String");
        for v in values {
            let v = v.as_f64().expect("each gain value is a number");
            write!(code, "{:#018x}, ", v.to_bits()).expect("writes to a String");
        }
        code.push_str("]),\n");
    }
    code.push_str("];\n/// The longest value list of [`SHIPPED_ANNSMC`].\n");
    writeln!(code, "pub const SHIPPED_ANNSMC_LONGEST: usize = {longest};").expect("writes to a String");
    fs::write(out.join("shipped_annsmc.rs"), code).expect("OUT_DIR is writable");

    if env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("none") {
        fs::copy("memory.x", out.join("memory.x")).expect("memory.x copies into OUT_DIR");
        println!("cargo:rustc-link-search={}", out.display());
        println!("cargo:rustc-link-arg-bin=firmware=-Tlink.x");
    }
}

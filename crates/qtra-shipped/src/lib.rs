//! # qtra-shipped
//!
//! The shipped parameter sets: `tuned.json` beside this crate's manifest,
//! compiled in, the defaults of every front end (`qtra.simulate(...,
//! gains=None)`, the CLI, reports, the Monte-Carlo study). Its own crate so
//! that every crate that needs the gains packages them (`cargo package`
//! includes the file).
//!
//! The file holds, per controller name, the tuned `gains` by `AnyGains` key,
//! (keys and lengths those of the controller's declared parameters),
//! their cost, and the method, seed, budget, scenarios and the command that
//! produced them; regenerate it with
//!
//! ```text
//! cargo run --release -p qtra-tune --bin qtra-tune -- tune --out crates/qtra-shipped/tuned.json
//! ```
//!
//! A controller absent from the file (or an entry the controller would
//! refuse) falls back to the core's hand-picked defaults,
//! [`AnyGains::default_for`]; the crate's tests check that every entry of
//! the shipped file is used, so the fallback never hides a broken entry.

#![warn(missing_docs)]

use std::collections::BTreeMap;
use std::sync::OnceLock;

use qtra_core::controller::{AnyGains, ControllerKind, ParamSet};
use qtra_core::Error;
use serde::{Deserialize, Serialize};

/// The file as compiled in.
pub const TUNED_JSON: &str = include_str!("../tuned.json");

/// One controller's entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Entry {
    /// Values per `AnyGains` key.
    pub gains: BTreeMap<String, Vec<f64>>,
    /// Closed-loop cost of the tuned gains.
    pub cost: f64,
    /// The core defaults' cost under the same cost function.
    pub default_cost: f64,
    /// Cost terms of the tuned gains: itae, chattering, saturation.
    #[serde(default)]
    pub cost_terms: BTreeMap<String, f64>,
    /// Evaluations spent.
    pub evaluations: usize,
    /// Wall time of the tuning, s.
    #[serde(default)]
    pub seconds: f64,
}

/// The whole file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TunedFile {
    /// Format version (1).
    pub format: u32,
    /// The command that wrote it.
    #[serde(default)]
    pub command: String,
    /// The optimizer (`"mcbdcs"`).
    #[serde(default)]
    pub method: String,
    /// Seed of every controller's run.
    #[serde(default)]
    pub seed: u64,
    /// Evaluation budget of every controller's run.
    #[serde(default)]
    pub evaluations: usize,
    /// Particles and communities.
    #[serde(default)]
    pub particles: usize,
    /// Communities (M-CBDCS).
    #[serde(default)]
    pub communities: usize,
    /// Scenario names the cost sums over.
    #[serde(default)]
    pub scenarios: Vec<String>,
    /// Plant names every scenario is flown on (the cost averages over all
    /// the runs); files before this field tuned on the nominal plant.
    #[serde(default = "nominal_only")]
    pub plants: Vec<String>,
    /// The cost function, in words.
    #[serde(default)]
    pub cost: String,
    /// Free text.
    #[serde(default)]
    pub note: String,
    /// Per controller name.
    pub controllers: BTreeMap<String, Entry>,
}

fn nominal_only() -> Vec<String> {
    vec!["nominal".into()]
}

impl TunedFile {
    /// Parses a file's text.
    pub fn parse(text: &str) -> Result<Self, Error> {
        serde_json::from_str(text)
            .map_err(|_| Error::UnknownName { arg: "tuned parameter file", expected: "valid JSON of format 1" })
    }

    /// The gains of an entry over the core defaults of `kind`, validated.
    pub fn gains(&self, kind: ControllerKind) -> Option<Result<AnyGains, Error>> {
        let entry = self.controllers.get(kind.name())?;
        let mut g = AnyGains::default_for(kind);
        Some((|| {
            for (k, v) in &entry.gains {
                g.set(k, v)?;
            }
            g.validate()?;
            Ok(g)
        })())
    }
}

/// The compiled-in file (a broken file reads as empty: the tests catch it).
pub fn shipped() -> &'static TunedFile {
    static FILE: OnceLock<TunedFile> = OnceLock::new();
    FILE.get_or_init(|| {
        TunedFile::parse(TUNED_JSON).unwrap_or_else(|_| TunedFile {
            format: 1,
            command: String::new(),
            method: String::new(),
            seed: 0,
            evaluations: 0,
            particles: 0,
            communities: 0,
            scenarios: Vec::new(),
            plants: nominal_only(),
            cost: String::new(),
            note: "unreadable".into(),
            controllers: BTreeMap::new(),
        })
    })
}

/// The shipped gains of `kind`: the tuned set if the file has a valid one,
/// else the core defaults.
pub fn shipped_gains(kind: ControllerKind) -> AnyGains {
    match shipped().gains(kind) {
        Some(Ok(g)) => g,
        _ => AnyGains::default_for(kind),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_file_parses_and_every_entry_is_valid() {
        let f = TunedFile::parse(TUNED_JSON).expect("tuned.json parses");
        assert_eq!(f.format, 1);
        for name in f.controllers.keys() {
            let kind = ControllerKind::from_name(name).expect("entry names a controller");
            let g = f.gains(kind).unwrap().expect("entry is valid");
            assert_eq!(shipped_gains(kind), g);
        }
    }

    #[test]
    fn every_controller_has_a_tuned_set_whose_recorded_cost_is_no_worse_than_the_defaults() {
        // The file's own numbers; qtra-tune's tests recompute both costs.
        let f = shipped();
        assert!(f.command.contains("qtra-tune") && f.evaluations > 0, "provenance recorded");
        for kind in ControllerKind::ALL {
            let e = f.controllers.get(kind.name()).unwrap_or_else(|| panic!("{} not tuned", kind.name()));
            assert!(
                e.cost.is_finite() && e.cost <= e.default_cost,
                "{}: {} vs {}",
                kind.name(),
                e.cost,
                e.default_cost
            );
            assert_eq!(e.evaluations, f.evaluations, "same budget for every controller");
            assert_ne!(shipped_gains(kind), AnyGains::default_for(kind));
        }
    }

    #[test]
    fn absent_controllers_fall_back_to_the_core_defaults() {
        let f = TunedFile::parse(r#"{"format": 1, "controllers": {}}"#).unwrap();
        assert!(f.gains(ControllerKind::Smc).is_none());
        let bad = TunedFile::parse(
            r#"{"format": 1, "controllers": {"smc": {"gains": {"c": [1, 2]}, "cost": 1, "default_cost": 2, "evaluations": 3}}}"#,
        )
        .unwrap();
        assert_eq!(bad.gains(ControllerKind::Smc).unwrap().unwrap_err().arg(), "c");
        assert!(TunedFile::parse("{").is_err());
    }
}

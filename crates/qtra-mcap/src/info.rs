//! What a run was: controller, scenario, plant, step, duration, seed and the
//! controller's gains, stored as the MCAP metadata record `qtra.run`.
//!
//! MCAP metadata is a string → string map. Numbers are written with Rust's
//! shortest round-trip formatting (`{}` of `f64`), so reading them back gives
//! the same bits; a gains key is stored as `gains.<key>` holding a JSON array
//! of numbers (`gains.c = [10.0,10.0,10.0]`).

use std::collections::BTreeMap;

use qtra_core::closed_loop::SimConfig;
use qtra_core::controller::ParamSet;

use crate::error::LogError;

/// Name of the metadata record.
pub const METADATA_NAME: &str = "qtra.run";

/// Version of the log layout (topics, fields); bumped on any change that an
/// older reader would misread.
pub const FORMAT_VERSION: &str = "1";

/// The format versions [`RunInfo::from_metadata`] reads; any other is
/// refused rather than misread.
pub const KNOWN_FORMAT_VERSIONS: [&str; 1] = [FORMAT_VERSION];

/// The parameters of one run, as logged.
#[derive(Debug, Clone, PartialEq)]
pub struct RunInfo {
    /// Controller name as in `qtra.CONTROLLERS` (`"smc_sat"`).
    pub controller: String,
    /// Scenario name as in `qtra.SCENARIOS` (`"step"`).
    pub scenario: String,
    /// `"nominal"` or `"rigid_body"`.
    pub plant: String,
    /// Step h, s.
    pub dt: f64,
    /// Duration, s.
    pub duration: f64,
    /// Seed of every random source.
    pub seed: u64,
    /// The controller's parameters by the API's gains keys, in key order.
    pub gains: Vec<(String, Vec<f64>)>,
}

impl RunInfo {
    /// A run of `controller` on `scenario`/`plant` with `config`; no gains.
    pub fn new(controller: &str, scenario: &str, plant: &str, config: &SimConfig) -> Self {
        RunInfo {
            controller: controller.to_string(),
            scenario: scenario.to_string(),
            plant: plant.to_string(),
            dt: config.dt,
            duration: config.duration,
            seed: config.seed,
            gains: Vec::new(),
        }
    }

    /// These info with the gains of `gains` (any law's), every key in its
    /// declared order.
    pub fn with_gains(mut self, gains: &impl ParamSet) -> Self {
        self.gains =
            gains.params().iter().enumerate().map(|(i, p)| (p.name.to_string(), gains.values(i).to_vec())).collect();
        self
    }

    /// The values of gains key `key`.
    pub fn gain(&self, key: &str) -> Option<&[f64]> {
        self.gains.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_slice())
    }

    /// The simulation configuration these info describe.
    pub fn config(&self) -> SimConfig {
        SimConfig { dt: self.dt, duration: self.duration, seed: self.seed }
    }

    /// The metadata map written to the log.
    pub fn to_metadata(&self, steps: usize) -> BTreeMap<String, String> {
        let mut m = BTreeMap::new();
        m.insert("format_version".into(), FORMAT_VERSION.into());
        m.insert("library".into(), format!("qtra-mcap {}", env!("CARGO_PKG_VERSION")));
        m.insert("controller".into(), self.controller.clone());
        m.insert("scenario".into(), self.scenario.clone());
        m.insert("plant".into(), self.plant.clone());
        m.insert("dt".into(), format!("{}", self.dt));
        m.insert("duration".into(), format!("{}", self.duration));
        m.insert("seed".into(), self.seed.to_string());
        m.insert("steps".into(), steps.to_string());
        for (k, v) in &self.gains {
            // serde_json writes shortest round-trip floats, like `{}`.
            let text = serde_json::to_string(v).unwrap_or_else(|_| "[]".into());
            m.insert(format!("gains.{k}"), text);
        }
        m
    }

    /// Parses [`RunInfo::to_metadata`]'s map back; a `format_version` not in
    /// [`KNOWN_FORMAT_VERSIONS`] (or none) is a [`LogError::Format`].
    pub fn from_metadata(m: &BTreeMap<String, String>) -> Result<Self, LogError> {
        let get = |key: &str| m.get(key).ok_or_else(|| LogError::format(METADATA_NAME, format!("missing key {key:?}")));
        let num = |key: &str| -> Result<f64, LogError> {
            let s = get(key)?;
            s.parse::<f64>().map_err(|_| LogError::format(METADATA_NAME, format!("{key} is not a number: {s:?}")))
        };
        let version = get("format_version")?;
        if !KNOWN_FORMAT_VERSIONS.contains(&version.as_str()) {
            return Err(LogError::format(
                METADATA_NAME,
                format!(
                    "format_version {version:?} is not one this reader knows ({})",
                    KNOWN_FORMAT_VERSIONS.join(", ")
                ),
            ));
        }
        let seed = get("seed")?;
        let seed = seed
            .parse::<u64>()
            .map_err(|_| LogError::format(METADATA_NAME, format!("seed is not an integer: {seed:?}")))?;
        let mut gains = Vec::new();
        for (k, v) in m.iter() {
            if let Some(key) = k.strip_prefix("gains.") {
                let values: Vec<f64> = serde_json::from_str(v)
                    .map_err(|e| LogError::format(METADATA_NAME, format!("{k} is not an array of numbers: {e}")))?;
                gains.push((key.to_string(), values));
            }
        }
        // Metadata maps are sorted by key; restore the controller's key order
        // where the key list is known, keep the map order otherwise.
        if let Some(kind) = gains_kind(get("controller")?) {
            let order: Vec<&str> = kind.params().iter().map(|p| p.name).collect();
            gains.sort_by_key(|(k, _)| order.iter().position(|o| o == k).unwrap_or(usize::MAX));
        }
        Ok(RunInfo {
            controller: get("controller")?.clone(),
            scenario: get("scenario")?.clone(),
            plant: get("plant")?.clone(),
            dt: num("dt")?,
            duration: num("duration")?,
            seed,
            gains,
        })
    }
}

fn gains_kind(name: &str) -> Option<qtra_core::controller::ControllerKind> {
    qtra_core::controller::ControllerKind::from_name(name)
}

#[cfg(test)]
mod tests {
    use super::*;
    use qtra_core::controller::{AnyGains, ControllerKind, SmcSatGains};

    #[test]
    fn metadata_round_trip_keeps_every_bit_and_key_order() {
        let mut g = SmcSatGains::default();
        g.c[1] = 0.1 + 0.2; // not representable in short decimal
        let config = SimConfig { dt: 1e-3 / 3.0, duration: 10.0, seed: u64::MAX };
        let info = RunInfo::new("smc_sat", "noise", "nominal", &config).with_gains(&AnyGains::SmcSat(g));
        let back = RunInfo::from_metadata(&info.to_metadata(30000)).unwrap();
        assert_eq!(back, info);
        let keys: Vec<&str> = back.gains.iter().map(|(k, _)| k.as_str()).collect();
        assert_eq!(keys, ["c", "eta", "phi"]);
        assert_eq!(ControllerKind::SmcSat.name(), "smc_sat");
    }

    #[test]
    fn a_missing_key_is_named() {
        let mut m = RunInfo::new("smc", "step", "nominal", &SimConfig::default()).to_metadata(1);
        m.remove("dt");
        let e = RunInfo::from_metadata(&m).unwrap_err().to_string();
        assert!(e.contains("\"dt\""), "{e}");
    }
}

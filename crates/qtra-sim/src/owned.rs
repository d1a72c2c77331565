//! A scenario that owns its tables: what the std side (Python, a tuning
//! problem, a batch) keeps, handing the core loop a borrowed
//! [`Scenario`] of it for each run.

use qtra_core::scenario::{
    Disturbance, DisturbancePart, DisturbanceTable, RefSample, RefTable, Reference, Scenario, Stages,
};
use qtra_core::Error;

/// A [`Scenario`] with its user tables and name owned.
#[derive(Debug, Clone, PartialEq)]
pub struct OwnedScenario {
    name: String,
    base: Scenario<'static>,
    reference: Option<(f64, Vec<RefSample>)>,
    disturbance: Vec<(f64, Vec<Stages>)>,
}

impl OwnedScenario {
    /// `base` (built-in shapes only) named `name`, its reference replaced by
    /// the table `reference` (control step, one sample per step) if given,
    /// and the tables `disturbance` (control step, one [`Stages`] per step)
    /// added after its own disturbance parts. Validated.
    pub fn new(
        name: String,
        base: Scenario<'static>,
        reference: Option<(f64, Vec<RefSample>)>,
        disturbance: Vec<(f64, Vec<Stages>)>,
    ) -> Result<Self, Error> {
        let owned = OwnedScenario { name, base, reference, disturbance };
        // The sum must have room for the tables.
        let mut d = owned.base.disturbance;
        for (dt, stages) in &owned.disturbance {
            d = d.plus(DisturbancePart::Table(DisturbanceTable { dt: *dt, stages }))?;
        }
        owned.get().validate()?;
        Ok(owned)
    }

    /// The name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Renamed.
    pub fn set_name(&mut self, name: String) {
        self.name = name;
    }

    /// The scenario without its tables (a table reference reads as the
    /// base's own reference there).
    pub fn base(&self) -> &Scenario<'static> {
        &self.base
    }

    /// The scenario without its tables, to change (faults; the tables and
    /// the name stay). Validated again by every run.
    pub fn base_mut(&mut self) -> &mut Scenario<'static> {
        &mut self.base
    }

    /// Whether it has tables (then it fits runs of one dt and length only).
    pub fn has_tables(&self) -> bool {
        self.reference.is_some() || !self.disturbance.is_empty()
    }

    /// The reference table, if any: (dt, samples).
    pub fn reference_table(&self) -> Option<(f64, &[RefSample])> {
        self.reference.as_ref().map(|(dt, s)| (*dt, s.as_slice()))
    }

    /// The scenario to fly, borrowing the tables.
    pub fn get(&self) -> Scenario<'_> {
        let reference = match &self.reference {
            Some((dt, samples)) => Reference::Table(RefTable { dt: *dt, samples }),
            None => self.base.reference,
        };
        let mut disturbance: Disturbance<'_> = self.base.disturbance;
        for (dt, stages) in &self.disturbance {
            // Room was checked by `new`.
            if let Ok(d) = disturbance.plus(DisturbancePart::Table(DisturbanceTable { dt: *dt, stages })) {
                disturbance = d;
            }
        }
        Scenario { name: &self.name, reference, disturbance, ..self.base }
    }
}

impl From<Scenario<'static>> for OwnedScenario {
    fn from(s: Scenario<'static>) -> Self {
        OwnedScenario { name: s.name.to_string(), base: s, reference: None, disturbance: Vec::new() }
    }
}

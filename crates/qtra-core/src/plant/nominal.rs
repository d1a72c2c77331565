//! The nominal attitude model of `docs/MODEL.md` §2 as a plant (with Case 3's
//! inertia mismatch and ℜ(t)): the torque command acts directly.

use crate::error::Error;
use crate::integrate::rk4_step;
use crate::model::{AttitudeDynamics, NominalModel};
use crate::params::Params;
use crate::scenario::{Scenario, Stages};

use super::{stage_picker, Plant};
use crate::{Real, StateOf, Vec3Of};

/// The nominal model of eq (12) as the truth: angles and rates integrated by
/// RK4, driven by u and ℜ at the stage times (the scenario's, passed in by
/// the loop), in the scalar `T`.
#[derive(Debug, Clone)]
pub struct NominalPlant<T: Real = f64> {
    model: NominalModel<T>,
    x: StateOf<T>,
}

impl<T: Real> NominalPlant<T> {
    /// The plant a scenario describes: the aircraft of `params` with the
    /// scenario's inertia scaling and initial state (its disturbance comes
    /// with each [`Plant::step`]).
    pub fn new(params: &Params, scenario: &Scenario) -> Result<Self, Error> {
        params.validate()?;
        scenario.validate()?;
        if let Some(f) = &scenario.rotor_fault {
            // The nominal plant has no rotors: refuse rather than ignore it.
            return Err(Error::OutOfRange {
                arg: "rotor_fault.rotor",
                rule: "absent: the nominal plant has no rotors (use rigid_body)",
                value: f.rotor as i64,
            });
        }
        let inertia = params.inertia.scaled_diagonal(scenario.plant_inertia_scale);
        inertia.validate()?;
        Ok(NominalPlant { model: NominalModel::new(inertia), x: scenario.x0.cast() })
    }

    /// The plant's own model (with any mismatch applied).
    pub fn model(&self) -> &NominalModel<T> {
        &self.model
    }
}

impl<T: Real> Plant<T> for NominalPlant<T> {
    #[inline]
    fn attitude(&self) -> StateOf<T> {
        self.x
    }

    #[inline]
    fn step(&mut self, t: f64, u: &Vec3Of<T>, h: f64, disturbance: &Stages<T>) {
        let dynamics = AttitudeDynamics { model: &self.model, disturbance: stage_picker(t, h, disturbance) };
        self.x = rk4_step(&dynamics, t, &self.x, u, h);
    }

    fn reset(&mut self, x0: &StateOf<T>) {
        self.x = *x0;
    }

    /// 20 ms: the plant itself has no stiff mode; the limit is what keeps the
    /// discrete sliding-mode laws from chattering into instability with the
    /// shipped gains (c·h ≪ 1).
    fn max_dt(&self) -> f64 {
        0.02
    }
}

//! Scenarios as data (`docs/MODEL.md` §6).
//!
//! A [`Scenario`] is a reference signal ([`Reference`]) plus what the world
//! adds: sensor noise, an external disturbance ℜ(t) ([`Disturbance`], a sum
//! of built-in parts such as the paper's Ψ(t), gusts and turbulence) and a
//! perturbed plant inertia. The paper's four cases are [`Scenario::new`];
//! any combination can be built by hand. User data (a reference at every
//! control step, a disturbance at every RK4 stage time) is borrowed from the
//! caller through the scenario's lifetime `'a`, so that nothing here
//! allocates. Angles are given in degrees only in the paper's cases, at the
//! edge, and stored in radians.

mod disturbance;
mod reference;

pub use disturbance::{
    turbulence_correlation, Disturbance, DisturbancePart, DisturbanceTable, Psi, Stages, Turbulence, CALM, MAX_PARTS,
    TURBULENCE_COMPONENTS, TURBULENCE_STREAM,
};
pub use reference::{Field, RefSample, RefTable, Reference, MULTISINE_MAX};

use crate::closed_loop::SimConfig;
use crate::error::{finite_all, non_negative, positive, Error};
use crate::rng::Rng;
use crate::{Real, State, StateOf, Vec3};

/// The four cases of Section 4, by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ScenarioKind {
    /// Case 1: a step to (3°, 1°, 2°).
    Step,
    /// Case 2: the step seen through clipped Gaussian sensor noise.
    Noise,
    /// Case 3: the step under Ψ(t) with the plant's inertia diagonal at 1.1×.
    Disturbance,
    /// Case 4: the hybrid superposition signal.
    Tracking,
}

impl ScenarioKind {
    /// Every case, in the order of the paper (and of `qtra.SCENARIOS`).
    pub const ALL: [ScenarioKind; 4] =
        [ScenarioKind::Step, ScenarioKind::Noise, ScenarioKind::Disturbance, ScenarioKind::Tracking];

    /// The name used by the Python API and the reports.
    pub const fn name(self) -> &'static str {
        match self {
            ScenarioKind::Step => "step",
            ScenarioKind::Noise => "noise",
            ScenarioKind::Disturbance => "disturbance",
            ScenarioKind::Tracking => "tracking",
        }
    }

    /// The case of a name, if it is one.
    pub fn from_name(name: &str) -> Option<Self> {
        ScenarioKind::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// White Gaussian sensor noise on all six measured components, clipped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorNoise {
    /// Standard deviation (rad, rad/s).
    pub sigma: f64,
    /// Every draw is clipped to ±clip.
    pub clip: f64,
}

impl SensorNoise {
    /// Case 2: σ = 0.01/3 clipped to ±0.01, the paper's "maximum amplitude 0.01".
    pub const CASE2: SensorNoise = SensorNoise { sigma: 0.01 / 3.0, clip: 0.01 };

    /// One noise vector n_k, drawn in component order 0..6: three
    /// [`Rng::normal_pair`]s, the values [`Rng::normal`] would give to 1e-14.
    #[inline]
    pub fn draw(&self, rng: &mut Rng) -> State {
        let mut n = State::zeros();
        for k in 0..3 {
            (n[2 * k], n[2 * k + 1]) = rng.normal_pair();
        }
        n.map(|z| (self.sigma * z).clamp(-self.clip, self.clip))
    }
}

/// What a faulty sensor delivers while the fault is active.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SensorFaultKind {
    /// One component of the measurement (0..6) reads NaN (a corrupt gyro axis).
    Nan {
        /// The component of `[φ, φ̇, θ, θ̇, ψ, ψ̇]`.
        component: usize,
    },
    /// The whole measurement is missing (recorded as NaN in every component).
    Dropout,
}

/// A sensor fault active for `start ≤ t < end` (s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorFault {
    /// What the sensor delivers.
    pub kind: SensorFaultKind,
    /// First faulty instant, s.
    pub start: f64,
    /// First healthy instant again, s.
    pub end: f64,
}

impl SensorFault {
    /// The measurement `y` as the faulty sensor delivers it at `t`.
    #[inline]
    pub fn apply<T: Real>(&self, t: f64, y: &mut StateOf<T>) {
        if t >= self.start && t < self.end {
            let nan = T::of(f64::NAN);
            match self.kind {
                SensorFaultKind::Nan { component } => y[component] = nan,
                SensorFaultKind::Dropout => y.fill(nan),
            }
        }
    }
}

/// What happens to a rotor of the rigid-body plant at a fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RotorFaultKind {
    /// The rotor stops producing thrust and the failure is detected: the
    /// allocator is told and redistributes over the other three.
    Failed,
    /// The motor sticks at the speed and tilt it has at the fault and keeps
    /// them; nothing detects it, so the allocator still counts on the rotor
    /// (the controllers see it only through the attitude).
    Stuck,
}

/// A rotor fault from `start` (s) to the end of the run (rigid-body plant only).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotorFault {
    /// What happens.
    pub kind: RotorFaultKind,
    /// The rotor, 0..4 (the allocation's numbering).
    pub rotor: usize,
    /// First faulty instant, s.
    pub start: f64,
}

/// One simulated situation: reference, noise, disturbance, plant mismatch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scenario<'a> {
    /// Its name in reports and logs (a paper case's: [`ScenarioKind::name`]).
    pub name: &'a str,
    /// The attitude reference.
    pub reference: Reference<'a>,
    /// Sensor noise, if any.
    pub noise: Option<SensorNoise>,
    /// External disturbance ℜ(t) ([`Disturbance::NONE`]: none).
    pub disturbance: Disturbance<'a>,
    /// The plant's inertia diagonal is this multiple of nominal (the
    /// controller keeps the nominal tensor). 1.0 = no mismatch.
    pub plant_inertia_scale: f64,
    /// Initial state x_0.
    pub x0: State,
    /// A sensor fault, if any (fault injection, beyond the paper).
    pub sensor_fault: Option<SensorFault>,
    /// A rotor fault, if any (rigid-body plant only; fault injection).
    pub rotor_fault: Option<RotorFault>,
}

/// Degrees to radians, element-wise.
fn deg(r: f64, p: f64, y: f64) -> Vec3 {
    Vec3::new(r, p, y) * (core::f64::consts::PI / 180.0)
}

impl Scenario<'static> {
    /// The named case.
    pub fn new(kind: ScenarioKind) -> Scenario<'static> {
        let step = Scenario {
            name: kind.name(),
            reference: Reference::Step { target: deg(3.0, 1.0, 2.0) },
            noise: None,
            disturbance: Disturbance::NONE,
            plant_inertia_scale: 1.0,
            x0: State::zeros(),
            sensor_fault: None,
            rotor_fault: None,
        };
        match kind {
            ScenarioKind::Step => step,
            ScenarioKind::Noise => Scenario { noise: Some(SensorNoise::CASE2), ..step },
            ScenarioKind::Disturbance => Scenario { disturbance: Psi::CASE3.into(), plant_inertia_scale: 1.1, ..step },
            ScenarioKind::Tracking => Scenario {
                reference: Reference::Hybrid {
                    a: deg(3.0, 1.0, 2.0),
                    b: deg(1.0, 0.5, 1.0),
                    c: deg(0.3, 0.2, 0.3),
                    w1: 1.0,
                    w2: 4.0,
                    tau: 0.5,
                },
                ..step
            },
        }
    }

    /// The case of a name (`"step"`, `"noise"`, `"disturbance"`, `"tracking"`).
    pub fn by_name(name: &str) -> Option<Scenario<'static>> {
        ScenarioKind::from_name(name).map(Scenario::new)
    }
}

impl<'a> Scenario<'a> {
    /// ℜ(t) as the plant sees it from outside (modelling error comes from the
    /// inertia mismatch, inside the plant).
    #[inline]
    pub fn disturbance_at(&self, t: f64) -> Vec3 {
        self.disturbance.at(t)
    }

    /// The tables fit a run of `config`: the step they were made for is the
    /// run's dt and they hold one entry per control step.
    pub fn validate_for(&self, config: &SimConfig) -> Result<(), Error> {
        let n = config.steps();
        if let Reference::Table(t) = &self.reference {
            if t.dt != config.dt {
                return Err(Error::invalid("reference.dt", "the run's dt (the table's grid)", t.dt));
            }
            if t.samples.len() != n {
                return Err(Error::Shape { arg: "reference", expected: n, got: t.samples.len() });
            }
        }
        for p in self.disturbance.parts() {
            if let DisturbancePart::Table(t) = p {
                if t.dt != config.dt {
                    return Err(Error::invalid("disturbance.dt", "the run's dt (the table's grid)", t.dt));
                }
                if t.stages.len() != n {
                    return Err(Error::Shape { arg: "disturbance", expected: n, got: t.stages.len() });
                }
            }
        }
        Ok(())
    }

    /// Every field finite and in range.
    pub fn validate(&self) -> Result<(), Error> {
        self.reference.validate()?;
        if let Some(n) = &self.noise {
            non_negative("noise.sigma", n.sigma)?;
            non_negative("noise.clip", n.clip)?;
        }
        self.disturbance.validate()?;
        positive("plant_inertia_scale", self.plant_inertia_scale)?;
        if let Some(f) = &self.sensor_fault {
            if let SensorFaultKind::Nan { component } = f.kind {
                if component >= 6 {
                    return Err(Error::OutOfRange {
                        arg: "sensor_fault.component",
                        rule: "in 0..6",
                        value: component as i64,
                    });
                }
            }
            crate::error::finite("sensor_fault.start", f.start)?;
            if f.end.is_nan() || f.end < f.start {
                return Err(Error::invalid("sensor_fault.end", ">= sensor_fault.start", f.end));
            }
        }
        if let Some(f) = &self.rotor_fault {
            if f.rotor >= crate::allocation::ROTORS {
                return Err(Error::OutOfRange {
                    arg: "rotor_fault.rotor",
                    rule: "a rotor index 0-3",
                    value: f.rotor as i64,
                });
            }
            crate::error::finite("rotor_fault.start", f.start)?;
        }
        finite_all("x0", self.x0.as_slice())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::closed_loop::{Sample, Simulation};
    use crate::controller::{Law, SmcSat, SmcSatGains};
    use crate::params::Params;
    use crate::plant::NominalPlant;

    const N: usize = 400;

    /// The states of a 0.4 s smc_sat run of `s` on the nominal plant.
    fn fly(s: Scenario<'_>) -> Result<[State; N], Error> {
        let params = Params::default();
        let config = SimConfig { duration: 0.4, ..SimConfig::default() };
        let controller = SmcSat::new(SmcSatGains::default(), &params.inertia)?;
        let mut sim = Simulation::new(controller, NominalPlant::new(&params, &s)?, s, &params, config)?;
        let mut out = [State::zeros(); N];
        sim.run(&mut |smp: &Sample| out[smp.k] = smp.x);
        Ok(out)
    }

    /// A reference and a disturbance given as tables of exactly what the
    /// analytic shapes give at the loop's times fly the same run, bit for bit.
    #[test]
    fn tables_of_the_loop_s_times_fly_the_analytic_run() {
        let chirp = Reference::Chirp {
            amplitude: Vec3::new(0.05, 0.02, 0.01),
            f0: 0.5,
            f1: 3.0,
            sweep: 0.4,
            offset: Vec3::zeros(),
        };
        let gust = DisturbancePart::Gust { start: 0.1, duration: 0.2, amplitude: Vec3::new(0.5, -0.4, 0.3) };
        let analytic = Scenario { reference: chirp, disturbance: gust.into(), ..Scenario::new(ScenarioKind::Step) };
        let h = 1e-3;
        let samples: [RefSample; N] = core::array::from_fn(|k| chirp.sample(k as f64 * h));
        let stages: [Stages; N] = core::array::from_fn(|k| gust.stages(k, k as f64 * h, h));
        let tabled = Scenario {
            reference: Reference::Table(RefTable { dt: h, samples: &samples }),
            disturbance: DisturbancePart::Table(DisturbanceTable { dt: h, stages: &stages }).into(),
            ..analytic
        };
        assert_eq!(fly(tabled).unwrap(), fly(analytic).unwrap());
    }

    #[test]
    fn a_table_that_does_not_fit_the_run_is_refused_naming_it() {
        let samples = [RefSample::default(); N - 1];
        let short = Scenario {
            reference: Reference::Table(RefTable { dt: 1e-3, samples: &samples }),
            ..Scenario::new(ScenarioKind::Step)
        };
        assert_eq!(fly(short).unwrap_err(), Error::Shape { arg: "reference", expected: N, got: N - 1 });
        let samples = [RefSample::default(); N];
        let other_dt = Scenario {
            reference: Reference::Table(RefTable { dt: 2e-3, samples: &samples }),
            ..Scenario::new(ScenarioKind::Step)
        };
        assert_eq!(fly(other_dt).unwrap_err().arg(), "reference.dt");
        let stages = [[Vec3::zeros(); 3]; N + 1];
        let long = Scenario {
            disturbance: DisturbancePart::Table(DisturbanceTable { dt: 1e-3, stages: &stages }).into(),
            ..Scenario::new(ScenarioKind::Step)
        };
        assert_eq!(fly(long).unwrap_err(), Error::Shape { arg: "disturbance", expected: N, got: N + 1 });
    }
}

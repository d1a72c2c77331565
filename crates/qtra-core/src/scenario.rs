//! The paper's four cases as data (`docs/MODEL.md` §6).
//!
//! A [`Scenario`] is a reference signal plus what the world adds: sensor
//! noise, an external disturbance Ψ(t) and a perturbed plant inertia. The four
//! named cases are constructors; any combination can be built by hand.
//! Angles are given in degrees only here, at the edge, and stored in radians.

use crate::error::{finite_all, non_negative, positive, Error};
use crate::rng::Rng;
use crate::{State, Vec3};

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

/// r, ṙ, r̈ at one instant, per channel (rad, rad/s, rad/s²).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RefSample {
    /// r.
    pub r: Vec3,
    /// ṙ.
    pub rd: Vec3,
    /// r̈.
    pub rdd: Vec3,
}

/// The attitude reference, analytic in t so that ṙ and r̈ are exact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reference {
    /// A step to `target` (rad) at t = 0, ṙ = r̈ = 0.
    Step {
        /// The held attitude, rad.
        target: Vec3,
    },
    /// r(t) = A(1 − e^{−t/τ}) + B sin(ω1 t) + C sin(ω2 t), per channel (Case 4).
    Hybrid {
        /// A, rad.
        a: Vec3,
        /// B, rad.
        b: Vec3,
        /// C, rad.
        c: Vec3,
        /// ω1, rad/s.
        w1: f64,
        /// ω2, rad/s.
        w2: f64,
        /// τ, s.
        tau: f64,
    },
}

impl Reference {
    /// r, ṙ, r̈ at `t`.
    #[inline]
    pub fn sample(&self, t: f64) -> RefSample {
        match *self {
            Reference::Step { target } => RefSample { r: target, rd: Vec3::zeros(), rdd: Vec3::zeros() },
            Reference::Hybrid { a, b, c, w1, w2, tau } => {
                let ex = libm::exp(-t / tau);
                let (s1, c1) = libm::sincos(w1 * t);
                let (s2, c2) = libm::sincos(w2 * t);
                RefSample {
                    r: a * (1.0 - ex) + b * s1 + c * s2,
                    rd: a * (ex / tau) + b * (w1 * c1) + c * (w2 * c2),
                    rdd: a * (-ex / (tau * tau)) - b * (w1 * w1 * s1) - c * (w2 * w2 * s2),
                }
            }
        }
    }

    /// The size of the step the response is judged against (rise, settling,
    /// overshoot): the target of a step, the A term of the hybrid signal.
    pub fn step_size(&self) -> Vec3 {
        match *self {
            Reference::Step { target } => target,
            Reference::Hybrid { a, .. } => a,
        }
    }

    fn validate(&self) -> Result<(), Error> {
        match self {
            Reference::Step { target } => finite_all("reference.target", target.as_slice()),
            Reference::Hybrid { a, b, c, w1, w2, tau } => {
                finite_all("reference.a", a.as_slice())?;
                finite_all("reference.b", b.as_slice())?;
                finite_all("reference.c", c.as_slice())?;
                non_negative("reference.w1", *w1)?;
                non_negative("reference.w2", *w2)?;
                positive("reference.tau", *tau)
            }
        }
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

    /// One noise vector n_k, drawn in component order 0..6.
    #[inline]
    pub fn draw(&self, rng: &mut Rng) -> State {
        State::from_fn(|_, _| (self.sigma * rng.normal()).clamp(-self.clip, self.clip))
    }
}

/// External disturbance Ψ(t) = a·sin(ω t) + b·1(t ≥ t_b), rad/s² (Case 3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disturbance {
    /// Sine amplitude per channel, rad/s².
    pub a: Vec3,
    /// Sine frequency, rad/s.
    pub omega: f64,
    /// Step amplitude per channel, rad/s².
    pub b: Vec3,
    /// Step time, s.
    pub t_b: f64,
}

impl Disturbance {
    /// Case 3: a = (0.5, 0.5, 0.3), ω = π, b = (0.3, 0.3, 0.2) from 5 s.
    pub const CASE3: Disturbance = Disturbance {
        a: Vec3::new(0.5, 0.5, 0.3),
        omega: core::f64::consts::PI,
        b: Vec3::new(0.3, 0.3, 0.2),
        t_b: 5.0,
    };

    /// Ψ(t).
    #[inline]
    pub fn at(&self, t: f64) -> Vec3 {
        let step = if t >= self.t_b { self.b } else { Vec3::zeros() };
        self.a * libm::sin(self.omega * t) + step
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
    pub fn apply(&self, t: f64, y: &mut State) {
        if t >= self.start && t < self.end {
            match self.kind {
                SensorFaultKind::Nan { component } => y[component] = f64::NAN,
                SensorFaultKind::Dropout => y.fill(f64::NAN),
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
pub struct Scenario {
    /// Which named case this was built as (reports and logs use its name).
    pub kind: ScenarioKind,
    /// The attitude reference.
    pub reference: Reference,
    /// Sensor noise, if any.
    pub noise: Option<SensorNoise>,
    /// External disturbance Ψ(t), if any.
    pub disturbance: Option<Disturbance>,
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

impl Scenario {
    /// The named case.
    pub fn new(kind: ScenarioKind) -> Scenario {
        let step = Scenario {
            kind,
            reference: Reference::Step { target: deg(3.0, 1.0, 2.0) },
            noise: None,
            disturbance: None,
            plant_inertia_scale: 1.0,
            x0: State::zeros(),
            sensor_fault: None,
            rotor_fault: None,
        };
        match kind {
            ScenarioKind::Step => step,
            ScenarioKind::Noise => Scenario { noise: Some(SensorNoise::CASE2), ..step },
            ScenarioKind::Disturbance => {
                Scenario { disturbance: Some(Disturbance::CASE3), plant_inertia_scale: 1.1, ..step }
            }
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
    pub fn by_name(name: &str) -> Option<Scenario> {
        ScenarioKind::from_name(name).map(Scenario::new)
    }

    /// ℜ(t) as the plant sees it from outside (modelling error comes from the
    /// inertia mismatch, inside the plant).
    #[inline]
    pub fn disturbance_at(&self, t: f64) -> Vec3 {
        match &self.disturbance {
            Some(d) => d.at(t),
            None => Vec3::zeros(),
        }
    }

    /// Every field finite and in range.
    pub fn validate(&self) -> Result<(), Error> {
        self.reference.validate()?;
        if let Some(n) = &self.noise {
            non_negative("noise.sigma", n.sigma)?;
            non_negative("noise.clip", n.clip)?;
        }
        if let Some(d) = &self.disturbance {
            finite_all("disturbance.a", d.a.as_slice())?;
            finite_all("disturbance.b", d.b.as_slice())?;
            non_negative("disturbance.omega", d.omega)?;
            crate::error::finite("disturbance.t_b", d.t_b)?;
        }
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

//! Scenario samplers: a template scenario whose parameters are drawn per
//! run (`docs/API.md`, `qtra.ScenarioSampler`; the Monte-Carlo study of
//! `docs/monte_carlo.md` is one).
//!
//! Run `seed` draws from `Rng::stream(seed, SAMPLER_STREAM)`, its own
//! stream, so the draws do not depend on the sensor noise (stream 0 of the
//! same seed). Draws happen in the order they were given; a per-channel
//! parameter takes three draws, roll, pitch, yaw. A `relative` draw
//! multiplies the template's value (value × x), an absolute one replaces it.
//! Every turbulence part of the template gets its own realisation per run,
//! seeded from the run's seed ([`turbulence_seed`]).

use qtra_core::rng::Rng;
use qtra_core::scenario::{DisturbancePart, Field, Scenario, SensorNoise, Turbulence};
use qtra_core::{Error, Vec3};

/// The stream of a run's draws (the Monte-Carlo study's, "MC").
pub const SAMPLER_STREAM: u64 = 0x4d43;

/// The seed of part `part`'s turbulence in run `seed`.
pub fn turbulence_seed(seed: u64, part: usize) -> u64 {
    Rng::stream(seed, SAMPLER_STREAM + 1 + part as u64).next_u64()
}

/// A distribution of one number.
#[derive(Debug, Clone, PartialEq)]
pub enum Dist {
    /// Always this value.
    Fixed(f64),
    /// Uniform on [lo, hi).
    Uniform {
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// Normal N(mean, std²).
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation.
        std: f64,
    },
    /// log-uniform on [lo, hi), lo > 0.
    LogUniform {
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// One of these values, each as likely.
    Choice(Vec<f64>),
}

impl Dist {
    /// One draw.
    pub fn draw(&self, rng: &mut Rng) -> f64 {
        match self {
            Dist::Fixed(v) => *v,
            Dist::Uniform { lo, hi } => rng.range(*lo, *hi),
            Dist::Normal { mean, std } => mean + std * rng.normal(),
            Dist::LogUniform { lo, hi } => (rng.range(lo.ln(), hi.ln())).exp(),
            Dist::Choice(v) => v[rng.below(v.len())],
        }
    }

    /// Finite parameters, lo ≤ hi, std ≥ 0, a non-empty choice.
    pub fn validate(&self, arg: &'static str) -> Result<(), Error> {
        let fin = |v: f64| qtra_core::error::finite(arg, v);
        match self {
            Dist::Fixed(v) => fin(*v),
            Dist::Uniform { lo, hi } => {
                fin(*lo)?;
                fin(*hi)?;
                if hi < lo {
                    return Err(Error::invalid(arg, ">= lo (uniform's hi)", *hi));
                }
                Ok(())
            }
            Dist::Normal { mean, std } => {
                fin(*mean)?;
                qtra_core::error::non_negative(arg, *std)
            }
            Dist::LogUniform { lo, hi } => {
                qtra_core::error::positive(arg, *lo)?;
                fin(*hi)?;
                if hi < lo {
                    return Err(Error::invalid(arg, ">= lo (log-uniform's hi)", *hi));
                }
                Ok(())
            }
            Dist::Choice(v) => {
                if v.is_empty() {
                    return Err(Error::OutOfRange { arg, rule: "a non-empty choice", value: 0 });
                }
                v.iter().try_for_each(|x| fin(*x))
            }
        }
    }
}

/// What a draw sets.
#[derive(Debug, Clone, PartialEq)]
pub enum Target {
    /// The plant's inertia scale.
    InertiaScale,
    /// The sensor noise's σ (clip 3σ, Case 2's rule).
    Noise,
    /// A parameter of the reference, by name.
    Reference(String),
    /// A parameter of disturbance part `part`, by name (turbulence: `sigma`,
    /// `tau`, `cutoff`).
    Disturbance(usize, String),
}

impl Target {
    /// The path as `qtra.ScenarioSampler` spells it (`"disturbance[1].sigma"`).
    pub fn path(&self) -> String {
        match self {
            Target::InertiaScale => "inertia_scale".into(),
            Target::Noise => "noise".into(),
            Target::Reference(f) => format!("reference.{f}"),
            Target::Disturbance(i, f) => format!("disturbance[{i}].{f}"),
        }
    }
}

/// One drawn parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Draw {
    /// What it sets.
    pub target: Target,
    /// Its distribution.
    pub dist: Dist,
    /// Multiply the template's value instead of replacing it.
    pub relative: bool,
}

/// Why a sampler was refused.
#[derive(Debug, Clone, PartialEq)]
pub enum SamplerError {
    /// A path that names no parameter of the template.
    UnknownPath(String),
    /// A refused distribution or drawn scenario.
    Core(Error),
}

impl std::fmt::Display for SamplerError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SamplerError::UnknownPath(p) => write!(f, "{p} names no parameter of the template scenario"),
            SamplerError::Core(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for SamplerError {}

impl From<Error> for SamplerError {
    fn from(e: Error) -> Self {
        SamplerError::Core(e)
    }
}

/// A template scenario and the draws that vary it per run.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioSampler {
    template: Scenario<'static>,
    draws: Vec<Draw>,
}

/// How a target is set: a number of channels and a setter.
enum Slot<'s> {
    Scalar(&'s mut f64),
    Channels(&'s mut Vec3),
}

fn slot<'s>(s: &'s mut Scenario<'static>, turb: &'s mut [Option<(Vec3, f64, f64)>], t: &Target) -> Option<Slot<'s>> {
    match t {
        Target::InertiaScale => Some(Slot::Scalar(&mut s.plant_inertia_scale)),
        Target::Noise => s.noise.as_mut().map(|n| Slot::Scalar(&mut n.sigma)),
        Target::Reference(f) => match s.reference.field(f)? {
            Field::Scalar(v) => Some(Slot::Scalar(v)),
            Field::Channels(v) => Some(Slot::Channels(v)),
        },
        Target::Disturbance(i, f) => {
            if let Some(Some((sigma, tau, cutoff))) = turb.get_mut(*i) {
                return match f.as_str() {
                    "sigma" => Some(Slot::Channels(sigma)),
                    "tau" => Some(Slot::Scalar(tau)),
                    "cutoff" => Some(Slot::Scalar(cutoff)),
                    _ => None,
                };
            }
            match s.disturbance.parts_mut().nth(*i)?.field(f)? {
                Field::Scalar(v) => Some(Slot::Scalar(v)),
                Field::Channels(v) => Some(Slot::Channels(v)),
            }
        }
    }
}

/// The turbulence parameters (σ, τ, cutoff) of each part (`None`: not turbulence).
fn turbulence_params(s: &Scenario<'static>) -> Vec<Option<(Vec3, f64, f64)>> {
    s.disturbance
        .parts()
        .map(|p| match p {
            DisturbancePart::Turbulence(t) => Some((t.sigma(), t.tau(), t.cutoff())),
            _ => None,
        })
        .collect()
}

impl ScenarioSampler {
    /// `template` varied by `draws`, each checked against it. A noise draw
    /// on a template without noise gives it Case 2's kind of noise.
    pub fn new(mut template: Scenario<'static>, draws: Vec<Draw>) -> Result<Self, SamplerError> {
        template.validate()?;
        if template.noise.is_none() && draws.iter().any(|d| d.target == Target::Noise) {
            template.noise = Some(SensorNoise { sigma: 0.0, clip: 0.0 });
        }
        let mut probe = template;
        let mut turb = turbulence_params(&probe);
        for d in &draws {
            d.dist.validate("sampler distribution")?;
            if slot(&mut probe, &mut turb, &d.target).is_none() {
                return Err(SamplerError::UnknownPath(d.target.path()));
            }
        }
        Ok(ScenarioSampler { template, draws })
    }

    /// The template.
    pub fn template(&self) -> &Scenario<'static> {
        &self.template
    }

    /// The draws, in order.
    pub fn draws(&self) -> &[Draw] {
        &self.draws
    }

    /// The scenario of run `seed`.
    pub fn sample(&self, seed: u64) -> Result<Scenario<'static>, Error> {
        let mut rng = Rng::stream(seed, SAMPLER_STREAM);
        let mut s = self.template;
        let mut turb = turbulence_params(&s);
        for d in &self.draws {
            let set = |v: &mut f64, rng: &mut Rng| {
                let x = d.dist.draw(rng);
                *v = if d.relative { *v * x } else { x };
            };
            match slot(&mut s, &mut turb, &d.target) {
                Some(Slot::Scalar(v)) => set(v, &mut rng),
                Some(Slot::Channels(v)) => {
                    for ch in 0..3 {
                        set(&mut v[ch], &mut rng);
                    }
                }
                None => {}
            }
        }
        if let Some(n) = &mut s.noise {
            if self.draws.iter().any(|d| d.target == Target::Noise) {
                // Case 2's rule: clipped at 3σ (σ = 0.01/3 → 0.01).
                n.clip = 3.0 * n.sigma;
            }
        }
        for (i, p) in s.disturbance.parts_mut().enumerate() {
            if let (DisturbancePart::Turbulence(t), Some(Some((sigma, tau, cutoff)))) = (&mut *p, turb.get(i)) {
                *t = Turbulence::new(*sigma, *tau, *cutoff, turbulence_seed(seed, i))?;
            }
        }
        s.validate()?;
        Ok(s)
    }
}

//! The supervised fitness of eq (28) for ANNSMC's networks (Section 3.2.1,
//! Steps 3 and 9): how well the RBF outputs match the ideal switching factor
//! on training samples taken from closed-loop runs.
//!
//! ```text
//! f = (1/N) Σ_{n=1..N} Σ_{m=1..M} (y_mn − ŷ_mn)²                       eq (28)
//! y_mn = clamp(W_mᵀ h_m(X_mn), 0, μ_max,m)                              the network of channel m, eq (22), (27)
//! ŷ_mn = μ*_mn = min((|ℜ̃_mn| + λ_m|s_mn|)/η_m + margin_m, μ_max,m)     the ideal factor (`docs/MODEL.md` §5)
//! ```
//!
//! M = 3 output neurons (one network per channel), X = [s, ṡ̂]. The samples
//! are recorded while ANNSMC flies the chosen scenarios (nominal plant) with
//! a base set of gains: X from its status (s, the filtered ṡ̂), ℜ̃ from
//! [`Annsmc::residual`], every `stride`-th step. The parameter vector is the
//! network only — centres, widths, weights — in the same ranges as the
//! closed-loop tuning ([`crate::tuning::tunables`]); c, η, λ, margin and
//! μ_max are those of the base gains, because they shape the samples
//! themselves. The result is the starting point of the online adaptation
//! (Steps 9–11 run inside the controller).

use qtra_core::closed_loop::{SimConfig, Simulation};
use qtra_core::controller::{Annsmc, AnnsmcGains, AnyGains, ControllerKind, Law, ParamSet};
use qtra_core::params::Params;
use qtra_core::plant::NominalPlant;
use qtra_core::rbf::Rbf;
use qtra_core::scenario::{Scenario, ScenarioKind};
use qtra_core::Error;

use crate::problem::{Bounds, Problem};
use crate::solver::{Budget, Observer, OptResult};
use crate::tuning::{tunables, GainSpace};
use crate::{minimize_observed, Method};

/// Training samples, per channel: network inputs and the ideal μ*.
#[derive(Debug, Clone, PartialEq)]
pub struct Samples {
    /// X = [s, ṡ̂] per channel.
    pub x: [Vec<[f64; 2]>; 3],
    /// μ* per channel.
    pub target: [Vec<f64>; 3],
}

impl Samples {
    /// Number of samples N (per channel).
    pub fn len(&self) -> usize {
        self.target[0].len()
    }

    /// No samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Records ANNSMC with `gains` on `scenarios` (nominal plant, `config`),
    /// one sample every `stride` ≥ 1 steps, skipping non-finite ones.
    pub fn record(
        gains: &AnnsmcGains,
        scenarios: &[ScenarioKind],
        config: SimConfig,
        stride: usize,
    ) -> Result<Samples, Error> {
        if stride == 0 {
            return Err(Error::OutOfRange { arg: "stride", rule: ">= 1", value: 0 });
        }
        let params = Params::default();
        let mut out = Samples { x: Default::default(), target: Default::default() };
        for kind in scenarios {
            let sc = Scenario::new(*kind);
            let controller = Annsmc::new(*gains, &params.inertia)?;
            let plant = NominalPlant::new(&params, &sc)?;
            let mut sim = Simulation::new(controller, plant, sc, &params, config)?;
            while let Some(sample) = sim.step() {
                if sample.k % stride != 0 {
                    continue;
                }
                let st = sample.status;
                let residual = sim.controller().residual();
                for m in 0..3 {
                    let (s, sd) = (st.sliding[m], st.sliding_rate[m]);
                    let ideal = ((residual[m].abs() + gains.lambda[m] * s.abs()) / gains.eta[m] + gains.margin[m])
                        .min(gains.mu_max[m]);
                    if s.is_finite() && sd.is_finite() && ideal.is_finite() {
                        out.x[m].push([s, sd]);
                        out.target[m].push(ideal);
                    }
                }
            }
        }
        // Channels could in principle drop different samples; keep N common.
        let n = out.target.iter().map(Vec::len).min().unwrap_or(0);
        for m in 0..3 {
            out.x[m].truncate(n);
            out.target[m].truncate(n);
        }
        if n == 0 {
            return Err(Error::OutOfRange { arg: "samples", rule: "at least one finite sample", value: 0 });
        }
        Ok(out)
    }
}

/// Eq (28) over ANNSMC's network parameters, as a [`Problem`].
#[derive(Debug, Clone)]
pub struct Eq28Fitness {
    space: GainSpace,
    samples: Samples,
}

impl Eq28Fitness {
    /// The fitness of networks over `base` (which supplies c, η, μ_max…) on
    /// `samples`.
    pub fn new(base: AnnsmcGains, samples: Samples) -> Result<Self, Error> {
        let net: Vec<_> =
            tunables(ControllerKind::Annsmc).iter().copied().filter(|t| t.key != "c" && t.key != "eta").collect();
        Ok(Eq28Fitness { space: GainSpace::with(AnyGains::Annsmc(base), &net)?, samples })
    }

    /// The parameter space (centres, widths, weights).
    pub fn space(&self) -> &GainSpace {
        &self.space
    }

    /// The samples.
    pub fn samples(&self) -> &Samples {
        &self.samples
    }

    /// f of eq (28) for `gains`' networks.
    pub fn fitness(&self, gains: &AnnsmcGains) -> f64 {
        let n = self.samples.len();
        let mut sum = 0.0;
        for m in 0..3 {
            let net: Rbf<4> = gains.network(m);
            let mu_max = gains.mu_max[m];
            for (x, t) in self.samples.x[m].iter().zip(&self.samples.target[m]) {
                let y = net.output(x).clamp(0.0, mu_max);
                sum += (y - t) * (y - t);
            }
        }
        sum / n as f64
    }
}

impl Problem for Eq28Fitness {
    fn bounds(&self) -> &Bounds {
        self.space.bounds()
    }
    fn cost(&self, x: &[f64]) -> f64 {
        match self.space.decode(x) {
            Ok(AnyGains::Annsmc(g)) if g.validate().is_ok() => self.fitness(&g),
            _ => f64::NAN,
        }
    }
}

/// What [`tune_eq28`] returns.
#[derive(Debug, Clone)]
pub struct Fitted {
    /// The base gains with the fitted networks.
    pub gains: AnnsmcGains,
    /// Eq (28) of the fitted networks.
    pub fitness: f64,
    /// Eq (28) of the base gains' networks.
    pub base_fitness: f64,
    /// Number of training samples N.
    pub samples: usize,
    /// The optimizer's run.
    pub run: OptResult,
}

/// Steps 1–8 with eq (28): samples from `base` on `scenarios` (10 s at
/// 1 kHz, one sample per 10 ms), then the networks minimising eq (28).
pub fn tune_eq28<'a>(
    base: AnnsmcGains,
    scenarios: &[ScenarioKind],
    method: Method,
    budget: Budget,
    seed: u64,
    threads: Option<usize>,
    observers: Vec<Box<dyn Observer + 'a>>,
) -> Result<Fitted, Error> {
    let samples = Samples::record(&base, scenarios, SimConfig::default(), 10)?;
    let problem = Eq28Fitness::new(base, samples)?;
    let run = minimize_observed(&problem, method, budget, seed, threads, observers)?;
    if run.x.is_empty() {
        return Err(Error::invalid("eq (28) fitness", "finite for at least one evaluated point", run.fun));
    }
    let AnyGains::Annsmc(gains) = problem.space().decode(&run.x)? else {
        unreachable!("the space is annsmc's");
    };
    Ok(Fitted {
        gains,
        fitness: problem.fitness(&gains),
        base_fitness: problem.fitness(&base),
        samples: problem.samples().len(),
        run,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_and_fitness_follow_eq_28() {
        let base = AnnsmcGains::default();
        let cfg = SimConfig { duration: 0.5, ..SimConfig::default() };
        let s = Samples::record(&base, &[ScenarioKind::Step], cfg, 5).unwrap();
        assert_eq!(s.len(), 100);
        let f = Eq28Fitness::new(base, s.clone()).unwrap();
        assert_eq!(f.space().dim(), 24 + 12 + 12);
        // By hand: the mean over samples of the squared error summed over channels.
        let mut want = 0.0;
        for m in 0..3 {
            for (x, t) in s.x[m].iter().zip(&s.target[m]) {
                let y = base.network(m).output(x).clamp(0.0, base.mu_max[m]);
                want += (y - t).powi(2);
            }
        }
        want /= s.len() as f64;
        assert!((f.fitness(&base) - want).abs() < 1e-12 * want.max(1.0));
        assert!(Samples::record(&base, &[ScenarioKind::Step], cfg, 0).is_err());
    }

    #[test]
    fn a_short_eq28_tuning_fits_better_than_the_hand_layout() {
        let base = AnnsmcGains::default();
        let cfg = SimConfig { duration: 1.0, ..SimConfig::default() };
        let s = Samples::record(&base, &[ScenarioKind::Disturbance], cfg, 10).unwrap();
        let p = Eq28Fitness::new(base, s).unwrap();
        let r = crate::minimize(&p, Method::default(), Budget::evaluations(400), 0, Some(1)).unwrap();
        let hand = p.fitness(&base);
        assert!(r.fun < hand, "tuned {} vs hand {hand}", r.fun);
    }
}

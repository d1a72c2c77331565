//! The batch engine on lanes: Monte-Carlo runs on the nominal plant stepped
//! [`WIDTH`] at a time as structure-of-arrays lanes ([`qtra_core::lanes`]),
//! one run per lane, each keeping its own seed, noise stream, inertia
//! scale, initial state, gains and controller state; rayon splits the lane
//! groups across cores.
//!
//! Every run's result is the same bits as [`run_one`] of it alone: each lane
//! does the scalar loop's IEEE operations in the scalar loop's order (the
//! tests below compare every run's metrics bit for bit; those of
//! `qtra_core::lanes` the math and noise kernels lane by lane). What differs between runs of one scenario family
//! (the sensor noise draws, faults, references or disturbances that are not
//! the same in every lane) is computed per lane by the scalar code itself;
//! what is the same in every lane (the reference and ℜ of a fixed case) is
//! computed once per group.
//!
//! The law, the plant and the clamp are the vector part. The group loop is
//! compiled twice — for baseline x86-64 (SSE2: two lanes an instruction)
//! and with AVX2 + FMA (four) — and [`Isa::detect`] picks once, at run time,
//! so the wheel still runs on any x86-64. The two give the same bits: no
//! operation changes (Rust never contracts a multiply and an add into an
//! FMA), only the width.
//!
//! A law without a lane kernel ([`lane_kernel`]) and a group whose runs
//! differ in step or duration run through the scalar [`run_one`].

// Lane loops index several arrays at once; an index reads clearest.
#![allow(clippy::needless_range_loop)]
use qtra_core::closed_loop::{SimConfig, Simulation, StageCarry};
use qtra_core::controller::{
    Annsmc, AnnsmcLanes, AnyController, AnyGains, Cnnsmc, CnnsmcLanes, ControllerKind, Dipid, DipidLanes, Smc,
    SmcLanes, SmcSat, SmcSatLanes, Stsmc, StsmcLanes, H,
};
use qtra_core::lanes::{
    angles, gather3, lane3, splat3, LaneBits, LaneLaw, Lanes, ModelLanes, NominalLanes, RefLanes, V3,
};
use qtra_core::metrics::{Metrics, MetricsAccumulator, MetricsLanes};
use qtra_core::params::{Inertia, Params};
use qtra_core::plant::{AnyPlant, NominalPlant, Plant, PlantKind};
use qtra_core::rng::{box_muller, unit, xoshiro256pp, Rng};
use qtra_core::scenario::{RefSample, SensorNoise};
use qtra_core::{State, Vec3};
use rayon::prelude::*;

use crate::{pool_size, run_batch, run_one, BatchError, MaxErrorLanes, RunSpec, RunSummary};

/// Runs per lane group: one AVX2 register of `f64`.
pub const WIDTH: usize = 4;

/// The instruction set a lane group is compiled for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Isa {
    /// Baseline x86-64 (SSE2), or whatever the target has elsewhere.
    Baseline,
    /// x86-64 with AVX2 and FMA.
    Avx2,
}

impl Isa {
    /// The widest this CPU runs (checked once per call, a few ns).
    pub fn detect() -> Isa {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
            return Isa::Avx2;
        }
        Isa::Baseline
    }

    /// `f()` compiled for this instruction set: with `Avx2` the closure is
    /// inlined into a function built with AVX2 + FMA, so its vector code
    /// uses them (mark the closure `#[inline(always)]`, and what it calls:
    /// a part left out of line runs on the baseline). Both give the same
    /// bits, so `Avx2` on a CPU without it runs the baseline instead.
    #[inline(always)]
    pub fn run<R>(self, f: impl FnOnce() -> R) -> R {
        #[cfg(target_arch = "x86_64")]
        if self == Isa::Avx2 && Isa::detect() == Isa::Avx2 {
            // SAFETY: the CPU has AVX2 and FMA (just checked; std caches it).
            return unsafe { avx2(f) };
        }
        f()
    }
}

/// [`Isa::run`]'s AVX2 + FMA body (`#[inline]`: see `kernel`).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
unsafe fn avx2<R>(f: impl FnOnce() -> R) -> R {
    f()
}

/// How [`run_nominal_batch_with`] steps the runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Engine {
    /// One [`Simulation`] per run ([`run_batch`]).
    Scalar,
    /// [`WIDTH`] runs per lane group, compiled for `Isa`.
    Lanes(Isa),
}

impl Engine {
    /// Lanes on the widest instruction set this CPU has.
    pub fn best() -> Engine {
        Engine::Lanes(Isa::detect())
    }
}

/// [`run_batch`] on the nominal plant for the law `gains` built on the
/// controller model `model`, on the best [`Engine`]: the same results, bit
/// for bit, as the scalar loop.
pub fn run_nominal_batch<'a, S>(
    gains: &AnyGains,
    model: &Inertia,
    params: &Params,
    runs: usize,
    spec: S,
    after: f64,
    threads: Option<usize>,
) -> Result<Vec<RunSummary>, BatchError>
where
    S: Fn(usize) -> RunSpec<'a> + Sync,
{
    run_nominal_batch_with(Engine::best(), gains, model, params, runs, spec, after, threads)
}

/// [`run_nominal_batch`] on a chosen engine (the benches and the tests
/// compare them).
#[allow(clippy::too_many_arguments)]
pub fn run_nominal_batch_with<'a, S>(
    engine: Engine,
    gains: &AnyGains,
    model: &Inertia,
    params: &Params,
    runs: usize,
    spec: S,
    after: f64,
    threads: Option<usize>,
) -> Result<Vec<RunSummary>, BatchError>
where
    S: Fn(usize) -> RunSpec<'a> + Sync,
{
    let nominal = |p: &Params, s: &qtra_core::scenario::Scenario<'a>| AnyPlant::new(PlantKind::Nominal, p, s);
    let isa = match engine {
        Engine::Lanes(isa) if lane_kernel(gains.kind()) => isa,
        _ => return run_batch(|| gains.build(model), params, runs, spec, nominal, after, threads),
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(pool_size(threads))
        .build()
        .map_err(|e| BatchError::ThreadPool(e.to_string()))?;
    let groups = runs.div_ceil(WIDTH);
    let group = |g: usize| -> Result<Vec<RunSummary>, qtra_core::Error> {
        let first = g * WIDTH;
        let count = WIDTH.min(runs - first);
        // A short last group is padded with copies of its last run.
        let specs: [RunSpec<'a>; WIDTH] = core::array::from_fn(|j| spec(first + j.min(count - 1)));
        let mut out = match fly_group(isa, gains, model, params, &specs, after) {
            Some(r) => r?,
            None => scalar_runs(gains, model, params, &specs, after)?,
        };
        out.truncate(count);
        Ok(out)
    };
    let out = pool.install(|| (0..groups).into_par_iter().map(group).collect::<Result<Vec<_>, _>>())?;
    Ok(out.into_iter().flatten().collect())
}

/// The metrics of `specs`, flown on this thread by the law `gains` (built on
/// `model`) on the nominal plant in lane groups — the tuner's closed-loop
/// cost, one candidate's scenarios side by side —, the scalar loop's bits;
/// `None` for a law without a lane kernel.
pub fn nominal_metrics(
    gains: &AnyGains,
    model: &Inertia,
    params: &Params,
    specs: &[RunSpec<'_>],
) -> Option<Result<Vec<Metrics>, qtra_core::Error>> {
    if !lane_kernel(gains.kind()) {
        return None;
    }
    let isa = Isa::detect();
    let mut out = Vec::with_capacity(specs.len());
    for chunk in specs.chunks(WIDTH) {
        let group: [RunSpec<'_>; WIDTH] = core::array::from_fn(|j| chunk[j.min(chunk.len() - 1)]);
        match fly_group(isa, gains, model, params, &group, 0.0)? {
            Ok(r) => out.extend(r.into_iter().take(chunk.len()).map(|r| r.metrics)),
            Err(e) => return Some(Err(e)),
        }
    }
    Some(Ok(out))
}

/// The runs of `specs` one by one through the scalar loop ([`run_one`]).
fn scalar_runs(
    gains: &AnyGains,
    model: &Inertia,
    params: &Params,
    specs: &[RunSpec<'_>],
    after: f64,
) -> Result<Vec<RunSummary>, qtra_core::Error> {
    specs
        .iter()
        .map(|s| {
            run_one(gains.build(model)?, AnyPlant::new(PlantKind::Nominal, params, &s.scenario)?, params, s, after)
        })
        .collect()
}

/// The scalar law of a lane kernel, out of the registry's enum.
trait FromAny: Sized {
    fn from_any(c: AnyController) -> Option<Self>;
}

/// The lane kernels, one line each (`Variant(scalar law, its lanes)`):
/// [`lane_kernel`], the engine's dispatch and the scalar law's extraction
/// follow from this list.
macro_rules! lane_kernels {
    ($($variant:ident($law:ty, $lanes:ty)),* $(,)?) => {
        /// Whether `kind` has a lane kernel (a law without one runs the
        /// scalar loop).
        pub fn lane_kernel(kind: ControllerKind) -> bool {
            // A law registered without a lane kernel falls through.
            #[allow(unreachable_patterns)]
            match kind {
                $(ControllerKind::$variant => true,)*
                _ => false,
            }
        }

        /// One lane group of the law `gains`; `None` for a law without a
        /// lane kernel.
        fn fly_group(
            isa: Isa,
            gains: &AnyGains,
            model: &Inertia,
            params: &Params,
            specs: &[RunSpec<'_>; WIDTH],
            after: f64,
        ) -> Option<Result<Vec<RunSummary>, qtra_core::Error>> {
            #[allow(unreachable_patterns)]
            Some(match gains.kind() {
                $(ControllerKind::$variant => kernel::$variant::fly(isa, gains, model, params, specs, after),)*
                _ => return None,
            })
        }

        /// Each law's [`fly`] in a module of its own. rustc assigns code to
        /// codegen units by module: in one module the kernels (each step
        /// loop inlined whole, once per instruction set) made one unit,
        /// which LLVM optimised on one core (four minutes on a 2-core VM);
        /// apart, they are optimised in parallel. `fly` and `avx2` are
        /// `#[inline]` so that their instances are compiled here, in each
        /// law's module, not in this one's.
        mod kernel {
            $(#[allow(non_snake_case)]
            pub(super) mod $variant {
                use super::super::*;

                pub(in super::super) fn fly(
                    isa: Isa,
                    gains: &AnyGains,
                    model: &Inertia,
                    params: &Params,
                    specs: &[RunSpec<'_>; WIDTH],
                    after: f64,
                ) -> Result<Vec<RunSummary>, qtra_core::Error> {
                    super::super::fly::<$lanes>(isa, gains, model, params, specs, after)
                }
            })*
        }

        $(impl FromAny for $law {
            fn from_any(c: AnyController) -> Option<Self> {
                match c {
                    AnyController::$variant(c) => Some(c),
                    _ => None,
                }
            }
        })*
    };
}

lane_kernels!(
    Annsmc(Annsmc<H>, AnnsmcLanes<WIDTH, H>),
    Cnnsmc(Cnnsmc<H>, CnnsmcLanes<WIDTH, H>),
    Dipid(Dipid, DipidLanes<WIDTH>),
    Smc(Smc, SmcLanes<WIDTH>),
    SmcSat(SmcSat, SmcSatLanes<WIDTH>),
    Stsmc(Stsmc, StsmcLanes<WIDTH>),
);

/// One lane group: validated run by run exactly as [`run_one`] validates
/// (a [`Simulation`] is built for each, and read from), then flown on
/// lanes, or alone when the runs' grids differ (`#[inline]`: see `kernel`).
#[inline]
fn fly<'a, K>(
    isa: Isa,
    gains: &AnyGains,
    model: &Inertia,
    params: &Params,
    specs: &[RunSpec<'a>; WIDTH],
    after: f64,
) -> Result<Vec<RunSummary>, qtra_core::Error>
where
    K: LaneLaw<WIDTH>,
    K::Scalar: FromAny,
{
    let mut sims = Vec::with_capacity(WIDTH);
    for s in specs {
        if !(after >= 0.0 && after < s.config.duration) {
            return Err(qtra_core::Error::invalid("after", "in [0, duration)", after));
        }
        let law = K::Scalar::from_any(gains.build(model)?).expect("the kind was matched");
        let plant = NominalPlant::new(params, &s.scenario)?;
        sims.push(Simulation::new(law, plant, s.scenario, params, s.config)?);
    }
    let same_grid =
        specs.iter().all(|s| s.config.dt == specs[0].config.dt && s.config.steps() == specs[0].config.steps());
    if !same_grid {
        return scalar_runs(gains, model, params, specs, after);
    }
    let sims: [Simulation<'a, K::Scalar, NominalPlant>; WIDTH] = match sims.try_into() {
        Ok(s) => s,
        Err(_) => unreachable!("one simulation per lane"),
    };
    let group = Group::<K>::new(&sims, params, after);
    Ok(isa
        .run(
            #[inline(always)]
            || group.run(&sims),
        )
        .to_vec())
}

/// The state of one lane group: the vector part (law, plant) and each
/// lane's scalar part (noise stream, ℜ carry, metrics).
struct Group<K: LaneLaw<WIDTH>> {
    law: K,
    plant: NominalLanes<WIDTH>,
    u_max: V3<WIDTH>,
    noise: NoiseLanes,
    stages: [StageCarry; WIDTH],
    metrics: MetricsLanes<WIDTH>,
    max_error: MaxErrorLanes<WIDTH>,
    config: SimConfig,
}

impl<K: LaneLaw<WIDTH>> Group<K> {
    fn new(sims: &[Simulation<'_, K::Scalar, NominalPlant>; WIDTH], params: &Params, after: f64) -> Self {
        let laws: [&K::Scalar; WIDTH] = core::array::from_fn(|l| sims[l].controller());
        let x0: [State; WIDTH] = core::array::from_fn(|l| sims[l].plant().attitude());
        let config = *sims[0].config();
        Group {
            law: K::gather(&laws),
            plant: NominalLanes {
                model: ModelLanes::gather(|l| *sims[l].plant().model()),
                x: core::array::from_fn(|i| Lanes::gather(|l| x0[l][i])),
            },
            u_max: gather3(|_| params.u_max.into()),
            noise: NoiseLanes::new(sims),
            stages: core::array::from_fn(|l| StageCarry::new(&sims[l].scenario().disturbance)),
            metrics: MetricsLanes::gather(&core::array::from_fn(|l| {
                MetricsAccumulator::new(sims[l].scenario(), config.dt, sims[l].steps())
            })),
            max_error: MaxErrorLanes::new(after, config.dt),
            config,
        }
    }

    /// Every step of the runs, `docs/MODEL.md` §4 in each lane.
    #[inline(always)]
    fn run(mut self, sims: &[Simulation<'_, K::Scalar, NominalPlant>; WIDTH]) -> [RunSummary; WIDTH] {
        let scenarios: [&qtra_core::scenario::Scenario; WIDTH] = core::array::from_fn(|l| sims[l].scenario());
        let shared_reference = scenarios.iter().all(|s| s.reference == scenarios[0].reference);
        let shared_disturbance = scenarios.iter().all(|s| s.disturbance == scenarios[0].disturbance);
        let noisy = scenarios.map(|s| s.noise.is_some());
        let faults = scenarios.map(|s| s.sensor_fault);
        let h = self.config.dt;
        for k in 0..sims[0].steps() {
            let t = k as f64 * h;
            // 1. measurement
            let x = self.plant.x;
            let mut y = x;
            if noisy == [true; WIDTH] {
                let n = self.noise.draw();
                for i in 0..6 {
                    y[i] = x[i] + n[i];
                }
            } else if noisy != [false; WIDTH] {
                let n = self.noise.draw();
                for (l, _) in noisy.iter().enumerate().filter(|(_, n)| **n) {
                    for i in 0..6 {
                        y[i].0[l] = x[i].0[l] + n[i].0[l];
                    }
                }
            }
            for (l, f) in faults.iter().enumerate() {
                if let Some(f) = f {
                    let mut yl = State::from_fn(|i, _| y[i].0[l]);
                    f.apply(t, &mut yl);
                    for i in 0..6 {
                        y[i].0[l] = yl[i];
                    }
                }
            }
            // 2. reference
            let r = if shared_reference {
                splat_ref(&scenarios[0].reference.sample_at(k, t))
            } else {
                let rs: [RefSample; WIDTH] = core::array::from_fn(|l| scenarios[l].reference.sample_at(k, t));
                RefLanes {
                    r: gather3(|l| rs[l].r.into()),
                    rd: gather3(|l| rs[l].rd.into()),
                    rdd: gather3(|l| rs[l].rdd.into()),
                }
            };
            // 3. control, the clamp to ±u_max (a non-finite command is zero)
            let mut raw = self.law.update(&y, &r, h);
            if !qtra_core::lanes::all_finite(&raw) {
                for l in 0..WIDTH {
                    if !lane3(&raw, l).iter().all(|v| v.is_finite()) {
                        raw.iter_mut().for_each(|c| c.0[l] = 0.0);
                    }
                }
            }
            let mut u = raw;
            for c in 0..3 {
                u[c] = raw[c].clamp(-self.u_max[c], self.u_max[c]);
            }
            // 5. integrate
            let stages: [V3<WIDTH>; 3] = if shared_disturbance {
                // The same ℜ in every lane: lane 0's carry serves all.
                let st = self.stages[0].next(&scenarios[0].disturbance, k, t, h);
                [splat3(st[0].into()), splat3(st[1].into()), splat3(st[2].into())]
            } else {
                let st: [[Vec3; 3]; WIDTH] =
                    core::array::from_fn(|l| self.stages[l].next(&scenarios[l].disturbance, k, t, h));
                [gather3(|l| st[l][0].into()), gather3(|l| st[l][1].into()), gather3(|l| st[l][2].into())]
            };
            self.plant.step(&u, h, &stages);
            // 4. record
            let saturated = [raw[0].ne(u[0]), raw[1].ne(u[1]), raw[2].ne(u[2])];
            self.metrics.push(k, t, &angles(&x), &r.r, &u, &saturated);
            self.max_error.push(t, &angles(&x), &r.r);
        }
        let (metrics, max_error) = (self.metrics.finish(), self.max_error.max());
        core::array::from_fn(|l| RunSummary { metrics: metrics[l], max_error_after: max_error[l] })
    }
}

/// The sensor noise of every lane ([`SensorNoise::draw`]): one xoshiro256++
/// per lane, seeded as the scalar loop seeds it, stepped side by side.
#[derive(Debug, Clone)]
pub(crate) struct NoiseLanes {
    s: [LaneBits<WIDTH>; 4],
    sigma: Lanes<WIDTH>,
    clip: Lanes<WIDTH>,
}

impl NoiseLanes {
    fn new<C: qtra_core::controller::Controller>(sims: &[Simulation<'_, C, NominalPlant>; WIDTH]) -> Self {
        let states = sims.each_ref().map(|s| Rng::new(s.config().seed).state());
        // A lane without noise draws too (its values are not used).
        NoiseLanes::from_lanes(states, sims.each_ref().map(|s| s.scenario().noise))
    }

    /// Lane `l` starts from the generator state `states[l]` and draws `noise[l]`.
    pub(crate) fn from_lanes(states: [[u64; 4]; WIDTH], noise: [Option<SensorNoise>; WIDTH]) -> Self {
        let noise = noise.map(|n| n.unwrap_or(SensorNoise { sigma: 0.0, clip: 0.0 }));
        NoiseLanes {
            s: core::array::from_fn(|j| LaneBits(states.map(|s| s[j]))),
            sigma: Lanes::gather(|l| noise[l].sigma),
            clip: Lanes::gather(|l| noise[l].clip),
        }
    }

    /// Lane `l` restarts from the generator state `state`, drawing `noise`.
    pub(crate) fn set(&mut self, l: usize, state: [u64; 4], noise: Option<SensorNoise>) {
        let noise = noise.unwrap_or(SensorNoise { sigma: 0.0, clip: 0.0 });
        for (s, v) in self.s.iter_mut().zip(state) {
            s.0[l] = v;
        }
        self.sigma.0[l] = noise.sigma;
        self.clip.0[l] = noise.clip;
    }

    /// [`NoiseLanes::draw`], the generators of the lanes outside `mask` left as they were.
    #[inline(always)]
    pub(crate) fn draw_for(&mut self, mask: LaneBits<WIDTH>) -> [Lanes<WIDTH>; 6] {
        let before = self.s;
        let n = self.draw();
        self.keep(mask, &before);
        n
    }

    /// The generators of the lanes in `mask` step past one draw (a
    /// measurement whose values are not used: the six uniforms of its three
    /// Box–Muller pairs).
    #[inline(always)]
    pub(crate) fn skip(&mut self, mask: LaneBits<WIDTH>) {
        let before = self.s;
        for _ in 0..6 {
            xoshiro256pp(&mut self.s);
        }
        self.keep(mask, &before);
    }

    /// Outside `mask`, the generator state back to `before`.
    #[inline(always)]
    fn keep(&mut self, mask: LaneBits<WIDTH>, before: &[LaneBits<WIDTH>; 4]) {
        for (s, b) in self.s.iter_mut().zip(before) {
            *s = (mask & *s) | (!mask & *b);
        }
    }

    /// Uniform in [0, 1) per lane ([`Rng::uniform`]).
    #[inline(always)]
    fn uniform(&mut self) -> Lanes<WIDTH> {
        unit(xoshiro256pp(&mut self.s))
    }

    /// n_k per lane, drawn in component order as [`SensorNoise::draw`].
    #[inline(always)]
    pub(crate) fn draw(&mut self) -> [Lanes<WIDTH>; 6] {
        let mut n = [Lanes::splat(0.0); 6];
        for k in 0..3 {
            let u1 = Lanes::splat(1.0) - self.uniform();
            let u2 = self.uniform();
            (n[2 * k], n[2 * k + 1]) = box_muller(u1, u2, Lanes::sqrt);
        }
        for z in n.iter_mut() {
            *z = (self.sigma * *z).clamp(-self.clip, self.clip);
        }
        n
    }
}

/// A reference sample in every lane.
#[inline(always)]
pub(crate) fn splat_ref(r: &RefSample) -> RefLanes<WIDTH> {
    RefLanes { r: splat3(r.r.into()), rd: splat3(r.rd.into()), rdd: splat3(r.rdd.into()) }
}

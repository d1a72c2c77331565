//! `AttitudeBatch`: N closed loops driven from outside, one control step per
//! call, for learners — the engine under `qtra.gym` (`qtra/Attitude-v0` is
//! N = 1, the vector env any N).
//!
//! Each env is a [`Simulation`] whose controller is [`External`]: the
//! action is the torque command, and the loop is [`Simulation::observe`]
//! then [`Simulation::act`] (`docs/MODEL.md` §4 steps 1–2, then 3–5), the
//! same loop `simulate` flies. On the nominal plant (torque actions, no
//! logs) the envs fly four to a lane group instead
//! ([`qtra_sim::DrivenLanes`]: the same bits, env by env, at a fraction of
//! the cost); `engine="scalar"` keeps one `Simulation` per env. One control step holds the action for
//! `sim_substeps` steps of h = `control_dt / sim_substeps`. With
//! `action="actuators"` (rigid body only) the action is instead the four
//! rotor speeds and four tilts, flown through
//! [`RigidBodyPlant::step_commands`](qtra_core::plant::RigidBodyPlant::step_commands)
//! (the env's [`EnvPlant`]), the allocator bypassed.
//!
//! `step` writes into buffers allocated once here (numpy arrays owned by
//! the batch, returned every call, overwritten by the next one), with the
//! GIL released and, from [`PARALLEL_ENVS`] envs on, the envs spread over
//! the calling thread and the batch's own helper threads ([`Crew`]).
//!
//! Autoreset is gymnasium's `NEXT_STEP` mode: the step after one that ended
//! an episode (terminated or truncated) ignores that env's action, starts
//! its next episode and returns its first observation with reward 0.
//!
//! Episodes are seeded: `reset(seeds)` seeds env i's generator with
//! `seeds[i]`; every episode of env i then takes one draw of it as the
//! seed of its scenario (a `ScenarioSampler`'s draw) and of its sensor
//! noise. The same seeds give the same episodes, bit for bit, for any
//! number of threads and any N (env i does not depend on env j).

use numpy::ndarray::{Array1, Array2};
use numpy::{PyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2};
use pyo3::prelude::*;
use std::sync::Mutex;

use qtra_alloc::{AllocatorKind, AnyAllocator};
use qtra_core::allocation::ROTORS;
use qtra_core::closed_loop::{Observation, SimConfig, Simulation};
use qtra_core::lanes::{angles, rates, sub3, Bits, LaneBits, Lanes, RefLanes, S6};
use qtra_core::params::Params;
use qtra_core::plant::{Actuators, AnyPlant, NominalPlant, Plant, PlantKind};
use qtra_core::rng::Rng;
use qtra_core::scenario::Scenario;
use qtra_core::scenario::Stages;
use qtra_core::{State, Vec3};
use qtra_sim::crew::Crew;
use qtra_sim::driven::External;
use qtra_sim::lanes::{Isa, WIDTH};
use qtra_sim::{DrivenLanes, ScenarioSampler};

use crate::args;
use crate::error::{guard, Error};

/// Observation width: y (6), r, ṙ, r̈ (3 each), e = y_angle − r (3),
/// ė = y_rate − ṙ (3).
pub const OBS_DIM: usize = 21;

/// Widest action: `action="actuators"`, four rotor speeds and four tilts.
const ACTION_MAX: usize = 2 * ROTORS;

/// Most envs of one batch.
pub const MAX_ENVS: usize = 1 << 20;

/// An env's plant: any plant flying the torque command, or, once
/// `commands` is set (`action="actuators"`), the rigid body flying those
/// rotor speeds (rad/s) and tilts (rad) directly.
pub struct EnvPlant {
    plant: AnyPlant<AnyAllocator>,
    commands: Option<([f64; ROTORS], [f64; ROTORS])>,
}

impl Plant for EnvPlant {
    fn attitude(&self) -> State {
        self.plant.attitude()
    }
    fn step(&mut self, t: f64, u: &Vec3, h: f64, disturbance: &Stages) {
        match (&mut self.plant, &self.commands) {
            (AnyPlant::RigidBody(p), Some((speeds, tilts))) => p.step_commands(t, speeds, tilts, h, disturbance),
            (p, _) => p.step(t, u, h, disturbance),
        }
    }
    fn reset(&mut self, x0: &State) {
        self.plant.reset(x0);
    }
    fn max_dt(&self) -> f64 {
        self.plant.max_dt()
    }
    fn actuators(&self) -> Option<Actuators> {
        self.plant.actuators()
    }
}

type Sim = Simulation<'static, External, EnvPlant>;

/// What the episodes fly.
enum World {
    Fixed(Scenario<'static>),
    Sampled(ScenarioSampler),
}

/// The reward's weights (see `qtra.gym`): tracking error, effort, chattering.
#[derive(Debug, Clone, Copy)]
struct Weights {
    error: f64,
    effort: f64,
    chattering: f64,
}

/// Everything an episode needs, shared by the envs.
struct Setup {
    world: World,
    params: Params,
    plant: PlantKind,
    allocator: Option<AllocatorKind>,
    /// h, the simulation step.
    h: f64,
    substeps: usize,
    /// Control steps per episode.
    horizon: usize,
    max_angle: f64,
    max_rate: f64,
    weights: Weights,
    /// The action commands the actuators (rigid body) instead of torques.
    actuators: bool,
    /// Where each finished episode goes as an MCAP log (the topics of
    /// `simulate(log=...)`), if anywhere.
    log_dir: Option<std::path::PathBuf>,
    /// The scenario's name, for the logs.
    name: String,
    /// The envs fly in lane groups ([`DrivenLanes`]), not one
    /// [`Simulation`] each.
    lanes: bool,
}

/// One env: its episode and its generator of episode seeds.
struct Env {
    /// The episode's loop (the scalar engine; with lanes, the env's lane
    /// of its group holds it), boxed: it takes kilobytes, and the lane
    /// engine's step reads the few words beside it.
    sim: Option<Box<Sim>>,
    /// An episode was started (the next step advances it unless `done`).
    started: bool,
    rng: Rng,
    /// Previous action (the chattering term), zero at an episode's start.
    prev: [f64; ACTION_MAX],
    /// Control steps taken in this episode.
    step: usize,
    /// The last step ended the episode: the next step resets (NEXT_STEP).
    done: bool,
    /// Episodes started.
    episode: u64,
    /// The episode's samples and metrics (`docs/MODEL.md` §7), when logging.
    log: Option<Box<(qtra_core::runner::Trajectory, qtra_core::metrics::MetricsAccumulator)>>,
}

/// The output buffers of a chunk of envs (env j's rows at index j).
struct Rows<'b> {
    obs: &'b mut [f32],
    reward: &'b mut [f32],
    terminated: &'b mut [bool],
    truncated: &'b mut [bool],
    t: &'b mut [f64],
}

impl Rows<'_> {
    /// The rows of the chunk's env `j` alone.
    fn one(&mut self, j: usize) -> Rows<'_> {
        Rows {
            obs: &mut self.obs[OBS_DIM * j..OBS_DIM * (j + 1)],
            reward: &mut self.reward[j..j + 1],
            terminated: &mut self.terminated[j..j + 1],
            truncated: &mut self.truncated[j..j + 1],
            t: &mut self.t[j..j + 1],
        }
    }
}

/// `L` envs' states side by side (one lane each; `L = 1` for the scalar
/// engine): what a control step's observation, reward and flags come from.
struct Outcome<'o, const L: usize> {
    /// True states x_k.
    x: &'o S6<L>,
    /// Measurements y_k.
    y: &'o S6<L>,
    /// References at t_k.
    r: &'o RefLanes<L>,
    /// t_k, s.
    t: [f64; L],
}

impl<const L: usize> Outcome<'_, L> {
    /// The observation rows (float32, [`OBS_DIM`] wide) of the lanes in
    /// `which` into `obs`, lane l's at row l.
    #[inline(always)]
    fn write_obs(&self, obs: &mut [f32], which: [bool; L]) {
        let (y, r) = (self.y, self.r);
        let e = sub3(&angles(y), &r.r);
        let ed = sub3(&rates(y), &r.rd);
        let fields = [
            y[0], y[1], y[2], y[3], y[4], y[5], r.r[0], r.r[1], r.r[2], r.rd[0], r.rd[1], r.rd[2], r.rdd[0], r.rdd[1],
            r.rdd[2], e[0], e[1], e[2], ed[0], ed[1], ed[2],
        ];
        // Each field's lanes to float32 at once, then into their rows (loops,
        // not `map`: a call left out of line would run without AVX2).
        let mut f32s = [[0.0f32; L]; OBS_DIM];
        for (o, v) in f32s.iter_mut().zip(&fields) {
            for (o, v) in o.iter_mut().zip(v.0) {
                *o = v as f32;
            }
        }
        let fields = f32s;
        for (l, row) in obs.chunks_exact_mut(OBS_DIM).enumerate().take(L).filter(|(l, _)| which[*l]) {
            for (o, v) in row.iter_mut().zip(&fields) {
                *o = v[l];
            }
        }
    }

    /// The reward's cost (see `qtra.gym`) of the actions `a` (clipped to
    /// [-1, 1]; a NaN component counts as 0) after the previous ones
    /// `prev`, which become these.
    #[inline(always)]
    fn cost(&self, w: &Weights, a: &[Lanes<L>], prev: &mut [Lanes<L>]) -> Lanes<L> {
        let e = sub3(&angles(self.x), &self.r.r);
        let we = Lanes::splat(w.error);
        let mut cost = we * e[0].abs() + we * e[1].abs() + we * e[2].abs();
        let (wu, wc) = (Lanes::splat(w.effort), Lanes::splat(w.chattering));
        for (a, p) in a.iter().zip(prev) {
            let a = a.finite().select(*a, Lanes::splat(0.0));
            cost = cost + (wu * a * a + wc * (a - *p).abs());
            *p = a;
        }
        cost
    }

    /// Outside the envelope: a non-finite state, |angle| > `max_angle` or
    /// |rate| > `max_rate`.
    #[inline(always)]
    fn outside(&self, max_angle: f64, max_rate: f64) -> LaneBits<L> {
        let x = self.x;
        let finite = x.iter().fold(LaneBits::splat(!0), |m, v| m & v.finite());
        let (angle, rate) = (Lanes::splat(max_angle), Lanes::splat(max_rate));
        let mut out = !finite;
        for c in 0..3 {
            out = out | x[2 * c].abs().gt(angle) | x[2 * c + 1].abs().gt(rate);
        }
        out
    }
}

/// One env's observation as lanes of one.
struct One {
    x: S6<1>,
    y: S6<1>,
    r: RefLanes<1>,
}

impl One {
    fn new(o: &Observation) -> One {
        let v3 = |v: &Vec3| [0, 1, 2].map(|c| Lanes([v[c]]));
        One {
            x: core::array::from_fn(|i| Lanes([o.x[i]])),
            y: core::array::from_fn(|i| Lanes([o.y[i]])),
            r: RefLanes { r: v3(&o.reference.r), rd: v3(&o.reference.rd), rdd: v3(&o.reference.rdd) },
        }
    }

    fn outcome(&self, t: f64) -> Outcome<'_, 1> {
        Outcome { x: &self.x, y: &self.y, r: &self.r, t: [t] }
    }
}

impl Setup {
    /// The next episode of `env`: its scenario (a sampler's draw of the
    /// episode's seed) and configuration.
    fn episode(&self, env: &mut Env) -> Result<(Scenario<'static>, SimConfig), String> {
        let seed = env.rng.next_u64();
        let scenario = match &self.world {
            World::Fixed(s) => *s,
            World::Sampled(sampler) => {
                sampler.sample(seed).map_err(|e| format!("scenario: the draw of episode seed {seed}: {e}"))?
            }
        };
        // One sample more than the episode's control steps × substeps: the
        // observation after the last control step is that sample's.
        let samples = self.horizon * self.substeps + 1;
        Ok((scenario, SimConfig { dt: self.h, duration: samples as f64 * self.h, seed }))
    }

    /// A new episode for `env` flying in lane `lane` of `group` (the lane
    /// engine) or in a `Simulation` of its own; its first observation into `row`.
    fn start(
        &self,
        env: &mut Env,
        group: Option<(&mut DrivenLanes<'static>, usize)>,
        row: Rows<'_>,
    ) -> Result<(), String> {
        let (scenario, config) = self.episode(env)?;
        let o = match group {
            Some((group, lane)) => {
                let plant = NominalPlant::new(&self.params, &scenario).map_err(|e| e.to_string())?;
                let sim =
                    Simulation::new(External, plant, scenario, &self.params, config).map_err(|e| e.to_string())?;
                group.start(lane, &sim).map_err(|e| e.to_string())?;
                group.observation(lane).ok_or("an empty episode")?
            }
            None => {
                let plant = qtra_alloc::plant(self.plant, self.allocator, &self.params, &scenario)
                    .map_err(|e| e.to_string())?;
                let plant = EnvPlant { plant, commands: None };
                let mut sim =
                    Simulation::new(External, plant, scenario, &self.params, config).map_err(|e| e.to_string())?;
                let o = *sim.observe().ok_or("an empty episode")?;
                // The box of the env's first episode serves all the others.
                match env.sim.as_mut() {
                    Some(b) => **b = sim,
                    None => env.sim = Some(Box::new(sim)),
                }
                o
            }
        };
        One::new(&o).outcome(o.t).write_obs(row.obs, [true]);
        (row.t[0], row.reward[0], row.terminated[0], row.truncated[0]) = (o.t, 0.0, false, false);
        env.prev = [0.0; ACTION_MAX];
        env.step = 0;
        env.started = true;
        env.done = false;
        env.episode += 1;
        // Room for the whole episode now, so recording never grows.
        let samples = self.horizon * self.substeps;
        env.log = self.log_dir.as_ref().map(|_| {
            Box::new((
                qtra_core::runner::Trajectory::with_capacity(samples),
                qtra_core::metrics::MetricsAccumulator::new(&scenario, self.h, samples),
            ))
        });
        Ok(())
    }

    /// Writes env `i`'s finished episode to `log_dir/env{i}_episode{n}.mcap`.
    fn write_log(&self, i: usize, env: &mut Env) -> Result<(), String> {
        let (Some(dir), Some(log), Some(sim)) = (&self.log_dir, env.log.take(), env.sim.as_ref()) else {
            return Ok(());
        };
        let (mut traj, metrics) = *log;
        traj.metrics = Some(metrics.finish());
        let path = dir.join(format!("env{i}_episode{}.mcap", env.episode));
        let config = SimConfig { duration: traj.len() as f64 * self.h, ..*sim.config() };
        // "python", as `simulate` logs a Python controller: the commands
        // came from Python (the learner), and `read_log` knows the name.
        let info = qtra_mcap::RunInfo::new(crate::pyctl::NAME, &self.name, self.plant.name(), &config);
        let file = std::fs::File::create(&path).map_err(|e| format!("log_dir: {}: {e}", path.display()))?;
        qtra_mcap::write_run_to(file, &traj, &info, qtra_mcap::WriterOptions::default())
            .map_err(|e| format!("log_dir: {}: {e}", path.display()))?;
        Ok(())
    }

    /// Action components: 3 torques, or 4 rotor speeds and 4 tilts.
    fn action_dim(&self) -> usize {
        if self.actuators {
            ACTION_MAX
        } else {
            3
        }
    }

    /// The actions of `L` envs side by side (env l's components from
    /// `actions[dim·l..]`, [`Setup::action_dim`] of them; zeros past the
    /// slice) clipped to Box(-1, 1) (a learner's out-of-range action is
    /// clipped here; the loop would clamp the torque anyway), and the torque
    /// they command, a × u_max (a NaN torque becomes 0 in the loop).
    #[inline(always)]
    fn command<const L: usize>(&self, actions: &[f32]) -> ([Lanes<L>; ACTION_MAX], [Lanes<L>; 3]) {
        let dim = self.action_dim();
        let (lo, hi) = (Lanes::splat(-1.0), Lanes::splat(1.0));
        let mut a = [Lanes::splat(0.0); ACTION_MAX];
        for (c, a) in a.iter_mut().enumerate().take(dim) {
            *a = Lanes::gather(|l| actions.get(dim * l + c).map_or(0.0, |v| *v as f64)).clamp(lo, hi);
        }
        let u = self.params.u_max;
        (a, [a[0] * Lanes::splat(u[0]), a[1] * Lanes::splat(u[1]), a[2] * Lanes::splat(u[2])])
    }

    /// The end of a control step of the chunk's envs `first..` in
    /// `active` (one per lane, `L` = 1 for the scalar engine), with actions
    /// `a` (clipped, [`Setup::action_dim`] of them), at `outcome`: the
    /// observations, rewards and flags into `rows`. A failure names the
    /// lane whose episode log could not be written.
    #[inline(always)]
    fn finish<const L: usize>(
        &self,
        first: usize,
        envs: &mut [Env],
        active: [bool; L],
        a: &[Lanes<L>; ACTION_MAX],
        outcome: &Outcome<'_, L>,
        rows: &mut Rows<'_>,
    ) -> Result<(), (usize, String)> {
        let dim = self.action_dim();
        outcome.write_obs(rows.obs, active);
        let mut prev = [Lanes::splat(0.0); ACTION_MAX];
        for (c, p) in prev.iter_mut().enumerate().take(dim) {
            *p = Lanes::gather(|l| envs.get(l).map_or(0.0, |e| e.prev[c]));
        }
        let cost = outcome.cost(&self.weights, &a[..dim], &mut prev[..dim]);
        let outside = outcome.outside(self.max_angle, self.max_rate);
        for (l, env) in envs.iter_mut().enumerate().take(L).filter(|(l, _)| active[*l]) {
            env.step += 1;
            for (p, v) in env.prev[..dim].iter_mut().zip(&prev) {
                *p = v.0[l];
            }
            rows.t[l] = outcome.t[l];
            rows.reward[l] = -cost.0[l] as f32;
            rows.terminated[l] = outside.lane(l);
            rows.truncated[l] = !outside.lane(l) && env.step >= self.horizon;
            env.done = rows.terminated[l] || rows.truncated[l];
            if env.done {
                self.write_log(first + l, env).map_err(|e| (l, e))?;
            }
        }
        Ok(())
    }

    /// One control step of env `i` alone (the scalar engine) with `action`
    /// in [-1, 1]: torques × u_max, or (`actuators`) rotor speeds over
    /// [ω_min, ω_max] and tilts × γ_max; after an episode's end, its next
    /// episode (NEXT_STEP).
    fn advance(&self, i: usize, env: &mut Env, action: &[f32], mut row: Rows<'_>) -> Result<(), String> {
        if env.done || !env.started {
            return self.start(env, None, row);
        }
        let sim = env.sim.as_mut().ok_or("no episode")?;
        let (a, u) = self.command::<1>(action);
        let mut u = Vec3::new(u[0].0[0], u[1].0[0], u[2].0[0]);
        let p = &self.params;
        if self.actuators {
            // A NaN actuator command holds that actuator's last one.
            let a = a.map(|v| v.0[0]);
            let speeds =
                [0, 1, 2, 3].map(|i| p.rotor_speed_min + 0.5 * (a[i] + 1.0) * (p.rotor_speed_max - p.rotor_speed_min));
            let tilts = [0, 1, 2, 3].map(|i| a[ROTORS + i] * p.tilt_max);
            sim.plant_mut().commands = Some((speeds, tilts));
            u = Vec3::zeros();
        }
        for _ in 0..self.substeps {
            let Some(sample) = sim.act(&u) else { break };
            if let Some(log) = env.log.as_mut() {
                qtra_core::closed_loop::Sink::record(&mut **log, &sample);
            }
        }
        let o = *sim.observe().ok_or("the episode ran out of samples")?;
        self.finish(i, core::slice::from_mut(env), [true], &a, &One::new(&o).outcome(o.t), &mut row).map_err(|(_, e)| e)
    }

    /// One control step of the envs `first..` of a lane group, as
    /// [`Setup::advance`] each: the envs whose episode ended start their
    /// next one, the others fly their actions side by side (the reward,
    /// the envelope and the observation's conversion on whole lanes, on
    /// the group's instruction set).
    fn advance_group(
        &self,
        first: usize,
        envs: &mut [Env],
        group: &mut DrivenLanes<'static>,
        actions: &[f32],
        rows: Rows<'_>,
    ) -> Result<(), String> {
        // Not `Isa::run`: through its closure this step measured 15 % slower
        // (1024 envs, one thread: 63–65 against 53–56 µs a call).
        match group.isa() {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: every group is made with `Isa::detect()` (`AttitudeBatch::new`).
            Isa::Avx2 => unsafe { self.fly_group_avx2(first, envs, group, actions, rows) },
            _ => self.fly_group(first, envs, group, actions, rows),
        }
    }

    /// [`Setup::fly_group`] compiled for AVX2 + FMA.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn fly_group_avx2(
        &self,
        first: usize,
        envs: &mut [Env],
        group: &mut DrivenLanes<'static>,
        actions: &[f32],
        rows: Rows<'_>,
    ) -> Result<(), String> {
        self.fly_group(first, envs, group, actions, rows)
    }

    /// [`Setup::advance_group`] on the instruction set it is compiled for.
    #[inline(always)]
    fn fly_group(
        &self,
        first: usize,
        envs: &mut [Env],
        group: &mut DrivenLanes<'static>,
        actions: &[f32],
        mut rows: Rows<'_>,
    ) -> Result<(), String> {
        let mut active = [false; WIDTH];
        for (j, env) in envs.iter_mut().enumerate() {
            if env.done || !env.started {
                self.start(env, Some((group, j)), rows.one(j)).map_err(|e| format!("env {}: {e}", first + j))?;
            } else {
                active[j] = true;
            }
        }
        if active == [false; WIDTH] {
            return Ok(());
        }
        let (a, u) = self.command::<WIDTH>(actions);
        group
            .advance(&u, active, self.substeps)
            .map_err(|j| format!("env {}: the episode ran out of samples", first + j))?;
        let outcome =
            Outcome { x: group.x(), y: group.y(), r: group.reference(), t: core::array::from_fn(|l| group.t(l)) };
        self.finish(first, envs, active, &a, &outcome, &mut rows).map_err(|(l, e)| format!("env {}: {e}", first + l))
    }
}

fn internal(e: PyErr) -> Error {
    Error::Internal(e.to_string())
}

/// A positive real argument.
fn positive(arg: &str, obj: &Bound<'_, PyAny>) -> Result<f64, Error> {
    let v = args::real(arg, obj)?;
    if !(v.is_finite() && v > 0.0) {
        return Err(Error::Arg(format!("{arg} must be finite and > 0, got {}", args::repr(obj))));
    }
    Ok(v)
}

/// N attitude loops stepped together; see `qtra.gym` for the observation,
/// reward and termination.
#[pyclass(module = "qtra", name = "AttitudeBatch")]
pub struct AttitudeBatch {
    setup: Setup,
    envs: Vec<Env>,
    /// One per chunk of [`WIDTH`] envs: its lane group (the lane engine),
    /// or None (the scalar engine, one `Simulation` per env).
    groups: Vec<Option<DrivenLanes<'static>>>,
    /// The helper threads; None (below [`PARALLEL_ENVS`] envs or with one
    /// thread): every env stepped on the calling thread.
    crew: Option<Crew>,
    obs: Py<PyArray2<f32>>,
    reward: Py<PyArray1<f32>>,
    terminated: Py<PyArray1<bool>>,
    truncated: Py<PyArray1<bool>>,
    time: Py<PyArray1<f64>>,
    scenario_name: String,
}

/// The blocks one call cuts the envs into (several per thread, so a thread
/// that wakes late still finds work).
const BLOCKS: usize = 32;

/// Fewest envs stepped on more than the calling thread: with fewer, two
/// threads gained little or nothing (64 envs 1.07–1.08× one thread on a
/// quiet machine, 0.83–1.07× on a busier one; 128 envs 1.17–1.24×;
/// BENCHMARKS §12). `docs/API.md` says it (`python/tests/test_gym.py` checks).
const PARALLEL_ENVS: usize = 128;

/// A run of whole chunks of envs and their buffers.
struct Block<'b> {
    /// Its first env's index.
    first: usize,
    envs: &'b mut [Env],
    groups: &'b mut [Option<DrivenLanes<'static>>],
    rows: Rows<'b>,
}

impl AttitudeBatch {
    /// Runs `f(setup, i, envs i.., their lane group, their rows)` over the
    /// chunks of [`WIDTH`] envs, GIL released; the failure of the lowest
    /// env is the answer.
    ///
    /// In parallel the calling thread works too, taking blocks of chunks
    /// beside the [`Crew`]'s helpers, and waits only for the helpers inside
    /// the call (`qtra_sim::crew`: not for a pool thread that may be asleep).
    fn each<F>(&mut self, py: Python<'_>, f: F) -> Result<(), Error>
    where
        F: Fn(&Setup, usize, &mut [Env], Option<&mut DrivenLanes<'static>>, Rows<'_>) -> Result<(), String> + Sync,
    {
        let mut obs = self.obs.bind(py).try_readwrite().map_err(|e| Error::Internal(e.to_string()))?;
        let mut reward = self.reward.bind(py).try_readwrite().map_err(|e| Error::Internal(e.to_string()))?;
        let mut term = self.terminated.bind(py).try_readwrite().map_err(|e| Error::Internal(e.to_string()))?;
        let mut trunc = self.truncated.bind(py).try_readwrite().map_err(|e| Error::Internal(e.to_string()))?;
        let mut time = self.time.bind(py).try_readwrite().map_err(|e| Error::Internal(e.to_string()))?;
        let slices =
            (obs.as_slice_mut(), reward.as_slice_mut(), term.as_slice_mut(), trunc.as_slice_mut(), time.as_slice_mut());
        let (Ok(obs), Ok(reward), Ok(terminated), Ok(truncated), Ok(t)) = slices else {
            return Err(Error::Internal("a buffer is not contiguous".into()));
        };
        let (setup, crew) = (&self.setup, &mut self.crew);
        let chunks = self.groups.len();
        let count = if crew.is_some() { BLOCKS.min(chunks) } else { 1 };
        let per = chunks.div_ceil(count);
        // Cut every buffer at the same chunk boundaries.
        let blocks: [Mutex<Option<Block<'_>>>; BLOCKS] = core::array::from_fn(|_| Mutex::new(None));
        let mut rest = Block {
            first: 0,
            envs: &mut self.envs,
            groups: &mut self.groups,
            rows: Rows { obs, reward, terminated, truncated, t },
        };
        for slot in blocks.iter().take(count) {
            let (envs, groups) = ((per * WIDTH).min(rest.envs.len()), per.min(rest.groups.len()));
            let (envs, envs_rest) = core::mem::take(&mut rest.envs).split_at_mut(envs);
            let (groups, groups_rest) = core::mem::take(&mut rest.groups).split_at_mut(groups);
            let r = &mut rest.rows;
            let (obs, obs_rest) = core::mem::take(&mut r.obs).split_at_mut(envs.len() * OBS_DIM);
            let (reward, reward_rest) = core::mem::take(&mut r.reward).split_at_mut(envs.len());
            let (terminated, term_rest) = core::mem::take(&mut r.terminated).split_at_mut(envs.len());
            let (truncated, trunc_rest) = core::mem::take(&mut r.truncated).split_at_mut(envs.len());
            let (t, t_rest) = core::mem::take(&mut r.t).split_at_mut(envs.len());
            let first = rest.first;
            rest = Block {
                first: first + envs.len(),
                envs: envs_rest,
                groups: groups_rest,
                rows: Rows {
                    obs: obs_rest,
                    reward: reward_rest,
                    terminated: term_rest,
                    truncated: trunc_rest,
                    t: t_rest,
                },
            };
            let block = Block { first, envs, groups, rows: Rows { obs, reward, terminated, truncated, t } };
            *slot.lock().map_err(|_| Error::Internal("a block's lock".into()))? = Some(block);
        }
        let failed: Mutex<Option<(usize, String)>> = Mutex::new(None);
        let run = |block: Block<'_>| -> Result<(), (usize, String)> {
            let Block { first, envs, groups, rows } = block;
            let chunks = envs.chunks_mut(WIDTH).zip(groups.iter_mut()).enumerate();
            for (c, (envs, group)) in chunks {
                let (lo, hi) = (c * WIDTH, c * WIDTH + envs.len());
                let rows = Rows {
                    obs: &mut rows.obs[lo * OBS_DIM..hi * OBS_DIM],
                    reward: &mut rows.reward[lo..hi],
                    terminated: &mut rows.terminated[lo..hi],
                    truncated: &mut rows.truncated[lo..hi],
                    t: &mut rows.t[lo..hi],
                };
                f(setup, first + lo, envs, group.as_mut(), rows).map_err(|e| (first + lo, e))?;
            }
            Ok(())
        };
        // Every thread scans the blocks from its own start and steps those
        // no other thread has taken.
        let scan = |start: usize| {
            for b in (0..count).map(|i| (start + i) % count) {
                let Some(block) = blocks[b].try_lock().ok().and_then(|mut slot| slot.take()) else { continue };
                if let Err((i, e)) = run(block) {
                    if let Ok(mut failed) = failed.lock() {
                        if failed.as_ref().is_none_or(|(j, _)| i < *j) {
                            *failed = Some((i, e));
                        }
                    }
                }
            }
        };
        py.detach(|| match crew {
            None => {
                scan(0);
                Ok(())
            }
            Some(crew) => {
                let size = crew.size();
                crew.run(&|w| scan(w * count / size))
            }
        })
        .map_err(|e| Error::Internal(e.into()))?;
        match failed.into_inner() {
            Ok(None) => Ok(()),
            Ok(Some((_, e))) => Err(Error::Arg(e)),
            Err(_) => Err(Error::Internal("a step's error lock".into())),
        }
    }
}

#[pymethods]
impl AttitudeBatch {
    #[new]
    #[pyo3(signature = (num_envs, *, plant, aircraft, scenario, control_dt, sim_substeps, duration, max_angle, max_rate, reward_weights, allocator=None, threads=None, log_dir=None, action=None, engine=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        num_envs: &Bound<'_, PyAny>,
        plant: &Bound<'_, PyAny>,
        aircraft: &Bound<'_, PyAny>,
        scenario: &Bound<'_, PyAny>,
        control_dt: &Bound<'_, PyAny>,
        sim_substeps: &Bound<'_, PyAny>,
        duration: &Bound<'_, PyAny>,
        max_angle: &Bound<'_, PyAny>,
        max_rate: &Bound<'_, PyAny>,
        reward_weights: &Bound<'_, PyAny>,
        allocator: Option<&Bound<'_, PyAny>>,
        threads: Option<&Bound<'_, PyAny>>,
        log_dir: Option<&Bound<'_, PyAny>>,
        action: Option<&Bound<'_, PyAny>>,
        engine: Option<&Bound<'_, PyAny>>,
    ) -> Result<AttitudeBatch, Error> {
        guard(|| {
            let bad_n =
                || Error::Arg(format!("num_envs must be an integer in [1, {MAX_ENVS}], got {}", args::show(num_envs)));
            if num_envs.is_instance_of::<pyo3::types::PyBool>() {
                return Err(bad_n());
            }
            let n: usize = num_envs.extract().map_err(|_| bad_n())?;
            if n == 0 || n > MAX_ENVS {
                return Err(bad_n());
            }
            let plant = crate::sim::plant_kind(plant)?;
            let allocator = crate::sim::allocator_kind(allocator, plant)?;
            let action = action.filter(|a| !a.is_none());
            let name = match action {
                None => Some("torque".to_string()),
                Some(a) => a.extract::<String>().ok(),
            };
            let actuators = match name.as_deref() {
                Some("torque") => false,
                Some("actuators") if plant == PlantKind::RigidBody => true,
                Some("actuators") => {
                    return Err(Error::Arg(
                        "action must be 'torque' on the nominal plant (it has no actuators), got 'actuators'".into(),
                    ))
                }
                _ => {
                    return Err(Error::Arg(format!(
                        "action must be 'torque' or 'actuators', got {}",
                        action.map_or("None".into(), args::repr)
                    )))
                }
            };
            let params = crate::aircraft::aircraft_arg("aircraft", Some(aircraft), Params::default())?;
            let control_dt = positive("control_dt", control_dt)?;
            let bad_sub = || {
                Error::Arg(format!("sim_substeps must be an integer in [1, 10000], got {}", args::show(sim_substeps)))
            };
            if sim_substeps.is_instance_of::<pyo3::types::PyBool>() {
                return Err(bad_sub());
            }
            let substeps: usize = sim_substeps.extract().map_err(|_| bad_sub())?;
            if substeps == 0 || substeps > 10_000 {
                return Err(bad_sub());
            }
            let duration = positive("duration", duration)?;
            let horizon = (duration / control_dt).round();
            if horizon < 1.0 || horizon * substeps as f64 > qtra_core::closed_loop::MAX_STEPS as f64 {
                return Err(Error::Arg(format!(
                    "duration must hold at least one control step of control_dt = {control_dt} and at most 1e8 \
                     simulation steps, got {duration}"
                )));
            }
            let horizon = horizon as usize;
            let h = control_dt / substeps as f64;
            let max_angle = positive("max_angle", max_angle)?;
            let max_rate = positive("max_rate", max_rate)?;
            let (w, _) = args::vector("reward_weights", reward_weights)?;
            if w.len() != 3 || !w.iter().all(|v| v.is_finite() && *v >= 0.0) {
                return Err(Error::Arg(format!(
                    "reward_weights must be three finite numbers >= 0 (error, effort, chattering), got {}",
                    args::repr(reward_weights)
                )));
            }
            let weights = Weights { error: w[0], effort: w[1], chattering: w[2] };
            let threads = match threads {
                Some(t) => args::threads(t)?,
                None => None,
            };
            // The scenario: a name, a qtra.Scenario (built-in shapes only:
            // a table would have to live as long as every episode), or a
            // qtra.ScenarioSampler drawn per episode.
            let qtra = py.import("qtra").map_err(internal)?;
            let sampler_class = qtra.getattr("ScenarioSampler").map_err(internal)?;
            let episode = horizon as f64 * control_dt + h;
            let (world, scenario_name) = if scenario.is_instance(&sampler_class).map_err(internal)? {
                let spec = scenario.call_method0("_spec")?;
                let (sampler, name) = crate::scenario::sampler_spec(&spec)?;
                (World::Sampled(sampler), name)
            } else {
                let owned = crate::scenario::scenario_arg(scenario, "scenario", h, episode)?;
                if owned.has_tables() {
                    return Err(Error::Arg(format!(
                        "scenario must have built-in shapes only in an env (no callable or sampled reference or \
                         disturbance), got {}",
                        args::repr(scenario)
                    )));
                }
                (World::Fixed(*owned.base()), owned.name().to_string())
            };
            let log_dir = match log_dir.filter(|d| !d.is_none()) {
                None => None,
                Some(d) => {
                    let path: std::path::PathBuf = d.extract().map_err(|_| {
                        Error::Arg(format!(
                            "log_dir must be None or a path (str or os.PathLike), got {}",
                            args::show(d)
                        ))
                    })?;
                    if !path.is_dir() {
                        return Err(Error::Arg(format!(
                            "log_dir must be an existing directory, got {}",
                            args::repr(d)
                        )));
                    }
                    Some(path)
                }
            };
            // The lane engine flies the nominal plant's torque loops; the
            // rigid body, actuator actions and episode logs need the
            // scalar loop's `Simulation` (its plant, its samples).
            let possible = plant == PlantKind::Nominal && !actuators && log_dir.is_none();
            let lanes = match engine.filter(|e| !e.is_none()).map(|e| (e.extract::<String>().ok(), e)) {
                None => possible,
                Some((Some(name), _)) if name == "auto" => possible,
                Some((Some(name), _)) if name == "scalar" => false,
                Some((Some(name), e)) if name == "lanes" => {
                    if !possible {
                        return Err(Error::Arg(format!(
                            "engine {} needs the nominal plant, action='torque' and no log_dir; use 'auto' or \
                             'scalar'",
                            args::repr(e)
                        )));
                    }
                    true
                }
                Some((_, e)) => {
                    return Err(Error::Arg(format!(
                        "engine must be 'auto', 'lanes' or 'scalar', got {}",
                        args::repr(e)
                    )))
                }
            };
            let setup = Setup {
                lanes,
                log_dir,
                name: scenario_name.clone(),
                world,
                params,
                plant,
                allocator,
                h,
                substeps,
                horizon,
                max_angle,
                max_rate,
                weights,
                actuators,
            };
            // Everything an episode checks, once here (seed 0's draw), so a
            // bad option fails at construction naming itself.
            let env = |seed: u64| Env {
                sim: None,
                started: false,
                rng: Rng::new(seed),
                prev: [0.0; ACTION_MAX],
                step: 0,
                done: true,
                episode: 0,
                log: None,
            };
            let group = || DrivenLanes::new(&setup.params, h, Isa::detect()).map_err(|e| Error::Arg(e.to_string()));
            let (mut probe, mut obs) = (env(0), [0.0f32; OBS_DIM]);
            let row = Rows {
                obs: &mut obs,
                reward: &mut [0.0],
                terminated: &mut [false],
                truncated: &mut [false],
                t: &mut [0.0],
            };
            let mut probe_group = if lanes { Some(group()?) } else { None };
            setup.start(&mut probe, probe_group.as_mut().map(|g| (g, 0)), row).map_err(Error::Arg)?;
            let chunks = n.div_ceil(WIDTH);
            let groups =
                (0..chunks).map(|_| if lanes { group().map(Some) } else { Ok(None) }).collect::<Result<_, _>>()?;
            // The calling thread is one of the `threads`: the crew has the others.
            let size = qtra_sim::pool_size(threads).min(chunks);
            let crew = if size <= 1 || n < PARALLEL_ENVS {
                None
            } else {
                Some(Crew::new(size - 1).map_err(|e| Error::Internal(format!("helper threads: {e}")))?)
            };
            let envs = (0..n).map(|i| env(i as u64)).collect();
            Ok(AttitudeBatch {
                setup,
                envs,
                groups,
                crew,
                obs: PyArray::from_owned_array(py, Array2::zeros((n, OBS_DIM))).unbind(),
                reward: PyArray::from_owned_array(py, Array1::zeros(n)).unbind(),
                terminated: PyArray::from_owned_array(py, Array1::from_elem(n, false)).unbind(),
                truncated: PyArray::from_owned_array(py, Array1::from_elem(n, false)).unbind(),
                time: PyArray::from_owned_array(py, Array1::zeros(n)).unbind(),
                scenario_name,
            })
        })
    }

    /// Starts a new episode in every env `i` with `mask[i]` (all if `mask`
    /// is None), seeding env i's generator with `seeds[i]` first if seeds
    /// are given; returns the observation buffer (N, 21).
    #[pyo3(signature = (seeds=None, mask=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seeds: Option<&Bound<'py, PyAny>>,
        mask: Option<&Bound<'py, PyAny>>,
    ) -> Result<Bound<'py, PyArray2<f32>>, Error> {
        guard(|| {
            let n = self.envs.len();
            let mask = match mask.filter(|m| !m.is_none()) {
                None => None,
                Some(m) => {
                    let v: Vec<bool> = m.extract().map_err(|_| {
                        Error::Arg(format!("mask must be None or a sequence of {n} bools, got {}", args::show(m)))
                    })?;
                    if v.len() != n {
                        return Err(Error::Arg(format!("mask must have {n} entries (one per env), got {}", v.len())));
                    }
                    Some(v)
                }
            };
            if let Some(s) = seeds.filter(|s| !s.is_none()) {
                let items: Vec<Bound<'py, PyAny>> = s.try_iter().and_then(|it| it.collect()).map_err(|_| {
                    Error::Arg(format!("seeds must be None or a sequence of {n} ints, got {}", args::show(s)))
                })?;
                if items.len() != n {
                    return Err(Error::Arg(format!("seeds must have {n} entries (one per env), got {}", items.len())));
                }
                let seeds = items
                    .iter()
                    .enumerate()
                    .map(|(i, o)| args::seed(&format!("seeds[{i}]"), o))
                    .collect::<Result<Vec<u64>, Error>>()?;
                for (i, (env, seed)) in self.envs.iter_mut().zip(seeds).enumerate() {
                    if mask.as_ref().is_none_or(|m| m[i]) {
                        env.rng = Rng::new(seed);
                    }
                }
            }
            self.each(py, |setup, first, envs, mut group, mut rows| {
                for (j, env) in envs.iter_mut().enumerate() {
                    if mask.as_ref().is_none_or(|m| m[first + j]) {
                        setup
                            .start(env, group.as_deref_mut().map(|g| (g, j)), rows.one(j))
                            .map_err(|e| format!("env {}: {e}", first + j))?;
                    }
                }
                Ok(())
            })?;
            Ok(self.obs.bind(py).clone())
        })
    }

    /// One control step of every env with `actions` (N, `action_dim`)
    /// float32 in [-1, 1] (see [`Setup::advance`]); returns the buffers
    /// (obs, reward, terminated, truncated), overwritten by the next call.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f32>,
    ) -> Result<
        (Bound<'py, PyArray2<f32>>, Bound<'py, PyArray1<f32>>, Bound<'py, PyArray1<bool>>, Bound<'py, PyArray1<bool>>),
        Error,
    > {
        guard(|| {
            let (n, dim) = (self.envs.len(), self.setup.action_dim());
            let shape = actions.as_array().shape().to_vec();
            if shape != [n, dim] {
                return Err(Error::Arg(format!("actions must have shape ({n}, {dim}), got {shape:?}")));
            }
            let owned;
            let a: &[f32] = match actions.as_slice() {
                Ok(s) => s,
                Err(_) => {
                    owned = actions.as_array().iter().copied().collect::<Vec<f32>>();
                    &owned
                }
            };
            self.each(py, |setup, first, envs, group, mut rows| {
                let actions = &a[dim * first..dim * (first + envs.len())];
                match group {
                    Some(group) => setup.advance_group(first, envs, group, actions, rows),
                    None => envs.iter_mut().enumerate().try_for_each(|(j, env)| {
                        setup
                            .advance(first + j, env, &actions[dim * j..dim * (j + 1)], rows.one(j))
                            .map_err(|e| format!("env {}: {e}", first + j))
                    }),
                }
            })?;
            Ok((
                self.obs.bind(py).clone(),
                self.reward.bind(py).clone(),
                self.terminated.bind(py).clone(),
                self.truncated.bind(py).clone(),
            ))
        })
    }

    /// t of each env's current observation, s (N,), overwritten by each call.
    #[getter]
    fn time<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.time.bind(py).clone()
    }

    /// N.
    #[getter]
    fn num_envs(&self) -> usize {
        self.envs.len()
    }

    /// Control steps per episode: round(duration / control_dt).
    #[getter]
    fn horizon(&self) -> usize {
        self.setup.horizon
    }

    /// The simulation step h = control_dt / sim_substeps, s.
    #[getter]
    fn sim_dt(&self) -> f64 {
        self.setup.h
    }

    /// The torque limits an action of ±1 commands, N·m.
    #[getter]
    fn u_max(&self) -> (f64, f64, f64) {
        let u = self.setup.params.u_max;
        (u[0], u[1], u[2])
    }

    /// What an action commands: `"torque"` or `"actuators"`.
    #[getter]
    fn action(&self) -> &'static str {
        if self.setup.actuators {
            "actuators"
        } else {
            "torque"
        }
    }

    /// Components of one env's action: 3, or 8 with `"actuators"`.
    #[getter]
    fn action_dim(&self) -> usize {
        self.setup.action_dim()
    }

    /// The scenario's name (a sampler's template's).
    #[getter]
    fn scenario(&self) -> &str {
        &self.scenario_name
    }

    /// The plant's name.
    #[getter]
    fn plant(&self) -> &'static str {
        self.setup.plant.name()
    }

    /// How the envs fly: `"lanes"` (four to a lane group, the nominal
    /// plant's torque loops) or `"scalar"` (one `Simulation` each).
    #[getter]
    fn engine(&self) -> &'static str {
        if self.setup.lanes {
            "lanes"
        } else {
            "scalar"
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "AttitudeBatch(num_envs={}, plant={:?}, scenario={:?}, sim_dt={}, horizon={})",
            self.envs.len(),
            self.setup.plant.name(),
            self.scenario_name,
            self.setup.h,
            self.setup.horizon
        )
    }
}

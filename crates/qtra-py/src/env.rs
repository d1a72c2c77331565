//! `AttitudeBatch`: N closed loops driven from outside, one control step per
//! call, for learners — the engine under `qtra.gym` (`qtra/Attitude-v0` is
//! N = 1, the vector env any N).
//!
//! Each env is a [`Simulation`] whose controller is [`External`]: the
//! action is the torque command, and the loop is [`Simulation::observe`]
//! then [`Simulation::act`] (`docs/MODEL.md` §4 steps 1–2, then 3–5), the
//! same loop `simulate` flies. One control step holds the action for
//! `sim_substeps` steps of h = `control_dt / sim_substeps`. With
//! `action="actuators"` (rigid body only) the action is instead the four
//! rotor speeds and four tilts, flown through
//! [`RigidBodyPlant::step_commands`](qtra_core::plant::RigidBodyPlant::step_commands)
//! (the env's [`EnvPlant`]), the allocator bypassed.
//!
//! `step` writes into buffers allocated once here (numpy arrays owned by
//! the batch, returned every call, overwritten by the next one), with the
//! GIL released and the envs spread over a rayon pool of the batch's own
//! (see `qtra_sim::run_batch` on why not rayon's global pool).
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
use rayon::prelude::*;

use qtra_alloc::{AllocatorKind, AnyAllocator};
use qtra_core::allocation::ROTORS;
use qtra_core::closed_loop::{SimConfig, Simulation};
use qtra_core::controller::{Controller, Status};
use qtra_core::model::angles;
use qtra_core::params::Params;
use qtra_core::plant::{Actuators, AnyPlant, Plant, PlantKind};
use qtra_core::rng::Rng;
use qtra_core::scenario::Stages;
use qtra_core::scenario::{RefSample, Scenario};
use qtra_core::{State, Vec3};
use qtra_sim::ScenarioSampler;

use crate::args;
use crate::error::{guard, Error};

/// Observation width: y (6), r, ṙ, r̈ (3 each), e = y_angle − r (3),
/// ė = y_rate − ṙ (3).
pub const OBS_DIM: usize = 21;

/// Widest action: `action="actuators"`, four rotor speeds and four tilts.
const ACTION_MAX: usize = 2 * ROTORS;

/// Most envs of one batch.
pub const MAX_ENVS: usize = 1 << 20;

/// The "controller" of an externally driven loop: it never computes a
/// command (the action is given to [`Simulation::act`]), has no state and
/// ignores the saturation feedback, so a learner sees exactly the plant.
#[derive(Debug, Clone, Copy)]
pub struct External;

impl Controller for External {
    fn update(&mut self, _y: &State, _r: &RefSample, _h: f64) -> Vec3 {
        Vec3::zeros()
    }
    fn reset(&mut self) {}
    fn status(&self) -> Status {
        Status::EMPTY
    }
    fn name(&self) -> &'static str {
        "external"
    }
}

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
}

/// One env: its episode and its generator of episode seeds.
struct Env {
    sim: Option<Sim>,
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
    log: Option<(qtra_core::runner::Trajectory, qtra_core::metrics::MetricsAccumulator)>,
}

/// The observation of `o` into `out` (float32, [`OBS_DIM`] wide).
fn write_obs(out: &mut [f32], y: &State, r: &RefSample) {
    for (j, v) in y.iter().enumerate() {
        out[j] = *v as f32;
    }
    for c in 0..3 {
        out[6 + c] = r.r[c] as f32;
        out[9 + c] = r.rd[c] as f32;
        out[12 + c] = r.rdd[c] as f32;
        out[15 + c] = (y[2 * c] - r.r[c]) as f32;
        out[18 + c] = (y[2 * c + 1] - r.rd[c]) as f32;
    }
}

impl Setup {
    /// A new episode for `env` (its next seed), its first observation into `obs`.
    fn start(&self, env: &mut Env, obs: &mut [f32], t: &mut f64) -> Result<(), String> {
        let seed = env.rng.next_u64();
        let scenario = match &self.world {
            World::Fixed(s) => *s,
            World::Sampled(sampler) => {
                sampler.sample(seed).map_err(|e| format!("scenario: the draw of episode seed {seed}: {e}"))?
            }
        };
        let plant =
            qtra_alloc::plant(self.plant, self.allocator, &self.params, &scenario).map_err(|e| e.to_string())?;
        // One sample more than the episode's control steps × substeps: the
        // observation after the last control step is that sample's.
        let samples = self.horizon * self.substeps + 1;
        let config = SimConfig { dt: self.h, duration: samples as f64 * self.h, seed };
        let plant = EnvPlant { plant, commands: None };
        let mut sim = Simulation::new(External, plant, scenario, &self.params, config).map_err(|e| e.to_string())?;
        let o = *sim.observe().ok_or("an empty episode")?;
        write_obs(obs, &o.y, &o.reference);
        *t = o.t;
        env.sim = Some(sim);
        env.prev = [0.0; ACTION_MAX];
        env.step = 0;
        env.done = false;
        env.episode += 1;
        // Room for the whole episode now, so recording never grows.
        env.log = self.log_dir.as_ref().map(|_| {
            (
                qtra_core::runner::Trajectory::with_capacity(samples - 1),
                qtra_core::metrics::MetricsAccumulator::new(&scenario, self.h, samples - 1),
            )
        });
        Ok(())
    }

    /// Writes env `i`'s finished episode to `log_dir/env{i}_episode{n}.mcap`.
    fn write_log(&self, i: usize, env: &mut Env) -> Result<(), String> {
        let (Some(dir), Some((mut traj, metrics)), Some(sim)) = (&self.log_dir, env.log.take(), env.sim.as_ref())
        else {
            return Ok(());
        };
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

    /// One control step of `env` with `action` in [-1, 1]: torques × u_max,
    /// or (`actuators`) rotor speeds over [ω_min, ω_max] and tilts × γ_max.
    #[allow(clippy::too_many_arguments)]
    fn advance(
        &self,
        i: usize,
        env: &mut Env,
        action: &[f32],
        obs: &mut [f32],
        reward: &mut f32,
        terminated: &mut bool,
        truncated: &mut bool,
        t: &mut f64,
    ) -> Result<(), String> {
        if env.done || env.sim.is_none() {
            self.start(env, obs, t)?;
            (*reward, *terminated, *truncated) = (0.0, false, false);
            return Ok(());
        }
        let sim = env.sim.as_mut().ok_or("no episode")?;
        // Box(-1, 1): a learner's out-of-range action is clipped here (the
        // loop would clamp the torque anyway); a NaN torque becomes 0 in
        // `act`, a NaN actuator command holds that actuator's last one.
        let dim = self.action_dim();
        let mut a = [0.0; ACTION_MAX];
        for (a, v) in a.iter_mut().zip(&action[..dim]) {
            *a = (*v as f64).clamp(-1.0, 1.0);
        }
        let p = &self.params;
        let u = if self.actuators {
            let speeds =
                [0, 1, 2, 3].map(|i| p.rotor_speed_min + 0.5 * (a[i] + 1.0) * (p.rotor_speed_max - p.rotor_speed_min));
            let tilts = [0, 1, 2, 3].map(|i| a[ROTORS + i] * p.tilt_max);
            sim.plant_mut().commands = Some((speeds, tilts));
            Vec3::zeros()
        } else {
            Vec3::new(a[0] * p.u_max[0], a[1] * p.u_max[1], a[2] * p.u_max[2])
        };
        for _ in 0..self.substeps {
            let Some(sample) = sim.act(&u) else { break };
            if let Some(log) = env.log.as_mut() {
                qtra_core::closed_loop::Sink::record(log, &sample);
            }
        }
        env.step += 1;
        let o = *sim.observe().ok_or("the episode ran out of samples")?;
        write_obs(obs, &o.y, &o.reference);
        *t = o.t;
        let e = angles(&o.x) - o.reference.r;
        let x = o.x;
        let mut cost = (0..3).map(|c| self.weights.error * e[c].abs()).sum::<f64>();
        for (a_c, prev) in a[..dim].iter().zip(&mut env.prev) {
            let a_c = if a_c.is_finite() { *a_c } else { 0.0 };
            cost += self.weights.effort * a_c * a_c + self.weights.chattering * (a_c - *prev).abs();
            *prev = a_c;
        }
        let outside = !x.iter().all(|v| v.is_finite())
            || [x[0], x[2], x[4]].iter().any(|v| v.abs() > self.max_angle)
            || [x[1], x[3], x[5]].iter().any(|v| v.abs() > self.max_rate);
        *reward = -cost as f32;
        *terminated = outside;
        *truncated = !outside && env.step >= self.horizon;
        env.done = *terminated || *truncated;
        if env.done {
            self.write_log(i, env)?;
        }
        Ok(())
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
    /// None: one env or one thread, stepped on the calling thread.
    pool: Option<rayon::ThreadPool>,
    obs: Py<PyArray2<f32>>,
    reward: Py<PyArray1<f32>>,
    terminated: Py<PyArray1<bool>>,
    truncated: Py<PyArray1<bool>>,
    time: Py<PyArray1<f64>>,
    scenario_name: String,
}

impl AttitudeBatch {
    /// Runs `f(setup, env i, its rows)` over every env `i` with `mask[i]`, in
    /// parallel, GIL released; the first failure is the answer.
    #[allow(clippy::type_complexity)]
    fn each<F>(&mut self, py: Python<'_>, mask: Option<&[bool]>, f: F) -> Result<(), Error>
    where
        F: Fn(&Setup, usize, &mut Env, &mut [f32], &mut f32, &mut bool, &mut bool, &mut f64) -> Result<(), String>
            + Sync,
    {
        let mut obs = self.obs.bind(py).try_readwrite().map_err(|e| Error::Internal(e.to_string()))?;
        let mut reward = self.reward.bind(py).try_readwrite().map_err(|e| Error::Internal(e.to_string()))?;
        let mut term = self.terminated.bind(py).try_readwrite().map_err(|e| Error::Internal(e.to_string()))?;
        let mut trunc = self.truncated.bind(py).try_readwrite().map_err(|e| Error::Internal(e.to_string()))?;
        let mut time = self.time.bind(py).try_readwrite().map_err(|e| Error::Internal(e.to_string()))?;
        let slices =
            (obs.as_slice_mut(), reward.as_slice_mut(), term.as_slice_mut(), trunc.as_slice_mut(), time.as_slice_mut());
        let (Ok(obs), Ok(reward), Ok(term), Ok(trunc), Ok(time)) = slices else {
            return Err(Error::Internal("a buffer is not contiguous".into()));
        };
        let (setup, envs, pool) = (&self.setup, &mut self.envs, &self.pool);
        let one = |(i, (((((env, o), r), te), tr), t)): (
            usize,
            (((((&mut Env, &mut [f32]), &mut f32), &mut bool), &mut bool), &mut f64),
        )| {
            if mask.is_some_and(|m| !m[i]) {
                return Ok(());
            }
            f(setup, i, env, o, r, te, tr, t).map_err(|e| format!("env {i}: {e}"))
        };
        py.detach(|| match pool {
            // One env or one thread: here, on the calling thread — a
            // hand-off to a pool thread costs more than a step.
            None => envs
                .iter_mut()
                .zip(obs.chunks_mut(OBS_DIM))
                .zip(reward.iter_mut())
                .zip(term.iter_mut())
                .zip(trunc.iter_mut())
                .zip(time.iter_mut())
                .enumerate()
                .try_for_each(one),
            Some(pool) => pool.install(|| {
                envs.par_iter_mut()
                    .zip(obs.par_chunks_mut(OBS_DIM))
                    .zip(reward.par_iter_mut())
                    .zip(term.par_iter_mut())
                    .zip(trunc.par_iter_mut())
                    .zip(time.par_iter_mut())
                    .enumerate()
                    .with_min_len(16)
                    .try_for_each(one)
            }),
        })
        .map_err(Error::Arg)
    }
}

#[pymethods]
impl AttitudeBatch {
    #[new]
    #[pyo3(signature = (num_envs, *, plant, aircraft, scenario, control_dt, sim_substeps, duration, max_angle, max_rate, reward_weights, allocator=None, threads=None, log_dir=None, action=None))]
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
            let setup = Setup {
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
            let mut probe = Env {
                sim: None,
                rng: Rng::new(0),
                prev: [0.0; ACTION_MAX],
                step: 0,
                done: true,
                episode: 0,
                log: None,
            };
            let mut row = [0.0f32; OBS_DIM];
            setup.start(&mut probe, &mut row, &mut 0.0).map_err(Error::Arg)?;
            let size = qtra_sim::pool_size(threads).min(n);
            let pool = if size <= 1 {
                None
            } else {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(size)
                    .build()
                    .map_err(|e| Error::Internal(format!("thread pool: {e}")))?;
                Some(pool)
            };
            let envs = (0..n)
                .map(|i| Env {
                    sim: None,
                    rng: Rng::new(i as u64),
                    prev: [0.0; ACTION_MAX],
                    step: 0,
                    done: true,
                    episode: 0,
                    log: None,
                })
                .collect();
            Ok(AttitudeBatch {
                setup,
                envs,
                pool,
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
            self.each(py, mask.as_deref(), |setup, _, env, o, r, te, tr, t| {
                setup.start(env, o, t)?;
                (*r, *te, *tr) = (0.0, false, false);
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
            self.each(py, None, |setup, i, env, o, r, te, tr, t| {
                setup.advance(i, env, &a[dim * i..dim * (i + 1)], o, r, te, tr, t)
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

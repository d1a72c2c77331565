//! Nominal loops driven from outside, [`WIDTH`] on lanes: the engine of the
//! vector env (`qtra.gym`), where a learner's action is the torque command
//! and every env is its own episode.
//!
//! Each lane is what a [`Simulation`] of the nominal plant with an external
//! controller computes — [`Simulation::observe`] then [`Simulation::act`]
//! (`docs/MODEL.md` §4 steps 1–2, then 3–5) — the same IEEE operations in the
//! same order, so every observation is the scalar loop's bits (the tests
//! below compare them step by step, through restarts). Lanes are
//! independent: each has its own episode, step index, noise stream, inertia
//! scale and disturbance carry; a lane can be (re)started while the others
//! fly on, and a step can leave lanes out (the env's NEXT_STEP autoreset).
//! What all lanes share (the reference and ℜ of one fixed scenario, at the
//! same step) is computed once.
//!
//! The plant, the clamp and the noise draws are the vector part, compiled
//! for baseline x86-64 and for AVX2 + FMA and chosen by [`Isa`] as in
//! [`crate::lanes`].

// Lane loops index several arrays at once; an index reads clearest.
#![allow(clippy::needless_range_loop)]
use qtra_core::closed_loop::{Observation, Simulation, StageCarry};
use qtra_core::controller::{Controller, Status};
use qtra_core::lanes::{gather3, splat3, LaneBits, Lanes, ModelLanes, NominalLanes, RefLanes, S6, V3};
use qtra_core::params::Params;
use qtra_core::plant::{NominalPlant, Plant};
use qtra_core::rng::Rng;
use qtra_core::scenario::{RefSample, Scenario};
use qtra_core::{Error, State, Vec3};

use crate::lanes::{splat_ref, Isa, NoiseLanes, WIDTH};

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

/// One lane's episode: where it is, and its ℜ carry.
#[derive(Debug, Clone, Copy)]
struct Lane {
    stages: StageCarry,
    /// The step of the current observation.
    k: usize,
    /// Samples in the episode (the last one is only observed).
    steps: usize,
    /// An episode was started here (else the lane holds a placeholder).
    live: bool,
}

/// [`WIDTH`] externally driven nominal loops side by side, each lane the
/// bits of its own [`Simulation`].
#[derive(Debug, Clone)]
pub struct DrivenLanes<'a> {
    plant: NominalLanes<WIDTH>,
    u_max: V3<WIDTH>,
    noise: NoiseLanes,
    /// The measurement y_k of each lane's current step.
    y: S6<WIDTH>,
    /// The reference at each lane's current step.
    r: RefLanes<WIDTH>,
    lanes: [Lane; WIDTH],
    /// Each lane's scenario (apart: a disturbance's parts take kilobytes,
    /// and the step reads the few fields it needs).
    scenarios: Box<[Scenario<'a>; WIDTH]>,
    h: f64,
    /// Every live lane's scenario has the same reference (so does ℜ).
    shared_reference: bool,
    shared_disturbance: bool,
    /// No live lane has a disturbance (ℜ = 0 without asking).
    calm: bool,
    /// The lanes whose scenario has sensor noise.
    noisy: LaneBits<WIDTH>,
    /// Some live lane has a sensor fault.
    faulty: bool,
    isa: Isa,
}

impl<'a> DrivenLanes<'a> {
    /// Lanes of step `h` for the aircraft `params`, none started (each holds
    /// a placeholder that is never advanced until [`DrivenLanes::start`]).
    pub fn new(params: &Params, h: f64, isa: Isa) -> Result<Self, Error> {
        let placeholder = Scenario::new(qtra_core::scenario::ScenarioKind::Step);
        let plant = NominalPlant::new(params, &placeholder)?;
        let lane = Lane { stages: StageCarry::new(&placeholder.disturbance), k: 0, steps: 0, live: false };
        Ok(DrivenLanes {
            plant: NominalLanes { model: ModelLanes::gather(|_| *plant.model()), x: [Lanes::splat(0.0); 6] },
            u_max: gather3(|_| params.u_max.into()),
            noise: NoiseLanes::from_lanes([Rng::new(0).state(); WIDTH], [None; WIDTH]),
            y: [Lanes::splat(0.0); 6],
            r: splat_ref(&placeholder.reference.sample(0.0)),
            lanes: [lane; WIDTH],
            scenarios: Box::new([placeholder; WIDTH]),
            h,
            shared_reference: true,
            shared_disturbance: true,
            calm: true,
            noisy: LaneBits([0; WIDTH]),
            faulty: false,
            isa,
        })
    }

    /// Starts the episode of `sim` (freshly built, not yet stepped, on this
    /// step h) in lane `l`; its first observation is then
    /// [`DrivenLanes::observation`]`(l)`.
    pub fn start<C: Controller>(&mut self, l: usize, sim: &Simulation<'a, C, NominalPlant>) -> Result<(), Error> {
        if sim.config().dt != self.h {
            return Err(Error::invalid("dt", "the lanes' step h", sim.config().dt));
        }
        let scenario = *sim.scenario();
        let x0 = sim.plant().attitude();
        let model = *sim.plant().model();
        self.plant.model.set(l, &model);
        for i in 0..6 {
            self.plant.x[i].0[l] = x0[i];
        }
        self.noise.set(l, Rng::new(sim.config().seed).state(), scenario.noise);
        self.lanes[l] = Lane { stages: StageCarry::new(&scenario.disturbance), k: 0, steps: sim.steps(), live: true };
        self.scenarios[l] = scenario;
        let live = || self.lanes.iter().zip(self.scenarios.iter()).filter(|(l, _)| l.live).map(|(_, s)| s);
        self.shared_reference = live().all(|s| s.reference == scenario.reference);
        self.shared_disturbance = live().all(|s| s.disturbance == scenario.disturbance);
        self.calm = live().all(|s| s.disturbance.is_none());
        self.faulty = live().any(|s| s.sensor_fault.is_some());
        self.noisy = LaneBits::gather(|j| self.lanes[j].live && self.scenarios[j].noise.is_some());
        let mut mask = [false; WIDTH];
        mask[l] = true;
        self.measure(mask);
        Ok(())
    }

    /// The true states x_k of the lanes' current steps.
    pub fn x(&self) -> &S6<WIDTH> {
        &self.plant.x
    }

    /// The measurements y_k of the lanes' current steps.
    pub fn y(&self) -> &S6<WIDTH> {
        &self.y
    }

    /// The references at the lanes' current steps.
    pub fn reference(&self) -> &RefLanes<WIDTH> {
        &self.r
    }

    /// The instruction set the lanes step on.
    pub fn isa(&self) -> Isa {
        self.isa
    }

    /// t_k = k·h of lane `l`'s current step, s.
    pub fn t(&self, l: usize) -> f64 {
        self.lanes[l].k as f64 * self.h
    }

    /// Lane `l`'s current observation (`None` before its first start).
    pub fn observation(&self, l: usize) -> Option<Observation> {
        let lane = &self.lanes[l];
        if !lane.live {
            return None;
        }
        let of = |v: &V3<WIDTH>| Vec3::new(v[0].0[l], v[1].0[l], v[2].0[l]);
        Some(Observation {
            k: lane.k,
            t: lane.k as f64 * self.h,
            x: State::from_fn(|i, _| self.plant.x[i].0[l]),
            y: State::from_fn(|i, _| self.y[i].0[l]),
            reference: RefSample { r: of(&self.r.r), rd: of(&self.r.rd), rdd: of(&self.r.rdd) },
        })
    }

    /// `substeps` loop steps of the lanes in `active`, each holding its
    /// torque command, lane `l` of `raw` (N·m, clamped to ±u_max; a
    /// command with a non-finite component is zero), then each one's next observation; the other lanes
    /// are left as they are. Refuses (naming the first such lane) a lane
    /// that is not started or whose episode has fewer than `substeps`
    /// steps left.
    pub fn advance(&mut self, raw: &V3<WIDTH>, active: [bool; WIDTH], substeps: usize) -> Result<(), usize> {
        for l in 0..WIDTH {
            if active[l] && !(self.lanes[l].live && self.lanes[l].k + substeps < self.lanes[l].steps) {
                return Err(l);
            }
        }
        self.isa.run(
            #[inline(always)]
            || self.fly(raw, active, substeps),
        );
        Ok(())
    }

    /// [`DrivenLanes::advance`] after its checks.
    #[inline(always)]
    fn fly(&mut self, raw: &V3<WIDTH>, active: [bool; WIDTH], substeps: usize) {
        let h = self.h;
        let all = active == [true; WIDTH];
        let mask = LaneBits::gather(|l| active[l]);
        // 3. the clamp to ±u_max (a non-finite command is zero, as
        // `Simulation::act` has it)
        let ok = raw[0].finite() & raw[1].finite() & raw[2].finite();
        let u: V3<WIDTH> =
            core::array::from_fn(|c| ok.select(raw[c], Lanes::splat(0.0)).clamp(-self.u_max[c], self.u_max[c]));
        let noisy = mask & self.noisy;
        let draws = noisy.0.iter().any(|m| *m != 0);
        // All lanes at one step stay so: every one advances each substep.
        let lockstep = all && self.lanes.iter().all(|s| s.k == self.lanes[0].k);
        for s in 0..substeps {
            if s > 0 && draws {
                // Step 1 of this step: the measurement no one sees (the
                // action is held) still takes its draws.
                self.noise.skip(noisy);
            }
            // 5. integrate
            let stages: [V3<WIDTH>; 3] = if self.calm {
                [[Lanes::splat(0.0); 3]; 3]
            } else if lockstep && self.shared_disturbance {
                let lane = &mut self.lanes[0];
                let st = lane.stages.next(&self.scenarios[0].disturbance, lane.k, lane.k as f64 * h, h);
                let carry = lane.stages;
                for lane in &mut self.lanes[1..] {
                    lane.stages = carry;
                }
                [splat3(st[0].into()), splat3(st[1].into()), splat3(st[2].into())]
            } else {
                let st: [[Vec3; 3]; WIDTH] = core::array::from_fn(|l| {
                    let lane = &mut self.lanes[l];
                    if active[l] {
                        lane.stages.next(&self.scenarios[l].disturbance, lane.k, lane.k as f64 * h, h)
                    } else {
                        [Vec3::zeros(); 3]
                    }
                });
                [gather3(|l| st[l][0].into()), gather3(|l| st[l][1].into()), gather3(|l| st[l][2].into())]
            };
            let before = self.plant.x;
            self.plant.step(&u, h, &stages);
            if !all {
                for i in 0..6 {
                    self.plant.x[i] = mask.select(self.plant.x[i], before[i]);
                }
            }
            for l in 0..WIDTH {
                self.lanes[l].k += active[l] as usize;
            }
        }
        self.measure(active);
    }

    /// Steps 1–2 (measurement, reference) at the current step of the lanes
    /// in `mask`, as [`Simulation::observe`] computes them.
    #[inline(always)]
    fn measure(&mut self, mask: [bool; WIDTH]) {
        let h = self.h;
        let bits = LaneBits::gather(|l| mask[l]);
        // 1. measurement
        let x = self.plant.x;
        let mut y = x;
        let noisy = bits & self.noisy;
        if noisy.0.iter().any(|m| *m != 0) {
            let n = self.noise.draw_for(noisy);
            for i in 0..6 {
                y[i] = noisy.select(x[i] + n[i], x[i]);
            }
        }
        for l in (0..WIDTH).filter(|l| self.faulty && mask[*l]) {
            if let Some(f) = &self.scenarios[l].sensor_fault {
                let mut yl = State::from_fn(|i, _| y[i].0[l]);
                f.apply(self.lanes[l].k as f64 * h, &mut yl);
                for i in 0..6 {
                    y[i].0[l] = yl[i];
                }
            }
        }
        for i in 0..6 {
            self.y[i] = bits.select(y[i], self.y[i]);
        }
        // 2. reference
        let first = (0..WIDTH).find(|l| mask[*l]);
        let Some(first) = first else { return };
        let k0 = self.lanes[first].k;
        let lockstep = (0..WIDTH).all(|l| !mask[l] || self.lanes[l].k == k0);
        if lockstep && self.shared_reference && mask == [true; WIDTH] {
            self.r = splat_ref(&self.scenarios[first].reference.sample_at(k0, k0 as f64 * h));
            return;
        }
        for l in (0..WIDTH).filter(|l| mask[*l]) {
            let lane = &self.lanes[l];
            let s = self.scenarios[l].reference.sample_at(lane.k, lane.k as f64 * h);
            for c in 0..3 {
                self.r.r[c].0[l] = s.r[c];
                self.r.rd[c].0[l] = s.rd[c];
                self.r.rdd[c].0[l] = s.rdd[c];
            }
        }
    }
}

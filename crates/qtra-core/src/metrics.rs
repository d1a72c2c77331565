//! The metrics of `docs/MODEL.md` §7, per channel, as streaming accumulators: a
//! [`MetricsAccumulator`] is a [`Sink`] that keeps a few numbers per channel
//! and no history, so it runs inside the allocation-free loop.
//!
//! Errors e = x_angle − r use the **true** state, not the measurement. With
//! h the step, N samples and T = N·h:
//!
//! | metric | definition |
//! |---|---|
//! | `rise_time` | t(first z ≥ 0.9) − t(first z ≥ 0.1), z = (x − x₀)/A, A the step size; NaN if never reached |
//! | `settling_time` | time of the sample after the last one with \|e\| > 2 %·\|A\|; 0 if never out; NaN if still out at the end |
//! | `overshoot` | 100·max(0, max sgn(A)·e)/\|A\|, % |
//! | `steady_state_error` | mean \|e\| over t ≥ T − 1 s |
//! | `iae`, `ise`, `itae` | h·Σ\|e\|, h·Σe², h·Σt\|e\| |
//! | `rms_error` | √(Σe²/N) |
//! | `rms_error_after_1s` | the same over t ≥ 1 s (Case 2 is judged after the transient) |
//! | `max_tracking_error_pct` | 100·max_{t ≥ 1 s}\|e\| / max\|r\| |
//! | `control_effort` | h·Σu² |
//! | `chattering` | Σ\|u_{k+1} − u_k\| / T, the total variation of u per second |

// Per-channel loops index several arrays at once; an index reads clearest.
#![allow(clippy::needless_range_loop)]

use crate::closed_loop::{Sample, Sink};
use crate::lanes::{gather3, lane3, splat3, Bits, LaneBits, Lanes, V3};
use crate::model::angles;
use crate::scenario::Scenario;
use crate::Vec3;

/// Number of metrics.
pub const COUNT: usize = 13;

/// Metric names, in the order of [`Metrics::values`].
pub const NAMES: [&str; COUNT] = [
    "rise_time",
    "settling_time",
    "overshoot",
    "steady_state_error",
    "iae",
    "ise",
    "itae",
    "rms_error",
    "rms_error_after_1s",
    "max_tracking_error_pct",
    "control_effort",
    "chattering",
    "saturation_fraction",
];

/// Every metric, per channel (roll, pitch, yaw).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Metrics {
    /// Values in the order of [`NAMES`]; the last, `saturation_fraction`, is
    /// the share of steps whose command hit a torque limit on that channel.
    pub values: [[f64; 3]; COUNT],
}

impl Metrics {
    /// A metric by name.
    pub fn get(&self, name: &str) -> Option<[f64; 3]> {
        NAMES.iter().position(|n| *n == name).map(|i| self.values[i])
    }

    /// (name, per-channel values) pairs.
    pub fn iter(&self) -> impl Iterator<Item = (&'static str, [f64; 3])> + '_ {
        NAMES.iter().copied().zip(self.values.iter().copied())
    }
}

/// Streaming computation of [`Metrics`].
#[derive(Debug, Clone)]
pub struct MetricsAccumulator {
    h: f64,
    duration: f64,
    x0: Vec3,
    step: Vec3,
    n: usize,
    t10: [f64; 3],
    t90: [f64; 3],
    last_out: [Option<usize>; 3],
    last_in_band: [bool; 3],
    max_lead: Vec3,
    sse_sum: Vec3,
    sse_n: usize,
    abs_sum: Vec3,
    sq_sum: Vec3,
    t_abs_sum: Vec3,
    sq_after_1s: Vec3,
    n_after_1s: usize,
    max_err_after_1s: Vec3,
    max_ref: Vec3,
    effort: Vec3,
    variation: Vec3,
    saturated: Vec3,
    u_prev: Option<Vec3>,
}

impl MetricsAccumulator {
    /// For a run of `steps` samples of `h` seconds on `scenario`.
    pub fn new(scenario: &Scenario, h: f64, steps: usize) -> Self {
        let nan = [f64::NAN; 3];
        MetricsAccumulator {
            h,
            duration: steps as f64 * h,
            x0: angles(&scenario.x0),
            step: scenario.reference.step_size() - angles(&scenario.x0),
            n: 0,
            t10: nan,
            t90: nan,
            last_out: [None; 3],
            last_in_band: [true; 3],
            max_lead: Vec3::zeros(),
            sse_sum: Vec3::zeros(),
            sse_n: 0,
            abs_sum: Vec3::zeros(),
            sq_sum: Vec3::zeros(),
            t_abs_sum: Vec3::zeros(),
            sq_after_1s: Vec3::zeros(),
            n_after_1s: 0,
            max_err_after_1s: Vec3::zeros(),
            max_ref: Vec3::zeros(),
            effort: Vec3::zeros(),
            variation: Vec3::zeros(),
            saturated: Vec3::zeros(),
            u_prev: None,
        }
    }

    /// The metrics of the samples seen so far.
    pub fn finish(&self) -> Metrics {
        let n = self.n.max(1) as f64;
        let mut v = [[f64::NAN; 3]; COUNT];
        for ch in 0..3 {
            let a = self.step[ch].abs();
            v[0][ch] = self.t90[ch] - self.t10[ch];
            v[1][ch] = if a == 0.0 {
                f64::NAN
            } else {
                match self.last_out[ch] {
                    None => 0.0,
                    Some(_) if !self.last_in_band[ch] => f64::NAN,
                    Some(k) => (k + 1) as f64 * self.h,
                }
            };
            v[2][ch] = if a == 0.0 { f64::NAN } else { 100.0 * self.max_lead[ch] / a };
            v[3][ch] = if self.sse_n == 0 { f64::NAN } else { self.sse_sum[ch] / self.sse_n as f64 };
            v[4][ch] = self.abs_sum[ch] * self.h;
            v[5][ch] = self.sq_sum[ch] * self.h;
            v[6][ch] = self.t_abs_sum[ch] * self.h;
            v[7][ch] = libm::sqrt(self.sq_sum[ch] / n);
            v[8][ch] =
                if self.n_after_1s == 0 { f64::NAN } else { libm::sqrt(self.sq_after_1s[ch] / self.n_after_1s as f64) };
            v[9][ch] = if self.n_after_1s == 0 || self.max_ref[ch] == 0.0 {
                f64::NAN
            } else {
                100.0 * self.max_err_after_1s[ch] / self.max_ref[ch]
            };
            v[10][ch] = self.effort[ch] * self.h;
            v[11][ch] = self.variation[ch] / self.duration;
            v[12][ch] = self.saturated[ch] / n;
        }
        Metrics { values: v }
    }
}

impl Sink for MetricsAccumulator {
    #[inline]
    fn record(&mut self, s: &Sample) {
        self.push(s.k, s.t, &angles(&s.x), &s.reference.r, &s.u, &s.saturated);
    }
}

impl MetricsAccumulator {
    /// The part of sample `k` the metrics read: t_k, the true angles, r_k,
    /// the applied torque and which channels the clamp saturated (what the
    /// batch engine's lanes hand over, with no [`Sample`] built).
    #[inline]
    pub fn push(&mut self, k: usize, t: f64, ang: &Vec3, r: &Vec3, u: &Vec3, saturated: &[bool; 3]) {
        let e = ang - r;
        let ae = e.abs();
        let e2 = e.component_mul(&e);
        let late = t >= self.duration - 1.0 - 0.5 * self.h;
        let after_1s = t >= 1.0 - 0.5 * self.h;
        // The sums channel-wise as vectors (two SSE2 lanes and one), each
        // the same operation as a channel's own.
        self.abs_sum += ae;
        self.sq_sum += e2;
        self.t_abs_sum += ae * t;
        self.effort += u.component_mul(u);
        if let Some(p) = self.u_prev {
            self.variation += (u - p).abs();
        }
        if late {
            self.sse_sum += ae;
            self.sse_n += 1;
        }
        if after_1s {
            self.sq_after_1s += e2;
            self.n_after_1s += 1;
        }
        for ch in 0..3 {
            let a = self.step[ch];
            if a != 0.0 {
                // Once z has reached 0.9 it has reached 0.1 too: both times known.
                if self.t90[ch].is_nan() {
                    let z = (ang[ch] - self.x0[ch]) / a;
                    if self.t10[ch].is_nan() && z >= 0.1 {
                        self.t10[ch] = t;
                    }
                    if z >= 0.9 {
                        self.t90[ch] = t;
                    }
                }
                let in_band = ae[ch] <= 0.02 * a.abs();
                if !in_band {
                    self.last_out[ch] = Some(k);
                }
                self.last_in_band[ch] = in_band;
                let lead = e[ch] * a.signum();
                if lead > self.max_lead[ch] {
                    self.max_lead[ch] = lead;
                }
            }
            if after_1s && ae[ch] > self.max_err_after_1s[ch] {
                self.max_err_after_1s[ch] = ae[ch];
            }
            let ar = r[ch].abs();
            if ar > self.max_ref[ch] {
                self.max_ref[ch] = ar;
            }
            if saturated[ch] {
                self.saturated[ch] += 1.0;
            }
        }
        self.u_prev = Some(*u);
        self.n += 1;
    }
}

/// [`MetricsAccumulator`] on lanes (the batch engine's): `L` runs on the same
/// grid (h, N), each with its own x₀ and step; every sum is the scalar
/// accumulator's, in its order, and its branches are per-lane selects, so
/// [`MetricsLanes::finish`] gives each lane the bits its run alone gives.
#[derive(Debug, Clone)]
pub struct MetricsLanes<const L: usize> {
    /// Lane 0's accumulator as built: h, duration and the shared counters.
    template: MetricsAccumulator,
    x0: V3<L>,
    step: V3<L>,
    /// Where step ≠ 0 (the step metrics are kept).
    stepped: [LaneBits<L>; 3],
    /// 0.02·|step| and sgn(step).
    band: V3<L>,
    sign: V3<L>,
    t10: V3<L>,
    t90: V3<L>,
    /// k of the last sample out of the band, NaN for none.
    last_out: V3<L>,
    last_in_band: [LaneBits<L>; 3],
    max_lead: V3<L>,
    sse_sum: V3<L>,
    abs_sum: V3<L>,
    sq_sum: V3<L>,
    t_abs_sum: V3<L>,
    sq_after_1s: V3<L>,
    max_err_after_1s: V3<L>,
    max_ref: V3<L>,
    effort: V3<L>,
    variation: V3<L>,
    saturated: V3<L>,
    u_prev: V3<L>,
    started: bool,
}

impl<const L: usize> MetricsLanes<L> {
    /// The accumulators of `L` runs, as [`MetricsAccumulator::new`] built
    /// them (the same h and number of steps in every lane).
    pub fn gather(runs: &[MetricsAccumulator; L]) -> Self {
        let v = |f: &dyn Fn(&MetricsAccumulator) -> Vec3| -> V3<L> { gather3(|l| f(&runs[l]).into()) };
        let step = v(&|m| m.step);
        let (zero, nan) = (splat3([0.0; 3]), splat3([f64::NAN; 3]));
        MetricsLanes {
            template: runs[0].clone(),
            x0: v(&|m| m.x0),
            stepped: step.map(|a| a.ne(Lanes::splat(0.0))),
            band: step.map(|a| a.map(|a| 0.02 * a.abs())),
            sign: step.map(|a| a.map(f64::signum)),
            step,
            t10: nan,
            t90: nan,
            last_out: nan,
            last_in_band: [LaneBits::splat(!0); 3],
            max_lead: zero,
            sse_sum: zero,
            abs_sum: zero,
            sq_sum: zero,
            t_abs_sum: zero,
            sq_after_1s: zero,
            max_err_after_1s: zero,
            max_ref: zero,
            effort: zero,
            variation: zero,
            saturated: zero,
            u_prev: zero,
            started: false,
        }
    }

    /// [`MetricsAccumulator::push`] in every lane; `saturated` per channel
    /// the mask of the lanes whose command the clamp cut.
    #[inline(always)]
    pub fn push(&mut self, k: usize, t: f64, ang: &V3<L>, r: &V3<L>, u: &V3<L>, saturated: &[LaneBits<L>; 3]) {
        let m = &self.template;
        let late = t >= m.duration - 1.0 - 0.5 * m.h;
        let after_1s = t >= 1.0 - 0.5 * m.h;
        let (tl, kl) = (Lanes::splat(t), Lanes::splat(k as f64));
        for ch in 0..3 {
            let e = ang[ch] - r[ch];
            let ae = e.abs();
            let stepped = self.stepped[ch];
            // Once z has reached 0.9 it has reached 0.1 too: both times known.
            let z = (ang[ch] - self.x0[ch]) / self.step[ch];
            let open = stepped & self.t90[ch].is_nan();
            let hit10 = open & self.t10[ch].is_nan() & z.ge(Lanes::splat(0.1));
            let hit90 = open & z.ge(Lanes::splat(0.9));
            self.t10[ch] = hit10.select(tl, self.t10[ch]);
            self.t90[ch] = hit90.select(tl, self.t90[ch]);
            let in_band = ae.le(self.band[ch]);
            self.last_out[ch] = (stepped & !in_band).select(kl, self.last_out[ch]);
            self.last_in_band[ch] = (stepped & in_band) | (!stepped & self.last_in_band[ch]);
            let lead = e * self.sign[ch];
            self.max_lead[ch] = (stepped & lead.gt(self.max_lead[ch])).select(lead, self.max_lead[ch]);
            if late {
                self.sse_sum[ch] = self.sse_sum[ch] + ae;
            }
            self.abs_sum[ch] = self.abs_sum[ch] + ae;
            self.sq_sum[ch] = self.sq_sum[ch] + e * e;
            self.t_abs_sum[ch] = self.t_abs_sum[ch] + tl * ae;
            if after_1s {
                self.sq_after_1s[ch] = self.sq_after_1s[ch] + e * e;
                self.max_err_after_1s[ch] = ae.gt(self.max_err_after_1s[ch]).select(ae, self.max_err_after_1s[ch]);
            }
            let ar = r[ch].abs();
            self.max_ref[ch] = ar.gt(self.max_ref[ch]).select(ar, self.max_ref[ch]);
            self.effort[ch] = self.effort[ch] + u[ch] * u[ch];
            if self.started {
                self.variation[ch] = self.variation[ch] + (u[ch] - self.u_prev[ch]).abs();
            }
            self.saturated[ch] = saturated[ch].select(self.saturated[ch] + Lanes::splat(1.0), self.saturated[ch]);
        }
        let m = &mut self.template;
        if late {
            m.sse_n += 1;
        }
        if after_1s {
            m.n_after_1s += 1;
        }
        m.n += 1;
        self.u_prev = *u;
        self.started = true;
    }

    /// The metrics of each lane's samples so far ([`MetricsAccumulator::finish`]).
    pub fn finish(&self) -> [Metrics; L] {
        core::array::from_fn(|l| {
            let v = |x: &V3<L>| Vec3::from(lane3(x, l));
            let last_out = self.last_out.map(|k| (!k.0[l].is_nan()).then_some(k.0[l] as usize));
            MetricsAccumulator {
                x0: v(&self.x0),
                step: v(&self.step),
                t10: lane3(&self.t10, l),
                t90: lane3(&self.t90, l),
                last_out,
                last_in_band: self.last_in_band.map(|b| b.lane(l)),
                max_lead: v(&self.max_lead),
                sse_sum: v(&self.sse_sum),
                abs_sum: v(&self.abs_sum),
                sq_sum: v(&self.sq_sum),
                t_abs_sum: v(&self.t_abs_sum),
                sq_after_1s: v(&self.sq_after_1s),
                max_err_after_1s: v(&self.max_err_after_1s),
                max_ref: v(&self.max_ref),
                effort: v(&self.effort),
                variation: v(&self.variation),
                saturated: v(&self.saturated),
                u_prev: self.started.then(|| v(&self.u_prev)),
                ..self.template.clone()
            }
            .finish()
        })
    }
}

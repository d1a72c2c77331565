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
        let ang = angles(&s.x);
        let e = ang - s.reference.r;
        let late = s.t >= self.duration - 1.0 - 0.5 * self.h;
        let after_1s = s.t >= 1.0 - 0.5 * self.h;
        for ch in 0..3 {
            let a = self.step[ch];
            let ae = e[ch].abs();
            if a != 0.0 {
                // Once z has reached 0.9 it has reached 0.1 too: both times known.
                if self.t90[ch].is_nan() {
                    let z = (ang[ch] - self.x0[ch]) / a;
                    if self.t10[ch].is_nan() && z >= 0.1 {
                        self.t10[ch] = s.t;
                    }
                    if z >= 0.9 {
                        self.t90[ch] = s.t;
                    }
                }
                let in_band = ae <= 0.02 * a.abs();
                if !in_band {
                    self.last_out[ch] = Some(s.k);
                }
                self.last_in_band[ch] = in_band;
                let lead = e[ch] * a.signum();
                if lead > self.max_lead[ch] {
                    self.max_lead[ch] = lead;
                }
            }
            if late {
                self.sse_sum[ch] += ae;
            }
            self.abs_sum[ch] += ae;
            self.sq_sum[ch] += e[ch] * e[ch];
            self.t_abs_sum[ch] += s.t * ae;
            if after_1s {
                self.sq_after_1s[ch] += e[ch] * e[ch];
                if ae > self.max_err_after_1s[ch] {
                    self.max_err_after_1s[ch] = ae;
                }
            }
            let ar = s.reference.r[ch].abs();
            if ar > self.max_ref[ch] {
                self.max_ref[ch] = ar;
            }
            self.effort[ch] += s.u[ch] * s.u[ch];
            if let Some(p) = self.u_prev {
                self.variation[ch] += (s.u[ch] - p[ch]).abs();
            }
        }
        if late {
            self.sse_n += 1;
        }
        if after_1s {
            self.n_after_1s += 1;
        }
        for ch in 0..3 {
            if s.saturated[ch] {
                self.saturated[ch] += 1.0;
            }
        }
        self.u_prev = Some(s.u);
        self.n += 1;
    }
}

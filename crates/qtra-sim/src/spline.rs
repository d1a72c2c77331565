//! Interpolation of user samples onto the loop's grid (`docs/API.md`,
//! `qtra.Scenario` samples):
//!
//! - [`CubicSpline`]: values only, the not-a-knot cubic spline (the third
//!   derivative continuous at the second and the second-to-last knots;
//!   scipy's `CubicSpline` default). For a smooth signal sampled every Δ its
//!   error is O(Δ⁴) in the value, O(Δ³) in the first and O(Δ²) in the second
//!   derivative, ends included.
//! - [`QuinticHermite`]: values with their first and second derivatives, the
//!   piecewise quintic that matches all three at both knots of every interval
//!   (C², exact for quintics; O(Δ⁶) in the value).
//!
//! Both evaluate outside the knots only within `1e-9·max(1, |t|)` of an end
//! (the end polynomial); further out is an error, never an extrapolation.

/// Why samples were refused.
#[derive(Debug, Clone, PartialEq)]
pub enum SplineError {
    /// Fewer knots than the spline needs.
    TooFew {
        /// Knots given.
        got: usize,
        /// Knots needed.
        need: usize,
    },
    /// Knot times not finite and strictly increasing, at this index.
    Times(usize),
    /// A non-finite value at this knot.
    Value(usize),
    /// Value arrays of different lengths than the knots.
    Length {
        /// Knots.
        knots: usize,
        /// Values.
        values: usize,
    },
    /// A time outside the knots (with the end tolerance).
    Outside {
        /// The time asked for.
        t: f64,
        /// First knot.
        lo: f64,
        /// Last knot.
        hi: f64,
    },
}

impl std::fmt::Display for SplineError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SplineError::TooFew { got, need } => write!(f, "must have at least {need} samples, got {got}"),
            SplineError::Times(i) => write!(f, "sample times must be finite and strictly increasing (at index {i})"),
            SplineError::Value(i) => write!(f, "sample values must be finite (at index {i})"),
            SplineError::Length { knots, values } => {
                write!(f, "must have one value per sample time: {knots} times, {values} values")
            }
            SplineError::Outside { t, lo, hi } => {
                write!(f, "samples cover [{lo}, {hi}] s but the run needs t = {t} s")
            }
        }
    }
}

impl std::error::Error for SplineError {}

fn check_times(t: &[f64], need: usize) -> Result<(), SplineError> {
    if t.len() < need {
        return Err(SplineError::TooFew { got: t.len(), need });
    }
    for i in 0..t.len() {
        if !t[i].is_finite() || (i > 0 && t[i] <= t[i - 1]) {
            return Err(SplineError::Times(i));
        }
    }
    Ok(())
}

fn check_values(n: usize, y: &[f64]) -> Result<(), SplineError> {
    if y.len() != n {
        return Err(SplineError::Length { knots: n, values: y.len() });
    }
    match y.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(SplineError::Value(i)),
        None => Ok(()),
    }
}

/// The interval of `t` in knots `x` (with the end tolerance), found by
/// bisection.
fn interval(x: &[f64], t: f64) -> Result<usize, SplineError> {
    let (lo, hi) = (x[0], x[x.len() - 1]);
    let tol = 1e-9 * t.abs().max(1.0);
    if !(t >= lo - tol && t <= hi + tol) {
        return Err(SplineError::Outside { t, lo, hi });
    }
    let i = x.partition_point(|v| *v <= t);
    Ok(i.saturating_sub(1).min(x.len() - 2))
}

/// The not-a-knot cubic spline through (x_i, y_i), at least 4 knots.
#[derive(Debug, Clone, PartialEq)]
pub struct CubicSpline {
    x: Vec<f64>,
    y: Vec<f64>,
    /// Second derivatives at the knots.
    m: Vec<f64>,
}

impl CubicSpline {
    /// The spline of samples `y` at increasing times `x`.
    pub fn new(x: &[f64], y: &[f64]) -> Result<Self, SplineError> {
        check_times(x, 4)?;
        check_values(x.len(), y)?;
        let n = x.len() - 1; // intervals
        let h: Vec<f64> = (0..n).map(|i| x[i + 1] - x[i]).collect();
        let d: Vec<f64> = (0..n).map(|i| (y[i + 1] - y[i]) / h[i]).collect();
        // Unknowns M_1 … M_{n−1}: the interior equations
        // h_{i−1} M_{i−1} + 2(h_{i−1} + h_i) M_i + h_i M_{i+1} = 6(d_i − d_{i−1}),
        // with M_0 and M_n eliminated by not-a-knot:
        // M_0 = (1 + h_0/h_1) M_1 − (h_0/h_1) M_2, and its mirror at the end.
        let k = n - 1;
        let (mut a, mut b, mut c, mut r) = (vec![0.0; k], vec![0.0; k], vec![0.0; k], vec![0.0; k]);
        for j in 0..k {
            let i = j + 1;
            a[j] = h[i - 1];
            b[j] = 2.0 * (h[i - 1] + h[i]);
            c[j] = h[i];
            r[j] = 6.0 * (d[i] - d[i - 1]);
        }
        // k ≥ 2 (at least 4 knots): the first and last rows differ.
        // First row: substitute M_0.
        let (h0, h1) = (h[0], h[1]);
        b[0] += a[0] * (1.0 + h0 / h1);
        c[0] -= a[0] * h0 / h1;
        a[0] = 0.0;
        // Last row: substitute M_n = (1 + h_{n−1}/h_{n−2}) M_{n−1} − (h_{n−1}/h_{n−2}) M_{n−2}.
        let (hl, hp) = (h[n - 1], h[n - 2]);
        b[k - 1] += c[k - 1] * (1.0 + hl / hp);
        a[k - 1] -= c[k - 1] * hl / hp;
        c[k - 1] = 0.0;
        // Thomas algorithm (the system is diagonally dominant but for the
        // not-a-knot rows, which stay well conditioned for comparable h).
        for j in 1..k {
            let w = a[j] / b[j - 1];
            b[j] -= w * c[j - 1];
            r[j] -= w * r[j - 1];
        }
        let mut inner = vec![0.0; k];
        inner[k - 1] = r[k - 1] / b[k - 1];
        for j in (0..k - 1).rev() {
            inner[j] = (r[j] - c[j] * inner[j + 1]) / b[j];
        }
        let mut m = vec![0.0; n + 1];
        m[1..n].copy_from_slice(&inner);
        m[0] = (1.0 + h0 / h1) * m[1] - (h0 / h1) * m[2];
        m[n] = (1.0 + hl / hp) * m[n - 1] - (hl / hp) * m[n - 2];
        Ok(CubicSpline { x: x.to_vec(), y: y.to_vec(), m })
    }

    /// Value, first and second derivative at `t`.
    pub fn eval(&self, t: f64) -> Result<[f64; 3], SplineError> {
        let i = interval(&self.x, t)?;
        let h = self.x[i + 1] - self.x[i];
        let (a, b) = ((self.x[i + 1] - t) / h, (t - self.x[i]) / h);
        let (m0, m1, y0, y1) = (self.m[i], self.m[i + 1], self.y[i], self.y[i + 1]);
        let v = a * y0 + b * y1 + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0;
        let d1 = (y1 - y0) / h + ((1.0 - 3.0 * a * a) * m0 + (3.0 * b * b - 1.0) * m1) * h / 6.0;
        let d2 = a * m0 + b * m1;
        Ok([v, d1, d2])
    }
}

/// The piecewise quintic Hermite interpolant of values, first and second
/// derivatives at increasing times, at least 2 knots.
#[derive(Debug, Clone, PartialEq)]
pub struct QuinticHermite {
    x: Vec<f64>,
    y: [Vec<f64>; 3],
}

impl QuinticHermite {
    /// The interpolant of `y`, `yd`, `ydd` at times `x`.
    pub fn new(x: &[f64], y: &[f64], yd: &[f64], ydd: &[f64]) -> Result<Self, SplineError> {
        check_times(x, 2)?;
        for v in [y, yd, ydd] {
            check_values(x.len(), v)?;
        }
        Ok(QuinticHermite { x: x.to_vec(), y: [y.to_vec(), yd.to_vec(), ydd.to_vec()] })
    }

    /// Value, first and second derivative at `t`.
    pub fn eval(&self, t: f64) -> Result<[f64; 3], SplineError> {
        let i = interval(&self.x, t)?;
        let h = self.x[i + 1] - self.x[i];
        let s = (t - self.x[i]) / h;
        let [y, yd, ydd] = &self.y;
        // p(s) = Σ c_j s^j on [0, 1] with p, p', p'' matching at both ends
        // (derivatives scaled by h and h²).
        let (p0, v0, a0) = (y[i], yd[i] * h, ydd[i] * h * h);
        let (p1, v1, a1) = (y[i + 1], yd[i + 1] * h, ydd[i + 1] * h * h);
        let c0 = p0;
        let c1 = v0;
        let c2 = 0.5 * a0;
        let c3 = 10.0 * (p1 - p0) - 6.0 * v0 - 4.0 * v1 - 1.5 * a0 + 0.5 * a1;
        let c4 = -15.0 * (p1 - p0) + 8.0 * v0 + 7.0 * v1 + 1.5 * a0 - a1;
        let c5 = 6.0 * (p1 - p0) - 3.0 * (v0 + v1) - 0.5 * a0 + 0.5 * a1;
        let v = c0 + s * (c1 + s * (c2 + s * (c3 + s * (c4 + s * c5))));
        let d1 = c1 + s * (2.0 * c2 + s * (3.0 * c3 + s * (4.0 * c4 + s * 5.0 * c5)));
        let d2 = 2.0 * c2 + s * (6.0 * c3 + s * (12.0 * c4 + s * 20.0 * c5));
        Ok([v, d1 / h, d2 / (h * h)])
    }
}

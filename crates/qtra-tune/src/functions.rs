//! Standard test functions, any dimension n ≥ 1, each with its minimum 0.
//!
//! ```text
//! sphere      f = Σ x_i²                                         x* = 0,  box [−100, 100]
//! rosenbrock  f = Σ_{i<n} 100(x_{i+1} − x_i²)² + (1 − x_i)²      x* = 1,  box [−5, 10]
//! rastrigin   f = 10n + Σ (x_i² − 10 cos 2πx_i)                  x* = 0,  box [−5.12, 5.12]
//! ackley      f = −20 exp(−0.2 √(Σx_i²/n)) − exp(Σ cos(2πx_i)/n) + 20 + e
//!                                                                 x* = 0,  box [−32.768, 32.768]
//! griewank    f = 1 + Σ x_i²/4000 − Π cos(x_i/√i)                 x* = 0,  box [−600, 600]
//! ```
//!
//! The boxes are the usual ones of the benchmark literature (Surjanovic &
//! Bingham's library, CEC suites). Rosenbrock in 1-D has no coupling term
//! and is (1 − x)².
//!
//! [`ShiftedRotated`] are the CEC-style versions (Suganthan et al., CEC 2005
//! technical report, §2): `g(x) = f(R(x − o) + x*)`, with a shift o drawn
//! uniformly in the central 80 % of the box and a random orthogonal R (Gram–Schmidt
//! on a Gaussian matrix), both from a seed; the minimum, 0, is at x = o,
//! off the origin and off the axes, so that no method wins by the optimum
//! sitting where its bias puts it. These are what M-CBDCS's defaults are
//! tuned on; the plain functions are what it is compared on.

use std::f64::consts::{E, TAU};

use qtra_core::rng::Rng;
use qtra_core::Error;

use crate::problem::{Bounds, Problem};

/// The five test functions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TestFunction {
    /// Σ x².
    Sphere,
    /// The banana valley.
    Rosenbrock,
    /// Cosine-modulated sphere, ~10ⁿ local minima.
    Rastrigin,
    /// Nearly flat outer region, deep funnel at 0.
    Ackley,
    /// Product of cosines over a wide quadratic bowl.
    Griewank,
}

impl TestFunction {
    /// All of them, in the order of the docs.
    pub const ALL: [TestFunction; 5] = [
        TestFunction::Sphere,
        TestFunction::Rosenbrock,
        TestFunction::Rastrigin,
        TestFunction::Ackley,
        TestFunction::Griewank,
    ];

    /// The API name (`"sphere"`, …).
    pub const fn name(self) -> &'static str {
        match self {
            TestFunction::Sphere => "sphere",
            TestFunction::Rosenbrock => "rosenbrock",
            TestFunction::Rastrigin => "rastrigin",
            TestFunction::Ackley => "ackley",
            TestFunction::Griewank => "griewank",
        }
    }

    /// The function of a name.
    pub fn from_name(name: &str) -> Result<Self, Error> {
        TestFunction::ALL.into_iter().find(|f| f.name() == name).ok_or(Error::UnknownName {
            arg: "test function",
            expected: "sphere, rosenbrock, rastrigin, ackley, griewank",
        })
    }

    /// The usual search interval, the same in every dimension.
    pub const fn domain(self) -> (f64, f64) {
        match self {
            TestFunction::Sphere => (-100.0, 100.0),
            TestFunction::Rosenbrock => (-5.0, 10.0),
            TestFunction::Rastrigin => (-5.12, 5.12),
            TestFunction::Ackley => (-32.768, 32.768),
            TestFunction::Griewank => (-600.0, 600.0),
        }
    }

    /// The minimiser x* in `dim` dimensions (the minimum is 0 there).
    pub fn optimum(self, dim: usize) -> Vec<f64> {
        match self {
            TestFunction::Rosenbrock => vec![1.0; dim],
            _ => vec![0.0; dim],
        }
    }

    /// f(x).
    pub fn eval(self, x: &[f64]) -> f64 {
        let n = x.len() as f64;
        match self {
            TestFunction::Sphere => x.iter().map(|v| v * v).sum(),
            TestFunction::Rosenbrock => {
                if x.len() == 1 {
                    return (1.0 - x[0]).powi(2);
                }
                x.windows(2).map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2)).sum()
            }
            TestFunction::Rastrigin => 10.0 * n + x.iter().map(|v| v * v - 10.0 * (TAU * v).cos()).sum::<f64>(),
            TestFunction::Ackley => {
                let sq: f64 = x.iter().map(|v| v * v).sum();
                let cs: f64 = x.iter().map(|v| (TAU * v).cos()).sum();
                // Rounding can leave −4e-16 at x = 0; the minimum is 0.
                (-20.0 * (-0.2 * (sq / n).sqrt()).exp() - (cs / n).exp() + 20.0 + E).max(0.0)
            }
            TestFunction::Griewank => {
                let s: f64 = x.iter().map(|v| v * v).sum::<f64>() / 4000.0;
                let p: f64 = x.iter().enumerate().map(|(i, v)| (v / ((i + 1) as f64).sqrt()).cos()).product();
                1.0 + s - p
            }
        }
    }

    /// The function as a [`Problem`] on its usual box in `dim` dimensions.
    pub fn problem(self, dim: usize) -> Result<FunctionProblem, Error> {
        let (lo, hi) = self.domain();
        Ok(FunctionProblem { function: self, bounds: Bounds::uniform(dim, lo, hi)? })
    }

    /// The function as a [`Problem`] on a box of your choice.
    pub fn on(self, bounds: Bounds) -> FunctionProblem {
        FunctionProblem { function: self, bounds }
    }
}

/// A CEC-style shifted and rotated [`TestFunction`] on its usual box: see
/// the module docs.
#[derive(Debug, Clone, PartialEq)]
pub struct ShiftedRotated {
    /// The base function.
    pub function: TestFunction,
    /// o, where the minimum 0 is.
    pub shift: Vec<f64>,
    /// R, row-major n×n, orthogonal.
    pub rotation: Vec<f64>,
    /// The box (the base function's usual one).
    pub bounds: Bounds,
    zstar: Vec<f64>,
}

impl ShiftedRotated {
    /// `function` in `dim` dimensions, shifted and rotated by draws from `seed`.
    pub fn new(function: TestFunction, dim: usize, seed: u64) -> Result<Self, Error> {
        let (lo, hi) = function.domain();
        let bounds = Bounds::uniform(dim, lo, hi)?;
        // Its own stream tag, so a problem's seed and an optimizer's seed never share draws.
        let mut rng = Rng::stream(seed, 0x5348_4946_5452_4f54);
        let w = hi - lo;
        let shift: Vec<f64> = (0..dim).map(|_| rng.range(lo + 0.1 * w, hi - 0.1 * w)).collect();
        // Gram–Schmidt (twice, for orthogonality to rounding) on Gaussian rows.
        let mut r = vec![0.0; dim * dim];
        for i in 0..dim {
            loop {
                for j in 0..dim {
                    r[i * dim + j] = rng.normal();
                }
                for _ in 0..2 {
                    for k in 0..i {
                        let dot: f64 = (0..dim).map(|j| r[i * dim + j] * r[k * dim + j]).sum();
                        for j in 0..dim {
                            r[i * dim + j] -= dot * r[k * dim + j];
                        }
                    }
                }
                let norm: f64 = (0..dim).map(|j| r[i * dim + j].powi(2)).sum::<f64>().sqrt();
                if norm > 1e-8 {
                    for j in 0..dim {
                        r[i * dim + j] /= norm;
                    }
                    break;
                }
            }
        }
        Ok(ShiftedRotated { function, shift, rotation: r, bounds, zstar: function.optimum(dim) })
    }

    /// g(x) = f(R(x − o) + x*); `z` is work space of the dimension.
    pub fn eval_into(&self, x: &[f64], z: &mut [f64]) -> f64 {
        let n = self.shift.len();
        for (i, zi) in z.iter_mut().enumerate() {
            let row = &self.rotation[i * n..(i + 1) * n];
            *zi = self.zstar[i] + row.iter().zip(x.iter().zip(&self.shift)).map(|(r, (x, o))| r * (x - o)).sum::<f64>();
        }
        self.function.eval(z)
    }

    /// g(x) (allocates; [`ShiftedRotated::eval_into`] does not).
    pub fn eval(&self, x: &[f64]) -> f64 {
        let mut z = vec![0.0; self.shift.len()];
        self.eval_into(x, &mut z)
    }

    /// The minimiser, o.
    pub fn optimum(&self) -> &[f64] {
        &self.shift
    }
}

impl Problem for ShiftedRotated {
    fn bounds(&self) -> &Bounds {
        &self.bounds
    }
    fn cost(&self, x: &[f64]) -> f64 {
        self.eval(x)
    }
    fn bulk_cost(&self, xs: &[Vec<f64>], out: &mut [f64]) {
        let mut z = vec![0.0; self.shift.len()];
        for (x, o) in xs.iter().zip(out.iter_mut()) {
            *o = self.eval_into(x, &mut z);
        }
    }
}

/// A [`TestFunction`] on a box. Batches are evaluated serially: one
/// evaluation costs nanoseconds, less than handing it to another thread.
#[derive(Debug, Clone, PartialEq)]
pub struct FunctionProblem {
    /// The function.
    pub function: TestFunction,
    /// The box.
    pub bounds: Bounds,
}

impl Problem for FunctionProblem {
    fn bounds(&self) -> &Bounds {
        &self.bounds
    }
    fn cost(&self, x: &[f64]) -> f64 {
        self.function.eval(x)
    }
    fn bulk_cost(&self, xs: &[Vec<f64>], out: &mut [f64]) {
        for (x, o) in xs.iter().zip(out.iter_mut()) {
            *o = self.function.eval(x);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn every_function_is_zero_at_its_optimum_and_positive_elsewhere() {
        for f in TestFunction::ALL {
            for dim in [1, 2, 10, 30] {
                let x = f.optimum(dim);
                assert!(f.eval(&x).abs() < 1e-12, "{} at x* in {dim}-D: {}", f.name(), f.eval(&x));
                let y: Vec<f64> = x.iter().map(|v| v + 0.37).collect();
                assert!(f.eval(&y) > 1e-6, "{} off x*", f.name());
            }
        }
    }

    #[test]
    fn known_values() {
        assert_eq!(TestFunction::Sphere.eval(&[1.0, 2.0]), 5.0);
        assert_eq!(TestFunction::Rosenbrock.eval(&[0.0, 0.0]), 1.0);
        assert!((TestFunction::Rastrigin.eval(&[1.0, 1.0]) - 2.0).abs() < 1e-12);
        assert!((TestFunction::Ackley.eval(&[1.0, 1.0]) - 3.625_384_938_440_363).abs() < 1e-12);
        assert!((TestFunction::Griewank.eval(&[PI, 0.0]) - (1.0 + PI * PI / 4000.0 + 1.0)).abs() < 1e-12);
    }

    #[test]
    fn shifted_rotated_functions_have_their_minimum_zero_at_the_shift() {
        for f in TestFunction::ALL {
            for (dim, seed) in [(2, 0), (10, 1), (30, 7)] {
                let g = ShiftedRotated::new(f, dim, seed).unwrap();
                // R is orthogonal.
                for i in 0..dim {
                    for k in 0..dim {
                        let dot: f64 = (0..dim).map(|j| g.rotation[i * dim + j] * g.rotation[k * dim + j]).sum();
                        assert!((dot - if i == k { 1.0 } else { 0.0 }).abs() < 1e-12);
                    }
                }
                assert!(g.bounds.contains(g.optimum()));
                assert!(g.eval(g.optimum()).abs() < 1e-12, "{} {dim}-D: {}", f.name(), g.eval(g.optimum()));
                // The optimum moved: the plain function's minimiser is not one any more.
                assert!(g.eval(&f.optimum(dim)) > 1e-3, "{} {dim}-D", f.name());
                let y: Vec<f64> = g.optimum().iter().map(|v| v + 0.37).collect();
                assert!(g.eval(&y) > 1e-6);
            }
        }
        // Same seed, same instance; another seed, another one.
        let a = ShiftedRotated::new(TestFunction::Rastrigin, 5, 3).unwrap();
        assert_eq!(a, ShiftedRotated::new(TestFunction::Rastrigin, 5, 3).unwrap());
        assert_ne!(a.shift, ShiftedRotated::new(TestFunction::Rastrigin, 5, 4).unwrap().shift);
    }

    #[test]
    fn names_round_trip_and_unknown_names_are_errors() {
        for f in TestFunction::ALL {
            assert_eq!(TestFunction::from_name(f.name()).unwrap(), f);
        }
        let e = TestFunction::from_name("himmelblau").unwrap_err();
        assert_eq!(e.arg(), "test function");
    }
}

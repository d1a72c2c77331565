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

use std::f64::consts::{E, TAU};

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
    fn names_round_trip_and_unknown_names_are_errors() {
        for f in TestFunction::ALL {
            assert_eq!(TestFunction::from_name(f.name()).unwrap(), f);
        }
        let e = TestFunction::from_name("himmelblau").unwrap_err();
        assert_eq!(e.arg(), "test function");
    }
}

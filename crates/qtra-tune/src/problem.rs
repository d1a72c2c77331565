//! The problem side of the optimizer framework: a box-bounded cost function.
//!
//! Shaped after argmin's `CostFunction`: a problem is only "the cost of a
//! parameter vector" plus its box `lo ≤ x ≤ hi`; a `bulk_cost` evaluates a
//! batch and goes parallel on rayon by default (closed-loop costs are
//! milliseconds each); cheap problems (the test functions) override it with a
//! plain loop. Results of `bulk_cost` are written by index, so the order of
//! evaluation never changes what a solver sees: parallel runs stay
//! bit-identical to serial ones.
//!
//! Ranking rule shared by every solver: a non-finite cost (NaN, ±∞) ranks as
//! +∞, worse than any finite cost, and a strict `<` against the incumbent
//! means it can never become a best ([`rank_key`]).

use qtra_core::error::finite_all;
use qtra_core::rng::Rng;
use qtra_core::Error;
use rayon::prelude::*;

/// The box `lo ≤ x ≤ hi` of a search space, validated at construction.
#[derive(Debug, Clone, PartialEq)]
pub struct Bounds {
    lo: Vec<f64>,
    hi: Vec<f64>,
}

impl Bounds {
    /// The box from per-dimension limits: at least one dimension, equal
    /// lengths, all finite, `lo[i] ≤ hi[i]` (equality fixes a parameter).
    pub fn new(lo: Vec<f64>, hi: Vec<f64>) -> Result<Self, Error> {
        if lo.is_empty() {
            return Err(Error::OutOfRange { arg: "dim", rule: ">= 1", value: 0 });
        }
        if hi.len() != lo.len() {
            return Err(Error::Shape { arg: "bounds.hi", expected: lo.len(), got: hi.len() });
        }
        finite_all("bounds.lo", &lo)?;
        finite_all("bounds.hi", &hi)?;
        for (i, (l, h)) in lo.iter().zip(&hi).enumerate() {
            if l > h {
                return Err(Error::invalid_at("bounds.hi", i, ">= bounds.lo", *h));
            }
        }
        Ok(Bounds { lo, hi })
    }

    /// The same interval `[lo, hi]` in every one of `dim` dimensions.
    pub fn uniform(dim: usize, lo: f64, hi: f64) -> Result<Self, Error> {
        if dim == 0 {
            return Err(Error::OutOfRange { arg: "dim", rule: ">= 1", value: 0 });
        }
        Bounds::new(vec![lo; dim], vec![hi; dim])
    }

    /// Number of dimensions.
    pub fn dim(&self) -> usize {
        self.lo.len()
    }

    /// Lower limits.
    pub fn lo(&self) -> &[f64] {
        &self.lo
    }

    /// Upper limits.
    pub fn hi(&self) -> &[f64] {
        &self.hi
    }

    /// `x` inside the box (inclusive).
    pub fn contains(&self, x: &[f64]) -> bool {
        x.len() == self.dim() && x.iter().zip(self.lo.iter().zip(&self.hi)).all(|(v, (l, h))| *l <= *v && *v <= *h)
    }

    /// A uniform draw from the box into `out`.
    pub fn sample(&self, rng: &mut Rng, out: &mut [f64]) {
        for ((o, l), h) in out.iter_mut().zip(&self.lo).zip(&self.hi) {
            *o = rng.range(*l, *h);
        }
    }
}

/// A box-bounded minimisation problem.
///
/// `Sync` because solvers evaluate it from rayon tasks.
pub trait Problem: Sync {
    /// The search box; its dimension is the problem's.
    fn bounds(&self) -> &Bounds;

    /// The cost of `x` (lower is better). A non-finite value is allowed and
    /// ranks worst; `x` is always inside [`Problem::bounds`].
    fn cost(&self, x: &[f64]) -> f64;

    /// The costs of a batch, `out[i] = cost(xs[i])`. The default runs on the
    /// current rayon pool; each result lands at its own index, so the outcome
    /// does not depend on the number of threads.
    fn bulk_cost(&self, xs: &[Vec<f64>], out: &mut [f64]) {
        xs.par_iter().zip(out.par_iter_mut()).with_max_len(1).for_each(|(x, o)| *o = self.cost(x));
    }
}

impl<P: Problem + ?Sized> Problem for &P {
    fn bounds(&self) -> &Bounds {
        (**self).bounds()
    }
    fn cost(&self, x: &[f64]) -> f64 {
        (**self).cost(x)
    }
    fn bulk_cost(&self, xs: &[Vec<f64>], out: &mut [f64]) {
        (**self).bulk_cost(xs, out)
    }
}

/// The value a cost is ranked by: itself when finite, +∞ otherwise (NaN and
/// ±∞ are failures of the evaluation, never good results).
#[inline]
pub fn rank_key(f: f64) -> f64 {
    if f.is_finite() {
        f
    } else {
        f64::INFINITY
    }
}

/// `a` strictly better than `b` under [`rank_key`]. A non-finite `a` is never
/// better than anything.
#[inline]
pub fn better(a: f64, b: f64) -> bool {
    a.is_finite() && a < rank_key(b)
}

/// A closure as a problem, for tests and quick use.
pub struct FnProblem<F> {
    bounds: Bounds,
    f: F,
    parallel: bool,
}

impl<F: Fn(&[f64]) -> f64 + Sync> FnProblem<F> {
    /// `f` on `bounds`, batches evaluated serially (cheap functions).
    pub fn new(bounds: Bounds, f: F) -> Self {
        FnProblem { bounds, f, parallel: false }
    }

    /// `f` on `bounds`, batches evaluated on the rayon pool (costly functions).
    pub fn parallel(bounds: Bounds, f: F) -> Self {
        FnProblem { bounds, f, parallel: true }
    }
}

impl<F: Fn(&[f64]) -> f64 + Sync> Problem for FnProblem<F> {
    fn bounds(&self) -> &Bounds {
        &self.bounds
    }
    fn cost(&self, x: &[f64]) -> f64 {
        (self.f)(x)
    }
    fn bulk_cost(&self, xs: &[Vec<f64>], out: &mut [f64]) {
        if self.parallel {
            xs.par_iter().zip(out.par_iter_mut()).with_max_len(1).for_each(|(x, o)| *o = (self.f)(x));
        } else {
            for (x, o) in xs.iter().zip(out.iter_mut()) {
                *o = (self.f)(x);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_reject_bad_boxes_naming_the_argument() {
        let e = Bounds::new(vec![0.0, 1.0], vec![1.0, 0.5]).unwrap_err();
        assert_eq!(e.to_string(), "bounds.hi[1] must be >= bounds.lo, got 0.5");
        let e = Bounds::new(vec![f64::NAN], vec![1.0]).unwrap_err();
        assert_eq!(e.to_string(), "bounds.lo[0] must be finite, got NaN");
        let e = Bounds::new(vec![0.0], vec![f64::INFINITY]).unwrap_err();
        assert_eq!(e.to_string(), "bounds.hi[0] must be finite, got inf");
        let e = Bounds::new(vec![0.0], vec![1.0, 2.0]).unwrap_err();
        assert_eq!(e.to_string(), "bounds.hi must have 1 values, got 2");
        assert_eq!(Bounds::uniform(0, 0.0, 1.0).unwrap_err().arg(), "dim");
        assert!(Bounds::new(vec![1.0], vec![1.0]).is_ok());
    }

    #[test]
    fn non_finite_costs_rank_worst() {
        assert!(!better(f64::NAN, 1.0));
        assert!(!better(f64::NEG_INFINITY, 1.0));
        assert!(better(1e300, f64::NAN));
        assert!(!better(1.0, 1.0));
        assert_eq!(rank_key(f64::NAN), f64::INFINITY);
    }

    #[test]
    fn samples_stay_in_the_box() {
        let b = Bounds::new(vec![-1.0, 2.0, 5.0], vec![1.0, 3.0, 5.0]).unwrap();
        let mut rng = Rng::new(3);
        let mut x = [0.0; 3];
        for _ in 0..1000 {
            b.sample(&mut rng, &mut x);
            assert!(b.contains(&x));
        }
    }
}

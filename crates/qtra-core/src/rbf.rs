//! Gaussian radial-basis-function network over a two-dimensional input, eq (27).
//!
//! ```text
//! h_j(X) = exp(−‖X − C_j‖² / (2 b_j²)),   j = 1 … H               eq (27)
//! y(X)   = Σ_j W_j h_j(X) = Wᵀh(X)                               (the output layer)
//! ```
//!
//! with X ∈ R² (the paper's X = [s, ṡ]), centres C_j ∈ R², scalar widths
//! b_j > 0 and weights W_j. The paper uses H = 4 hidden units; `H` is a const
//! generic so the benchmarks can grow it (to 64) without a heap.
//!
//! Analytic gradients of the output, with z_j = (X − C_j)/b_j:
//!
//! ```text
//! ∂y/∂W_j = h_j
//! ∂y/∂C_j = W_j h_j (X − C_j) / b_j²
//! ∂y/∂b_j = W_j h_j ‖X − C_j‖² / b_j³
//! ∂y/∂X   = −Σ_j W_j h_j (X − C_j) / b_j²
//! ```
//!
//! The exponent is formed as ½‖z_j‖² rather than ‖X − C_j‖²/(2b_j²), so a
//! tiny width gives h = 0 or 1 but never 0/0: any b_j > 0 yields finite
//! activations in [0, 1].

use crate::error::{finite_all, positive_all, Error};
use crate::lanes::{self, Lanes};
use crate::real::{exp, exp_each, Real};

/// Input dimension of the network (X = [s, ṡ]).
pub const INPUTS: usize = 2;

/// Gaussian activation of one unit, eq (27): exp(−½‖(x − c)/b‖²).
#[inline]
pub fn gaussian<T: Real>(x: &[T; INPUTS], c: &[T; INPUTS], b: T) -> T {
    exp(exponent(x, c, b))
}

/// −½‖(x − c)/b‖², the exponent of [`gaussian`].
#[inline(always)]
fn exponent<T: Real>(x: &[T; INPUTS], c: &[T; INPUTS], b: T) -> T {
    let z0 = (x[0] - c[0]) / b;
    let z1 = (x[1] - c[1]) / b;
    T::of(-0.5) * (z0 * z0 + z1 * z1)
}

/// An RBF network with `H` Gaussian hidden units and one linear output, in
/// the scalar `T`.
///
/// Plain data (`Copy`): a controller keeps one per channel and adapts its
/// weights in place.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rbf<const H: usize, T: Real = f64> {
    /// Centres C_j (units of X).
    pub centers: [[T; INPUTS]; H],
    /// Widths b_j > 0 (units of X).
    pub widths: [T; H],
    /// Output weights W_j.
    pub weights: [T; H],
}

/// Gradient of the network output y = Wᵀh(X) at one input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gradient<const H: usize, T: Real = f64> {
    /// ∂y/∂W_j = h_j.
    pub weights: [T; H],
    /// ∂y/∂C_j.
    pub centers: [[T; INPUTS]; H],
    /// ∂y/∂b_j.
    pub widths: [T; H],
    /// ∂y/∂X.
    pub input: [T; INPUTS],
}

impl<const H: usize> Rbf<H> {
    /// A network from its parameters: centres and weights finite, widths
    /// finite and > 0.
    pub fn new(centers: [[f64; INPUTS]; H], widths: [f64; H], weights: [f64; H]) -> Result<Self, Error> {
        let net = Rbf { centers, widths, weights };
        net.validate()?;
        Ok(net)
    }

    /// Centres and weights finite, widths finite and > 0.
    pub fn validate(&self) -> Result<(), Error> {
        finite_all("centers", self.centers.as_flattened())?;
        positive_all("widths", &self.widths)?;
        finite_all("weights", &self.weights)
    }

    /// The same network in the scalar `T`, every parameter rounded to nearest
    /// (validate first: rounding keeps finite values finite, but a width
    /// below `T`'s smallest value becomes 0).
    pub fn cast<T: Real>(&self) -> Rbf<H, T> {
        Rbf {
            centers: self.centers.map(|c| c.map(T::of)),
            widths: self.widths.map(T::of),
            weights: self.weights.map(T::of),
        }
    }
}

impl<const H: usize, T: Real> Rbf<H, T> {
    /// The hidden layer h(X) of eq (27), [`gaussian`] of each unit; every
    /// entry in [0, 1].
    #[inline]
    pub fn hidden(&self, x: &[T; INPUTS]) -> [T; H] {
        let mut e = [T::zero(); H];
        for (j, ej) in e.iter_mut().enumerate() {
            *ej = exponent(x, &self.centers[j], self.widths[j]);
        }
        exp_each(e)
    }

    /// Wᵀh for a hidden layer already computed.
    #[inline]
    pub fn output_of(&self, h: &[T; H]) -> T {
        self.weights.iter().zip(h).map(|(&w, &h)| w * h).sum()
    }

    /// The output y(X) = Wᵀh(X).
    #[inline]
    pub fn output(&self, x: &[T; INPUTS]) -> T {
        self.output_of(&self.hidden(x))
    }

    /// The output and its analytic gradient with respect to weights, centres,
    /// widths and the input (formulas in the module docs).
    pub fn gradient(&self, x: &[T; INPUTS]) -> (T, Gradient<H, T>) {
        let zero = T::zero();
        let mut g =
            Gradient { weights: [zero; H], centers: [[zero; INPUTS]; H], widths: [zero; H], input: [zero; INPUTS] };
        let mut y = zero;
        for j in 0..H {
            let c = &self.centers[j];
            let b = self.widths[j];
            let h = gaussian(x, c, b);
            g.weights[j] = h;
            y += self.weights[j] * h;
            // A unit whose activation underflowed contributes nothing; skipping
            // it also avoids 0·∞ when (X − C)/b overflows for a tiny width.
            if h == zero {
                continue;
            }
            let z = [(x[0] - c[0]) / b, (x[1] - c[1]) / b];
            let wh = self.weights[j] * h;
            for ((gc, gx), zi) in g.centers[j].iter_mut().zip(g.input.iter_mut()).zip(z) {
                *gc = wh * zi / b;
                *gx -= wh * zi / b;
            }
            g.widths[j] = wh * (z[0] * z[0] + z[1] * z[1]) / b;
        }
        (y, g)
    }
}

/// `L` networks side by side (the batch engine's lanes), lane `l` the
/// network of run `l`: [`Rbf::hidden`] and [`Rbf::output_of`] with the same
/// operations in the same order.
#[derive(Debug, Clone, Copy)]
pub struct RbfLanes<const L: usize, const H: usize> {
    centers: [[Lanes<L>; INPUTS]; H],
    widths: [Lanes<L>; H],
    /// The weights W, per unit.
    pub weights: [Lanes<L>; H],
}

impl<const L: usize, const H: usize> RbfLanes<L, H> {
    /// Lane `l` is `net(l)`.
    pub fn gather(net: impl Fn(usize) -> Rbf<H>) -> Self {
        let nets: [Rbf<H>; L] = core::array::from_fn(net);
        RbfLanes {
            centers: core::array::from_fn(|j| core::array::from_fn(|i| Lanes::gather(|l| nets[l].centers[j][i]))),
            widths: core::array::from_fn(|j| Lanes::gather(|l| nets[l].widths[j])),
            weights: core::array::from_fn(|j| Lanes::gather(|l| nets[l].weights[j])),
        }
    }

    /// The hidden layer h(X) per lane ([`gaussian`], its exp on lanes).
    #[inline(always)]
    pub fn hidden(&self, x: &[Lanes<L>; INPUTS]) -> [Lanes<L>; H] {
        let mut h = [Lanes::splat(0.0); H];
        for (j, hj) in h.iter_mut().enumerate() {
            let b = self.widths[j];
            let z0 = (x[0] - self.centers[j][0]) / b;
            let z1 = (x[1] - self.centers[j][1]) / b;
            *hj = lanes::exp(Lanes::splat(-0.5) * (z0 * z0 + z1 * z1));
        }
        h
    }

    /// Wᵀh per lane, summed from −0 as `Sum` does.
    #[inline(always)]
    pub fn output_of(&self, h: &[Lanes<L>; H]) -> Lanes<L> {
        let mut y = Lanes::splat(-0.0);
        for (w, h) in self.weights.iter().zip(h) {
            y = y + *w * *h;
        }
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn close(a: f64, b: f64, scale: f64) -> bool {
        (a - b).abs() <= 1e-6 * scale.max(1.0)
    }

    #[test]
    fn all_zero_weights_give_zero_output_and_zero_parameter_gradient() {
        let net = Rbf::<4>::new([[0.0; 2]; 4], [1.0; 4], [0.0; 4]).unwrap();
        let (y, g) = net.gradient(&[0.3, -0.2]);
        assert_eq!(y, 0.0);
        assert!(g.centers.as_flattened().iter().chain(&g.widths).chain(&g.input).all(|v| *v == 0.0));
        assert!(g.weights.iter().all(|h| *h > 0.0 && *h <= 1.0));
    }

    #[test]
    fn activation_is_one_at_the_centre_and_exp_minus_half_one_width_away() {
        let c = [0.2, -0.4];
        assert_eq!(gaussian(&c, &c, 0.3), 1.0);
        let x = [c[0] + 0.3, c[1]];
        assert!((gaussian(&x, &c, 0.3) - libm::exp(-0.5)).abs() < 1e-15);
    }

    #[test]
    fn the_layer_at_once_is_each_unit_alone_bit_for_bit() {
        // Near, far (the exp underflows to +0) and in the subnormal band.
        let centers = [[0.0, 0.0], [0.5, -1.0], [3.0, 4.0], [0.0, 38.3]];
        let net = Rbf::<4>::new(centers, [0.7, 0.1, 0.05, 1.0], [1.0; 4]).unwrap();
        for x in [[0.0, 0.0], [0.2, -0.9], [-1.0, 2.0], [0.0, 0.0001], [f64::NAN, 0.0]] {
            let h = net.hidden(&x);
            for (j, hj) in h.iter().enumerate() {
                let one = gaussian(&x, &centers[j], net.widths[j]);
                assert!(hj.to_bits() == one.to_bits() || (hj.is_nan() && one.is_nan()), "unit {j} at {x:?}");
            }
        }
        assert!(net.hidden(&[0.0, 0.0])[3] > 0.0 && net.hidden(&[0.0, 0.0])[3] < f64::MIN_POSITIVE);
    }

    #[test]
    fn tiny_width_never_produces_nan() {
        let net = Rbf::<2>::new([[0.0, 0.0], [1.0, 1.0]], [1e-300, 1e-300], [1.0, 2.0]).unwrap();
        for x in [[0.0, 0.0], [1.0, 1.0], [0.5, 0.5], [1e300, -1e300]] {
            let (y, g) = net.gradient(&x);
            assert!(y.is_finite());
            assert!(g.centers.as_flattened().iter().chain(&g.widths).chain(&g.input).all(|v| v.is_finite()));
        }
    }

    #[test]
    fn invalid_width_is_refused_by_name() {
        let e = Rbf::<2>::new([[0.0; 2]; 2], [1.0, 0.0], [0.0; 2]).unwrap_err();
        assert_eq!(e, Error::invalid_at("widths", 1, "finite and > 0", 0.0));
        let e = Rbf::<2>::new([[0.0, f64::NAN], [0.0; 2]], [1.0; 2], [0.0; 2]).unwrap_err();
        assert_eq!(e.arg(), "centers");
    }

    /// Central difference of `f` at `p` along one coordinate.
    fn central(mut f: impl FnMut(f64) -> f64, p: f64) -> f64 {
        let d = 1e-6 * p.abs().max(1.0);
        (f(p + d) - f(p - d)) / (2.0 * d)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        /// Every analytic partial derivative equals its central finite difference.
        #[test]
        #[allow(clippy::needless_range_loop)] // indices name the perturbed parameter
        fn gradient_equals_central_differences(
            centers in prop::array::uniform4(prop::array::uniform2(-2.0f64..2.0)),
            widths in prop::array::uniform4(0.2f64..3.0),
            weights in prop::array::uniform4(-3.0f64..3.0),
            x in prop::array::uniform2(-2.5f64..2.5),
        ) {
            let net = Rbf::<4>::new(centers, widths, weights).unwrap();
            let (y, g) = net.gradient(&x);
            prop_assert!((y - net.output(&x)).abs() < 1e-12);
            let scale = weights.iter().map(|w| w.abs()).sum::<f64>() / widths.iter().cloned().fold(f64::MAX, f64::min);
            for j in 0..4 {
                let fd = central(|p| { let mut n = net; n.weights[j] = p; n.output(&x) }, weights[j]);
                prop_assert!(close(g.weights[j], fd, 1.0), "dW[{j}] {} vs {fd}", g.weights[j]);
                let fd = central(|p| { let mut n = net; n.widths[j] = p; n.output(&x) }, widths[j]);
                prop_assert!(close(g.widths[j], fd, scale), "db[{j}] {} vs {fd}", g.widths[j]);
                for i in 0..2 {
                    let fd = central(|p| { let mut n = net; n.centers[j][i] = p; n.output(&x) }, centers[j][i]);
                    prop_assert!(close(g.centers[j][i], fd, scale), "dC[{j}][{i}] {} vs {fd}", g.centers[j][i]);
                }
            }
            for i in 0..2 {
                let fd = central(|p| { let mut xi = x; xi[i] = p; net.output(&xi) }, x[i]);
                prop_assert!(close(g.input[i], fd, scale), "dX[{i}] {} vs {fd}", g.input[i]);
            }
        }

        /// With non-negative weights the output is in [0, ΣW]: the property
        /// that keeps ANNSMC's μ_N ≥ 0 under weight projection.
        #[test]
        fn non_negative_weights_give_output_between_zero_and_weight_sum(
            centers in prop::array::uniform4(prop::array::uniform2(-2.0f64..2.0)),
            widths in prop::array::uniform4(0.01f64..3.0),
            weights in prop::array::uniform4(0.0f64..5.0),
            x in prop::array::uniform2(-50.0f64..50.0),
        ) {
            let net = Rbf::<4>::new(centers, widths, weights).unwrap();
            let y = net.output(&x);
            prop_assert!(y >= 0.0 && y <= weights.iter().sum::<f64>() + 1e-12);
        }
    }

    #[test]
    fn sixty_four_units_work_without_a_heap() {
        let mut centers = [[0.0; 2]; 64];
        for (j, c) in centers.iter_mut().enumerate() {
            *c = [(j % 8) as f64 * 0.25 - 1.0, (j / 8) as f64 * 0.25 - 1.0];
        }
        let net = Rbf::<64>::new(centers, [0.3; 64], [1.0; 64]).unwrap();
        let (y, g) = net.gradient(&[0.1, 0.2]);
        assert!((y - g.weights.iter().sum::<f64>()).abs() < 1e-12);
    }
}

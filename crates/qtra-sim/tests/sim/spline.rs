use qtra_sim::spline::*;

fn signal(t: f64) -> [f64; 3] {
    let w = 2.0;
    [(w * t).sin() + 0.3 * t, w * (w * t).cos() + 0.3, -w * w * (w * t).sin()]
}

/// Against sin: the not-a-knot spline's errors shrink as Δ⁴, Δ³, Δ²
/// (halving Δ divides them by about 16, 8, 4), the ends included.
#[test]
fn the_cubic_spline_converges_at_its_order_to_a_smooth_signal() {
    let err = |n: usize| {
        let x: Vec<f64> = (0..=n).map(|i| 3.0 * i as f64 / n as f64).collect();
        let y: Vec<f64> = x.iter().map(|t| signal(*t)[0]).collect();
        let s = CubicSpline::new(&x, &y).unwrap();
        let mut e = [0.0f64; 3];
        for k in 0..=3000 {
            let t = k as f64 * 1e-3;
            let (got, want) = (s.eval(t).unwrap(), signal(t));
            for j in 0..3 {
                e[j] = e[j].max((got[j] - want[j]).abs());
            }
        }
        e
    };
    let (a, b) = (err(40), err(80));
    for (j, order) in [4.0, 3.0, 2.0].iter().enumerate() {
        let ratio = a[j] / b[j];
        assert!(ratio > 0.8 * 2f64.powf(*order), "derivative {j}: errors {} -> {} (ratio {ratio})", a[j], b[j]);
    }
    assert!(b[0] < 1e-6 && b[1] < 1e-4 && b[2] < 2e-2, "{b:?}");
}

#[test]
fn the_cubic_spline_reproduces_a_cubic_exactly() {
    let f = |t: f64| [t * t * t - 2.0 * t, 3.0 * t * t - 2.0, 6.0 * t];
    let x = [0.0, 0.3, 1.0, 1.1, 2.0, 2.5];
    let y: Vec<f64> = x.iter().map(|t| f(*t)[0]).collect();
    let s = CubicSpline::new(&x, &y).unwrap();
    for t in [0.0, 0.15, 0.99, 1.7, 2.5] {
        let (got, want) = (s.eval(t).unwrap(), f(t));
        for j in 0..3 {
            assert!((got[j] - want[j]).abs() < 1e-9, "t = {t}, derivative {j}: {got:?} vs {want:?}");
        }
    }
}

#[test]
fn the_quintic_hermite_matches_the_knots_and_a_quintic() {
    let f = |t: f64| [t.powi(5) - t * t, 5.0 * t.powi(4) - 2.0 * t, 20.0 * t.powi(3) - 2.0];
    let x = [0.0, 0.4, 1.0, 1.7];
    let ys: Vec<[f64; 3]> = x.iter().map(|t| f(*t)).collect();
    let col = |j: usize| ys.iter().map(|v| v[j]).collect::<Vec<_>>();
    let q = QuinticHermite::new(&x, &col(0), &col(1), &col(2)).unwrap();
    for t in [0.0, 0.2, 0.4, 0.77, 1.7] {
        let (got, want) = (q.eval(t).unwrap(), f(t));
        for j in 0..3 {
            assert!((got[j] - want[j]).abs() < 1e-9 * (1.0 + want[j].abs()), "t = {t}, {j}: {got:?} vs {want:?}");
        }
    }
}

#[test]
fn bad_samples_and_times_outside_are_refused() {
    assert_eq!(CubicSpline::new(&[0.0, 1.0, 2.0], &[0.0; 3]).unwrap_err(), SplineError::TooFew { got: 3, need: 4 });
    assert_eq!(CubicSpline::new(&[0.0, 1.0, 1.0, 2.0], &[0.0; 4]).unwrap_err(), SplineError::Times(2));
    assert_eq!(CubicSpline::new(&[0.0, 1.0, 2.0, 3.0], &[0.0, f64::NAN, 0.0, 0.0]).unwrap_err(), SplineError::Value(1));
    assert!(matches!(CubicSpline::new(&[0.0, 1.0, 2.0, 3.0], &[0.0; 5]), Err(SplineError::Length { .. })));
    let s = CubicSpline::new(&[0.0, 1.0, 2.0, 3.0], &[0.0; 4]).unwrap();
    assert!(s.eval(3.0 + 1e-12).is_ok(), "the end tolerance");
    assert_eq!(s.eval(3.1).unwrap_err(), SplineError::Outside { t: 3.1, lo: 0.0, hi: 3.0 });
    assert!(s.eval(f64::NAN).is_err());
}

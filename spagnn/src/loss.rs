//! Trajectory negative log-likelihood: a bivariate Gaussian of the centre plus a Von Mises of the heading, per
//! future step, with a log I0 that is stable from 0 to 1e4 and beyond.
//!
//! Per step, with `dx = (x - mu_x) / sigma_x`, `dy = (y - mu_y) / sigma_y`:
//! - Gaussian: `ln(2 pi) + ln sigma_x + ln sigma_y + ln(1 - rho^2) / 2 + (dx^2 + dy^2 - 2 rho dx dy) / (2 (1 - rho^2))`;
//! - Von Mises: `ln(2 pi) + ln I0(kappa) - kappa cos(theta - eta)`, computed as
//!   `ln(2 pi) + ln(I0(kappa) e^-kappa) + 2 kappa sin^2((theta - eta) / 2)` (no cancellation at large kappa).
//!
//! The inputs must already be valid (`sigma > 0`, `|rho| < 1`, `kappa >= 0`, as the output head builds them).

use burn::tensor::Tensor;

/// `ln(2 pi)`.
pub const LN_2PI: f32 = 1.837_877_1;

/// Where the two Abramowitz-Stegun approximations of I0 meet.
const I0_BRANCH: f32 = 3.75;

/// `ln I0(x)` for `x >= 0`: [`log_i0e`] plus `x`.
///
/// # Shapes
/// - `x`: any shape `[..]`; returns the same shape.
pub fn log_i0<const D: usize>(x: Tensor<D>) -> Tensor<D> {
    let x = x.clamp_min(0.0); // [..]
    log_i0e(x.clone()) + x // [..]
}

/// `ln(I0(x) e^-x)` for `x >= 0` (the exponentially scaled I0: no cancellation at large `x`), from Abramowitz
/// and Stegun 9.8.1 (`x <= 3.75`, absolute error of I0 < 1.6e-7) and 9.8.2 (`x > 3.75`, as
/// `ln(poly(3.75 / x)) - ln(x) / 2`, relative error < 1.9e-7). Each branch gets its input clamped to its own
/// range before the two are joined with `mask_where`, so the unused branch never makes NaN or infinite values
/// (whose gradients a mask would not stop).
///
/// # Shapes
/// - `x`: any shape `[..]`; returns the same shape.
pub fn log_i0e<const D: usize>(x: Tensor<D>) -> Tensor<D> {
    let x = x.clamp_min(0.0); // [..]
    let small_x = x.clone().clamp_max(I0_BRANCH); // [..]
    let t2 = (small_x.clone() / I0_BRANCH).square(); // [..]
    let small_poly = horner(
        t2,
        &[
            1.0,
            3.515_622_9,
            3.089_942_4,
            1.206_749_2,
            0.265_973_2,
            0.036_076_8,
            0.004_581_3,
        ],
    ); // [..]
    let small = small_poly.log() - small_x; // [..]
    let large_x = x.clone().clamp_min(I0_BRANCH); // [..]
    let u = large_x.clone().recip() * I0_BRANCH; // [..]
    let large_poly = horner(
        u,
        &[
            0.398_942_3,
            0.013_285_92,
            0.002_253_19,
            -0.001_575_65,
            0.009_162_81,
            -0.020_577_06,
            0.026_355_37,
            -0.016_476_33,
            0.003_923_77,
        ],
    ); // [..]
    let large = large_poly.log() - large_x.log() * 0.5; // [..]
    small.mask_where(x.greater_elem(I0_BRANCH), large) // [..]
}

/// `c[0] + c[1] t + c[2] t^2 + ...`, element-wise.
fn horner<const D: usize>(t: Tensor<D>, coefficients: &[f32]) -> Tensor<D> {
    let mut acc = t.zeros_like();
    for &c in coefficients.iter().rev() {
        acc = acc * t.clone() + c;
    }
    acc
}

/// NLL of the bivariate Gaussian of the centre.
///
/// # Shapes
/// - `mu_x`, `mu_y`, `sigma_x`, `sigma_y`, `rho`, `x`, `y`: all one shape `[..]`; returns that shape.
pub fn gaussian_nll<const D: usize>(
    mu_x: Tensor<D>,
    mu_y: Tensor<D>,
    sigma_x: Tensor<D>,
    sigma_y: Tensor<D>,
    rho: Tensor<D>,
    x: Tensor<D>,
    y: Tensor<D>,
) -> Tensor<D> {
    let dx = (x - mu_x) / sigma_x.clone(); // [..]
    let dy = (y - mu_y) / sigma_y.clone(); // [..]
    let one_minus_rho2 = rho.clone().square().neg() + 1.0; // [..]
    let mahalanobis = dx.clone().square() + dy.clone().square() - rho * dx * dy * 2.0; // [..]
    let quadratic = mahalanobis / (one_minus_rho2.clone() * 2.0); // [..]
    sigma_x.log() + sigma_y.log() + one_minus_rho2.log() * 0.5 + quadratic + LN_2PI // [..]
}

/// NLL of the Von Mises of the heading.
///
/// # Shapes
/// - `eta`, `kappa`, `theta`: one shape `[..]`; returns that shape.
pub fn von_mises_nll<const D: usize>(
    eta: Tensor<D>,
    kappa: Tensor<D>,
    theta: Tensor<D>,
) -> Tensor<D> {
    let half_sin = ((theta - eta) * 0.5).sin(); // [..]
    let misalignment = half_sin.square() * 2.0; // [..], 1 - cos(theta - eta)
    log_i0e(kappa.clone()) + kappa * misalignment + LN_2PI // [..]
}

/// Per-step trajectory NLL (Gaussian + Von Mises).
///
/// # Shapes
/// - `states`: `[n, steps, 7]`, `mu_x, mu_y, sigma_x, sigma_y, rho, eta, kappa` (see [`crate::transform`]).
/// - `targets`: `[n, steps, 3]`, the true `(x_m, y_m, heading_rad)` in the same actor frame.
/// - returns `[n, steps]`.
pub fn trajectory_nll(states: Tensor<3>, targets: Tensor<3>) -> Tensor<2> {
    let part = |t: &Tensor<3>, i: usize| t.clone().narrow(2, i, 1).squeeze_dim::<2>(2); // [n, steps]
    let gaussian = gaussian_nll(
        part(&states, 0),
        part(&states, 1),
        part(&states, 2),
        part(&states, 3),
        part(&states, 4),
        part(&targets, 0),
        part(&targets, 1),
    ); // [n, steps]
    let von_mises = von_mises_nll(part(&states, 5), part(&states, 6), part(&targets, 2)); // [n, steps]
    gaussian + von_mises // [n, steps]
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::{Device, TensorData};

    fn values<const D: usize>(t: Tensor<D>) -> Vec<f32> {
        t.into_data().try_to_vec::<f32>().expect("f32 tensor")
    }

    fn t1(v: &[f32], device: &Device) -> Tensor<1> {
        Tensor::<1>::from_data(TensorData::new(v.to_vec(), [v.len()]), device)
    }

    /// References from mpmath (30 digits): ln I0 at 0, 0.5, 3.75, 10, 700, 1e4.
    #[test]
    fn log_i0_matches_references() {
        let device = Device::flex();
        let xs = [0.0f32, 0.5, 3.75, 10.0, 700.0, 1e4];
        let refs = [
            0.0f64,
            0.061_549_719_185_481_3,
            2.210_354_211_972_019,
            7.942_972_083_118_695,
            695.805_699_998_443_4,
            9_994.475_903_781_432,
        ];
        let got = values(log_i0(t1(&xs, &device)));
        for ((x, g), r) in xs.iter().zip(got).zip(refs) {
            let tol = 1e-5 + 2e-6 * r.abs();
            assert!((g as f64 - r).abs() < tol, "ln I0({x}) = {g}, expected {r}");
        }
    }

    /// At kappa -> 0 the Von Mises is uniform: NLL = ln(2 pi) whatever the angle.
    #[test]
    fn von_mises_at_zero_kappa_is_ln_2pi() {
        let device = Device::flex();
        let eta = t1(&[0.0, 1.0, -2.0], &device);
        let kappa = t1(&[0.0, 1e-7, 0.0], &device);
        let theta = t1(&[0.5, -3.0, 2.9], &device);
        for g in values(von_mises_nll(eta, kappa, theta)) {
            assert!((g - LN_2PI).abs() < 1e-5, "{g}");
        }
    }

    /// With identity covariance the Gaussian NLL at the mean is ln(2 pi); one sigma off along x adds 1/2.
    #[test]
    fn gaussian_identity_covariance_closed_form() {
        let device = Device::flex();
        let mu_x = t1(&[1.0, 1.0], &device);
        let mu_y = t1(&[-2.0, -2.0], &device);
        let sigma = t1(&[1.0, 1.0], &device);
        let rho = t1(&[0.0, 0.0], &device);
        let x = t1(&[1.0, 2.0], &device);
        let y = t1(&[-2.0, -2.0], &device);
        let got = values(gaussian_nll(mu_x, mu_y, sigma.clone(), sigma, rho, x, y));
        assert!((got[0] - LN_2PI).abs() < 1e-6, "{got:?}");
        assert!((got[1] - LN_2PI - 0.5).abs() < 1e-6, "{got:?}");
    }

    /// A correlated case against the closed form computed in f64, through `trajectory_nll`'s layout.
    #[test]
    fn trajectory_nll_matches_closed_form() {
        let device = Device::flex();
        let s = [0.3f32, -0.2, 1.5, 0.7, 0.4, 0.2, 3.0];
        let g = [1.0f32, 0.5, -0.3];
        let states = Tensor::<3>::from_data(TensorData::new(s.to_vec(), [1, 1, 7]), &device);
        let targets = Tensor::<3>::from_data(TensorData::new(g.to_vec(), [1, 1, 3]), &device);
        let got = values(trajectory_nll(states, targets))[0] as f64;
        let s: Vec<f64> = s.iter().map(|&v| v as f64).collect();
        let g: Vec<f64> = g.iter().map(|&v| v as f64).collect();
        let (dx, dy) = ((g[0] - s[0]) / s[2], (g[1] - s[1]) / s[3]);
        let r2 = 1.0 - s[4] * s[4];
        let ln2pi = (2.0 * std::f64::consts::PI).ln();
        let gauss = ln2pi
            + s[2].ln()
            + s[3].ln()
            + 0.5 * r2.ln()
            + (dx * dx + dy * dy - 2.0 * s[4] * dx * dy) / (2.0 * r2);
        // ln I0(3) = 1.5853076..., from mpmath.
        let vm = ln2pi + 1.585_307_621_813_421 - s[6] * (g[2] - s[5]).cos();
        assert!((got - gauss - vm).abs() < 1e-4, "{got} vs {}", gauss + vm);
    }

    /// d/dx ln I0(x) = I1(x) / I0(x): finite from 0 to 1e4, on both sides of the branch point, against mpmath.
    #[test]
    fn log_i0_gradient_is_finite_and_correct() {
        let device = Device::flex().autodiff();
        let xs = [0.0f32, 0.5, 3.7, 3.8, 10.0, 700.0, 1e4];
        let x = t1(&xs, &device).require_grad();
        let grads = log_i0(x.clone()).sum().backward();
        let g = values(x.grad(&grads).expect("gradient of x"));
        // I1 / I0 from mpmath (20 digits).
        let refs = [
            0.0f64,
            0.242_499_612_580_802,
            0.850_906_424_954_456,
            0.855_366_224_398_542,
            0.948_599_825_954_846,
            0.999_285_458_818_426,
            0.999_949_998_749_875,
        ];
        for ((x, g), r) in xs.iter().zip(g).zip(refs) {
            assert!(g.is_finite(), "gradient at {x} is {g}");
            assert!((g as f64 - r).abs() < 2e-4, "gradient at {x}: {g} vs {r}");
        }
    }

    /// Gaussian and Von Mises NLLs equal the metrics crate's f64 functions over a spread of cases, large
    /// kappa included.
    #[test]
    fn nll_matches_metrics_crate() {
        let device = Device::flex();
        let cases: [[f32; 10]; 5] = [
            // mu_x, mu_y, sigma_x, sigma_y, rho, eta, kappa, x, y, theta
            [0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            [0.3, -0.2, 1.5, 0.7, 0.4, 0.2, 3.0, 1.0, 0.5, -0.3],
            [5.0, 1.0, 0.2, 3.0, -0.9, -3.0, 50.0, 4.7, -2.0, 3.0],
            [-1.0, 2.0, 0.05, 0.05, 0.0, 1.0, 1e4, -1.01, 2.02, 1.001],
            [0.0, 0.0, 10.0, 0.5, 0.95, 0.5, 0.3, 3.0, 1.0, -2.5],
        ];
        let col = |i: usize| -> Tensor<1> {
            let v: Vec<f32> = cases.iter().map(|c| c[i]).collect();
            t1(&v, &device)
        };
        let gauss = values(gaussian_nll(
            col(0),
            col(1),
            col(2),
            col(3),
            col(4),
            col(7),
            col(8),
        ));
        let vm = values(von_mises_nll(col(5), col(6), col(9)));
        for (k, c) in cases.iter().enumerate() {
            let c: Vec<f64> = c.iter().map(|&v| v as f64).collect();
            let g_ref = metrics::gaussian_nll(c[0], c[1], c[2], c[3], c[4], c[7], c[8]);
            let v_ref = metrics::von_mises_nll(c[5], c[6], c[9]);
            assert!(
                (gauss[k] as f64 - g_ref).abs() < 1e-4 * (1.0 + g_ref.abs()),
                "case {k}: {} vs {g_ref}",
                gauss[k]
            );
            assert!(
                (vm[k] as f64 - v_ref).abs() < 1e-4 * (1.0 + v_ref.abs()),
                "case {k}: {} vs {v_ref}",
                vm[k]
            );
        }
    }

    /// The autodiff gradient of `trajectory_nll` with respect to every state value matches central differences
    /// of the metrics crate's f64 NLLs.
    #[test]
    fn trajectory_nll_gradient_matches_finite_differences() {
        let device = Device::flex().autodiff();
        let s = [0.3f32, -0.2, 1.5, 0.7, 0.4, 0.2, 3.0];
        let g = [1.0f32, 0.5, -0.3];
        let states =
            Tensor::<3>::from_data(TensorData::new(s.to_vec(), [1, 1, 7]), &device).require_grad();
        let targets = Tensor::<3>::from_data(TensorData::new(g.to_vec(), [1, 1, 3]), &device);
        let grads = trajectory_nll(states.clone(), targets).sum().backward();
        let grad = values(states.grad(&grads).expect("gradient of the states"));
        let g: Vec<f64> = g.iter().map(|&v| v as f64).collect();
        let nll = |p: &[f64]| {
            metrics::gaussian_nll(p[0], p[1], p[2], p[3], p[4], g[0], g[1])
                + metrics::von_mises_nll(p[5], p[6], g[2])
        };
        let h = 1e-6;
        for i in 0..7 {
            let mut plus: Vec<f64> = s.iter().map(|&v| v as f64).collect();
            let mut minus = plus.clone();
            plus[i] += h;
            minus[i] -= h;
            let fd = (nll(&plus) - nll(&minus)) / (2.0 * h);
            assert!(
                (grad[i] as f64 - fd).abs() < 1e-3 * (1.0 + fd.abs()),
                "d/d state[{i}]: {} vs {fd}",
                grad[i]
            );
        }
    }
}

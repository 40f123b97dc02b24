//! Negative log-likelihoods and entropies of the forecast laws: the bivariate Gaussian over a centre (metres)
//! and the Von Mises over a heading (radians). Natural logarithms, so values are in nats; densities are per m^2
//! and per radian.

use crate::bessel::{log_i0e, one_minus_i1_over_i0};

/// `ln(2 pi)` (mpmath: 1.837877066409345483560659).
const LN_TAU: f64 = 1.837_877_066_409_345_3;

/// `ln(1 - rho^2)`, formed as `ln((1 - rho)(1 + rho))` to keep precision near |rho| = 1.
fn ln_one_minus_rho2(rho: f64) -> f64 {
    ((1.0 - rho) * (1.0 + rho)).ln()
}

/// Negative log density of the bivariate Gaussian with mean `(mu_x, mu_y)`, standard deviations `sigma_x`,
/// `sigma_y` (m, > 0) and correlation `rho` (|rho| < 1) at the point `(x, y)` (m), nats:
///
/// `ln(2 pi) + ln sigma_x + ln sigma_y + ln(1 - rho^2) / 2 + z / (2 (1 - rho^2))`,
/// `z = dx^2 / sigma_x^2 + dy^2 / sigma_y^2 - 2 rho dx dy / (sigma_x sigma_y)`, `d = (x, y) - mu`.
pub fn gaussian_nll(mu_x: f64, mu_y: f64, sigma_x: f64, sigma_y: f64, rho: f64, x: f64, y: f64) -> f64 {
    let (u, v) = ((x - mu_x) / sigma_x, (y - mu_y) / sigma_y);
    let one_minus_rho2 = (1.0 - rho) * (1.0 + rho);
    let z = u * u + v * v - 2.0 * rho * u * v;
    LN_TAU + sigma_x.ln() + sigma_y.ln() + 0.5 * ln_one_minus_rho2(rho) + 0.5 * z / one_minus_rho2
}

/// Negative log density of the Von Mises law with mean `eta` (rad) and concentration `kappa` (>= 0) at the
/// angle `theta` (rad), nats: `ln(2 pi) + ln I0(kappa) - kappa cos(theta - eta)`; `ln(2 pi)` at kappa = 0.
pub fn von_mises_nll(eta: f64, kappa: f64, theta: f64) -> f64 {
    // ln I0(k) - k cos d = ln I0e(k) + k (1 - cos d), and 1 - cos d = 2 sin^2(d / 2): no cancellation at large k.
    let half = 0.5 * (theta - eta);
    LN_TAU + log_i0e(kappa) + kappa * 2.0 * half.sin().powi(2)
}

/// Differential entropy of the bivariate Gaussian, nats: `1 + ln(2 pi) + ln(det Sigma) / 2`,
/// `det Sigma = sigma_x^2 sigma_y^2 (1 - rho^2)`.
pub fn gaussian_entropy(sigma_x: f64, sigma_y: f64, rho: f64) -> f64 {
    1.0 + LN_TAU + sigma_x.ln() + sigma_y.ln() + 0.5 * ln_one_minus_rho2(rho)
}

/// Differential entropy of the Von Mises law, nats: `ln(2 pi I0(kappa)) - kappa I1(kappa) / I0(kappa)`;
/// `ln(2 pi)` at kappa = 0 (uniform), about `ln(2 pi e / kappa) / 2` for large kappa.
pub fn von_mises_entropy(kappa: f64) -> f64 {
    // = ln(2 pi) + ln I0e(k) + k (1 - I1/I0): the large terms k and k I1/I0 cancel analytically.
    let k = kappa.abs();
    LN_TAU + log_i0e(k) + k * one_minus_i1_over_i0(k)
}

#[cfg(test)]
#[allow(clippy::excessive_precision, reason = "the reference digits are kept as mpmath printed them")]
mod tests {
    use super::*;
    use std::f64::consts::{E, TAU};

    fn close(got: f64, want: f64, tol: f64, what: &str) {
        assert!((got - want).abs() <= tol, "{what}: got {got}, want {want} (tol {tol})");
    }

    #[test]
    fn ln_tau_constant() {
        assert_eq!(LN_TAU, TAU.ln());
    }

    #[test]
    fn gaussian_closed_forms() {
        close(gaussian_nll(3.0, -1.0, 1.0, 1.0, 0.0, 3.0, -1.0), TAU.ln(), 1e-15, "identity covariance at the mean");
        // One sigma along x, independent axes: ln(2 pi sx sy) + 1/2.
        close(gaussian_nll(0.0, 0.0, 2.0, 3.0, 0.0, 2.0, 0.0), (TAU * 6.0).ln() + 0.5, 1e-14, "one sigma");
        // Correlated: against the inverse covariance written out for sx = 2, sy = 3, rho = 0.5 at d = (1, 2):
        // Sigma = [[4, 3], [3, 9]], det 27, Sigma^-1 = [[9, -3], [-3, 4]] / 27, d' Sigma^-1 d = (9 - 12 + 16) / 27.
        let want = TAU.ln() + 0.5 * 27.0_f64.ln() + 0.5 * 13.0 / 27.0;
        close(gaussian_nll(1.0, 1.0, 2.0, 3.0, 0.5, 2.0, 3.0), want, 1e-14, "correlated");
        // mpmath: 1 + log(2 pi) + log(27) / 2 = 4.485795499411510020653527.
        close(gaussian_entropy(2.0, 3.0, 0.5), 4.485795499411510020653527, 1e-14, "entropy sx=2 sy=3 rho=0.5");
        close(gaussian_entropy(1.0, 1.0, 0.0), 1.0 + TAU.ln(), 1e-15, "standard entropy");
    }

    #[test]
    fn von_mises_closed_forms() {
        close(von_mises_nll(0.3, 0.0, -2.0), TAU.ln(), 1e-15, "uniform at kappa = 0");
        close(von_mises_nll(0.3, 1e-12, -2.0), TAU.ln(), 1e-11, "kappa -> 0");
        // Against the definition ln(2 pi) + ln I0(k) - k cos(d), with ln I0(10) from mpmath.
        let want = TAU.ln() + 7.942972083118695554494865 - 10.0 * (0.4_f64).cos();
        close(von_mises_nll(0.1, 10.0, 0.5), want, 1e-13, "kappa = 10");
        // Wrapping: theta and theta + 2 pi are the same angle.
        close(von_mises_nll(0.1, 10.0, 0.5 + TAU), want, 1e-12, "wrapped");
        // Huge kappa at the mean: ln(2 pi) + ln I0e(k) ~ ln(2 pi) - ln(2 pi k) / 2, finite.
        let k = 1e8;
        close(von_mises_nll(1.0, k, 1.0), TAU.ln() - 0.5 * (TAU * k).ln(), 1e-8, "kappa = 1e8 at the mean");
    }

    #[test]
    fn von_mises_entropy_limits() {
        close(von_mises_entropy(0.0), TAU.ln(), 1e-15, "kappa = 0");
        close(von_mises_entropy(1e-9), TAU.ln(), 1e-15, "kappa -> 0");
        // mpmath: log(2 pi I0(k)) - k I1(k) / I0(k) at 40 digits.
        close(von_mises_entropy(1e4), -3.186206650908158158795159, 1e-12, "kappa = 1e4");
        close(von_mises_entropy(1e6), -5.488816495777276810013227, 1e-12, "kappa = 1e6");
        for k in [1e6, 1e9] {
            close(von_mises_entropy(k), 0.5 * (TAU * E / k).ln(), 1e-5, "large-kappa limit");
        }
        // Formula at a moderate kappa, from the separately tested Bessel parts.
        let k = 10.0;
        let want = TAU.ln() + 7.942972083118695554494865 - k * 0.9485998259548459589713019;
        close(von_mises_entropy(k), want, 1e-13, "kappa = 10");
    }
}

//! Modified Bessel functions of the first kind, orders 0 and 1, in the forms the Von Mises law needs:
//! `ln I0(kappa)` and `I1(kappa) / I0(kappa)`, accurate to a few ulps from 0 to 1e300 and never overflowing.
//!
//! `I0(kappa)` itself overflows `f64` near kappa = 713, so nothing here forms it for large kappa:
//! - kappa <= [`SERIES_LIMIT`]: the power series `I_nu(k) = sum_m (k/2)^(2m+nu) / (m! (m+nu)!)` (all terms
//!   positive, no cancellation);
//! - beyond: the exponentially scaled asymptotic expansion (Abramowitz & Stegun 9.7.1)
//!   `I_nu(k) = e^k / sqrt(2 pi k) * sum_n (-1)^n a_n(nu) / k^n`, `a_n(nu) = prod_{j=1..n} (4 nu^2 - (2j-1)^2) / (n! 8^n)`,
//!   truncated where its terms fall under 1e-17 (at kappa > 20 the smallest term is about e^(-2 kappa) < 1e-17,
//!   so the divergent tail is never reached).

use std::f64::consts::TAU;

/// Largest kappa at which the power series is used.
pub(crate) const SERIES_LIMIT: f64 = 20.0;

/// Relative size of the last term kept.
const TERM_EPS: f64 = 1e-17;

/// `(I0(k) - 1, I1(k))` by their power series; for 0 <= k <= [`SERIES_LIMIT`]. `I0 - 1` keeps its digits at
/// small k, where `ln I0 = ln_1p(I0 - 1)`.
fn series(k: f64) -> (f64, f64) {
    let q = 0.25 * k * k;
    let (mut t0, mut t1) = (1.0, 0.5 * k);
    let (mut tail0, mut s1) = (0.0, t1);
    for m in 1..500 {
        let m = m as f64;
        t0 *= q / (m * m);
        t1 *= q / (m * (m + 1.0));
        tail0 += t0;
        s1 += t1;
        if t0 <= TERM_EPS * (1.0 + tail0) {
            break;
        }
    }
    (tail0, s1)
}

/// The scaled asymptotic sums `S_nu = I_nu(k) e^(-k) sqrt(2 pi k)` for nu = 0, 1, and `S_0 - S_1` summed term by
/// term (their leading 1s cancel exactly); for k > [`SERIES_LIMIT`].
fn asymptotic(k: f64) -> (f64, f64, f64) {
    let (mut t0, mut t1) = (1.0_f64, 1.0_f64);
    let (mut s0, mut s1, mut diff) = (1.0, 1.0, 0.0);
    for n in 1..100 {
        let odd = (2 * n - 1) as f64;
        let scale = 8.0 * n as f64 * k;
        let (n0, n1) = (t0 * odd * odd / scale, t1 * (odd * odd - 4.0) / scale);
        if n0.abs() > t0.abs() {
            break; // the expansion starts to diverge: the previous term was the smallest
        }
        (t0, t1) = (n0, n1);
        s0 += t0;
        s1 += t1;
        diff += t0 - t1;
        if t0.abs().max(t1.abs()) < TERM_EPS {
            break;
        }
    }
    (s0, s1, diff)
}

/// `ln I0(kappa) - kappa`, the log of the exponentially scaled `I0`; never overflows. `I0` is even, so the sign of
/// kappa is ignored.
pub fn log_i0e(kappa: f64) -> f64 {
    let k = kappa.abs();
    if k <= SERIES_LIMIT {
        series(k).0.ln_1p() - k
    } else {
        let (s0, _, _) = asymptotic(k);
        s0.ln() - 0.5 * (TAU * k).ln()
    }
}

/// `ln I0(kappa)`, natural log of the modified Bessel function of order 0; accurate and finite for any finite
/// kappa (I0 is even, so the sign of kappa is ignored).
pub fn log_i0(kappa: f64) -> f64 {
    let k = kappa.abs();
    // Not `log_i0e(k) + k`: at small k that sum would cancel the digits of ln I0 ~ k^2 / 4.
    if k <= SERIES_LIMIT { series(k).0.ln_1p() } else { log_i0e(k) + k }
}

/// `I1(kappa) / I0(kappa)`, the mean resultant length of a Von Mises law, in [0, 1) for kappa >= 0 (odd in kappa).
pub fn i1_over_i0(kappa: f64) -> f64 {
    let k = kappa.abs();
    let r = if k <= SERIES_LIMIT {
        let (tail0, i1) = series(k);
        i1 / (1.0 + tail0)
    } else {
        let (s0, s1, _) = asymptotic(k);
        s1 / s0
    };
    r.copysign(kappa)
}

/// `1 - I1(|kappa|) / I0(|kappa|)`, without the cancellation of forming the ratio first when kappa is large.
pub(crate) fn one_minus_i1_over_i0(kappa: f64) -> f64 {
    let k = kappa.abs();
    if k <= SERIES_LIMIT {
        let (tail0, i1) = series(k);
        1.0 - i1 / (1.0 + tail0)
    } else {
        let (s0, _, diff) = asymptotic(k);
        diff / s0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// (kappa, ln I0(kappa), I1(kappa) / I0(kappa)), from mpmath 1.3.0 at 40 digits:
    /// `mp.dps = 40; log(besseli(0, k)); besseli(1, k) / besseli(0, k)`.
    #[allow(clippy::excessive_precision, reason = "the reference digits are kept as mpmath printed them")]
    const REFERENCE: [(f64, f64, f64); 7] = [
        (1e-3, 2.499999843750017361108873e-7, 4.999999375000104166648763e-4),
        (0.5, 0.06154971918548130394128457, 0.2424996125808019453507024),
        (10.0, 7.942972083118695554494865, 0.9485998259548459589713019),
        (20.0, 17.58961042824427429080055, 0.9746705078898071258997225),
        (20.5, 18.07710350414847507855605, 0.9752965699325820849827377),
        (700.0, 695.8056999984434490768029, 0.9992854588184260932734378),
        (1e4, 9994.475903781432301004509, 0.9999499987498749804646865),
    ];

    #[test]
    fn log_i0_and_ratio_match_high_precision_references() {
        for (k, ln_i0, ratio) in REFERENCE {
            let got = log_i0(k);
            assert!((got - ln_i0).abs() <= 4.0 * f64::EPSILON * ln_i0.abs(), "log_i0({k}) = {got}, want {ln_i0}");
            let got = i1_over_i0(k);
            assert!((got - ratio).abs() <= 4.0 * f64::EPSILON * ratio, "i1_over_i0({k}) = {got}, want {ratio}");
            let got = one_minus_i1_over_i0(k);
            assert!((got - (1.0 - ratio)).abs() <= 1e-15, "1 - ratio at {k} = {got}, want {}", 1.0 - ratio);
        }
    }

    #[test]
    fn limits_and_symmetry() {
        assert_eq!(log_i0(0.0), 0.0);
        assert_eq!(i1_over_i0(0.0), 0.0);
        assert_eq!(log_i0(-10.0), log_i0(10.0));
        assert_eq!(i1_over_i0(-10.0), -i1_over_i0(10.0));
        // Far beyond overflow of I0 itself: ln I0(k) ~ k - ln(2 pi k) / 2, ratio ~ 1 - 1 / (2k).
        for k in [1e6, 1e12, 1e300] {
            let got = log_i0(k);
            let want = k - 0.5 * (TAU * k).ln() + 1.0 / (8.0 * k);
            assert!(
                got.is_finite() && (got - want).abs() <= 4.0 * f64::EPSILON * want,
                "log_i0({k}) = {got}, want {want}"
            );
            let deficit = one_minus_i1_over_i0(k);
            assert!((deficit * 2.0 * k - 1.0).abs() < 1e-5, "1 - ratio at {k} = {deficit}");
        }
        // Continuous across the switch from series to expansion.
        let (below, above) = (log_i0(SERIES_LIMIT), log_i0(SERIES_LIMIT * (1.0 + f64::EPSILON)));
        assert!((above - below).abs() < 1e-13, "{below} vs {above}");
    }
}

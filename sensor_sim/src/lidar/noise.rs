//! Sensor realism: seeded per-column random streams, Gaussian range noise, random dropout, and the
//! intensity of a return from its range and incidence.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::profile::{IntensityModel, Realism};
use crate::sweep::Hit;

/// SplitMix64's finaliser: spreads nearby seeds and frame numbers over unrelated keys.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The random stream of one column of one frame: a ChaCha8 key from (seed, frame) and the column as the
/// stream number, so a column's draws depend on nothing else (not on threads, not on other columns).
pub(crate) fn column_rng(seed: u64, frame: u64, column: u32) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(mix(seed ^ mix(frame)));
    rng.set_stream(u64::from(column));
    rng
}

/// Dropout and range noise of one return, in that order of draws; `None` when the return is lost.
/// Draws nothing for a switch that is off.
pub(crate) fn measured_range(realism: &Realism, rng: &mut ChaCha8Rng, true_range_m: f64) -> Option<f64> {
    if realism.dropout_probability > 0.0 && rng.random::<f64>() < realism.dropout_probability {
        return None;
    }
    let sigma = realism.range_noise_sigma_m;
    if sigma > 0.0 {
        let z: f64 = rng.sample(StandardNormal);
        Some((true_range_m + sigma * z).max(0.0))
    } else {
        Some(true_range_m)
    }
}

/// `reflectivity(hit) * |cos(incidence)| / (1 + (r / r0)^2)`, clamped to [0, 1].
pub(crate) fn intensity(model: &IntensityModel, hit: Hit, range_m: f64, cos_incidence: f64) -> f32 {
    let reflectivity = match hit {
        Hit::Ground => model.reflectivity_ground,
        Hit::Actor(_) => model.reflectivity_actor,
        Hit::Static(_) => model.reflectivity_static,
    };
    let falloff = 1.0 + (range_m / model.r0_m).powi(2);
    (reflectivity * cos_incidence.abs() / falloff).clamp(0.0, 1.0) as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let a: Vec<u64> = (0..4).map(|_| column_rng(7, 3, 11).random()).collect();
        let b: Vec<u64> = (0..4).map(|_| column_rng(7, 3, 11).random()).collect();
        assert_eq!(a, b);
        let mut r = column_rng(7, 3, 11);
        let first: u64 = r.random();
        for (seed, frame, column) in [(7, 3, 12), (7, 4, 11), (8, 3, 11)] {
            let other: u64 = column_rng(seed, frame, column).random();
            assert_ne!(first, other, "stream ({seed}, {frame}, {column}) repeats (7, 3, 11)");
        }
    }

    #[test]
    fn intensity_follows_the_model() {
        let m =
            IntensityModel { r0_m: 50.0, reflectivity_ground: 0.4, reflectivity_actor: 0.8, reflectivity_static: 0.5 };
        let got = intensity(&m, Hit::Actor(0), 50.0, 0.5);
        assert!((got - 0.2).abs() < 1e-7, "0.8 * 0.5 / 2 = 0.2, got {got}");
        assert!((intensity(&m, Hit::Ground, 0.0, -1.0) - 0.4).abs() < 1e-7);
        let bright = IntensityModel { reflectivity_static: 1.0, ..m };
        assert!(intensity(&bright, Hit::Static(0), 0.0, 1.0) <= 1.0);
    }
}

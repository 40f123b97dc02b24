//! Time of the space-time collision check of one frame: 100 forecasts of 30 steps (0.1 s ... 3.0 s).
#![allow(missing_docs, reason = "criterion's macros generate undocumented items")]

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use metrics::{BoxRecord, DetectionRecord, ForecastStep, first_collision_times};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// 100 car-sized boxes on straight constant-speed paths over an 80 m x 80 m area (seeded).
fn frame_detections() -> Vec<DetectionRecord> {
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    (0..100)
        .map(|_| {
            let (x, y) = (rng.random_range(-40.0..40.0), rng.random_range(-40.0..40.0));
            let heading: f64 = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
            let speed = rng.random_range(0.0..15.0);
            let forecast = (1..=30)
                .map(|k| {
                    let t = k as f64 * 0.1;
                    ForecastStep {
                        t,
                        mu_x: x + speed * heading.cos() * t,
                        mu_y: y + speed * heading.sin() * t,
                        sigma_x: 0.3 + 0.1 * t,
                        sigma_y: 0.3 + 0.1 * t,
                        rho: 0.0,
                        eta: heading,
                        kappa: 20.0,
                    }
                })
                .collect();
            let bbox =
                BoxRecord { x, y, heading, length: rng.random_range(3.8..5.2), width: rng.random_range(1.7..2.1) };
            DetectionRecord { score: rng.random_range(0.5..1.0), bbox, gt_id: None, forecast }
        })
        .collect()
}

fn bench_collision(c: &mut Criterion) {
    let detections = frame_detections();
    c.bench_function("collision_100_forecasts_x_30_steps", |b| {
        b.iter(|| first_collision_times(black_box(&detections), black_box(0.0), black_box(3.0)))
    });
}

criterion_group!(benches, bench_collision);
criterion_main!(benches);

//! Hand-built fixtures for the space-time collision rate, and the sweep against a brute-force pairwise check.

use metrics::{
    BoxRecord, CollisionRates, DetectionRecord, EgoPose, ForecastStep, FrameRecord, boxes_overlap, collision_rates,
    first_collision_times,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use scene::OrientedBox;

/// A 4 m x 2 m detection whose forecast moves at (vx, vy) m/s from (x, y), heading along +x, 30 steps of 0.1 s.
fn mover(score: f64, x: f64, y: f64, vx: f64, vy: f64) -> DetectionRecord {
    let forecast = (1..=30)
        .map(|k| {
            let t = k as f64 * 0.1;
            ForecastStep {
                t,
                mu_x: x + vx * t,
                mu_y: y + vy * t,
                sigma_x: 0.5,
                sigma_y: 0.5,
                rho: 0.0,
                eta: 0.0,
                kappa: 4.0,
            }
        })
        .collect();
    DetectionRecord { score, bbox: BoxRecord { x, y, heading: 0.0, length: 4.0, width: 2.0 }, gt_id: None, forecast }
}

fn frame(index: u64, detections: Vec<DetectionRecord>) -> FrameRecord {
    FrameRecord {
        frame: index,
        t: index as f64 * 0.1,
        ego: EgoPose { x: 0.0, y: 0.0, heading: 0.0, in_junction: false },
        actors: vec![],
        detections,
    }
}

fn rates(frames: &[FrameRecord], threshold: f64) -> (usize, usize, usize, f64, f64) {
    let r = collision_rates(frames, threshold);
    (r.num_trajectories, r.colliding_1s, r.colliding_3s, r.permille_1s, r.permille_3s)
}

#[test]
fn all_trajectories_colliding() {
    let frames = vec![frame(
        0,
        vec![mover(0.9, 0.0, 0.0, 5.0, 0.0), mover(0.8, 1.0, 0.5, 5.0, 0.0), mover(0.7, 2.0, 1.0, 5.0, 0.0)],
    )];
    assert_eq!(rates(&frames, 0.5), (3, 3, 3, 1000.0, 1000.0));
}

#[test]
fn none_colliding() {
    // Parallel lanes 3 m apart (boxes 2 m wide), and one convoy 5 m apart along the lane (boxes 4 m long).
    let frames = vec![frame(
        0,
        vec![mover(0.9, 0.0, 0.0, 10.0, 0.0), mover(0.9, 0.0, 3.0, 10.0, 0.0), mover(0.9, 5.0, 0.0, 10.0, 0.0)],
    )];
    assert_eq!(rates(&frames, 0.5), (3, 0, 0, 0.0, 0.0));
}

#[test]
fn touching_side_by_side_is_not_a_collision() {
    let frames = vec![frame(0, vec![mover(0.9, 0.0, 0.0, 10.0, 0.0), mover(0.9, 0.0, 2.0, 10.0, 0.0)])];
    assert_eq!(rates(&frames, 0.5), (2, 0, 0, 0.0, 0.0));
}

#[test]
fn a_pair_meeting_at_2_4_s_counts_within_3_s_only() {
    // Head-on at 10 m/s each from 50 m apart: centres 4 m apart (touching) at 2.3 s, overlapping 2.4-2.6 s.
    let frames = vec![frame(
        0,
        vec![mover(0.9, -25.0, 0.0, 10.0, 0.0), mover(0.9, 25.0, 0.0, -10.0, 0.0), mover(0.9, 0.0, 40.0, 0.0, 0.0)],
    )];
    let first = first_collision_times(&frames[0].detections, 0.5, 3.0);
    let got: Vec<Option<f64>> = first.iter().map(|c| c.first_collision_s).collect();
    assert_eq!(got, vec![Some(2.4), Some(2.4), None]);
    let (n, c1, c3, p1, p3) = rates(&frames, 0.5);
    assert_eq!((n, c1, c3, p1), (3, 0, 2, 0.0));
    assert!((p3 - 2000.0 / 3.0).abs() < 1e-9, "{p3}");
}

#[test]
fn a_false_positive_duplicate_collides_with_its_original() {
    // One real car and a duplicate detection of it 0.5 m off, plus a car far away.
    let dets = vec![mover(0.9, 0.0, 0.0, 8.0, 0.0), mover(0.6, 0.5, 0.2, 8.0, 0.0), mover(0.9, 0.0, 30.0, 8.0, 0.0)];
    let frames = vec![frame(0, dets)];
    let (n, c1, c3, p1, p3) = rates(&frames, 0.5);
    assert_eq!((n, c1, c3), (3, 2, 2));
    assert!((p1 - 2000.0 / 3.0).abs() < 1e-9 && (p3 - 2000.0 / 3.0).abs() < 1e-9, "{p1} {p3}");
    // Above the duplicate's score, it is no trajectory and nothing collides.
    assert_eq!(rates(&frames, 0.7), (2, 0, 0, 0.0, 0.0));
}

#[test]
fn empty_and_single_trajectory_frames_are_defined() {
    assert_eq!(collision_rates(&[], 0.5), CollisionRates::default());
    let frames = vec![frame(0, vec![]), frame(1, vec![mover(0.9, 0.0, 0.0, 1.0, 0.0)]), frame(2, vec![])];
    assert_eq!(rates(&frames, 0.5), (1, 0, 0, 0.0, 0.0));
    let only_low = vec![frame(0, vec![mover(0.1, 0.0, 0.0, 1.0, 0.0), mover(0.1, 0.0, 0.0, 1.0, 0.0)])];
    assert_eq!(rates(&only_low, 0.5), (0, 0, 0, 0.0, 0.0));
    // Pooling: a colliding pair in one frame, two lone trajectories in others: 2 of 4.
    let pooled = vec![
        frame(0, vec![mover(0.9, 0.0, 0.0, 1.0, 0.0), mover(0.9, 1.0, 0.0, 1.0, 0.0)]),
        frame(1, vec![mover(0.9, 0.0, 0.0, 1.0, 0.0)]),
        frame(2, vec![mover(0.9, 1.0, 0.0, 1.0, 0.0)]),
    ];
    assert_eq!(rates(&pooled, 0.5), (4, 2, 2, 500.0, 500.0));
}

/// Random scene: `n` boxes of random size and heading moving along random straight lines in a 60 m square.
fn random_detections(rng: &mut ChaCha8Rng, n: usize) -> Vec<DetectionRecord> {
    (0..n)
        .map(|_| {
            let (x, y) = (rng.random_range(-30.0..30.0), rng.random_range(-30.0..30.0));
            let (heading, speed) =
                (rng.random_range(-std::f64::consts::PI..std::f64::consts::PI), rng.random_range(0.0..12.0));
            let (length, width) = (rng.random_range(3.5..5.5), rng.random_range(1.6..2.2));
            let forecast = (1..=30)
                .map(|k| {
                    let t = k as f64 * 0.1;
                    ForecastStep {
                        t,
                        mu_x: x + speed * heading.cos() * t,
                        mu_y: y + speed * heading.sin() * t,
                        sigma_x: 0.5,
                        sigma_y: 0.5,
                        rho: 0.0,
                        eta: heading,
                        kappa: 4.0,
                    }
                })
                .collect();
            DetectionRecord {
                score: rng.random_range(0.0..1.0),
                bbox: BoxRecord { x, y, heading, length, width },
                gt_id: None,
                forecast,
            }
        })
        .collect()
}

#[test]
fn sweep_agrees_with_brute_force_on_random_scenes() {
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let (mut colliding, mut total) = (0, 0);
    for scene in 0..20 {
        let dets = random_detections(&mut rng, 60);
        let threshold = 0.3;
        let got = first_collision_times(&dets, threshold, 3.0);
        let kept: Vec<usize> = (0..dets.len()).filter(|&d| dets[d].score >= threshold).collect();
        let boxes = |d: usize, k: usize| {
            let s = &dets[d].forecast[k];
            OrientedBox {
                x: s.mu_x,
                y: s.mu_y,
                heading: s.eta,
                length: dets[d].bbox.length,
                width: dets[d].bbox.width,
                height: 0.0,
            }
        };
        total += kept.len();
        colliding += got.iter().filter(|c| c.first_collision_s.is_some()).count();
        for (c, &d) in got.iter().zip(&kept) {
            assert_eq!(c.detection, d);
            let want = (0..30).find(|&k| kept.iter().any(|&o| o != d && boxes_overlap(&boxes(d, k), &boxes(o, k))));
            let want = want.map(|k| dets[d].forecast[k].t);
            match (c.first_collision_s, want) {
                (None, None) => {}
                (Some(a), Some(b)) if (a - b).abs() < 1e-9 => {}
                (a, b) => panic!("scene {scene}, detection {d}: sweep {a:?}, brute force {b:?}"),
            }
        }
    }
    assert!(colliding > 0 && colliding < total, "the scenes should mix both cases: {colliding} of {total}");
}

#[test]
fn trajectories_with_different_step_times_meet_only_at_shared_times() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (mut colliding, mut total) = (0, 0);
    for scene in 0..20 {
        let mut dets = random_detections(&mut rng, 60);
        // Every third detection forecasts at 0.2 s steps only, every fifth stops at 1.5 s.
        for (d, det) in dets.iter_mut().enumerate() {
            if d % 3 == 0 {
                det.forecast = det.forecast.iter().copied().skip(1).step_by(2).collect();
            }
            if d % 5 == 0 {
                det.forecast.truncate(det.forecast.iter().take_while(|s| s.t < 1.55).count());
            }
        }
        let got = first_collision_times(&dets, 0.0, 3.0);
        total += got.len();
        colliding += got.iter().filter(|c| c.first_collision_s.is_some()).count();
        let place = |d: usize, s: &ForecastStep| OrientedBox {
            x: s.mu_x,
            y: s.mu_y,
            heading: s.eta,
            length: dets[d].bbox.length,
            width: dets[d].bbox.width,
            height: 0.0,
        };
        for c in &got {
            let d = c.detection;
            let want = dets[d].forecast.iter().find(|s| {
                (0..dets.len()).any(|o| {
                    o != d
                        && dets[o]
                            .forecast
                            .iter()
                            .any(|so| (so.t - s.t).abs() < 1e-6 && boxes_overlap(&place(d, s), &place(o, so)))
                })
            });
            match (c.first_collision_s, want.map(|s| s.t)) {
                (None, None) => {}
                (Some(a), Some(b)) if (a - b).abs() < 1e-9 => {}
                (a, b) => panic!("scene {scene}, detection {d}: sweep {a:?}, brute force {b:?}"),
            }
        }
    }
    assert!(colliding > 0 && colliding < total, "the scenes should mix both cases: {colliding} of {total}");
}

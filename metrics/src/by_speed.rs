//! Forecast error by the actor's true speed, beside a constant-velocity extrapolation of the same detections:
//! whether a forecaster reads motion from its input better than differencing its own boxes would.
//!
//! Definition: the pairs are the true positives of [`crate::forecast_pairs`] (at the operating point) that have a
//! truth 1 s later and whose actor was also a true positive (score >= the same threshold) `lag_s` earlier. For
//! each such pair:
//! - the *true speed* is the distance the actor's centre covers over the next second, in m/s (its mean speed over
//!   the first horizon, so a car braking to a stop falls in the bucket of the speed it still has);
//! - the *constant-velocity* forecast moves the detection's centre by the velocity of its own boxes,
//!   (centre now - the earlier detection's centre) / `lag_s`, for h seconds. Matching both detections to the same
//!   ground-truth id is an oracle association: a tracker can only do as well, so this baseline is generous;
//! - the *speed bias* is the forecast's displacement over the first second along the actor's true heading minus
//!   the actor's own, in m/s (negative: the forecast is too slow);
//! - the pair *collides* if its detection's forecast trajectory runs into another trajectory of its frame within
//!   3 s, as [`crate::collision_rates`] counts it (every detection at or above the threshold is a partner, a
//!   false positive too): which actors' forecasts the collision rate comes from.
//!
//! Model and baseline are averaged over exactly the same pairs, per bucket of true speed and over all of them.
//! Sums run in frame, then detection order, so the same input gives the same bits.

use serde::Serialize;

use crate::collision::{COLLISION_HORIZONS_S, first_collision_times};
use crate::forecast::{TIME_TOLERANCE_S, forecast_pairs, frame_at, step_at};
use crate::matching::{MatchOutcome, Matching};
use crate::records::{DetectionRecord, FrameRecord};

/// Lower edges of the speed buckets, m/s (the last is open).
pub const SPEED_BUCKETS_MPS: [f64; 8] = [0.0, 0.5, 5.0, 10.0, 15.0, 20.0, 25.0, 30.0];

/// The constant-velocity baseline's default differencing lag, seconds (5 frames at 10 Hz: the cpu grid's five
/// sweeps; the paper's ten are 1.0 s).
pub const CV_LAG_S: f64 = 0.5;

/// Forecast errors of one group of pairs.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct SpeedBucket {
    /// Lowest true speed of the group, m/s.
    pub speed_from_mps: f64,
    /// One past its highest (`None`: open).
    pub speed_below_mps: Option<f64>,
    /// Pairs with a truth at 1 s.
    pub pairs_1s: usize,
    /// The forecast's mean L2 at 1 s, cm.
    pub l2_1s_cm: f64,
    /// The constant-velocity extrapolation's, cm.
    pub cv_l2_1s_cm: f64,
    /// Mean signed speed error of the forecast over the first second, m/s.
    pub speed_bias_mps: f64,
    /// Mean signed speed error of the constant-velocity extrapolation, m/s.
    pub cv_speed_bias_mps: f64,
    /// Of the pairs with a truth at 1 s, those whose forecast collides within 3 s.
    pub colliding_3s: usize,
    /// `1000 * colliding_3s / pairs_1s`, per mille (0 without pairs).
    pub collision_3s_permille: f64,
    /// Of those, pairs with a truth at 3 s.
    pub pairs_3s: usize,
    /// The forecast's mean L2 at 3 s, cm.
    pub l2_3s_cm: f64,
    /// The constant-velocity extrapolation's, cm.
    pub cv_l2_3s_cm: f64,
}

/// [`forecast_by_speed`]'s result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ForecastBySpeed {
    /// Score threshold of the operating point.
    pub score_threshold: f64,
    /// The baseline's lag, seconds.
    pub cv_lag_s: f64,
    /// True positives with a truth at 1 s that had no earlier true positive of the same actor (left out).
    pub without_history: usize,
    /// All pairs together.
    pub all: SpeedBucket,
    /// One per bucket of [`SPEED_BUCKETS_MPS`] that holds a pair, in increasing speed.
    pub buckets: Vec<SpeedBucket>,
}

#[derive(Default, Clone, Copy)]
struct Sums {
    n1: usize,
    l2_1: f64,
    cv_1: f64,
    bias: f64,
    cv_bias: f64,
    c3: usize,
    n3: usize,
    l2_3: f64,
    cv_3: f64,
}

impl Sums {
    fn bucket(&self, from: f64, below: Option<f64>) -> SpeedBucket {
        let mean = |s: f64, n: usize| if n == 0 { 0.0 } else { s / n as f64 };
        SpeedBucket {
            speed_from_mps: from,
            speed_below_mps: below,
            pairs_1s: self.n1,
            l2_1s_cm: mean(self.l2_1, self.n1),
            cv_l2_1s_cm: mean(self.cv_1, self.n1),
            speed_bias_mps: mean(self.bias, self.n1),
            cv_speed_bias_mps: mean(self.cv_bias, self.n1),
            colliding_3s: self.c3,
            collision_3s_permille: 1000.0 * mean(self.c3 as f64, self.n1),
            pairs_3s: self.n3,
            l2_3s_cm: mean(self.l2_3, self.n3),
            cv_l2_3s_cm: mean(self.cv_3, self.n3),
        }
    }
}

/// Index of the frame whose time is `t_s` (as [`frame_at`]).
fn index_at(frames: &[FrameRecord], t_s: f64) -> Option<usize> {
    let i = frames.partition_point(|f| f.t < t_s - TIME_TOLERANCE_S);
    frames.get(i).filter(|f| (f.t - t_s).abs() <= TIME_TOLERANCE_S).map(|_| i)
}

/// The true positive of `matching` with score >= `score_threshold` on the actor `id` in frame `f`, if any.
fn detection_of<'a>(frames: &'a [FrameRecord], matching: &Matching, f: usize, id: &str, score_threshold: f64) -> Option<&'a DetectionRecord> {
    let frame = &frames[f];
    frame.detections.iter().zip(matching.outcomes.get(f)?).find_map(|(d, o)| match *o {
        MatchOutcome::TruePositive { actor } if d.score >= score_threshold && frame.actors.get(actor).is_some_and(|a| a.id == id) => Some(d),
        _ => None,
    })
}

/// Forecast errors by true speed beside the constant-velocity extrapolation of the same detections (see the
/// module documentation), over the true positives of `matching` with score >= `score_threshold`, the baseline
/// differencing boxes `lag_s` apart (a positive number of seconds; [`CV_LAG_S`] is the default).
pub fn forecast_by_speed(frames: &[FrameRecord], matching: &Matching, score_threshold: f64, lag_s: f64) -> ForecastBySpeed {
    let mut all = Sums::default();
    let mut per = [Sums::default(); SPEED_BUCKETS_MPS.len()];
    let mut without_history = 0;
    // Per frame, whether each detection's trajectory collides within 3 s (computed once a frame has a pair).
    let mut colliding: Vec<Option<Vec<bool>>> = vec![None; frames.len()];
    for pair in forecast_pairs(frames, matching, score_threshold) {
        let (Some(l2_1), frame) = (pair.l2_cm[1], &frames[pair.frame]) else {
            continue;
        };
        let (now, det) = (&frame.actors[pair.actor], &frame.detections[pair.detection]);
        let truth_at = |h: f64| frame_at(frames, frame.t + h).and_then(|g| g.actors.iter().find(|a| a.id == now.id)).map(|a| a.bbox);
        let Some(t1) = truth_at(1.0) else { continue };
        let earlier = index_at(frames, frame.t - lag_s).and_then(|i| detection_of(frames, matching, i, &now.id, score_threshold));
        let Some(earlier) = earlier else {
            without_history += 1;
            continue;
        };
        let (b, e) = (&det.bbox, &earlier.bbox);
        let (vx, vy) = ((b.x - e.x) / lag_s, (b.y - e.y) / lag_s);
        let cv_at = |h: f64| (b.x + vx * h, b.y + vy * h);
        let (hx, hy) = (now.bbox.heading.cos(), now.bbox.heading.sin());
        let along = |dx: f64, dy: f64| dx * hx + dy * hy;
        let true_along = along(t1.x - now.bbox.x, t1.y - now.bbox.y);
        let speed = (t1.x - now.bbox.x).hypot(t1.y - now.bbox.y);
        let Some(step1) = step_at(&det.forecast, 1.0) else {
            continue;
        };
        let (cx1, cy1) = cv_at(1.0);
        let k = SPEED_BUCKETS_MPS.partition_point(|&edge| edge <= speed).saturating_sub(1);
        let collides = colliding[pair.frame].get_or_insert_with(|| {
            let mut c = vec![false; frame.detections.len()];
            for t in first_collision_times(&frame.detections, score_threshold, COLLISION_HORIZONS_S[1]) {
                c[t.detection] = t.first_collision_s.is_some();
            }
            c
        })[pair.detection];
        for s in [&mut all, &mut per[k]] {
            s.n1 += 1;
            s.c3 += usize::from(collides);
            s.l2_1 += l2_1;
            s.cv_1 += 100.0 * (cx1 - t1.x).hypot(cy1 - t1.y);
            s.bias += along(step1.mu_x - b.x, step1.mu_y - b.y) - true_along;
            s.cv_bias += along(vx, vy) - true_along;
        }
        if let (Some(l2_3), Some(t3)) = (pair.l2_cm[2], truth_at(3.0)) {
            let (cx3, cy3) = cv_at(3.0);
            for s in [&mut all, &mut per[k]] {
                s.n3 += 1;
                s.l2_3 += l2_3;
                s.cv_3 += 100.0 * (cx3 - t3.x).hypot(cy3 - t3.y);
            }
        }
    }
    let buckets = per
        .iter()
        .enumerate()
        .filter(|(_, s)| s.n1 > 0)
        .map(|(k, s)| s.bucket(SPEED_BUCKETS_MPS[k], SPEED_BUCKETS_MPS.get(k + 1).copied()))
        .collect();
    ForecastBySpeed { score_threshold, cv_lag_s: lag_s, without_history, all: all.bucket(0.0, None), buckets }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::matching::match_frames;
    use crate::records::{ActorRecord, BoxRecord, EgoPose, ForecastStep};

    fn bx(x: f64, y: f64) -> BoxRecord {
        BoxRecord { x, y, heading: 0.0, length: 4.5, width: 1.8 }
    }

    /// 41 frames at 0.1 s of one actor driving east at `speed` m/s, detected exactly; each detection forecasts
    /// its own centre moving at `forecast_speed`.
    fn run(speed: f64, forecast_speed: f64) -> Vec<FrameRecord> {
        (0..=40)
            .map(|i| {
                let t = i as f64 * 0.1;
                let x = speed * t;
                let forecast = (1..=30)
                    .map(|s| {
                        let h = s as f64 * 0.1;
                        ForecastStep { t: h, mu_x: x + forecast_speed * h, mu_y: 0.0, sigma_x: 0.5, sigma_y: 0.5, rho: 0.0, eta: 0.0, kappa: 10.0 }
                    })
                    .collect();
                FrameRecord {
                    frame: i,
                    t,
                    ego: EgoPose { x: 0.0, y: 0.0, heading: 0.0, in_junction: false },
                    actors: vec![ActorRecord { id: "v".into(), bbox: bx(x, 0.0), visible: true, points: 100, in_range: true }],
                    detections: vec![DetectionRecord { score: 0.9, bbox: bx(x, 0.0), gt_id: None, forecast }],
                }
            })
            .collect()
    }

    #[test]
    fn a_forecast_too_slow_loses_to_constant_velocity_by_its_speed_error() {
        let frames = run(12.0, 10.0);
        let m = match_frames(&frames, 0.5);
        let r = forecast_by_speed(&frames, &m, 0.5, CV_LAG_S);
        // Frames 5..=30 have a detection 0.5 s earlier and a truth 1 s later; 0..=4 have no history.
        assert_eq!(r.without_history, 5);
        assert_eq!(r.all.pairs_1s, 26);
        assert_eq!(r.all.pairs_3s, 6); // frames 5..=10 have a truth 3 s later
        assert!((r.all.l2_1s_cm - 200.0).abs() < 1e-6, "{}", r.all.l2_1s_cm);
        assert!((r.all.l2_3s_cm - 600.0).abs() < 1e-6);
        assert!(r.all.cv_l2_1s_cm.abs() < 1e-6 && r.all.cv_l2_3s_cm.abs() < 1e-6);
        assert!((r.all.speed_bias_mps + 2.0).abs() < 1e-9 && r.all.cv_speed_bias_mps.abs() < 1e-9);
        assert_eq!(r.buckets.len(), 1);
        assert_eq!((r.buckets[0].speed_from_mps, r.buckets[0].speed_below_mps), (10.0, Some(15.0)));
    }

    #[test]
    fn a_longer_lag_averages_the_boxes_jitter_out() {
        // The detections jitter by +-10 cm along the motion, frame by frame. Over 0.5 s (an odd number of frames)
        // the two boxes differ by 20 cm of noise, a 0.4 m/s velocity error: 50 cm at 1 s, 130 at 3 s. Over 1.0 s
        // the noise cancels and only the box's own 10 cm remains; the history needed is 10 frames, not 5.
        let mut frames = run(12.0, 12.0);
        for f in &mut frames {
            f.detections[0].bbox.x += if f.frame % 2 == 0 { 0.1 } else { -0.1 };
        }
        let m = match_frames(&frames, 0.5);
        let short = forecast_by_speed(&frames, &m, 0.5, 0.5);
        let long = forecast_by_speed(&frames, &m, 0.5, 1.0);
        assert_eq!((short.without_history, short.all.pairs_1s, short.cv_lag_s), (5, 26, 0.5));
        assert_eq!((long.without_history, long.all.pairs_1s, long.all.pairs_3s, long.cv_lag_s), (10, 21, 1, 1.0));
        assert!((short.all.cv_l2_1s_cm - 50.0).abs() < 1e-6 && (short.all.cv_l2_3s_cm - 130.0).abs() < 1e-6, "{short:?}");
        assert!((long.all.cv_l2_1s_cm - 10.0).abs() < 1e-6 && (long.all.cv_l2_3s_cm - 10.0).abs() < 1e-6, "{long:?}");
        // The forecast (exact here) is scored on the same terms whatever the lag.
        assert!(short.all.l2_1s_cm.abs() < 1e-6 && long.all.l2_1s_cm.abs() < 1e-6);
    }

    #[test]
    fn a_pair_collides_when_its_forecast_runs_into_another_trajectory() {
        // A second car 3 m to the side of the first, driving beside it; its forecast either keeps its lane or
        // turns into the first car's (1.5 m/s sideways: the boxes, 1.8 m wide, overlap after 0.8 s).
        let with_neighbour = |sideways: f64| {
            let mut frames = run(12.0, 12.0);
            for f in &mut frames {
                let x = f.actors[0].bbox.x;
                let forecast = f.detections[0].forecast.iter().map(|s| ForecastStep { mu_y: 3.0 - sideways * s.t, ..*s }).collect();
                f.actors.push(ActorRecord { id: "w".into(), bbox: bx(x, 3.0), visible: true, points: 100, in_range: true });
                f.detections.push(DetectionRecord { score: 0.9, bbox: bx(x, 3.0), gt_id: None, forecast });
            }
            frames
        };
        let apart = with_neighbour(0.0);
        let r = forecast_by_speed(&apart, &match_frames(&apart, 0.5), 0.5, CV_LAG_S);
        assert_eq!((r.all.pairs_1s, r.all.colliding_3s, r.all.collision_3s_permille), (52, 0, 0.0));
        let into = with_neighbour(1.5);
        let r = forecast_by_speed(&into, &match_frames(&into, 0.5), 0.5, CV_LAG_S);
        assert_eq!((r.all.pairs_1s, r.all.colliding_3s), (52, 52), "{r:?}");
        assert!((r.buckets[0].collision_3s_permille - 1000.0).abs() < 1e-9);
        // Below the threshold the neighbour is neither a pair nor a partner.
        let mut faint = into.clone();
        for f in &mut faint {
            f.detections[1].score = 0.4;
        }
        let r = forecast_by_speed(&faint, &match_frames(&faint, 0.5), 0.5, CV_LAG_S);
        assert_eq!((r.all.pairs_1s, r.all.colliding_3s), (26, 0));
    }

    #[test]
    fn speeds_fall_in_their_buckets_and_a_stopped_actor_in_the_first() {
        let m0 = run(0.0, 0.0);
        let r = forecast_by_speed(&m0, &match_frames(&m0, 0.5), 0.5, CV_LAG_S);
        assert_eq!((r.buckets.len(), r.buckets[0].speed_from_mps, r.buckets[0].speed_below_mps), (1, 0.0, Some(0.5)));
        assert_eq!(r.all.l2_1s_cm, 0.0);
        let fast = run(33.0, 33.0);
        let r = forecast_by_speed(&fast, &match_frames(&fast, 0.5), 0.5, CV_LAG_S);
        assert_eq!((r.buckets[0].speed_from_mps, r.buckets[0].speed_below_mps), (30.0, None));
        // Below the score threshold nothing counts.
        let r = forecast_by_speed(&fast, &match_frames(&fast, 0.5), 0.95, CV_LAG_S);
        assert_eq!((r.all.pairs_1s, r.without_history, r.buckets.len()), (0, 0, 0));
    }
}

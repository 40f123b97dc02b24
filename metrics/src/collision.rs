//! The space-time collision rate of forecasts: how often forecast trajectories of one frame run into each other.
//!
//! Definition (DESIGN.md, "Metric definitions"): for each frame, every detection above the threshold contributes
//! one forecast trajectory: at each forecast step t, a box of the detection's length and width, centred at
//! (mu_x, mu_y), heading eta. A trajectory collides within [0, h] if at some step t <= h its box overlaps another
//! trajectory's box of the same frame at the same t with an intersection of positive area. Rate = colliding
//! trajectories / trajectories, pooled over all frames, in per mille. A frame with fewer than two trajectories
//! contributes its trajectories and no collision.
//!
//! Choices where the definition is silent:
//! - "Above the threshold" is score >= the operating point's threshold, as for the forecast metrics.
//! - Step times equal to the millisecond are the same time (steps are 0.1 s apart); a first collision time is
//!   reported at that resolution.
//! - Positive area means interpenetration deeper than [`OVERLAP_TOLERANCE_M`](crate::OVERLAP_TOLERANCE_M):
//!   touching boxes do not collide.
//! - No trajectory at all: the rate is 0 (defined, not NaN).
//!
//! Per step, a sort-and-sweep on x over the boxes' bounding circles (the order carried over from the previous step
//! and insertion-sorted, when all trajectories share their step times) and a bounding-circle test run before the
//! exact separating-axis test; overlapping inscribed circles accept a pair without it, and a pair whose two
//! trajectories have both collided already is not tested again.

use scene::OrientedBox;

use crate::overlap::{OVERLAP_TOLERANCE_M, bounding_radius, separation};
use crate::records::{DetectionRecord, ForecastStep, FrameRecord};

/// Horizons of the reported rates, seconds: `0-1s` and `0-3s`.
pub const COLLISION_HORIZONS_S: [f64; 2] = [1.0, 3.0];

/// Resolution at which step times are compared, seconds.
const STEP_RESOLUTION_S: f64 = 1e-3;

/// `t` in whole milliseconds (saturating for absurd values; validated input has finite times).
fn time_key(t_s: f64) -> i64 {
    (t_s / STEP_RESOLUTION_S).round() as i64
}

/// When one forecast trajectory first collides with another of its frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectoryCollision {
    /// Index of the detection in its frame's `detections`.
    pub detection: usize,
    /// First forecast step time at which its box overlaps another trajectory's box, seconds (millisecond
    /// resolution); `None` if it never does up to the horizon.
    pub first_collision_s: Option<f64>,
}

/// One trajectory box at one step, with its bounding circle (`radius`; `left`, `right` = x -/+ radius for the
/// sweep) and its inscribed circle (`inner_radius`).
#[derive(Clone, Copy)]
struct Placed {
    left: f64,
    right: f64,
    trajectory: u32,
    bbox: OrientedBox,
    radius: f64,
    inner_radius: f64,
}

impl Placed {
    fn new(trajectory: usize, det: &DetectionRecord, s: &ForecastStep) -> Self {
        let bbox = OrientedBox {
            x: s.mu_x,
            y: s.mu_y,
            heading: s.eta,
            length: det.bbox.length,
            width: det.bbox.width,
            height: 0.0,
        };
        let radius = bounding_radius(&bbox);
        let inner_radius = 0.5 * bbox.length.min(bbox.width);
        Self {
            left: bbox.x - radius,
            right: bbox.x + radius,
            trajectory: trajectory as u32,
            bbox,
            radius,
            inner_radius,
        }
    }

    /// Sweep order: left end, then trajectory (a strict total order, for determinism).
    fn before(&self, other: &Self) -> bool {
        self.left.total_cmp(&other.left).then(self.trajectory.cmp(&other.trajectory)).is_lt()
    }
}

/// The boxes of every trajectory grouped by step: `steps[s] = (time key, range into boxes)`, in time order.
struct StepBoxes {
    boxes: Vec<Placed>,
    steps: Vec<(i64, std::ops::Range<usize>)>,
    /// Every trajectory has the same step times, so each step holds every trajectory in the same order.
    aligned: bool,
}

fn steps_of(det: &DetectionRecord, horizon_key: i64) -> impl Iterator<Item = (i64, &ForecastStep)> {
    det.forecast.iter().map(|s| (time_key(s.t), s)).take_while(move |&(k, _)| k <= horizon_key)
}

/// Places every kept trajectory's boxes up to the horizon, step by step.
fn place(detections: &[DetectionRecord], kept: &[usize], horizon_key: i64) -> StepBoxes {
    let keys0: Vec<i64> = steps_of(&detections[kept[0]], horizon_key).map(|(k, _)| k).collect();
    let aligned =
        kept[1..].iter().all(|&d| steps_of(&detections[d], horizon_key).map(|(k, _)| k).eq(keys0.iter().copied()));
    let n = kept.len();
    if aligned {
        // The common case: step-major directly.
        let mut boxes = Vec::with_capacity(n * keys0.len());
        for k in 0..keys0.len() {
            boxes.extend(
                kept.iter().enumerate().map(|(i, &d)| Placed::new(i, &detections[d], &detections[d].forecast[k])),
            );
        }
        let steps = keys0.iter().enumerate().map(|(k, &key)| (key, k * n..(k + 1) * n)).collect();
        return StepBoxes { boxes, steps, aligned };
    }
    let mut entries: Vec<(i64, usize, usize)> = kept
        .iter()
        .enumerate()
        .flat_map(|(i, &d)| steps_of(&detections[d], horizon_key).enumerate().map(move |(k, (key, _))| (key, i, k)))
        .collect();
    entries.sort_unstable();
    let boxes: Vec<Placed> = entries
        .iter()
        .map(|&(_, i, k)| Placed::new(i, &detections[kept[i]], &detections[kept[i]].forecast[k]))
        .collect();
    let mut steps = Vec::new();
    let mut start = 0;
    for group in entries.chunk_by(|a, b| a.0 == b.0) {
        steps.push((group[0].0, start..start + group.len()));
        start += group.len();
    }
    StepBoxes { boxes, steps, aligned }
}

/// Sorts `order` (positions into `boxes`) into sweep order; cheap when it is nearly sorted already, as it is
/// from one step to the next.
fn insertion_sort(order: &mut [u32], boxes: &[Placed]) {
    for i in 1..order.len() {
        let mut j = i;
        while j > 0 && boxes[order[j] as usize].before(&boxes[order[j - 1] as usize]) {
            order.swap(j, j - 1);
            j -= 1;
        }
    }
}

/// First collision step (milliseconds) of each trajectory, `trajectories[i]` being `detections[kept[i]]`.
fn first_collision_keys(detections: &[DetectionRecord], kept: &[usize], horizon_key: i64) -> Vec<Option<i64>> {
    let mut first: Vec<Option<i64>> = vec![None; kept.len()];
    if kept.len() < 2 {
        return first;
    }
    let placed = place(detections, kept, horizon_key);
    let mut order: Vec<u32> = Vec::new();
    let mut active: Vec<u32> = Vec::new();
    for (key, range) in &placed.steps {
        let boxes = &placed.boxes[range.clone()];
        if !placed.aligned || order.len() != boxes.len() {
            order = (0..boxes.len() as u32).collect();
            order.sort_unstable_by(|&a, &b| {
                let (a, b) = (&boxes[a as usize], &boxes[b as usize]);
                a.left.total_cmp(&b.left).then(a.trajectory.cmp(&b.trajectory))
            });
        } else {
            insertion_sort(&mut order, boxes);
        }
        active.clear();
        for &p in &order {
            let item = &boxes[p as usize];
            active.retain(|&q| boxes[q as usize].right > item.left);
            let j = item.trajectory as usize;
            for &q in &active {
                let other = &boxes[q as usize];
                let i = other.trajectory as usize;
                if (first[i].is_some() && first[j].is_some()) || i == j {
                    continue;
                }
                let reach = item.radius + other.radius;
                let (dx, dy) = (item.bbox.x - other.bbox.x, item.bbox.y - other.bbox.y);
                let d2 = dx * dx + dy * dy;
                if d2 >= reach * reach {
                    continue;
                }
                // Inscribed circles overlapping deeper than the tolerance: the boxes do too, no exact test needed.
                let inner = item.inner_radius + other.inner_radius - OVERLAP_TOLERANCE_M;
                if (inner > 0.0 && d2 < inner * inner) || separation(&other.bbox, &item.bbox) < -OVERLAP_TOLERANCE_M {
                    first[i].get_or_insert(*key);
                    first[j].get_or_insert(*key);
                }
            }
            active.push(p);
        }
    }
    first
}

fn kept_detections(detections: &[DetectionRecord], score_threshold: f64) -> Vec<usize> {
    (0..detections.len()).filter(|&d| detections[d].score >= score_threshold).collect()
}

/// For each detection of one frame with score >= `score_threshold`, in detection order, the first forecast step
/// time <= `horizon_s` at which its box overlaps another such detection's box at the same step.
pub fn first_collision_times(
    detections: &[DetectionRecord],
    score_threshold: f64,
    horizon_s: f64,
) -> Vec<TrajectoryCollision> {
    let kept = kept_detections(detections, score_threshold);
    let first = first_collision_keys(detections, &kept, time_key(horizon_s));
    kept.iter()
        .zip(first)
        .map(|(&detection, key)| TrajectoryCollision {
            detection,
            first_collision_s: key.map(|k| k as f64 * STEP_RESOLUTION_S),
        })
        .collect()
}

/// Collision rates of a run, pooled over frames.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CollisionRates {
    /// Trajectories (detections with score >= the threshold) over all frames.
    pub num_trajectories: usize,
    /// Trajectories that collide within [0, 1 s].
    pub colliding_1s: usize,
    /// Trajectories that collide within [0, 3 s].
    pub colliding_3s: usize,
    /// `1000 * colliding_1s / num_trajectories`, per mille; 0 without trajectories.
    pub permille_1s: f64,
    /// `1000 * colliding_3s / num_trajectories`, per mille; 0 without trajectories.
    pub permille_3s: f64,
}

/// Per frame: its trajectories (detections with score >= `score_threshold`) and how many of them collide within
/// 1 s and within 3 s ([`COLLISION_HORIZONS_S`]): the counts [`collision_rates`] pools (and a bootstrap
/// resamples).
pub fn collision_counts(frames: &[FrameRecord], score_threshold: f64) -> Vec<FrameCollisions> {
    let [h1, h3] = COLLISION_HORIZONS_S.map(time_key);
    frames
        .iter()
        .map(|frame| {
            let kept = kept_detections(&frame.detections, score_threshold);
            let first = first_collision_keys(&frame.detections, &kept, h3);
            FrameCollisions {
                trajectories: kept.len(),
                colliding_1s: first.iter().filter(|k| k.is_some_and(|k| k <= h1)).count(),
                colliding_3s: first.iter().filter(|k| k.is_some()).count(),
            }
        })
        .collect()
}

/// One frame's share of [`CollisionRates`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FrameCollisions {
    /// Trajectories of the frame.
    pub trajectories: usize,
    /// Of them, colliding within [0, 1 s].
    pub colliding_1s: usize,
    /// Of them, colliding within [0, 3 s].
    pub colliding_3s: usize,
}

/// The space-time collision rates within 1 s and 3 s of the trajectories of detections with score >=
/// `score_threshold`.
pub fn collision_rates(frames: &[FrameRecord], score_threshold: f64) -> CollisionRates {
    let mut rates = CollisionRates::default();
    for c in collision_counts(frames, score_threshold) {
        rates.num_trajectories += c.trajectories;
        rates.colliding_1s += c.colliding_1s;
        rates.colliding_3s += c.colliding_3s;
    }
    let permille =
        |n: usize| if rates.num_trajectories == 0 { 0.0 } else { 1000.0 * n as f64 / rates.num_trajectories as f64 };
    rates.permille_1s = permille(rates.colliding_1s);
    rates.permille_3s = permille(rates.colliding_3s);
    rates
}

//! The forecast-aware ego (`--ego yield`): it follows its route at the speed the road allows and takes the
//! strongest acceleration whose planned boxes overlap no forecast box within the 3 s horizon.
//!
//! Each frame the planner rolls candidate constant accelerations (from +2.6 m/s^2 down to -4.5 m/s^2, the ego
//! vType's limits) along the route's centreline, 0.1 s apart for 3 s, the speed capped by what the road ahead
//! allows (each segment's limit, reached with at most 2 m/s^2 of braking) and by what the sensor region lets it
//! see (it can stop at 4.5 m/s^2 within the `sight_m` it sees ahead: an obstacle just beyond the region is
//! still stopped for once it appears). After the 3 s every candidate ends in a full stop at 4.5 m/s^2 while each
//! forecast actor goes on from its 3 s box at its 3 s speed braking just as hard (what SUMO's safe-speed rule
//! assumes of a leader), so that a plan is only free when the ego could still stop behind whatever it follows.
//! The ego's box at each step, grown by a safety margin, is tested against every forecast box at the same step
//! (the detection's size at the forecast mean and heading, grown by one sigma each side). The first candidate
//! without an overlap is commanded; when none is free it brakes as hard as it may.
//!
//! Forecasts it does not yield to, and why:
//! - detections scoring below [`MIN_SCORE`] (the paper's tracker drops them too);
//! - a detection whose box overlaps the ego's own box now: that is the ego itself (a learned detector may see
//!   it) or a contact braking cannot undo;
//! - a follower: behind the ego, within half a lane of its axis and heading the same way (its forecast crosses
//!   the ego's braking plan by construction; keeping its distance is the follower's job).

use metrics::{DetectionRecord, boxes_overlap};
use scene::{EgoState, OrientedBox, RoutePath};

/// Detections below this score are not yielded to.
pub const MIN_SCORE: f64 = 0.5;
/// Candidate accelerations, m/s^2, most preferred first.
const ACCELERATIONS: [f64; 6] = [2.6, 1.0, 0.0, -1.5, -3.0, -4.5];
/// Comfortable braking towards a lower limit ahead, m/s^2.
const ANTICIPATION_DECEL: f64 = 2.0;
/// Full braking: the ego's vType decel, and what every other actor is assumed able to do, m/s^2.
const FULL_DECEL: f64 = 4.5;
/// Distance kept free ahead of the sight-limited stopping distance, metres.
const SIGHT_MARGIN_M: f64 = 3.0;
/// Plan step and length.
const DT_S: f64 = 0.1;
const STEPS: usize = 30;
/// Safety margins added to the ego's box: length (split front and back) and width, metres.
const MARGIN_LENGTH_M: f64 = 1.0;
const MARGIN_WIDTH_M: f64 = 0.4;
/// Most a forecast box grows by its uncertainty, metres (each dimension).
const MAX_GROWTH_M: f64 = 2.0;

/// What the planner decided for the next step.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Speed commanded for the next step, m/s.
    pub target_speed_mps: f64,
    /// The candidate acceleration taken, m/s^2.
    pub acceleration: f64,
    /// The first conflict of the most preferred candidate: (seconds ahead, detection index); `None` when the
    /// ego goes as fast as the road allows.
    pub conflict: Option<(f64, usize)>,
    /// The ego's planned boxes every 0.5 s of the chosen candidate's 3 s (for the pictures).
    pub boxes: Vec<OrientedBox>,
}

/// A route centreline with arc lengths.
struct Arc<'a> {
    path: &'a RoutePath,
    s: Vec<f64>,
}

impl<'a> Arc<'a> {
    fn new(path: &'a RoutePath) -> Self {
        let mut s = Vec::with_capacity(path.points.len());
        let mut acc = 0.0;
        for (i, p) in path.points.iter().enumerate() {
            if i > 0 {
                let q = path.points[i - 1];
                acc += (p[0] - q[0]).hypot(p[1] - q[1]);
            }
            s.push(acc);
        }
        Self { path, s }
    }

    /// Arc length of the point of the path nearest to `(x, y)`.
    fn project(&self, x: f64, y: f64) -> f64 {
        let pts = &self.path.points;
        let mut best = (f64::INFINITY, 0.0);
        for i in 1..pts.len() {
            let (a, b) = (pts[i - 1], pts[i]);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let len2 = dx * dx + dy * dy;
            let u = if len2 > 0.0 { (((x - a[0]) * dx + (y - a[1]) * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
            let (px, py) = (a[0] + u * dx, a[1] + u * dy);
            let d = (x - px).hypot(y - py);
            if d < best.0 {
                best = (d, self.s[i - 1] + u * (self.s[i] - self.s[i - 1]));
            }
        }
        best.1
    }

    /// The segment index holding arc length `s` (the last one beyond the end).
    fn segment(&self, s: f64) -> usize {
        let n = self.s.len();
        match self.s.iter().position(|&si| si > s) {
            Some(0) => 0,
            Some(i) => i - 1,
            None => n.saturating_sub(2),
        }
    }

    /// Position and heading at arc length `s`; beyond the end the last segment continues straight.
    fn pose(&self, s: f64) -> (f64, f64, f64) {
        let pts = &self.path.points;
        let i = self.segment(s);
        let (a, b) = (pts[i], pts[i + 1]);
        let len = self.s[i + 1] - self.s[i];
        let heading = (b[1] - a[1]).atan2(b[0] - a[0]);
        let u = if len > 0.0 { (s - self.s[i]) / len } else { 0.0 };
        (a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1]), heading)
    }

    /// The fastest speed at arc length `s` that can still slow to every limit ahead at the anticipation rate.
    fn allowed_speed(&self, s: f64) -> f64 {
        let lim = &self.path.speed_limits_mps;
        let here = lim[self.segment(s)];
        self.s
            .iter()
            .zip(lim)
            .filter(|(si, _)| **si > s)
            .map(|(si, l)| (l * l + 2.0 * ANTICIPATION_DECEL * (si - s)).sqrt())
            .fold(here, f64::min)
    }
}

/// The forecast box of detection `d` at step `k` (1-based: 0.1 s ... 3.0 s), grown by its one-sigma extent;
/// past its last step the actor goes on along its last heading from its last speed, braking at
/// [`FULL_DECEL`].
fn forecast_box(d: &DetectionRecord, k: usize) -> Option<OrientedBox> {
    let n = d.forecast.len();
    let last = d.forecast.last()?;
    let s = d.forecast.get(k.min(n) - 1)?;
    let growth = (2.0 * s.sigma_x.max(s.sigma_y)).min(MAX_GROWTH_M);
    let (mut x, mut y) = (s.mu_x, s.mu_y);
    if k > n {
        let before = if n >= 2 { (d.forecast[n - 2].mu_x, d.forecast[n - 2].mu_y) } else { (d.bbox.x, d.bbox.y) };
        let (c, sn) = (last.eta.cos(), last.eta.sin());
        let v = (((last.mu_x - before.0) * c + (last.mu_y - before.1) * sn) / DT_S).max(0.0);
        let t = ((k - n) as f64 * DT_S).min(v / FULL_DECEL);
        let dist = v * t - 0.5 * FULL_DECEL * t * t;
        x += c * dist;
        y += sn * dist;
    }
    Some(OrientedBox { x, y, heading: s.eta, length: d.bbox.length + growth, width: d.bbox.width + growth, height: 0.0 })
}

fn ego_box(ego: &EgoState) -> OrientedBox {
    OrientedBox { x: ego.x, y: ego.y, heading: ego.heading, length: ego.length, width: ego.width, height: ego.height }
}

/// Whether the planner yields to `d` at all (see the module docs).
fn relevant(ego: &EgoState, d: &DetectionRecord) -> bool {
    if d.score < MIN_SCORE || d.forecast.is_empty() {
        return false;
    }
    let b = d.bbox.to_oriented_box();
    if boxes_overlap(&ego_box(ego), &b) {
        return false;
    }
    let (s, c) = ego.heading.sin_cos();
    let (dx, dy) = (b.x - ego.x, b.y - ego.y);
    let (ahead, side) = (c * dx + s * dy, -s * dx + c * dy);
    let same_way = scene::wrap_angle(b.heading - ego.heading).abs() < 30f64.to_radians();
    let follower = ahead < -ego.length / 2.0 && side.abs() < 1.75 && same_way;
    !follower
}

/// The plan for the next step of an ego at `ego` on `path`, given the predictor's detections now and how far
/// ahead of its centre the predictor sees (`sight_m`).
pub fn plan(ego: &EgoState, path: &RoutePath, detections: &[DetectionRecord], sight_m: f64) -> Plan {
    if path.points.len() < 2 {
        // No route left to plan along (the ego is about to arrive): hold still rather than guess.
        return Plan { target_speed_mps: 0.0, acceleration: ACCELERATIONS[ACCELERATIONS.len() - 1], conflict: None, boxes: Vec::new() };
    }
    let arc = Arc::new(path);
    let s0 = arc.project(ego.x, ego.y);
    let sight_speed = (2.0 * FULL_DECEL * (sight_m - ego.length / 2.0 - SIGHT_MARGIN_M).max(0.0)).sqrt();
    let others: Vec<(usize, &DetectionRecord)> = detections.iter().enumerate().filter(|(_, d)| relevant(ego, d)).collect();
    let mut first_conflict = None;
    for &a in &ACCELERATIONS {
        let (mut s, mut v) = (s0, ego.speed.max(0.0));
        let mut next_speed = None;
        let mut conflict = None;
        let mut boxes = Vec::new();
        let mut k = 0;
        // The candidate for the horizon, then a full stop.
        while k < STEPS || v > 0.0 {
            k += 1;
            let accel = if k <= STEPS { a } else { -FULL_DECEL };
            v = (v + accel * DT_S).clamp(0.0, arc.allowed_speed(s).min(sight_speed));
            s += v * DT_S;
            next_speed.get_or_insert(v);
            let (x, y, heading) = arc.pose(s);
            let planned = OrientedBox { x, y, heading, length: ego.length + MARGIN_LENGTH_M, width: ego.width + MARGIN_WIDTH_M, height: 0.0 };
            if k <= STEPS && k % 5 == 0 {
                boxes.push(OrientedBox { length: ego.length, width: ego.width, ..planned });
            }
            if let Some(&(i, _)) = others.iter().find(|(_, d)| forecast_box(d, k).is_some_and(|f| boxes_overlap(&planned, &f))) {
                conflict = Some((k as f64 * DT_S, i));
                break;
            }
        }
        if first_conflict.is_none() {
            first_conflict = conflict;
        }
        if conflict.is_none() {
            return Plan { target_speed_mps: next_speed.unwrap_or(0.0), acceleration: a, conflict: first_conflict, boxes };
        }
    }
    let a = ACCELERATIONS[ACCELERATIONS.len() - 1];
    Plan { target_speed_mps: (ego.speed + a * DT_S).max(0.0), acceleration: a, conflict: first_conflict, boxes: Vec::new() }
}

#[cfg(test)]
mod tests {
    use super::*;
    use metrics::{BoxRecord, ForecastStep};

    const SIGHT: f64 = 100.0;

    fn ego(x: f64, speed: f64) -> EgoState {
        EgoState { id: "ego".into(), x, y: 0.0, heading: 0.0, speed, length: 4.6, width: 1.85, height: 1.5 }
    }

    fn straight(limit: f64) -> RoutePath {
        RoutePath { points: vec![[-50.0, 0.0], [0.0, 0.0], [200.0, 0.0]], speed_limits_mps: vec![limit; 3] }
    }

    /// A detection at (x, y) heading `heading`, moving at `speed` along it, forecast 3 s.
    fn det(x: f64, y: f64, heading: f64, speed: f64, score: f64) -> DetectionRecord {
        let forecast = (1..=STEPS)
            .map(|k| {
                let t = k as f64 * DT_S;
                ForecastStep { t, mu_x: x + heading.cos() * speed * t, mu_y: y + heading.sin() * speed * t, sigma_x: 0.1, sigma_y: 0.1, rho: 0.0, eta: heading, kappa: 100.0 }
            })
            .collect();
        DetectionRecord { score, bbox: BoxRecord { x, y, heading, length: 4.5, width: 1.8 }, gt_id: None, forecast }
    }

    #[test]
    fn an_empty_road_accelerates_to_the_limit_and_no_further() {
        let p = plan(&ego(0.0, 5.0), &straight(13.9), &[], SIGHT);
        assert_eq!(p.acceleration, 2.6);
        assert!((p.target_speed_mps - 5.26).abs() < 1e-9, "{p:?}");
        let p = plan(&ego(0.0, 13.9), &straight(13.9), &[], SIGHT);
        assert!((p.target_speed_mps - 13.9).abs() < 1e-9, "{p:?}");
    }

    #[test]
    fn a_lower_limit_ahead_is_anticipated() {
        // 10 m ahead the limit drops to 5 m/s: at 12 m/s the ego must already slow down.
        let path = RoutePath { points: vec![[-50.0, 0.0], [10.0, 0.0], [100.0, 0.0]], speed_limits_mps: vec![13.9, 5.0, 5.0] };
        let p = plan(&ego(0.0, 12.0), &path, &[], SIGHT);
        assert!(p.target_speed_mps < 12.0, "{p:?}");
    }

    #[test]
    fn a_crossing_car_makes_the_ego_brake_and_a_passed_one_does_not() {
        // A car crossing 15 m ahead, from the right, at 10 m/s: reaches the ego's lane in about 1.5 s.
        let crossing = det(15.0, -15.0, std::f64::consts::FRAC_PI_2, 10.0, 0.9);
        let p = plan(&ego(0.0, 10.0), &straight(13.9), std::slice::from_ref(&crossing), SIGHT);
        assert!(p.acceleration < 0.0 && p.conflict.is_some(), "{p:?}");
        // The same car already past the lane, moving away: nothing to yield to.
        let gone = det(15.0, 8.0, std::f64::consts::FRAC_PI_2, 10.0, 0.9);
        assert_eq!(plan(&ego(0.0, 10.0), &straight(13.9), &[gone], SIGHT).acceleration, 2.6);
        // A low-score detection is not yielded to.
        let weak = DetectionRecord { score: 0.3, ..crossing };
        assert_eq!(plan(&ego(0.0, 10.0), &straight(13.9), &[weak], SIGHT).acceleration, 2.6);
    }

    #[test]
    fn a_stopped_leader_is_stopped_for() {
        let leader = det(30.0, 0.0, 0.0, 0.0, 0.9);
        let p = plan(&ego(0.0, 12.0), &straight(13.9), &[leader], SIGHT);
        assert!(p.acceleration < 0.0, "{p:?}");
    }

    #[test]
    fn the_ego_keeps_to_what_it_can_stop_within_sight_and_behind_a_braking_leader() {
        // 35 m of sight: at most sqrt(2 * 4.5 * (35 - 2.3 - 3)) = 16.3 m/s, whatever the limit.
        let p = plan(&ego(0.0, 20.0), &straight(27.8), &[], 35.0);
        assert!(p.target_speed_mps < 16.4, "{p:?}");
        // A leader 60 m ahead at 10 m/s, the ego at 25 m/s: holding speed is free for 3 s (15 m apart then), but
        // if the leader then braked the ego could not stop behind it; so the ego brakes now.
        let leader = det(60.0, 0.0, 0.0, 10.0, 0.9);
        let p = plan(&ego(0.0, 25.0), &straight(27.8), std::slice::from_ref(&leader), SIGHT);
        assert!(p.acceleration < 0.0, "{p:?}");
        // 150 m ahead, it may even speed up.
        let far = det(150.0, 0.0, 0.0, 10.0, 0.9);
        assert_eq!(plan(&ego(0.0, 25.0), &straight(27.8), &[far], 200.0).acceleration, 2.6);
    }

    #[test]
    fn followers_and_the_ego_itself_are_ignored() {
        // A faster car right behind, same lane: braking would 'collide' with its forecast, but it is the follower's
        // job to keep its distance.
        let follower = det(-8.0, 0.0, 0.0, 14.0, 0.9);
        assert_eq!(plan(&ego(0.0, 10.0), &straight(13.9), &[follower], SIGHT).acceleration, 2.6);
        // A detection on the ego's own box (a learned detector may see the ego): ignored.
        let me = det(0.2, 0.0, 0.0, 0.0, 0.9);
        assert_eq!(plan(&ego(0.0, 10.0), &straight(13.9), &[me], SIGHT).acceleration, 2.6);
    }
}

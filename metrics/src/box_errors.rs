//! Why detections miss IoU 0.7: the error of each found actor's box split into its parts (centre along and
//! across the actor, length, width, heading), and what IoU each found actor would reach if one part were exact.
//!
//! Definition: for every evaluated actor of every frame (see [`crate::match_frames`]), its *best detection* is
//! the detection scoring at least `score_threshold` with the highest BEV rotated IoU to it (ties to the lower
//! index); the actor is *found* when that IoU is at least 0.5. Errors are the detection minus the ground truth,
//! the centre offset in the actor's own frame (longitudinal along its heading, lateral to its left), the heading
//! wrapped to (-90, 90] degrees (a box turned by 180 degrees is the same box: IoU does not see it; such flips are
//! counted apart). "If the centre were exact" is the IoU of the detection moved onto the actor's centre, and so on
//! for the heading (the actor's heading modulo 180 degrees) and the size (the actor's length and width).
//!
//! An actor is *oblique* when its heading in the ego's frame is more than 10 degrees from both axes: the BEV grid
//! is axis-aligned with the ego, and most roads of a scenario run along or across it.
//!
//! [`BoxErrors::by_motion`] splits the well-seen actors (at least [`MOTION_MIN_POINTS`] LiDAR returns, seen in
//! the previous frame too) by how they move: `stat` (under 0.5 m/s between the previous frame and this one),
//! `slow` (under 5 m/s) or `fast`, and by their heading against the line of sight from the ego: `toward` it,
//! `away` from it, or `cross` (|cos| <= 0.5). Each group counts the actors that some detection overlaps (best IoU
//! >= 0.1, so that badly placed boxes are in, not only the found ones) and gives their signed longitudinal
//! error (+: ahead along the actor's heading) and the shares reaching IoU 0.5 and 0.7. The LiDAR's rolling
//! shutter puts a moving actor's returns behind its box at the frame time, so the detector has to read the
//! speed to place the box; a standing car placed as if it moved shows up as a positive tail in `stat`.

use std::f64::consts::FRAC_PI_2;

use scene::{OrientedBox, rotated_iou, wrap_angle};
use serde::Serialize;

use crate::records::FrameRecord;

/// Headings within this of an axis of the ego's frame count as axis-aligned.
pub const OBLIQUE_DEG: f64 = 10.0;
/// LiDAR returns an actor needs to join [`BoxErrors::by_motion`].
pub const MOTION_MIN_POINTS: u32 = 100;

/// Signed quantiles of one error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SignedSpread {
    /// Mean.
    pub mean: f64,
    /// 10th percentile (nearest rank).
    pub p10: f64,
    /// Median.
    pub median: f64,
    /// 90th percentile.
    pub p90: f64,
}

impl SignedSpread {
    fn of(values: &[f64]) -> Option<Self> {
        if values.is_empty() {
            return None;
        }
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        Some(Self { mean: values.iter().sum::<f64>() / values.len() as f64, p10: nearest_rank(&v, 0.1), median: nearest_rank(&v, 0.5), p90: nearest_rank(&v, 0.9) })
    }
}

/// One group of [`BoxErrors::by_motion`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MotionGroup {
    /// `stat`, `slow` or `fast`.
    pub motion: &'static str,
    /// `toward`, `away` or `cross`.
    pub sight: &'static str,
    /// Well-seen actors of the group that a detection overlaps (best IoU >= 0.1).
    pub actors: usize,
    /// Their best detection's longitudinal centre error, metres, signed.
    pub longitudinal_m: Option<SignedSpread>,
    /// Share whose best detection reaches IoU 0.5.
    pub iou_0_5: f64,
    /// ... IoU 0.7.
    pub iou_0_7: f64,
}

/// Median, 90th percentile and mean of the absolute values of one error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spread {
    /// Median of |error|.
    pub median: f64,
    /// 90th percentile of |error| (nearest rank).
    pub p90: f64,
    /// Mean of the signed error (a bias).
    pub mean_signed: f64,
}

impl Spread {
    fn of(values: &[f64]) -> Option<Self> {
        if values.is_empty() {
            return None;
        }
        let mut abs: Vec<f64> = values.iter().map(|v| v.abs()).collect();
        abs.sort_by(f64::total_cmp);
        Some(Self { median: nearest_rank(&abs, 0.5), p90: nearest_rank(&abs, 0.9), mean_signed: values.iter().sum::<f64>() / values.len() as f64 })
    }
}

/// The `q` quantile of non-empty sorted `v`, nearest rank.
fn nearest_rank(v: &[f64], q: f64) -> f64 {
    v[((q * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1]
}

/// Share of one group's found actors at IoU >= 0.7, as they are and with one part of the box made exact.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AtIou07 {
    /// Found actors in the group.
    pub found: usize,
    /// Share of them whose best detection reaches IoU 0.7.
    pub now: f64,
    /// ... if its centre were the actor's.
    pub centre_exact: f64,
    /// ... if only its longitudinal centre error were 0.
    pub longitudinal_exact: f64,
    /// ... if its heading were the actor's (modulo 180 degrees).
    pub heading_exact: f64,
    /// ... if its length and width were the actor's.
    pub size_exact: f64,
}

/// The box errors of a run's found actors.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BoxErrors {
    /// The score threshold detections had to reach.
    pub score_threshold: f64,
    /// Evaluated actors over all frames.
    pub num_gt: usize,
    /// Of them, found (best detection at IoU >= 0.5).
    pub found: usize,
    /// Longitudinal centre error, metres (`None` when nothing was found).
    pub longitudinal_m: Option<Spread>,
    /// Lateral centre error, metres.
    pub lateral_m: Option<Spread>,
    /// Length error, metres.
    pub length_m: Option<Spread>,
    /// Width error, metres.
    pub width_m: Option<Spread>,
    /// Heading error wrapped to (-90, 90] degrees.
    pub heading_deg: Option<Spread>,
    /// Found actors whose detection points the other way (heading off by more than 90 degrees).
    pub flipped: usize,
    /// IoU 0.7 shares over every found actor.
    pub all: Option<AtIou07>,
    /// ... over the axis-aligned ones.
    pub axis_aligned: Option<AtIou07>,
    /// ... over the oblique ones.
    pub oblique: Option<AtIou07>,
    /// The well-seen actors by motion and heading against the line of sight (module docs), groups in the order
    /// stat, slow, fast and toward, cross, away; empty groups left out.
    pub by_motion: Vec<MotionGroup>,
}

const MOTIONS: [&str; 3] = ["stat", "slow", "fast"];
const SIGHTS: [&str; 3] = ["toward", "cross", "away"];

/// The motion group of an actor at `now` that was at `before` `dt` seconds earlier, seen from `ego`.
fn motion_group(now: &OrientedBox, before: &OrientedBox, dt: f64, ego: (f64, f64)) -> (usize, usize) {
    let speed = (now.x - before.x).hypot(now.y - before.y) / dt;
    let motion = if speed < 0.5 { 0 } else if speed < 5.0 { 1 } else { 2 };
    let (rx, ry) = (now.x - ego.0, now.y - ego.1);
    let radial = (now.heading.cos() * rx + now.heading.sin() * ry) / rx.hypot(ry).max(1e-6);
    let sight = if radial < -0.5 { 0 } else if radial <= 0.5 { 1 } else { 2 };
    (motion, sight)
}

/// `a` wrapped to (-pi/2, pi/2] (a heading modulo a half turn).
fn wrap_half(a: f64) -> f64 {
    wrap_angle(2.0 * a) / 2.0
}

/// Whether a heading, relative to the ego's, is more than [`OBLIQUE_DEG`] from both axes.
pub fn is_oblique(heading_in_ego: f64) -> bool {
    let r = heading_in_ego.rem_euclid(FRAC_PI_2);
    r.min(FRAC_PI_2 - r) > OBLIQUE_DEG.to_radians()
}

struct Found {
    oblique: bool,
    iou: [f64; 5],
}

fn shares(found: &[&Found]) -> Option<AtIou07> {
    if found.is_empty() {
        return None;
    }
    let share = |k: usize| found.iter().filter(|f| f.iou[k] >= 0.7).count() as f64 / found.len() as f64;
    Some(AtIou07 { found: found.len(), now: share(0), centre_exact: share(1), longitudinal_exact: share(2), heading_exact: share(3), size_exact: share(4) })
}

/// The box errors of `frames`' found actors, detections scoring at least `score_threshold`.
pub fn box_errors(frames: &[FrameRecord], score_threshold: f64) -> BoxErrors {
    let (mut lon, mut lat, mut len, mut wid, mut head) = (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut found: Vec<Found> = Vec::new();
    let (mut num_gt, mut flipped) = (0usize, 0usize);
    // Per motion group: (longitudinal errors, IoUs) of the overlapped well-seen actors.
    let mut groups: Vec<(Vec<f64>, Vec<f64>)> = vec![(Vec::new(), Vec::new()); MOTIONS.len() * SIGHTS.len()];
    for (k, f) in frames.iter().enumerate() {
        let dets: Vec<OrientedBox> = f.detections.iter().filter(|d| d.score >= score_threshold).map(|d| d.bbox.to_oriented_box()).collect();
        // The frame before, when it is the previous step of the same run (one frame index earlier).
        let prev = k.checked_sub(1).map(|j| &frames[j]).filter(|p| p.frame + 1 == f.frame && f.t > p.t);
        for a in f.actors.iter().filter(|a| a.is_evaluated()) {
            num_gt += 1;
            let g = a.bbox.to_oriented_box();
            let best = dets.iter().map(|d| (rotated_iou(d, &g), d)).fold(None::<(f64, &OrientedBox)>, |acc, (iou, d)| match acc {
                Some((b, _)) if b >= iou => acc,
                _ => Some((iou, d)),
            });
            let (c, s) = (g.heading.cos(), g.heading.sin());
            if let (Some(p), Some((iou, d))) = (prev, best.filter(|(iou, _)| *iou >= 0.1))
                && a.points >= MOTION_MIN_POINTS
                && let Some(before) = p.actors.iter().find(|b| b.id == a.id)
            {
                let (m, v) = motion_group(&g, &before.bbox.to_oriented_box(), f.t - p.t, (f.ego.x, f.ego.y));
                let group = &mut groups[m * SIGHTS.len() + v];
                group.0.push((d.x - g.x) * c + (d.y - g.y) * s);
                group.1.push(iou);
            }
            let Some((iou, d)) = best.filter(|(iou, _)| *iou >= 0.5) else { continue };
            let (dx, dy) = (d.x - g.x, d.y - g.y);
            let along = dx * c + dy * s;
            lon.push(along);
            lat.push(-dx * s + dy * c);
            len.push(d.length - g.length);
            wid.push(d.width - g.width);
            head.push(wrap_half(d.heading - g.heading).to_degrees());
            if wrap_angle(d.heading - g.heading).abs() > FRAC_PI_2 {
                flipped += 1;
            }
            let centred = OrientedBox { x: g.x, y: g.y, ..*d };
            let no_lon = OrientedBox { x: d.x - along * c, y: d.y - along * s, ..*d };
            let turned = OrientedBox { heading: d.heading - wrap_half(d.heading - g.heading), ..*d };
            let sized = OrientedBox { length: g.length, width: g.width, ..*d };
            found.push(Found {
                oblique: is_oblique(g.heading - f.ego.heading),
                iou: [iou, rotated_iou(&centred, &g), rotated_iou(&no_lon, &g), rotated_iou(&turned, &g), rotated_iou(&sized, &g)],
            });
        }
    }
    let all: Vec<&Found> = found.iter().collect();
    let (obl, axis): (Vec<&Found>, Vec<&Found>) = found.iter().partition(|f| f.oblique);
    BoxErrors {
        score_threshold,
        num_gt,
        found: found.len(),
        longitudinal_m: Spread::of(&lon),
        lateral_m: Spread::of(&lat),
        length_m: Spread::of(&len),
        width_m: Spread::of(&wid),
        heading_deg: Spread::of(&head),
        flipped,
        all: shares(&all),
        axis_aligned: shares(&axis),
        oblique: shares(&obl),
        by_motion: groups
            .iter()
            .enumerate()
            .filter(|(_, g)| !g.1.is_empty())
            .map(|(i, (lon, iou))| {
                let share = |t: f64| iou.iter().filter(|v| **v >= t).count() as f64 / iou.len() as f64;
                MotionGroup { motion: MOTIONS[i / SIGHTS.len()], sight: SIGHTS[i % SIGHTS.len()], actors: lon.len(), longitudinal_m: SignedSpread::of(lon), iou_0_5: share(0.5), iou_0_7: share(0.7) }
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;
    use crate::matching::tests::{actor, car, det, frame};
    use crate::records::BoxRecord;

    #[test]
    fn a_longitudinal_offset_is_split_out_and_undone() {
        // A 4 x 2 m car heading north (pi/2); its detection 1 m ahead along the heading (IoU 3/5 = 0.6).
        let g = BoxRecord { heading: FRAC_PI_2, ..car(10.0, 0.0) };
        let d = BoxRecord { y: 1.0, ..g };
        let f = frame(0, vec![actor("a", g, 20)], vec![det(0.9, d), det(0.1, g)]);
        let e = box_errors(&[f], 0.3);
        assert_eq!((e.num_gt, e.found, e.flipped), (1, 1, 0));
        let lon = e.longitudinal_m.unwrap();
        assert!((lon.median - 1.0).abs() < 1e-12 && (lon.mean_signed - 1.0).abs() < 1e-12, "{lon:?}");
        assert!(e.lateral_m.unwrap().median.abs() < 1e-12);
        let s = e.all.unwrap();
        // 0.6 now; exact with the centre or the longitudinal offset undone; heading and size do not help.
        assert_eq!((s.now, s.centre_exact, s.longitudinal_exact, s.heading_exact, s.size_exact), (0.0, 1.0, 1.0, 0.0, 0.0));
        // North is an axis of the ego's frame (heading 0).
        assert_eq!((e.axis_aligned.unwrap().found, e.oblique), (1, None));
    }

    #[test]
    fn a_flipped_heading_is_counted_but_costs_no_iou() {
        let g = car(0.0, 5.0);
        let d = BoxRecord { heading: PI, width: 1.6, ..g };
        let e = box_errors(&[frame(0, vec![actor("a", g, 5)], vec![det(0.8, d)])], 0.0);
        assert_eq!((e.found, e.flipped), (1, 1));
        assert!(e.heading_deg.unwrap().median.abs() < 1e-9);
        let w = e.width_m.unwrap();
        assert!((w.mean_signed + 0.4).abs() < 1e-12, "{w:?}");
        // IoU 0.8: at 0.7 already; exact size makes it 1.
        assert_eq!(e.all.unwrap().now, 1.0);
    }

    #[test]
    fn misses_low_scores_and_ignored_actors_are_left_out() {
        let g = BoxRecord { heading: 0.6, ..car(0.0, 0.0) };
        let f = frame(
            0,
            vec![actor("found", g, 30), actor("missed", car(30.0, 0.0), 30), actor("hidden", car(60.0, 0.0), 0)],
            vec![det(0.9, g), det(0.2, car(30.0, 0.0)), det(0.9, car(60.0, 0.0))],
        );
        let e = box_errors(&[f], 0.5);
        assert_eq!((e.num_gt, e.found), (2, 1));
        // 0.6 rad (34 deg) off the ego's axes: oblique.
        assert_eq!((e.oblique.unwrap().found, e.axis_aligned), (1, None));
        let none = box_errors(&[], 0.5);
        assert_eq!((none.found, none.longitudinal_m, none.all), (0, None, None));
    }

    #[test]
    fn well_seen_actors_are_split_by_motion_and_sight() {
        // The ego at (0, -50) heading east. A car standing at (10, -50) heading west (toward the ego), its box
        // put 1 m toward the ego (ahead along its heading: IoU 3/5 = 0.6); a car at (20, -50) driving east at
        // 10 m/s, away from the ego, found exactly; a sparse one (50 points) and one new in frame 1 left out.
        let west = |x: f64| BoxRecord { heading: PI, ..car(x, -50.0) };
        let f0 = frame(0, vec![actor("stand", west(10.0), 300), actor("drive", car(19.0, -50.0), 300), actor("sparse", car(0.0, -30.0), 50)], vec![]);
        let f1 = frame(
            1,
            vec![actor("stand", west(10.0), 300), actor("drive", car(20.0, -50.0), 300), actor("sparse", car(0.0, -30.0), 50), actor("new", car(0.0, -70.0), 500)],
            vec![det(0.9, west(9.0)), det(0.9, car(20.0, -50.0)), det(0.9, car(0.0, -30.0)), det(0.9, car(0.0, -70.0))],
        );
        let e = box_errors(&[f0.clone(), f1.clone()], 0.3);
        let g: Vec<(&str, &str, usize)> = e.by_motion.iter().map(|g| (g.motion, g.sight, g.actors)).collect();
        assert_eq!(g, vec![("stat", "toward", 1), ("fast", "away", 1)]);
        let stand = &e.by_motion[0];
        let lon = stand.longitudinal_m.unwrap();
        assert!((lon.mean - 1.0).abs() < 1e-9 && (lon.p90 - 1.0).abs() < 1e-9, "{lon:?}");
        assert_eq!((stand.iou_0_5, stand.iou_0_7), (1.0, 0.0));
        assert_eq!((e.by_motion[1].iou_0_5, e.by_motion[1].iou_0_7), (1.0, 1.0));
        // Frame 1 without frame 0 before it (another run's frame 0, or a gap): no motion, no groups.
        assert!(box_errors(&[f1.clone()], 0.3).by_motion.is_empty());
        let gap = FrameRecord { frame: 5, t: 0.5, ..f1 };
        assert!(box_errors(&[f0, gap], 0.3).by_motion.is_empty());
    }

    #[test]
    fn oblique_means_more_than_ten_degrees_from_both_axes() {
        assert!(!is_oblique(0.0) && !is_oblique(9f64.to_radians()) && !is_oblique(-FRAC_PI_2 + 0.1) && !is_oblique(PI));
        assert!(is_oblique(11f64.to_radians()) && is_oblique(45f64.to_radians()) && is_oblique(-100f64.to_radians()));
    }
}

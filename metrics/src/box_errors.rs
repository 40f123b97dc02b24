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

use std::f64::consts::FRAC_PI_2;

use scene::{OrientedBox, rotated_iou, wrap_angle};
use serde::Serialize;

use crate::records::FrameRecord;

/// Headings within this of an axis of the ego's frame count as axis-aligned.
pub const OBLIQUE_DEG: f64 = 10.0;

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
        let rank = |q: f64| abs[((q * abs.len() as f64).ceil() as usize).clamp(1, abs.len()) - 1];
        Some(Self { median: rank(0.5), p90: rank(0.9), mean_signed: values.iter().sum::<f64>() / values.len() as f64 })
    }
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
    for f in frames {
        let dets: Vec<OrientedBox> = f.detections.iter().filter(|d| d.score >= score_threshold).map(|d| d.bbox.to_oriented_box()).collect();
        for a in f.actors.iter().filter(|a| a.is_evaluated()) {
            num_gt += 1;
            let g = a.bbox.to_oriented_box();
            let best = dets.iter().map(|d| (rotated_iou(d, &g), d)).fold(None::<(f64, &OrientedBox)>, |acc, (iou, d)| match acc {
                Some((b, _)) if b >= iou => acc,
                _ => Some((iou, d)),
            });
            let Some((iou, d)) = best.filter(|(iou, _)| *iou >= 0.5) else { continue };
            let (c, s) = (g.heading.cos(), g.heading.sin());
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
    fn oblique_means_more_than_ten_degrees_from_both_axes() {
        assert!(!is_oblique(0.0) && !is_oblique(9f64.to_radians()) && !is_oblique(-FRAC_PI_2 + 0.1) && !is_oblique(PI));
        assert!(is_oblique(11f64.to_radians()) && is_oblique(45f64.to_radians()) && is_oblique(-100f64.to_radians()));
    }
}

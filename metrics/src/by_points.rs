//! Detection quality by how many LiDAR points the ground truth has: the same AP, computed once per bucket of
//! evaluated actors (as Waymo Open's difficulty levels and KITTI's easy / moderate / hard split a benchmark), so
//! that a low overall AP can be read as "misses the sparse, far or occluded actors" or "misses everything".
//!
//! Definition: for the bucket `[lo, hi)` the evaluated ground truth is the evaluated actors (see
//! [`match_frames`]) with `lo <= points < hi`; every other actor is ignored like an actor without points (a
//! detection that falls on it is neither a true nor a false positive). AP and the highest recall reached are then
//! those of [`pr_curve`] and [`average_precision`] on that ground truth. A bucket without ground truth has no AP
//! (`None`), never 0.

use serde::Serialize;

use crate::matching::match_frames;
use crate::precision_recall::{average_precision, pr_curve};
use crate::records::{ActorRecord, FrameRecord};
use crate::report::AP_IOUS;

/// Bucket edges of [`detection_by_points`]'s default split, points in the current sweep: 1-4, 5-19, 20-99, 100+.
pub const POINTS_BUCKETS: [u32; 4] = [1, 5, 20, 100];

/// One bucket's detection quality.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PointsBucket {
    /// Fewest points of its actors.
    pub points_from: u32,
    /// Its actors have fewer points than this (`None`: no upper bound).
    pub points_below: Option<u32>,
    /// Evaluated ground-truth actors in it, over all frames.
    pub num_gt: usize,
    /// AP at IoU 0.5 (`None` without ground truth).
    pub ap_0_5: Option<f64>,
    /// AP at IoU 0.7.
    pub ap_0_7: Option<f64>,
    /// The highest recall at IoU 0.5 over all scores (`None` without ground truth).
    pub max_recall_0_5: Option<f64>,
}

/// Detection AP per bucket of ground-truth point counts; `edges` ascending, the first >= 1 (actors without
/// points are never ground truth). Buckets are `[edges[i], edges[i + 1])`, the last unbounded.
pub fn detection_by_points(frames: &[FrameRecord], edges: &[u32]) -> Vec<PointsBucket> {
    edges
        .iter()
        .enumerate()
        .map(|(i, &lo)| {
            let hi = edges.get(i + 1).copied();
            let d = detection_where(frames, |_, a| a.points >= lo && hi.is_none_or(|h| a.points < h));
            PointsBucket { points_from: lo, points_below: hi, num_gt: d.num_gt, ap_0_5: d.ap_0_5, ap_0_7: d.ap_0_7, max_recall_0_5: d.max_recall_0_5 }
        })
        .collect()
}

/// Detection quality on a subset of the evaluated ground truth.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SubsetDetection {
    /// Evaluated ground-truth actors kept, over all frames.
    pub num_gt: usize,
    /// AP at IoU 0.5 (`None` without ground truth).
    pub ap_0_5: Option<f64>,
    /// AP at IoU 0.7.
    pub ap_0_7: Option<f64>,
    /// The highest recall at IoU 0.5 over all scores (`None` without ground truth).
    pub max_recall_0_5: Option<f64>,
}

/// AP on the evaluated actors for which `keep(frame index, actor)` holds; the others are ignored like actors
/// outside the evaluated range (a detection on one is neither a true nor a false positive). Frames are scored
/// whole: a subset of frames is `keep` false for every actor of the others, and their detections then count
/// only where they fall on nothing ignored, so pass only the frames of interest to score a subset of frames.
pub fn detection_where(frames: &[FrameRecord], keep: impl Fn(usize, &ActorRecord) -> bool) -> SubsetDetection {
    let only: Vec<FrameRecord> = frames
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let mut f = f.clone();
            for a in &mut f.actors {
                a.in_range &= keep(i, a);
            }
            f
        })
        .collect();
    let curves = AP_IOUS.map(|iou| pr_curve(&only, &match_frames(&only, iou)));
    let num_gt = curves[0].num_gt;
    let defined = |v: f64| (num_gt > 0).then_some(v);
    SubsetDetection {
        num_gt,
        ap_0_5: defined(average_precision(&curves[0])),
        ap_0_7: defined(average_precision(&curves[1])),
        max_recall_0_5: defined(curves[0].points.iter().map(|p| p.recall).fold(0.0, f64::max)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::matching::tests::{actor, car, det, frame};

    #[test]
    fn each_bucket_scores_its_own_actors_and_ignores_the_rest() {
        // A dense actor found exactly, a sparse one missed (its detection is 2.5 m off: IoU 1.5 / 6.5), a hidden
        // one with a detection on it (never ground truth), and a false positive far away.
        let f = frame(
            0,
            vec![actor("dense", car(0.0, 0.0), 150), actor("sparse", car(20.0, 0.0), 2), actor("hidden", car(40.0, 0.0), 0)],
            vec![det(0.9, car(0.0, 0.0)), det(0.8, car(22.5, 0.0)), det(0.7, car(40.0, 0.0)), det(0.6, car(0.0, 30.0))],
        );
        let b = detection_by_points(&[f], &POINTS_BUCKETS);
        assert_eq!(b.len(), 4);
        assert_eq!((b[0].points_from, b[0].points_below, b[0].num_gt), (1, Some(5), 1));
        // Bucket 1-4: the sparse actor's only candidate misses it; the dense actor's detection is ignored.
        assert_eq!((b[0].ap_0_5, b[0].max_recall_0_5), (Some(0.0), Some(0.0)));
        // No actor with 5-99 points: no AP at all.
        assert_eq!((b[1].num_gt, b[1].ap_0_5, b[1].ap_0_7), (0, None, None));
        assert_eq!((b[2].num_gt, b[2].ap_0_5), (0, None));
        // 100+: the top-scored detection is a true positive, so AP 1 at both IoUs, before the false positive.
        assert_eq!((b[3].points_below, b[3].num_gt, b[3].ap_0_5, b[3].ap_0_7, b[3].max_recall_0_5), (None, 1, Some(1.0), Some(1.0), Some(1.0)));
    }

    #[test]
    fn one_bucket_from_one_point_is_the_overall_ap() {
        let f = frame(
            0,
            vec![actor("a", car(0.0, 0.0), 3), actor("b", car(10.0, 0.0), 300)],
            vec![det(0.9, car(0.5, 0.0)), det(0.4, car(10.0, 0.0)), det(0.5, car(0.0, 20.0))],
        );
        let all = detection_by_points(std::slice::from_ref(&f), &[1]);
        let m = match_frames(std::slice::from_ref(&f), 0.7);
        let want = average_precision(&pr_curve(std::slice::from_ref(&f), &m));
        assert_eq!(all[0].ap_0_7, Some(want));
        // TP, FP, TP: precision 1 at recall 0.5, 2/3 at recall 1 -> AP 0.5 + 0.5 * 2/3.
        assert!((want - (0.5 + 1.0 / 3.0)).abs() < 1e-12, "{want}");
    }

    #[test]
    fn a_subset_ignores_the_other_actors_and_the_detections_on_them() {
        // "cut" is found 1 m off (IoU 6 / 10 = 0.6), "whole" exactly; its detection scores lower.
        let f = frame(0, vec![actor("cut", car(0.0, 0.0), 50), actor("whole", car(10.0, 0.0), 50)], vec![det(0.9, car(1.0, 0.0)), det(0.8, car(10.0, 0.0))]);
        let all = detection_where(std::slice::from_ref(&f), |_, _| true);
        // IoU 0.5: two true positives. IoU 0.7: a false positive, then a true positive (AP 0.5 x 0.5).
        assert_eq!((all.num_gt, all.ap_0_5, all.ap_0_7, all.max_recall_0_5), (2, Some(1.0), Some(0.25), Some(1.0)));
        // Without "cut": at IoU 0.5 its detection falls on an ignored actor (neither true nor false positive);
        // at 0.7 it matches nothing, ignored or not, and stays a false positive ahead of the true one.
        let whole = detection_where(std::slice::from_ref(&f), |_, a| a.id == "whole");
        assert_eq!((whole.num_gt, whole.ap_0_5, whole.ap_0_7), (1, Some(1.0), Some(0.5)));
        let none = detection_where(std::slice::from_ref(&f), |_, _| false);
        assert_eq!((none.num_gt, none.ap_0_5), (0, None));
    }
}

//! The pooled precision-recall curve, all-point interpolated AP, and the operating point at a target recall.
//!
//! Definitions (DESIGN.md, "Metric definitions"):
//! - AP: all-point interpolated (precision made monotone from the right, area under the PR curve), detections of
//!   all frames pooled and sorted by score, at IoU 0.5 and 0.7.
//! - Operating point: the highest score threshold at which the pooled recall at IoU 0.5 reaches the target (80 %
//!   by default, 95 % for ablations). Forecast and collision metrics use only detections with score >= it.
//!
//! Choices where the definition is silent:
//! - Pooled order: descending score, then frame position, then detection index (deterministic).
//! - Ignored detections (on actors with no point) are left out of the curve.
//! - No evaluated ground truth: recall is 0 everywhere and AP is 0 (defined, not NaN).
//! - The recall at a threshold counts every detection with score >= it, ties included, so only the last point of a
//!   run of equal scores is a candidate operating point.
//! - Target unreachable (or no ground truth): the threshold is the lowest score of any detection (ignored ones
//!   included), so every detection is kept, the achieved recall is the curve's final recall (< target) and
//!   `reached` is false; with no detection at all the threshold is 0.

use crate::matching::{MatchOutcome, Matching};
use crate::records::FrameRecord;

/// One point of the PR curve: after taking every pooled detection down to this one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrPoint {
    /// The detection's score.
    pub score: f64,
    /// True positives / detections so far.
    pub precision: f64,
    /// True positives / evaluated ground truth.
    pub recall: f64,
}

/// The PR curve of a run at one IoU threshold.
#[derive(Debug, Clone, PartialEq)]
pub struct PrCurve {
    /// The IoU threshold of the matching.
    pub iou_threshold: f64,
    /// Evaluated ground-truth actors over all frames.
    pub num_gt: usize,
    /// One point per non-ignored detection, in pooled order.
    pub points: Vec<PrPoint>,
    /// Lowest score of any detection (ignored ones included); `None` without detections.
    pub lowest_score: Option<f64>,
}

/// The operating point: the score threshold that reaches the target recall.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OperatingPoint {
    /// The recall asked for, in (0, 1].
    pub target_recall: f64,
    /// IoU threshold of the matching the recall is measured at.
    pub iou_threshold: f64,
    /// Keep detections with score >= this.
    pub score_threshold: f64,
    /// Pooled recall of the detections kept.
    pub achieved_recall: f64,
    /// Whether `achieved_recall >= target_recall`.
    pub reached: bool,
}

/// `(frame position, detection index)` of every detection in pooled order: descending score, then position, then
/// index.
pub fn pooled_order(frames: &[FrameRecord]) -> Vec<(usize, usize)> {
    let mut order: Vec<(usize, usize)> =
        frames.iter().enumerate().flat_map(|(f, fr)| (0..fr.detections.len()).map(move |d| (f, d))).collect();
    let score = |&(f, d): &(usize, usize)| frames[f].detections[d].score;
    order.sort_by(|a, b| score(b).total_cmp(&score(a)).then(a.cmp(b)));
    order
}

/// The pooled PR curve of `matching` (computed from the same `frames`).
pub fn pr_curve(frames: &[FrameRecord], matching: &Matching) -> PrCurve {
    let mut points = Vec::new();
    let (mut tp, mut seen) = (0_usize, 0_usize);
    let mut lowest_score: Option<f64> = None;
    for (f, d) in pooled_order(frames) {
        let score = frames[f].detections[d].score;
        lowest_score = Some(score); // pooled order is descending
        let outcome = matching.outcomes.get(f).and_then(|o| o.get(d)).copied().unwrap_or(MatchOutcome::FalsePositive);
        match outcome {
            MatchOutcome::Ignored { .. } => continue,
            MatchOutcome::TruePositive { .. } => tp += 1,
            MatchOutcome::FalsePositive => {}
        }
        seen += 1;
        let recall = if matching.num_gt == 0 { 0.0 } else { tp as f64 / matching.num_gt as f64 };
        points.push(PrPoint { score, precision: tp as f64 / seen as f64, recall });
    }
    PrCurve { iou_threshold: matching.iou_threshold, num_gt: matching.num_gt, points, lowest_score }
}

/// All-point interpolated average precision in [0, 1]: `sum_i (r_i - r_(i-1)) * max_(j >= i) p_j`, `r_0 = 0`.
/// 0 without ground truth or detections.
pub fn average_precision(curve: &PrCurve) -> f64 {
    let mut envelope: Vec<f64> = curve.points.iter().map(|p| p.precision).collect();
    for i in (0..envelope.len().saturating_sub(1)).rev() {
        envelope[i] = envelope[i].max(envelope[i + 1]);
    }
    let mut previous_recall = 0.0;
    let mut ap = 0.0;
    for (p, interpolated) in curve.points.iter().zip(envelope) {
        ap += (p.recall - previous_recall) * interpolated;
        previous_recall = p.recall;
    }
    ap
}

/// The highest score threshold whose pooled recall reaches `target_recall` (see the module docs for ties and
/// for an unreachable target).
pub fn operating_point(curve: &PrCurve, target_recall: f64) -> OperatingPoint {
    let pts = &curve.points;
    let reached_at = (0..pts.len()).find(|&i| {
        let end_of_ties = i + 1 == pts.len() || pts[i + 1].score != pts[i].score;
        end_of_ties && curve.num_gt > 0 && pts[i].recall >= target_recall
    });
    let (score_threshold, achieved_recall, reached) = match reached_at {
        Some(i) => (pts[i].score, pts[i].recall, true),
        None => (curve.lowest_score.unwrap_or(0.0), pts.last().map_or(0.0, |p| p.recall), false),
    };
    OperatingPoint { target_recall, iou_threshold: curve.iou_threshold, score_threshold, achieved_recall, reached }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::matching::match_frames;
    use crate::matching::tests::{actor, car, det, frame};

    fn close(got: f64, want: f64, what: &str) {
        assert!((got - want).abs() < 1e-12, "{what}: got {got}, want {want}");
    }

    /// 2 GT over two frames; 3 detections: 0.9 TP, 0.8 FP, 0.7 TP at IoU 0.5, where the 0.7 one has IoU 0.6.
    fn two_gt_three_dets() -> Vec<FrameRecord> {
        vec![
            frame(0, vec![actor("a", car(0.0, 0.0), 9)], vec![det(0.9, car(0.0, 0.0)), det(0.8, car(30.0, 0.0))]),
            frame(1, vec![actor("b", car(10.0, 0.0), 9)], vec![det(0.7, car(11.0, 0.0))]),
        ]
    }

    #[test]
    fn ap_by_hand_with_a_false_positive_in_the_middle() {
        let frames = two_gt_three_dets();
        let curve = pr_curve(&frames, &match_frames(&frames, 0.5));
        let pr: Vec<(f64, f64)> = curve.points.iter().map(|p| (p.precision, p.recall)).collect();
        assert_eq!(pr, vec![(1.0, 0.5), (0.5, 0.5), (2.0 / 3.0, 1.0)]);
        // Envelope (1, 2/3, 2/3): AP = 0.5 * 1 + 0 * 2/3 + 0.5 * 2/3 = 5/6.
        close(average_precision(&curve), 5.0 / 6.0, "AP at 0.5");
        // At 0.7 the last detection (IoU 0.6) is a false positive: PR (1, .5), (.5, .5), (1/3, .5): AP = 0.5.
        close(average_precision(&pr_curve(&frames, &match_frames(&frames, 0.7))), 0.5, "AP at 0.7");
    }

    #[test]
    fn ignored_detections_leave_the_curve_untouched() {
        let mut frames = two_gt_three_dets();
        frames[0].actors.push(actor("hidden", car(30.0, 0.0), 0)); // the 0.8 FP now falls on an ignored actor
        let curve = pr_curve(&frames, &match_frames(&frames, 0.5));
        assert_eq!(curve.num_gt, 2);
        assert_eq!(curve.points.len(), 2, "{curve:?}");
        close(average_precision(&curve), 1.0, "AP with the FP ignored");
    }

    /// 5 GT in one frame; detections 0.9 TP, 0.8 TP, 0.7 FP, 0.6 TP, 0.5 TP, 0.4 FP.
    fn five_gt() -> Vec<FrameRecord> {
        let actors = (0..5).map(|i| actor(&format!("v{i}"), car(10.0 * i as f64, 0.0), 20)).collect();
        let dets = vec![
            det(0.9, car(0.0, 0.0)),
            det(0.8, car(10.0, 0.0)),
            det(0.7, car(0.0, 30.0)),
            det(0.6, car(20.0, 0.0)),
            det(0.5, car(30.0, 0.0)),
            det(0.4, car(0.0, -30.0)),
        ];
        vec![frame(0, actors, dets)]
    }

    #[test]
    fn operating_point_at_80_percent() {
        let frames = five_gt();
        let curve = pr_curve(&frames, &match_frames(&frames, 0.5));
        let op = operating_point(&curve, 0.8);
        assert_eq!((op.score_threshold, op.achieved_recall, op.reached), (0.5, 0.8, true), "{op:?}");
        let op = operating_point(&curve, 0.6);
        assert_eq!((op.score_threshold, op.achieved_recall, op.reached), (0.6, 0.6, true), "{op:?}");
        // 95 % is out of reach: keep everything, report the recall reached.
        let op = operating_point(&curve, 0.95);
        assert_eq!((op.score_threshold, op.achieved_recall, op.reached), (0.4, 0.8, false), "{op:?}");
    }

    #[test]
    fn tied_scores_are_taken_together() {
        let mut frames = five_gt();
        frames[0].detections[4].score = 0.4; // the 0.5 TP now ties with the 0.4 FP
        let op = operating_point(&pr_curve(&frames, &match_frames(&frames, 0.5)), 0.8);
        assert_eq!((op.score_threshold, op.achieved_recall), (0.4, 0.8), "{op:?}");
    }

    #[test]
    fn empty_inputs_are_defined() {
        let none: Vec<FrameRecord> = vec![frame(0, vec![], vec![])];
        let curve = pr_curve(&none, &match_frames(&none, 0.5));
        assert_eq!(average_precision(&curve), 0.0);
        let op = operating_point(&curve, 0.8);
        assert_eq!((op.score_threshold, op.achieved_recall, op.reached), (0.0, 0.0, false));
        let no_gt = vec![frame(0, vec![], vec![det(0.3, car(0.0, 0.0))])];
        let curve = pr_curve(&no_gt, &match_frames(&no_gt, 0.5));
        assert_eq!(average_precision(&curve), 0.0);
        assert_eq!(operating_point(&curve, 0.8).score_threshold, 0.3);
    }
}

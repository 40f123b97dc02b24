//! Greedy detection-to-ground-truth matching per frame, by BEV rotated IoU.
//!
//! Definitions (DESIGN.md, "Metric definitions"):
//! - Evaluated ground truth of a frame: its actors with `points >= 1`. Actors with no point are ignored: a
//!   detection that matches one of them is neither a true nor a false positive.
//! - Matching: per frame, detections in descending score, each to the unmatched ground-truth box of highest BEV
//!   rotated IoU if that IoU >= the threshold (greedy). `gt_id` in the records is informational and not read.
//!
//! Choices where the definition is silent:
//! - Ties: equal scores are taken in detection-index order; equal IoUs go to the lower actor index.
//! - A detection first tries the evaluated actors; only if none is left at IoU >= threshold is it checked against
//!   the ignored actors, so an ignored actor never takes a match from an evaluated one.
//! - Ignored actors are not used up: several detections may fall on the same ignored actor, and each is ignored.

use scene::OrientedBox;

use scene::rotated_iou;
use crate::records::FrameRecord;

/// What one detection turned out to be at one IoU threshold.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MatchOutcome {
    /// Matched to the evaluated actor `actors[actor]` of its frame.
    TruePositive {
        /// Index into the frame's `actors`.
        actor: usize,
    },
    /// Matched no evaluated actor and no ignored one.
    FalsePositive,
    /// Fell on the ignored actor `actors[actor]` (`points == 0`): neither true nor false positive.
    Ignored {
        /// Index into the frame's `actors`.
        actor: usize,
    },
}

/// The matching of every frame of a run at one IoU threshold.
#[derive(Debug, Clone, PartialEq)]
pub struct Matching {
    /// The IoU threshold used.
    pub iou_threshold: f64,
    /// Number of evaluated ground-truth actors over all frames.
    pub num_gt: usize,
    /// `outcomes[f][d]`: the outcome of `frames[f].detections[d]`.
    pub outcomes: Vec<Vec<MatchOutcome>>,
}

/// Detection indices of one frame in matching order: descending score, then ascending index.
pub fn score_order(frame: &FrameRecord) -> Vec<usize> {
    let mut order: Vec<usize> = (0..frame.detections.len()).collect();
    order.sort_by(|&a, &b| frame.detections[b].score.total_cmp(&frame.detections[a].score).then(a.cmp(&b)));
    order
}

/// Matches the detections of one frame at `iou_threshold`; one outcome per detection, in detection order.
pub fn match_frame(frame: &FrameRecord, iou_threshold: f64) -> Vec<MatchOutcome> {
    let actor_boxes: Vec<OrientedBox> = frame.actors.iter().map(|a| a.bbox.to_oriented_box()).collect();
    let mut taken = vec![false; frame.actors.len()];
    let mut outcomes = vec![MatchOutcome::FalsePositive; frame.detections.len()];
    for d in score_order(frame) {
        let det_box = frame.detections[d].bbox.to_oriented_box();
        // Highest IoU first; `>` keeps the lower index on ties.
        let mut best_gt: Option<(usize, f64)> = None;
        let mut best_ignored: Option<(usize, f64)> = None;
        for (a, actor) in frame.actors.iter().enumerate() {
            let iou = rotated_iou(&det_box, &actor_boxes[a]);
            if iou < iou_threshold {
                continue;
            }
            let slot = if actor.is_evaluated() {
                if taken[a] {
                    continue;
                }
                &mut best_gt
            } else {
                &mut best_ignored
            };
            if slot.is_none_or(|(_, best)| iou > best) {
                *slot = Some((a, iou));
            }
        }
        outcomes[d] = match (best_gt, best_ignored) {
            (Some((a, _)), _) => {
                taken[a] = true;
                MatchOutcome::TruePositive { actor: a }
            }
            (None, Some((a, _))) => MatchOutcome::Ignored { actor: a },
            (None, None) => MatchOutcome::FalsePositive,
        };
    }
    outcomes
}

/// Matches every frame at `iou_threshold` and counts the evaluated ground truth.
pub fn match_frames(frames: &[FrameRecord], iou_threshold: f64) -> Matching {
    Matching {
        iou_threshold,
        num_gt: frames.iter().map(|f| f.actors.iter().filter(|a| a.is_evaluated()).count()).sum(),
        outcomes: frames.iter().map(|f| match_frame(f, iou_threshold)).collect(),
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::records::{ActorRecord, BoxRecord, DetectionRecord, EgoPose};

    /// A 4 m x 2 m box at (x, y), heading 0: two of them shifted by dx along x have IoU (4 - dx) / (4 + dx).
    pub(crate) fn car(x: f64, y: f64) -> BoxRecord {
        BoxRecord { x, y, heading: 0.0, length: 4.0, width: 2.0 }
    }

    pub(crate) fn actor(id: &str, bbox: BoxRecord, points: u32) -> ActorRecord {
        ActorRecord { id: id.into(), bbox, visible: points > 0, points, in_range: true }
    }

    pub(crate) fn det(score: f64, bbox: BoxRecord) -> DetectionRecord {
        DetectionRecord { score, bbox, gt_id: None, forecast: Vec::new() }
    }

    pub(crate) fn frame(index: u64, actors: Vec<ActorRecord>, detections: Vec<DetectionRecord>) -> FrameRecord {
        FrameRecord {
            frame: index,
            t: index as f64 * 0.1,
            ego: EgoPose { x: 0.0, y: -50.0, heading: 0.0, in_junction: false },
            actors,
            detections,
        }
    }

    /// An actor outside the evaluated region is ignored like one without points: not ground truth, and a
    /// detection on it is neither true nor false positive; `in_range` is absent from old files (= inside).
    #[test]
    fn out_of_range_actors_are_ignored() {
        let mut far = actor("far", car(30.0, 0.0), 50);
        far.in_range = false;
        let f = frame(0, vec![actor("a", car(0.0, 0.0), 5), far], vec![det(0.9, car(30.0, 0.0)), det(0.8, car(0.0, 0.0))]);
        assert_eq!(match_frame(&f, 0.5), vec![MatchOutcome::Ignored { actor: 1 }, MatchOutcome::TruePositive { actor: 0 }]);
        assert_eq!(match_frames(&[f], 0.5).num_gt, 1);
        let old: ActorRecord = serde_json::from_str(r#"{"id": "v", "box": {"x": 0, "y": 0, "heading": 0, "length": 4, "width": 2}, "visible": true, "points": 3}"#).unwrap();
        assert!(old.in_range && old.is_evaluated());
        let written = serde_json::to_string(&actor("a", car(0.0, 0.0), 5)).unwrap();
        assert!(!written.contains("in_range"), "inside is the default and is not written: {written}");
    }

    #[test]
    fn greedy_in_score_order_takes_the_best_unmatched_box() {
        use MatchOutcome::*;
        // Two actors 3 m apart; the top detection sits between them, nearer actor 1.
        let f = frame(
            0,
            vec![actor("a", car(0.0, 0.0), 5), actor("b", car(3.0, 0.0), 5)],
            vec![det(0.5, car(0.2, 0.0)), det(0.9, car(2.0, 0.0)), det(0.7, car(3.1, 0.0))],
        );
        // IoU(det1, a) = 2/6, IoU(det1, b) = 3/5: det1 takes b; det2 (IoU 3.9/4.1 with b) finds b taken and has
        // IoU 0.9/7.1 with a: false positive; det0 (IoU 3.8/4.2 with a) takes a. At 0.7, det1 matches nothing.
        assert_eq!(match_frame(&f, 0.5), vec![TruePositive { actor: 0 }, TruePositive { actor: 1 }, FalsePositive]);
        assert_eq!(match_frame(&f, 0.7), vec![TruePositive { actor: 0 }, FalsePositive, TruePositive { actor: 1 }]);
    }

    #[test]
    fn ignored_actors_are_neither_true_nor_false_positives() {
        use MatchOutcome::*;
        let f = frame(
            0,
            vec![actor("seen", car(0.0, 0.0), 3), actor("hidden", car(20.0, 0.0), 0)],
            vec![det(0.9, car(20.0, 0.0)), det(0.8, car(20.2, 0.0)), det(0.7, car(0.1, 0.0)), det(0.6, car(40.0, 0.0))],
        );
        let m = match_frames(std::slice::from_ref(&f), 0.5);
        assert_eq!(m.num_gt, 1, "the hidden actor is not evaluated ground truth");
        assert_eq!(
            m.outcomes[0],
            vec![Ignored { actor: 1 }, Ignored { actor: 1 }, TruePositive { actor: 0 }, FalsePositive]
        );
    }

    #[test]
    fn equal_scores_go_in_index_order() {
        use MatchOutcome::*;
        let f = frame(0, vec![actor("a", car(0.0, 0.0), 3)], vec![det(0.8, car(0.5, 0.0)), det(0.8, car(0.0, 0.0))]);
        assert_eq!(score_order(&f), vec![0, 1]);
        assert_eq!(match_frame(&f, 0.5), vec![TruePositive { actor: 0 }, FalsePositive]);
    }
}

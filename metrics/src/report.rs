//! The `metrics.json` of a run (DESIGN.md, "File contracts") and `evaluate`, which computes it from the frames.
//!
//! Layout, exactly:
//! ```json
//! {"detection": {"ap": {"0.5": 0.0, "0.7": 0.0}, "num_gt": 0, "num_det": 0},
//!  "operating_point": {"recall": 0.8, "iou": 0.5, "score_threshold": 0.0, "achieved_recall": 0.0},
//!  "forecast": {"l2_cm": {"0s": 0.0, "1s": 0.0, "3s": 0.0}, "heading_deg": {"0s": 0.0, "1s": 0.0, "3s": 0.0},
//!               "nll": {"centroid_3s": 0.0, "heading_3s": 0.0}, "entropy": {"centroid_3s": 0.0, "heading_3s": 0.0},
//!               "num_matched": 0},
//!  "collision_permille": {"0-1s": 0.0, "0-3s": 0.0},
//!  "ego": {"collisions": 0, "progress_m": 0.0, "min_ttc_s": null}}   (+ "time_to_clear_junction_s" when known)
//! ```
//! Every number is finite: means over empty sets are 0.0 (with `num_matched` 0), rates without trajectories 0.0,
//! AP without ground truth 0.0. The same frames give the same report bit for bit (sums run in a fixed order).

use serde::{Deserialize, Serialize};

use crate::collision::collision_rates;
use crate::ego::{EgoOutcome, TtcConfig, ego_outcome};
use crate::ego_from_frames::ego_samples_from_frames;
use crate::error::MetricsError;
use crate::forecast::forecast_metrics;
use crate::matching::match_frames;
use crate::precision_recall::{PrCurve, average_precision, operating_point, pr_curve};
use crate::records::FrameRecord;
use crate::validate::validate;

/// IoU threshold of the operating point and of the forecast and collision metrics (DESIGN.md).
pub const OPERATING_IOU: f64 = 0.5;

/// IoU thresholds of the reported AP.
pub const AP_IOUS: [f64; 2] = [0.5, 0.7];

/// What `evaluate` needs beyond the frames; fields left out on read take their defaults.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct EvalConfig {
    /// Target recall of the operating point, in (0, 1]: 0.8 by default, 0.95 for ablations.
    pub recall: f64,
    /// Ego box length for the ego outcomes, metres (the records carry only the ego pose).
    pub ego_length_m: f64,
    /// Ego box width, metres.
    pub ego_width_m: f64,
    /// Time-to-collision projection.
    pub ttc: TtcConfig,
}

impl Default for EvalConfig {
    /// Recall 0.8, a 4.6 m x 1.85 m ego, TTC up to 3 s every 0.1 s.
    fn default() -> Self {
        Self { recall: 0.8, ego_length_m: 4.6, ego_width_m: 1.85, ttc: TtcConfig::default() }
    }
}

/// `metrics.json`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MetricsReport {
    /// Detection quality.
    pub detection: DetectionReport,
    /// The operating point.
    pub operating_point: OperatingPointReport,
    /// Forecast quality at the operating point.
    pub forecast: ForecastReport,
    /// Space-time collision rates at the operating point, per mille.
    pub collision_permille: CollisionReport,
    /// Closed-loop ego outcomes.
    pub ego: EgoReport,
}

/// `detection` of `metrics.json`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DetectionReport {
    /// AP at IoU 0.5 and 0.7.
    pub ap: ApReport,
    /// Evaluated ground-truth actors (points >= 1) over all frames.
    pub num_gt: usize,
    /// Detections over all frames (all scores, ignored ones included).
    pub num_det: usize,
}

/// `detection.ap`: all-point interpolated AP, in [0, 1].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ApReport {
    /// At IoU 0.5.
    #[serde(rename = "0.5")]
    pub iou_0_5: f64,
    /// At IoU 0.7.
    #[serde(rename = "0.7")]
    pub iou_0_7: f64,
}

/// `operating_point`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OperatingPointReport {
    /// Target recall.
    pub recall: f64,
    /// IoU threshold the recall is measured at.
    pub iou: f64,
    /// Detections with score >= this are kept. When the target is out of reach it is the lowest score of any
    /// detection (everything kept; 0 without detections), and `achieved_recall` < `recall` says so.
    pub score_threshold: f64,
    /// Pooled recall at that threshold.
    pub achieved_recall: f64,
}

/// Values at the horizons 0 s, 1 s, 3 s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HorizonReport {
    /// At 0 s (the detected box).
    #[serde(rename = "0s")]
    pub at_0s: f64,
    /// At 1 s.
    #[serde(rename = "1s")]
    pub at_1s: f64,
    /// At 3 s.
    #[serde(rename = "3s")]
    pub at_3s: f64,
}

/// The centre and heading laws at 3 s, nats.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LawReport {
    /// Bivariate Gaussian over the centre (per m^2).
    pub centroid_3s: f64,
    /// Von Mises over the heading (per radian).
    pub heading_3s: f64,
}

/// `forecast`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ForecastReport {
    /// Mean centre error, centimetres.
    pub l2_cm: HorizonReport,
    /// Mean absolute heading error, degrees.
    pub heading_deg: HorizonReport,
    /// Mean negative log-likelihood of the truth at 3 s.
    pub nll: LawReport,
    /// Mean entropy of the forecast laws at 3 s.
    pub entropy: LawReport,
    /// True positives at the operating point.
    pub num_matched: usize,
}

/// `collision_permille`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CollisionReport {
    /// Trajectories colliding within [0, 1 s], per mille.
    #[serde(rename = "0-1s")]
    pub within_1s: f64,
    /// Trajectories colliding within [0, 3 s], per mille.
    #[serde(rename = "0-3s")]
    pub within_3s: f64,
}

/// `ego`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EgoReport {
    /// Distinct actors the ego overlapped.
    pub collisions: usize,
    /// Path length of the ego, metres.
    pub progress_m: f64,
    /// Minimum time to collision, seconds; `null` when never.
    pub min_ttc_s: Option<f64>,
    /// Seconds from the first record until the ego's centre first leaves a junction it was in (records'
    /// `ego.in_junction` going from true to false); absent when it never was in one or never left it (so a
    /// run without junctions keeps DESIGN.md's layout exactly).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_to_clear_junction_s: Option<f64>,
}

impl EgoReport {
    fn new(o: EgoOutcome, frames: &[FrameRecord]) -> Self {
        Self { collisions: o.collisions, progress_m: o.progress_m, min_ttc_s: o.min_ttc_s, time_to_clear_junction_s: time_to_clear_junction(frames) }
    }
}

/// See [`EgoReport::time_to_clear_junction_s`].
pub fn time_to_clear_junction(frames: &[FrameRecord]) -> Option<f64> {
    let t0 = frames.first()?.t;
    frames.windows(2).find(|w| w[0].ego.in_junction && !w[1].ego.in_junction).map(|w| w[1].t - t0)
}

fn check_config(cfg: &EvalConfig) -> Result<(), MetricsError> {
    let bad = |field, value, expected| Err(MetricsError::InvalidConfig { field, value, expected });
    if !(cfg.recall > 0.0 && cfg.recall <= 1.0) {
        return bad("recall", cfg.recall, "a number in (0, 1]");
    }
    if !(cfg.ego_length_m.is_finite() && cfg.ego_length_m > 0.0) {
        return bad("ego_length_m", cfg.ego_length_m, "a finite number > 0");
    }
    if !(cfg.ego_width_m.is_finite() && cfg.ego_width_m > 0.0) {
        return bad("ego_width_m", cfg.ego_width_m, "a finite number > 0");
    }
    Ok(())
}

/// Validates the frames and the configuration, then computes every metric of `metrics.json`.
///
/// The ego block comes from the records alone (see [`ego_samples_from_frames`]): `progress_m` from the ego poses,
/// `collisions` and `min_ttc_s` from the actor boxes against an ego box of `cfg.ego_length_m` x `cfg.ego_width_m`
/// with finite-difference speeds. A harness with the true ego size and speeds can call
/// [`ego_outcome`](crate::ego_outcome) itself and replace `ego`.
pub fn evaluate(frames: &[FrameRecord], cfg: &EvalConfig) -> Result<MetricsReport, MetricsError> {
    validate(frames)?;
    check_config(cfg)?;
    let matching = AP_IOUS.map(|iou| match_frames(frames, iou));
    let curves = [pr_curve(frames, &matching[0]), pr_curve(frames, &matching[1])];
    let op = operating_point(&curves[0], cfg.recall);
    let fc = forecast_metrics(frames, &matching[0], op.score_threshold);
    let collisions = collision_rates(frames, op.score_threshold);
    let ego = ego_outcome(&ego_samples_from_frames(frames, cfg.ego_length_m, cfg.ego_width_m), &cfg.ttc)?;
    let [h0, h1, h3] = fc.horizons;
    Ok(MetricsReport {
        detection: DetectionReport {
            ap: ApReport { iou_0_5: average_precision(&curves[0]), iou_0_7: average_precision(&curves[1]) },
            num_gt: matching[0].num_gt,
            num_det: frames.iter().map(|f| f.detections.len()).sum(),
        },
        operating_point: OperatingPointReport {
            recall: cfg.recall,
            iou: OPERATING_IOU,
            score_threshold: op.score_threshold,
            achieved_recall: op.achieved_recall,
        },
        forecast: ForecastReport {
            l2_cm: HorizonReport { at_0s: h0.l2_cm, at_1s: h1.l2_cm, at_3s: h3.l2_cm },
            heading_deg: HorizonReport { at_0s: h0.heading_deg, at_1s: h1.heading_deg, at_3s: h3.heading_deg },
            nll: LawReport { centroid_3s: fc.nll_centroid_3s, heading_3s: fc.nll_heading_3s },
            entropy: LawReport { centroid_3s: fc.entropy_centroid_3s, heading_3s: fc.entropy_heading_3s },
            num_matched: fc.num_matched,
        },
        collision_permille: CollisionReport { within_1s: collisions.permille_1s, within_3s: collisions.permille_3s },
        ego: EgoReport::new(ego, frames),
    })
}

/// Validates the frames, matches them at `iou_threshold` and returns the pooled PR curve (for plots; `evaluate`
/// computes its own).
pub fn pr_curve_at_iou(frames: &[FrameRecord], iou_threshold: f64) -> Result<PrCurve, MetricsError> {
    validate(frames)?;
    if !(iou_threshold > 0.0 && iou_threshold <= 1.0) {
        return Err(MetricsError::InvalidConfig {
            field: "iou_threshold",
            value: iou_threshold,
            expected: "a number in (0, 1]",
        });
    }
    Ok(pr_curve(frames, &match_frames(frames, iou_threshold)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::records::EgoPose;

    fn at(t: f64, in_junction: bool) -> FrameRecord {
        FrameRecord { frame: (t * 10.0).round() as u64, t, ego: EgoPose { x: t, y: 0.0, heading: 0.0, in_junction }, actors: vec![], detections: vec![] }
    }

    #[test]
    fn time_to_clear_is_the_first_exit_after_being_inside() {
        let run = |flags: &[bool]| time_to_clear_junction(&flags.iter().enumerate().map(|(i, &j)| at(10.0 + i as f64 * 0.1, j)).collect::<Vec<_>>());
        assert_eq!(run(&[false, false, true, true, false, true, false]), Some((10.0 + 4.0 * 0.1) - 10.0));
        assert_eq!(run(&[true, false]), Some((10.0 + 0.1) - 10.0));
        // Never inside, or never out again: no time.
        assert_eq!(run(&[false, false, false]), None);
        assert_eq!(run(&[false, true, true]), None);
        assert_eq!(run(&[]), None);
    }
}

//! Scoring of interplay runs: rotated IoU, detection AP, forecast errors, NLL, entropy, space-time collision
//! rate, ego outcomes. Pure functions over `frames.jsonl` records; no I/O.
//!
//! [`evaluate`] turns the records of a run ([`FrameRecord`], world frame) into its `metrics.json`
//! ([`MetricsReport`]); the steps are public for plots and other tools:
//! [`validate`] -> [`match_frames`] -> [`pr_curve`] -> [`average_precision`], [`operating_point`] ->
//! [`forecast_metrics`], [`collision_rates`]; [`ego_outcome`] for the ego. Each module's docs quote the
//! definition it implements (DESIGN.md, "Metric definitions") and name the choices made where it is silent.

mod bessel;
mod box_errors;
mod by_points;
mod by_speed;
mod collision;
mod compare;
mod distributions;
mod ego;
mod ego_from_frames;
mod error;
mod forecast;

mod matching;
mod overlap;
mod precision_recall;
mod records;
mod report;
mod validate;

pub use bessel::{i1_over_i0, log_i0, log_i0e};
pub use box_errors::{AtIou07, BoxErrors, MOTION_MIN_POINTS, MotionGroup, OBLIQUE_DEG, SignedSpread, Spread, box_errors, is_oblique};
pub use by_points::{POINTS_BUCKETS, PointsBucket, SubsetDetection, detection_by_points, detection_where};
pub use by_speed::{CV_LAG_S, ForecastBySpeed, SPEED_BUCKETS_MPS, SpeedBucket, forecast_by_speed};
pub use collision::{
    COLLISION_HORIZONS_S, CollisionRates, FrameCollisions, TrajectoryCollision, collision_counts, collision_rates,
    first_collision_times,
};
pub use compare::{BootstrapConfig, Comparison, RunDraws, RunItems, SpeedRange, Statistic, blocks, compare, compare_groups, frames_digest, run_items, run_items_at_speed};
pub use distributions::{gaussian_entropy, gaussian_nll, von_mises_entropy, von_mises_nll};
pub use ego::{EgoOutcome, EgoSample, MovingBox, TtcConfig, ego_outcome, time_to_collision};
pub use ego_from_frames::ego_samples_from_frames;
pub use error::{Item, Location, MetricsError};
pub use forecast::{
    ForecastMetrics, ForecastPair, HORIZONS_S, HorizonErrors, TIME_TOLERANCE_S, forecast_metrics, forecast_pairs, frame_at,
    step_at,
};
pub use scene::{intersection_area, rotated_iou};
pub use matching::{MatchOutcome, Matching, match_frame, match_frames, score_order};
pub use overlap::{OVERLAP_TOLERANCE_M, bounding_radius, boxes_overlap, separation};
pub use precision_recall::{
    OperatingPoint, PrCurve, PrPoint, average_precision, operating_point, pooled_order, pr_curve,
};
pub use records::{ActorRecord, BoxRecord, DetectionRecord, EgoPose, ForecastStep, FrameRecord, parse_frames_jsonl};
pub use report::{
    AP_IOUS, ApReport, CollisionReport, DetectionReport, EgoReport, EvalConfig, ForecastReport, HorizonReport,
    LawReport, MetricsReport, OPERATING_IOU, OperatingPointReport, evaluate, pr_curve_at_iou,
};
pub use validate::validate;

//! Forecast quality over the true positives at the operating point: L2 and heading errors at 0 s, 1 s and 3 s,
//! and the NLL and entropy of the 3 s forecast laws.
//!
//! Definitions (DESIGN.md, "Metric definitions"):
//! - L2 at horizon h: over true positives at the operating point, the mean distance in cm between the forecast
//!   mean at t = h (the forecast entry whose `t` equals h) and the matched actor's true centre h seconds later (the
//!   same id in the frame at t + h; a pair whose actor is gone by then is skipped for that horizon). At 0 s: the
//!   detection's box centre against the actor's centre now. Heading error the same, in degrees,
//!   |wrap(eta - true heading)|, and the box heading at 0 s.
//! - NLL and entropy at 3 s: means over the same true positives, of the bivariate Gaussian (mu, sigma_x, sigma_y,
//!   rho) at the true position and of the Von Mises (eta, kappa) at the true heading.
//!
//! Choices where the definition is silent:
//! - Times match within [`TIME_TOLERANCE_S`] (the frame at t + h, the forecast entry at h), as frame and step
//!   times are sums of 0.1 s steps. A pair whose run ends before t + h, or whose forecast has no entry at h, is
//!   skipped for that horizon like a pair whose actor is gone.
//! - NLL and entropy at 3 s are taken over exactly the pairs of the 3 s L2 (so they are comparable).
//! - A mean over no pair is 0.0 (with its count 0), never NaN.
//! - Sums run in frame, then detection order, so the same input gives the same bits.

use scene::wrap_angle;

use crate::distributions::{gaussian_entropy, gaussian_nll, von_mises_entropy, von_mises_nll};
use crate::matching::{MatchOutcome, Matching};
use crate::records::{ActorRecord, ForecastStep, FrameRecord};

/// Horizons at which errors are reported, seconds.
pub const HORIZONS_S: [f64; 3] = [0.0, 1.0, 3.0];

/// Tolerance when matching a frame time or a forecast step time to a wanted time, seconds.
pub const TIME_TOLERANCE_S: f64 = 1e-3;

/// The horizon of the NLL and entropy, seconds.
const LAW_HORIZON_S: f64 = 3.0;

/// Errors at one horizon.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HorizonErrors {
    /// The horizon, seconds.
    pub horizon_s: f64,
    /// Mean centre error, centimetres.
    pub l2_cm: f64,
    /// Mean absolute heading error, degrees, in [0, 180].
    pub heading_deg: f64,
    /// Pairs the means are over.
    pub num_pairs: usize,
}

/// Forecast metrics of a run at one operating point.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ForecastMetrics {
    /// Errors at 0 s, 1 s and 3 s ([`HORIZONS_S`]).
    pub horizons: [HorizonErrors; 3],
    /// Mean Gaussian NLL of the true centre at 3 s, nats (density per m^2).
    pub nll_centroid_3s: f64,
    /// Mean Von Mises NLL of the true heading at 3 s, nats (density per radian).
    pub nll_heading_3s: f64,
    /// Mean Gaussian entropy at 3 s, nats.
    pub entropy_centroid_3s: f64,
    /// Mean Von Mises entropy at 3 s, nats.
    pub entropy_heading_3s: f64,
    /// True positives at the operating point (the 0 s pairs).
    pub num_matched: usize,
}

/// Running mean that is 0.0 over nothing.
#[derive(Default, Clone, Copy)]
struct Mean {
    sum: f64,
    n: usize,
}

impl Mean {
    fn add(&mut self, v: f64) {
        self.sum += v;
        self.n += 1;
    }

    fn value(&self) -> f64 {
        if self.n == 0 { 0.0 } else { self.sum / self.n as f64 }
    }
}

/// The frame whose time is `t_s` within [`TIME_TOLERANCE_S`]; frames are in increasing time (validated).
pub fn frame_at(frames: &[FrameRecord], t_s: f64) -> Option<&FrameRecord> {
    let i = frames.partition_point(|f| f.t < t_s - TIME_TOLERANCE_S);
    frames.get(i).filter(|f| (f.t - t_s).abs() <= TIME_TOLERANCE_S)
}

/// The forecast entry whose `t` is `h_s` within [`TIME_TOLERANCE_S`].
pub fn step_at(forecast: &[ForecastStep], h_s: f64) -> Option<&ForecastStep> {
    forecast.iter().find(|s| (s.t - h_s).abs() <= TIME_TOLERANCE_S)
}

fn find_actor<'a>(frame: &'a FrameRecord, id: &str) -> Option<&'a ActorRecord> {
    frame.actors.iter().find(|a| a.id == id)
}

/// One true positive at the operating point with its errors at each of [`HORIZONS_S`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForecastPair {
    /// Index of the frame in the run.
    pub frame: usize,
    /// Index of the matched actor in that frame's `actors`.
    pub actor: usize,
    /// Index of the true-positive detection in that frame's `detections`.
    pub detection: usize,
    /// Centre error at each horizon, cm; `None` where the pair has no truth or no forecast entry at it.
    pub l2_cm: [Option<f64>; 3],
    /// Absolute heading error at each horizon, degrees; `None` exactly where `l2_cm` is.
    pub heading_deg: [Option<f64>; 3],
    /// At 3 s: Gaussian NLL, Von Mises NLL, Gaussian entropy, Von Mises entropy; `None` where `l2_cm[2]` is.
    pub laws_3s: Option<[f64; 4]>,
}

/// The true positives of `matching` (at the operating point's IoU, computed from the same `frames`) with score >=
/// `score_threshold`, in frame, then detection order, each with its errors: the items [`forecast_metrics`]
/// averages (and a bootstrap resamples).
pub fn forecast_pairs(frames: &[FrameRecord], matching: &Matching, score_threshold: f64) -> Vec<ForecastPair> {
    let mut pairs = Vec::new();
    for (f, frame) in frames.iter().enumerate() {
        let Some(outcomes) = matching.outcomes.get(f) else { continue };
        for (detection, (det, outcome)) in frame.detections.iter().zip(outcomes).enumerate() {
            let MatchOutcome::TruePositive { actor } = *outcome else { continue };
            let Some(now) = frame.actors.get(actor) else { continue };
            if det.score < score_threshold {
                continue;
            }
            let b = &det.bbox;
            let mut pair = ForecastPair { frame: f, actor, detection, l2_cm: [None; 3], heading_deg: [None; 3], laws_3s: None };
            pair.l2_cm[0] = Some(100.0 * (b.x - now.bbox.x).hypot(b.y - now.bbox.y));
            pair.heading_deg[0] = Some(wrap_angle(b.heading - now.bbox.heading).abs().to_degrees());
            for (k, &h) in HORIZONS_S.iter().enumerate().skip(1) {
                let Some(step) = step_at(&det.forecast, h) else { continue };
                let Some(truth) = frame_at(frames, frame.t + h).and_then(|later| find_actor(later, &now.id)) else {
                    continue;
                };
                let t = &truth.bbox;
                pair.l2_cm[k] = Some(100.0 * (step.mu_x - t.x).hypot(step.mu_y - t.y));
                pair.heading_deg[k] = Some(wrap_angle(step.eta - t.heading).abs().to_degrees());
                if h == LAW_HORIZON_S {
                    pair.laws_3s = Some([
                        gaussian_nll(step.mu_x, step.mu_y, step.sigma_x, step.sigma_y, step.rho, t.x, t.y),
                        von_mises_nll(step.eta, step.kappa, t.heading),
                        gaussian_entropy(step.sigma_x, step.sigma_y, step.rho),
                        von_mises_entropy(step.kappa),
                    ]);
                }
            }
            pairs.push(pair);
        }
    }
    pairs
}

/// Forecast metrics over the true positives of `matching` (at the operating point's IoU, computed from the same
/// `frames`) with score >= `score_threshold`: the means of [`forecast_pairs`].
pub fn forecast_metrics(frames: &[FrameRecord], matching: &Matching, score_threshold: f64) -> ForecastMetrics {
    let mut l2 = [Mean::default(); 3];
    let mut heading = [Mean::default(); 3];
    let mut laws = [Mean::default(); 4];
    for pair in forecast_pairs(frames, matching, score_threshold) {
        for k in 0..3 {
            if let (Some(e), Some(h)) = (pair.l2_cm[k], pair.heading_deg[k]) {
                l2[k].add(e);
                heading[k].add(h);
            }
        }
        if let Some(v) = pair.laws_3s {
            for (m, x) in laws.iter_mut().zip(v) {
                m.add(x);
            }
        }
    }
    let horizon = |k: usize| HorizonErrors {
        horizon_s: HORIZONS_S[k],
        l2_cm: l2[k].value(),
        heading_deg: heading[k].value(),
        num_pairs: l2[k].n,
    };
    ForecastMetrics {
        horizons: [horizon(0), horizon(1), horizon(2)],
        nll_centroid_3s: laws[0].value(),
        nll_heading_3s: laws[1].value(),
        entropy_centroid_3s: laws[2].value(),
        entropy_heading_3s: laws[3].value(),
        num_matched: l2[0].n,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::matching::match_frames;
    use crate::matching::tests::{actor, car, det, frame};
    use crate::records::{BoxRecord, DetectionRecord};

    fn step(t: f64, mu_x: f64, mu_y: f64, eta: f64) -> ForecastStep {
        ForecastStep { t, mu_x, mu_y, sigma_x: 0.5, sigma_y: 0.8, rho: 0.2, eta, kappa: 25.0 }
    }

    /// Frames 0..=40 at 0.1 s; actor "v" drives east at 10 m/s from x = 0; actor "w" leaves after frame 15.
    /// Frame 0 holds a detection of each plus a low-score one of "v".
    fn run() -> Vec<FrameRecord> {
        let mut frames: Vec<FrameRecord> = (0..=40)
            .map(|i| {
                let t = i as f64 * 0.1;
                let mut actors = vec![actor("v", car(10.0 * t, 0.0), 30)];
                if i <= 15 {
                    actors.push(actor("w", car(0.0, 20.0), 30));
                }
                frame(i, actors, vec![])
            })
            .collect();
        let forecast = (1..=30)
            .map(|k| {
                let t = k as f64 * 0.1;
                // Off by (0.3 m, 0.4 m) and 0.1 rad at 3 s, by 0.3 m in y and -0.2 rad at 1 s, exact otherwise.
                match k {
                    10 => step(t, 10.0, 0.3, -0.2),
                    30 => step(t, 30.3, 0.4, 0.1),
                    _ => step(t, 10.0 * t, 0.0, 0.0),
                }
            })
            .collect();
        let v_box = BoxRecord { x: 0.06, y: -0.08, heading: 0.05, length: 4.0, width: 2.0 };
        frames[0].detections = vec![
            DetectionRecord { score: 0.9, bbox: v_box, gt_id: Some("v".into()), forecast },
            det(0.8, car(0.0, 20.0)),
            det(0.1, car(0.0, 0.0)),
        ];
        frames
    }

    #[test]
    fn errors_at_each_horizon_by_hand() {
        let frames = run();
        let m = forecast_metrics(&frames, &match_frames(&frames, 0.5), 0.5);
        assert_eq!(m.num_matched, 2, "the 0.1 detection is below the threshold (and a duplicate)");
        let [h0, h1, h3] = m.horizons;
        // 0 s: detection v off by (0.06, -0.08) = 10 cm and 0.05 rad; detection w exact.
        assert_eq!(h0.num_pairs, 2);
        assert!((h0.l2_cm - 5.0).abs() < 1e-9, "{h0:?}");
        assert!((h0.heading_deg - 0.05_f64.to_degrees() / 2.0).abs() < 1e-9, "{h0:?}");
        // 1 s and 3 s: only v (w has no forecast entries, and is gone by 3 s anyway).
        assert_eq!((h1.num_pairs, h3.num_pairs), (1, 1));
        assert!((h1.l2_cm - 30.0).abs() < 1e-9 && (h1.heading_deg - 0.2_f64.to_degrees()).abs() < 1e-9, "{h1:?}");
        assert!((h3.l2_cm - 50.0).abs() < 1e-9 && (h3.heading_deg - 0.1_f64.to_degrees()).abs() < 1e-9, "{h3:?}");
        let s = step(3.0, 30.3, 0.4, 0.1);
        assert_eq!(m.nll_centroid_3s, gaussian_nll(30.3, 0.4, s.sigma_x, s.sigma_y, s.rho, 30.0, 0.0));
        assert_eq!(m.nll_heading_3s, von_mises_nll(0.1, 25.0, 0.0));
        assert_eq!(m.entropy_centroid_3s, gaussian_entropy(0.5, 0.8, 0.2));
        assert_eq!(m.entropy_heading_3s, von_mises_entropy(25.0));
    }

    #[test]
    fn pairs_without_a_future_are_skipped_and_empty_means_are_zero() {
        let mut frames = run();
        frames.truncate(25); // the run ends at 2.4 s: no truth at 3 s
        let m = forecast_metrics(&frames, &match_frames(&frames, 0.5), 0.5);
        assert_eq!((m.horizons[1].num_pairs, m.horizons[2].num_pairs), (1, 0));
        assert_eq!((m.horizons[2].l2_cm, m.nll_centroid_3s, m.entropy_heading_3s), (0.0, 0.0, 0.0));
        let m = forecast_metrics(&frames, &match_frames(&frames, 0.5), 0.95);
        assert_eq!(
            m,
            ForecastMetrics {
                horizons: [
                    HorizonErrors { horizon_s: 0.0, ..Default::default() },
                    HorizonErrors { horizon_s: 1.0, ..Default::default() },
                    HorizonErrors { horizon_s: 3.0, ..Default::default() },
                ],
                ..Default::default()
            }
        );
    }

    #[test]
    fn heading_errors_wrap() {
        let mut frames = run();
        frames[0].detections[0].bbox.heading = std::f64::consts::PI * 2.0 - 0.05; // = -0.05 rad
        let m = forecast_metrics(&frames, &match_frames(&frames, 0.5), 0.5);
        assert!((m.horizons[0].heading_deg - 0.05_f64.to_degrees() / 2.0).abs() < 1e-9, "{:?}", m.horizons[0]);
    }
}

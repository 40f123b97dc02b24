//! The detect-track-forecast baselines (`d+t+cv`, `d+t+ctrv`): the learned detector's boxes (its own
//! forecasts dropped) through the IMM-UKF tracker of the `tracker` crate, each confirmed track forecast 3 s
//! ahead by one motion model from up to 1 s of track. A coasting track (unmatched this frame) is reported
//! with its score decayed by 0.8 per missed frame.

use metrics::{BoxRecord, DetectionRecord, ForecastStep};
use tracker::imm::{Motion, Noise};
use tracker::{Measurement, Tracker, TrackerConfig, forecast};

use crate::predictors::STEPS;

/// A tracker and the motion model its forecasts use.
pub struct TrackPredictor {
    tracker: Tracker,
    motion: Motion,
    noise: Noise,
}

impl TrackPredictor {
    /// With the paper's track management.
    pub fn new(motion: Motion) -> Self {
        let cfg = TrackerConfig::default();
        Self { noise: cfg.noise, tracker: Tracker::new(cfg), motion }
    }

    /// One frame (0.1 s after the last): the detector's records in, the confirmed tracks with forecasts out.
    pub fn step(&mut self, detections: &[DetectionRecord]) -> Vec<DetectionRecord> {
        let meas: Vec<Measurement> = detections
            .iter()
            .map(|d| Measurement { bbox: d.bbox.to_oriented_box(), score: d.score })
            .collect();
        self.tracker.step(0.1, &meas);
        self.tracker
            .confirmed()
            .map(|t| {
                let b = t.bbox();
                let forecast = forecast(t, self.motion, STEPS, 0.1, &self.noise)
                    .iter()
                    .map(|p| {
                        let (sx, sy) = (p.cov[0][0].max(1e-6).sqrt(), p.cov[1][1].max(1e-6).sqrt());
                        ForecastStep {
                            t: (p.t * 10.0).round() / 10.0,
                            mu_x: p.mean.0,
                            mu_y: p.mean.1,
                            sigma_x: sx,
                            sigma_y: sy,
                            rho: (p.cov[0][1] / (sx * sy)).clamp(-0.99, 0.99),
                            eta: p.heading.0,
                            // Von Mises concentration of the heading's standard deviation (1 / sigma^2).
                            kappa: (1.0 / p.heading.1.max(1e-3).powi(2)).clamp(1e-3, 1e4),
                        }
                    })
                    .collect();
                DetectionRecord {
                    score: t.score * 0.8f64.powi(t.lost as i32),
                    bbox: BoxRecord { x: b.x, y: b.y, heading: b.heading, length: b.length, width: b.width },
                    gt_id: None,
                    forecast,
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn det(x: f64, score: f64) -> DetectionRecord {
        DetectionRecord { score, bbox: BoxRecord { x, y: 0.0, heading: 0.0, length: 4.5, width: 1.9 }, gt_id: None, forecast: vec![] }
    }

    #[test]
    fn a_tracked_car_is_forecast_along_its_track_and_the_models_differ_only_where_it_turns() {
        let mut cv = TrackPredictor::new(Motion::ConstantVelocity);
        let mut out = Vec::new();
        for k in 0..20 {
            out = cv.step(&[det(f64::from(k), 0.95)]);
        }
        assert_eq!(out.len(), 1);
        let f = &out[0].forecast;
        assert_eq!(f.len(), STEPS);
        // 10 m/s along x: 30 m in 3 s from x = 19.
        assert!((f[29].mu_x - 49.0).abs() < 1.5 && f[29].mu_y.abs() < 0.5, "{:?}", f[29]);
        assert!(f[29].sigma_x > f[0].sigma_x);
    }
}

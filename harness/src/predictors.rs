//! Predictors that need no learning, each what its name says and measured beside the model:
//! - `const-velocity`: perfect perception of what the LiDAR sees (the ground-truth boxes of actors with at
//!   least one point now, score 1) and a straight-line future at the current speed along the heading, with a
//!   fixed uncertainty that grows with the horizon. No interaction.
//! - `oracle`: the same detections and the true future poses, with a tight law: the sanity floor.

use std::collections::BTreeMap;

use metrics::{BoxRecord, DetectionRecord, ForecastStep};
use scene::{ActorState, SceneFrame};

/// Forecast steps: 0.1 s to 3.0 s.
pub const STEPS: usize = 30;
const DT_S: f64 = 0.1;

/// Which predictor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Predictor {
    /// The full model (the committed checkpoint models/spagnn_cpu, or --checkpoint).
    Spagnn,
    /// Ablation: feature indexing at the anchor + MLP (models/mlp_cpu).
    Mlp,
    /// Ablation: Rotated RoI Align + CNN_R + MLP (models/mlp_rroi_cpu).
    MlpRroi,
    /// Ablation: GNN without spatial awareness (models/gnn_cpu).
    Gnn,
    /// Ablation: GNN with global boxes (models/gnn_global_boxes_cpu).
    GnnGlobalBoxes,
    /// Ablation: GNN with relative boxes (models/gnn_relative_boxes_cpu).
    GnnRelativeBoxes,
    /// End-to-end Social LSTM on our backbone (models/e2e_slstm_cpu).
    E2eSlstm,
    /// End-to-end Convolutional Social Pooling on our backbone (models/e2e_csp_cpu).
    E2eCsp,
    /// End-to-end CAR-Net on our backbone (models/e2e_carnet_cpu).
    E2eCarnet,
    /// Ground-truth boxes of the actors the LiDAR sees, straight-line future.
    ConstVelocity,
    /// Ground-truth boxes of the actors the LiDAR sees, their true future.
    Oracle,
    /// Detect-track-forecast: the spagnn checkpoint's detections, the IMM-UKF tracker, a constant-velocity
    /// forecast of each track.
    #[value(name = "d+t+cv")]
    #[serde(rename = "d+t+cv")]
    DtCv,
    /// Detect-track-forecast with a constant-turn-rate forecast.
    #[value(name = "d+t+ctrv")]
    #[serde(rename = "d+t+ctrv")]
    DtCtrv,
}

/// The predictors that need no model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Baseline {
    /// Ground-truth boxes, straight-line future.
    ConstVelocity,
    /// Ground-truth boxes, true future.
    Oracle,
}

impl Predictor {
    /// The model variant a learned predictor runs (`None` for the baselines).
    pub fn variant(self) -> Option<spagnn::Variant> {
        use spagnn::Variant as V;
        Some(match self {
            // The tracking baselines run the full model's detector.
            Predictor::Spagnn | Predictor::DtCv | Predictor::DtCtrv => V::Spagnn,
            Predictor::Mlp => V::Mlp,
            Predictor::MlpRroi => V::MlpRroi,
            Predictor::Gnn => V::Gnn,
            Predictor::GnnGlobalBoxes => V::GnnGlobalBoxes,
            Predictor::GnnRelativeBoxes => V::GnnRelativeBoxes,
            Predictor::E2eSlstm => V::E2eSlstm,
            Predictor::E2eCsp => V::E2eCsp,
            Predictor::E2eCarnet => V::E2eCarnet,
            Predictor::ConstVelocity | Predictor::Oracle => return None,
        })
    }

    /// The baseline a non-learned predictor is.
    pub fn baseline(self) -> Option<Baseline> {
        match self {
            Predictor::ConstVelocity => Some(Baseline::ConstVelocity),
            Predictor::Oracle => Some(Baseline::Oracle),
            _ => None,
        }
    }

    /// The tracker's forecasting model, for the detect-track-forecast baselines.
    pub fn track_motion(self) -> Option<tracker::imm::Motion> {
        match self {
            Predictor::DtCv => Some(tracker::imm::Motion::ConstantVelocity),
            Predictor::DtCtrv => Some(tracker::imm::Motion::ConstantTurnRate),
            _ => None,
        }
    }

    /// The committed checkpoint of a learned predictor: `models/<variant>_cpu`.
    pub fn default_checkpoint(self) -> Option<std::path::PathBuf> {
        self.variant().map(|v| traffic::pyenv::project_root().join("models").join(format!("{}_cpu", v.name())))
    }
}

/// The constant-velocity baseline's law: along-track sigma 0.2 m + 1.0 m/s, cross-track 0.2 m + 0.25 m/s,
/// heading concentration 50 / (1 + 2 t). Fixed, documented, not fitted.
fn cv_law(t: f64) -> (f64, f64, f64) {
    (0.2 + 1.0 * t, 0.2 + 0.25 * t, 50.0 / (1.0 + 2.0 * t))
}

/// A box record of an actor.
pub fn box_record(a: &ActorState) -> BoxRecord {
    BoxRecord { x: a.bbox.x, y: a.bbox.y, heading: a.bbox.heading, length: a.bbox.length, width: a.bbox.width }
}

/// Rotates an along/cross-track standard deviation pair into world sigma_x, sigma_y and rho.
fn world_law(heading: f64, along: f64, cross: f64) -> (f64, f64, f64) {
    let (s, c) = heading.sin_cos();
    let sxx = c * c * along * along + s * s * cross * cross;
    let syy = s * s * along * along + c * c * cross * cross;
    let sxy = c * s * (along * along - cross * cross);
    let (sx, sy) = (sxx.sqrt(), syy.sqrt());
    (sx, sy, (sxy / (sx * sy)).clamp(-0.999, 0.999))
}

/// Step `s` (1-based, at `s x 0.1` s) of a baseline's forecast from the pose `now` (x, y, heading) at `speed`:
/// const-velocity along the heading with [`cv_law`]; the oracle at `future()` (`None`: unknown, which ends the
/// forecast) with its tight law. One law for the closed loop ([`predict`]) and `validate --baseline`
/// ([`predict_targets`]).
fn baseline_step(baseline: Baseline, s: usize, now: [f64; 3], speed: f64, future: impl FnOnce() -> Option<[f64; 3]>) -> Option<ForecastStep> {
    let t = s as f64 * DT_S;
    let t_rounded = (t * 10.0).round() / 10.0;
    let [x, y, heading] = now;
    Some(match baseline {
        Baseline::ConstVelocity => {
            let (along, cross, kappa) = cv_law(t);
            let (sigma_x, sigma_y, rho) = world_law(heading, along, cross);
            ForecastStep { t: t_rounded, mu_x: x + heading.cos() * speed * t, mu_y: y + heading.sin() * speed * t, sigma_x, sigma_y, rho, eta: heading, kappa }
        }
        Baseline::Oracle => {
            let [fx, fy, fh] = future()?;
            ForecastStep { t: t_rounded, mu_x: fx, mu_y: fy, sigma_x: 0.05, sigma_y: 0.05, rho: 0.0, eta: fh, kappa: 1000.0 }
        }
    })
}

/// Detections with forecasts for `frames[k]`, seen actors only (`points[i] >= 1` for `frames[k].actors[i]`).
/// `frames` must reach 3 s past `k` for the oracle (absent futures end its forecast early).
pub fn predict(predictor: Baseline, frames: &[SceneFrame], k: usize, points: &[u32]) -> Vec<DetectionRecord> {
    let frame = &frames[k];
    let future: Vec<BTreeMap<&str, &ActorState>> = (1..=STEPS)
        .map(|s| frames.get(k + s).map(|f| f.actors.iter().map(|a| (a.id.as_str(), a)).collect()).unwrap_or_default())
        .collect();
    frame
        .actors
        .iter()
        .zip(points)
        .filter(|(_, p)| **p >= 1)
        .map(|(a, _)| {
            let b = &a.bbox;
            let forecast = (1..=STEPS)
                .map_while(|s| {
                    let future = || future[s - 1].get(a.id.as_str()).map(|f| [f.bbox.x, f.bbox.y, f.bbox.heading]);
                    baseline_step(predictor, s, [b.x, b.y, b.heading], a.speed, future)
                })
                .collect();
            DetectionRecord { score: 1.0, bbox: box_record(a), gt_id: Some(a.id.clone()), forecast }
        })
        .collect()
}

/// The baselines on a training set's sample (`harness validate --baseline`): each target's ground-truth box as a
/// detection of score 1 with the baseline's forecast, in the sample's BEV frame, so that the frames match a
/// model's `validate --oracle-boxes` run box for box. `const-velocity` moves the box along its heading at its
/// speed (0 where unknown, as in a sequence's first frame) with [`predict`]'s law; `oracle` takes the true
/// future, ending where it is unknown, with its tight law.
pub fn predict_targets(baseline: Baseline, targets: &[spagnn::ActorTarget]) -> Vec<spagnn::DetectionForecast> {
    targets
        .iter()
        .map(|a| {
            let b = a.bbox;
            let now = [b.x, b.y, b.heading].map(f64::from);
            let forecast = (1..=STEPS)
                .map_while(|s| {
                    let future = || a.future.get(s - 1).copied().flatten().map(|p| p.map(f64::from));
                    let f = baseline_step(baseline, s, now, f64::from(a.speed_mps.unwrap_or(0.0)), future)?;
                    Some(spagnn::ForecastStep {
                        t: f.t as f32,
                        mu_x: f.mu_x as f32,
                        mu_y: f.mu_y as f32,
                        sigma_x: f.sigma_x as f32,
                        sigma_y: f.sigma_y as f32,
                        rho: f.rho as f32,
                        eta: f.eta as f32,
                        kappa: f.kappa as f32,
                    })
                })
                .collect();
            spagnn::DetectionForecast { detection: spagnn::Detection { score: 1.0, bbox: b }, forecast }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn world_law_of_an_axis_aligned_track_is_diagonal() {
        let (sx, sy, rho) = world_law(0.0, 2.0, 0.5);
        assert!((sx - 2.0).abs() < 1e-12 && (sy - 0.5).abs() < 1e-12 && rho.abs() < 1e-12);
        let (sx, sy, rho) = world_law(std::f64::consts::FRAC_PI_2, 2.0, 0.5);
        assert!((sx - 0.5).abs() < 1e-9 && (sy - 2.0).abs() < 1e-9 && rho.abs() < 1e-9, "{sx} {sy} {rho}");
        let (_, _, rho) = world_law(std::f64::consts::FRAC_PI_4, 2.0, 0.5);
        assert!(rho > 0.8, "a diagonal track correlates x and y: rho {rho}");
    }
}

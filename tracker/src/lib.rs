//! The detect-track-forecast baseline of the paper's Table I ("tracking-based baselines"): detections
//! filtered by score, matched to tracks by IoU with the Hungarian algorithm, each track an Interacting
//! Multiple Model of unscented Kalman filters (constant velocity and constant turn rate), with the paper's
//! track management: detections below 0.5 dropped, a lost track kept 9 cycles, a track born at once from a
//! detection above 0.9 and otherwise after 3 consecutive matches. Forecasts extrapolate the track's state
//! with either model, their uncertainty the filter's covariance propagated ahead.

pub mod hungarian;
pub mod imm;

use imm::{Cov, Imm, Meas, Motion, Noise, propagate, wrap};
use scene::OrientedBox;

/// One detection handed to the tracker (world frame).
#[derive(Debug, Clone, PartialEq)]
pub struct Measurement {
    /// Its box (height ignored).
    pub bbox: OrientedBox,
    /// Detector score in [0, 1].
    pub score: f64,
}

/// Track management, the paper's settings by default.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackerConfig {
    /// Detections below this score are dropped.
    pub min_score: f64,
    /// A detection at or above this score starts a confirmed track at once.
    pub birth_score: f64,
    /// Otherwise a track is confirmed after this many consecutive matches.
    pub birth_hits: u32,
    /// A confirmed track unmatched for more than this many cycles is deleted.
    pub max_lost: u32,
    /// A track and a detection match only at or above this IoU (the predicted box against the detected one).
    pub min_iou: f64,
    /// Speed assumed at birth and its standard deviation, m/s (the detector measures no speed).
    pub birth_speed: (f64, f64),
    /// The filters' noise.
    pub noise: Noise,
}

impl Default for TrackerConfig {
    fn default() -> Self {
        Self { min_score: 0.5, birth_score: 0.9, birth_hits: 3, max_lost: 9, min_iou: 0.1, birth_speed: (0.0, 8.0), noise: Noise::default() }
    }
}

/// A track.
#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    /// Its id, unique for the tracker's life.
    pub id: u64,
    /// The filter.
    pub imm: Imm,
    /// Box length and width, smoothed over the matched detections.
    pub size: (f64, f64),
    /// Consecutive matches so far.
    pub hits: u32,
    /// Cycles since its last match.
    pub lost: u32,
    /// Confirmed (reported) or tentative.
    pub confirmed: bool,
    /// The score of its last matched detection.
    pub score: f64,
    /// Its last 10 combined positions and headings (1 s at 10 Hz), oldest first.
    pub history: Vec<(f64, f64, f64)>,
}

impl Track {
    /// Its current box.
    pub fn bbox(&self) -> OrientedBox {
        let x = self.imm.combined().x;
        OrientedBox { x: x[0], y: x[1], heading: x[2], length: self.size.0, width: self.size.1, height: 0.0 }
    }

    /// Records its combined pose in the 1 s history.
    fn remember(&mut self) {
        let b = self.bbox();
        self.history.push((b.x, b.y, b.heading));
        if self.history.len() > 10 {
            self.history.remove(0);
        }
    }
}

/// One forecast step: the mean position, its covariance and the heading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForecastPoint {
    /// Seconds ahead.
    pub t: f64,
    /// Mean x, y (metres).
    pub mean: (f64, f64),
    /// Position covariance `[[xx, xy], [xy, yy]]`.
    pub cov: [[f64; 2]; 2],
    /// Mean heading (radians) and its standard deviation.
    pub heading: (f64, f64),
}

/// The tracker.
#[derive(Debug, Clone)]
pub struct Tracker {
    cfg: TrackerConfig,
    tracks: Vec<Track>,
    next_id: u64,
}

impl Tracker {
    /// An empty tracker.
    pub fn new(cfg: TrackerConfig) -> Self {
        Self { cfg, tracks: Vec::new(), next_id: 0 }
    }

    /// Every live track (confirmed and tentative).
    pub fn tracks(&self) -> &[Track] {
        &self.tracks
    }

    /// The confirmed tracks: matched this cycle, or coasting for at most `max_lost` cycles.
    pub fn confirmed(&self) -> impl Iterator<Item = &Track> {
        self.tracks.iter().filter(|t| t.confirmed)
    }

    /// One cycle: predict every track `dt` seconds, match the detections, update, manage.
    pub fn step(&mut self, dt: f64, detections: &[Measurement]) {
        let dets: Vec<&Measurement> = detections.iter().filter(|d| d.score >= self.cfg.min_score && d.score.is_finite()).collect();
        // Every track predicted to now; the matched ones are updated below.
        let noise = self.cfg.noise;
        for t in &mut self.tracks {
            t.imm.predict(dt, &noise);
        }
        let predicted: Vec<OrientedBox> = self.tracks.iter().map(Track::bbox).collect();
        let iou: Vec<Vec<f64>> = predicted.iter().map(|p| dets.iter().map(|d| scene::rotated_iou(p, &d.bbox)).collect()).collect();
        let cost: Vec<Vec<f64>> = iou.iter().map(|r| r.iter().map(|v| 1.0 - v).collect()).collect();
        let assignment = hungarian::assign(&cost);
        let mut used = vec![false; dets.len()];
        for (ti, track) in self.tracks.iter_mut().enumerate() {
            let m = assignment[ti].filter(|&di| iou[ti][di] >= self.cfg.min_iou);
            match m {
                Some(di) => {
                    used[di] = true;
                    let d = dets[di];
                    // The detector's heading may be off by half a turn: measure the one nearer the track's.
                    let pred_h = predicted[ti].heading;
                    let h = if wrap(d.bbox.heading - pred_h).abs() > std::f64::consts::FRAC_PI_2 { wrap(d.bbox.heading + std::f64::consts::PI) } else { d.bbox.heading };
                    track.imm.update(&Meas::new(d.bbox.x, d.bbox.y, h), &noise);
                    track.size = (0.7 * track.size.0 + 0.3 * d.bbox.length, 0.7 * track.size.1 + 0.3 * d.bbox.width);
                    track.hits += 1;
                    track.lost = 0;
                    track.score = d.score;
                    if track.hits >= self.cfg.birth_hits {
                        track.confirmed = true;
                    }
                }
                None => {
                    track.hits = 0;
                    track.lost += 1;
                }
            }
            track.remember();
        }
        let max_lost = self.cfg.max_lost;
        // A tentative track dies at its first miss; a confirmed one after max_lost.
        self.tracks.retain(|t| if t.confirmed { t.lost <= max_lost } else { t.lost == 0 });
        for (di, d) in dets.iter().enumerate() {
            if used[di] {
                continue;
            }
            let z = Meas::new(d.bbox.x, d.bbox.y, d.bbox.heading);
            let imm = Imm::new(&z, self.cfg.birth_speed.0, self.cfg.birth_speed.1, &self.cfg.noise);
            let confirmed = d.score >= self.cfg.birth_score || self.cfg.birth_hits <= 1;
            self.tracks.push(Track { id: self.next_id, imm, size: (d.bbox.length, d.bbox.width), hits: 1, lost: 0, confirmed, score: d.score, history: vec![(z[0], z[1], z[2])] });
            self.next_id += 1;
        }
    }
}

/// Forecasts a track `steps` x `dt` seconds ahead with one motion model (that model's estimate in the IMM):
/// the mean path is the model's from the estimate, the covariance the unscented transform's with the model's
/// process noise.
pub fn forecast(track: &Track, motion: Motion, steps: usize, dt: f64, noise: &Noise) -> Vec<ForecastPoint> {
    let k = if motion == Motion::ConstantVelocity { 0 } else { 1 };
    let mut e = track.imm.models[k].clone();
    if motion == Motion::ConstantVelocity {
        e.x[4] = 0.0;
    }
    let mut out = Vec::with_capacity(steps);
    for s in 1..=steps {
        // The mean follows the model from the estimate (the most likely path); the covariance is the unscented
        // transform's. (The transform's own mean drifts inside a turn as the yaw-rate spread grows.)
        let mean = propagate(motion, &e.x, dt);
        e = e.predict(motion, dt, noise);
        e.x = mean;
        let p: &Cov = &e.p;
        out.push(ForecastPoint { t: s as f64 * dt, mean: (e.x[0], e.x[1]), cov: [[p[(0, 0)], p[(0, 1)]], [p[(1, 0)], p[(1, 1)]]], heading: (e.x[2], p[(2, 2)].max(0.0).sqrt()) });
    }
    out
}

#[cfg(test)]
mod tests;

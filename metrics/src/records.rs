//! The serde types of one `frames.jsonl` line (DESIGN.md, "File contracts"), world frame.
//!
//! One line per frame:
//! `{"frame": 12, "t": 1.2, "ego": {"x":..,"y":..,"heading":..},
//!   "actors": [{"id": "veh3", "box": {"x":..,"y":..,"heading":..,"length":..,"width":..}, "visible": true, "points": 57}],
//!   "detections": [{"score": 0.93, "box": {...}, "gt_id": "veh3" | null,
//!                   "forecast": [{"t": 0.1, "mu_x":..,"mu_y":..,"sigma_x":..,"sigma_y":..,"rho":..,"eta":..,"kappa":..}, ...]}]}`
//!
//! Positions are world-frame metres (x east, y north), headings radians counter-clockwise from +x, times seconds.
//! Unknown fields are ignored on read (the ego may carry speed or size), so writers may add fields.

use scene::OrientedBox;
use serde::{Deserialize, Serialize};

/// One frame of a run: the ground truth and what the predictor reported.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameRecord {
    /// Frame index, strictly increasing along a run.
    pub frame: u64,
    /// Simulated time, seconds, strictly increasing along a run.
    pub t: f64,
    /// The ego's box centre pose.
    pub ego: EgoPose,
    /// Every other road user, ground truth.
    pub actors: Vec<ActorRecord>,
    /// The predictor's detections, each with its forecast.
    pub detections: Vec<DetectionRecord>,
}

/// The ego's box centre pose, world frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EgoPose {
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
    /// Heading, radians counter-clockwise from +x.
    pub heading: f64,
    /// Whether the ego's centre is inside a junction where roads cross or merge (for the time to clear the
    /// junction); absent (false) when the writer does not know.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub in_junction: bool,
}

/// A bird's-eye-view box: centre, heading and sizes, world frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BoxRecord {
    /// Centre x, metres.
    pub x: f64,
    /// Centre y, metres.
    pub y: f64,
    /// Heading of the length axis, radians counter-clockwise from +x.
    pub heading: f64,
    /// Extent along the heading, metres.
    pub length: f64,
    /// Extent across the heading, metres.
    pub width: f64,
}

impl BoxRecord {
    /// The box as the shared type, with height 0 (unknown).
    pub fn to_oriented_box(&self) -> OrientedBox {
        OrientedBox { x: self.x, y: self.y, heading: self.heading, length: self.length, width: self.width, height: 0.0 }
    }
}

impl From<&BoxRecord> for OrientedBox {
    fn from(b: &BoxRecord) -> Self {
        b.to_oriented_box()
    }
}

/// One ground-truth road user in one frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ActorRecord {
    /// Stable id within a run; the same id in a later frame is the same actor.
    pub id: String,
    /// Its box.
    #[serde(rename = "box")]
    pub bbox: BoxRecord,
    /// The training visibility rule (>= 1 point now, or >= 2 points in 2 past sweeps); not used for evaluation.
    pub visible: bool,
    /// LiDAR points on the actor in the current sweep; evaluated ground truth has `points >= 1`.
    pub points: u32,
    /// Whether the actor is inside the run's evaluated region (the BEV grid the models see, around the ego);
    /// absent in a file means inside. Actors outside are ignored like actors without points.
    #[serde(default = "inside", skip_serializing_if = "is_inside")]
    pub in_range: bool,
}

fn inside() -> bool {
    true
}

fn is_inside(v: &bool) -> bool {
    *v
}

impl ActorRecord {
    /// Whether the actor is evaluated ground truth (at least one LiDAR point in the current sweep, inside the
    /// evaluated region).
    pub fn is_evaluated(&self) -> bool {
        self.points >= 1 && self.in_range
    }
}

/// One detection with its forecast.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DetectionRecord {
    /// Confidence in [0, 1].
    pub score: f64,
    /// The detected box now.
    #[serde(rename = "box")]
    pub bbox: BoxRecord,
    /// The actor the predictor matched it to; informational only (evaluation matches from the boxes).
    pub gt_id: Option<String>,
    /// Forecast steps in increasing `t` (0.1 s ... 3.0 s).
    pub forecast: Vec<ForecastStep>,
}

/// One forecast step: a bivariate Gaussian over the centre and a Von Mises over the heading, world frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ForecastStep {
    /// Seconds after the frame's time.
    pub t: f64,
    /// Mean centre x, metres.
    pub mu_x: f64,
    /// Mean centre y, metres.
    pub mu_y: f64,
    /// Standard deviation along world x, metres (> 0).
    pub sigma_x: f64,
    /// Standard deviation along world y, metres (> 0).
    pub sigma_y: f64,
    /// Correlation of x and y, in (-1, 1).
    pub rho: f64,
    /// Von Mises mean heading, radians counter-clockwise from +x.
    pub eta: f64,
    /// Von Mises concentration, dimensionless (>= 0; 0 is uniform; 1 / kappa is about the variance in rad^2).
    pub kappa: f64,
}

/// Parses the bytes of a `frames.jsonl` (one [`FrameRecord`] per line; blank lines skipped). The error names
/// the line (from 1) and what is wrong with it.
pub fn parse_frames_jsonl(bytes: &[u8]) -> Result<Vec<FrameRecord>, String> {
    let mut frames = Vec::new();
    for (i, line) in bytes.split(|&b| b == b'\n').enumerate() {
        let line = std::str::from_utf8(line).map_err(|_| format!("line {}: not readable as UTF-8 text", i + 1))?;
        if line.trim().is_empty() {
            continue;
        }
        frames.push(serde_json::from_str(line).map_err(|e| format!("line {}: {e}", i + 1))?);
    }
    Ok(frames)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_documented_line_and_ignores_extra_fields() {
        let line = r#"{"frame": 12, "t": 1.2, "ego": {"x": 1.0, "y": 2.0, "heading": 0.5, "speed": 3.0},
            "actors": [{"id": "veh3", "box": {"x": 5.0, "y": 6.0, "heading": 0.1, "length": 4.5, "width": 1.8},
                        "visible": true, "points": 57}],
            "detections": [{"score": 0.93, "box": {"x": 5.1, "y": 6.0, "heading": 0.1, "length": 4.4, "width": 1.8},
                            "gt_id": null,
                            "forecast": [{"t": 0.1, "mu_x": 5.2, "mu_y": 6.0, "sigma_x": 0.1, "sigma_y": 0.2,
                                          "rho": 0.0, "eta": 0.1, "kappa": 50.0}]}]}"#;
        let f: FrameRecord = serde_json::from_str(line).expect("the documented layout parses");
        assert_eq!(f.frame, 12);
        assert_eq!(f.ego, EgoPose { x: 1.0, y: 2.0, heading: 0.5, in_junction: false });
        assert_eq!(f.actors[0].id, "veh3");
        assert_eq!(f.actors[0].bbox.length, 4.5);
        assert_eq!(f.detections[0].gt_id, None);
        assert_eq!(f.detections[0].forecast[0].kappa, 50.0);
        let back: FrameRecord =
            serde_json::from_str(&serde_json::to_string(&f).expect("serializes")).expect("round trip");
        assert_eq!(back, f);
        let json = serde_json::to_string(&f.detections[0]).expect("serializes");
        assert!(json.contains(r#""box":{"#) && json.contains(r#""gt_id":null"#), "{json}");
    }

    #[test]
    fn box_record_converts_with_zero_height() {
        let b = BoxRecord { x: 1.0, y: 2.0, heading: 0.3, length: 4.0, width: 2.0 };
        let o = OrientedBox::from(&b);
        assert_eq!((o.x, o.y, o.heading, o.length, o.width, o.height), (1.0, 2.0, 0.3, 4.0, 2.0, 0.0));
    }
}

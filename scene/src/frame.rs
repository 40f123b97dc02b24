//! One simulation step as the rest of the system sees it, and the command that goes back.

use serde::{Deserialize, Serialize};

use crate::actor::{ActorState, EgoState};
use crate::pose::Point2;

/// Simulated seconds between frames.
pub const FRAME_DT_S: f64 = 0.1;

/// Everything the simulator reports for one step, in the world frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneFrame {
    /// Frame index, 0 at the end of warm-up.
    pub frame: u64,
    /// Simulated time of this state, seconds since the start of the simulation (warm-up included); for SUMO
    /// the label its own outputs (FCD) give the same state.
    pub t: f64,
    /// The ego vehicle.
    pub ego: EgoState,
    /// Every other road user, sorted by id.
    pub actors: Vec<ActorState>,
    /// State of every traffic-light-controlled link, sorted by (tls, link index).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub signals: Vec<SignalState>,
}

/// The state of one traffic-light-controlled link (one connection from an incoming to an outgoing lane).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SignalState {
    /// Traffic light id.
    pub tls: String,
    /// Index of the link in the traffic light's state string.
    pub link: u32,
    /// Incoming lane id.
    pub from_lane: String,
    /// Outgoing lane id.
    pub to_lane: String,
    /// Current colour.
    pub state: SignalColor,
}

/// A signal colour with SUMO's meanings (the letter in `getRedYellowGreenState`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SignalColor {
    /// `G`: green, priority.
    Green,
    /// `g`: green, must yield (permissive).
    GreenMinor,
    /// `y`: yellow.
    Yellow,
    /// `r`: red.
    Red,
    /// `u`: red-yellow.
    RedYellow,
    /// `s`: green right turn arrow; stop, then go.
    Stop,
    /// `o` / `O`: off, blinking or no signal.
    Off,
}

impl SignalColor {
    /// Parses one letter of SUMO's state string; `None` for a letter SUMO does not define.
    pub fn from_sumo(c: char) -> Option<Self> {
        Some(match c {
            'G' => Self::Green,
            'g' => Self::GreenMinor,
            'y' | 'Y' => Self::Yellow,
            'r' | 'R' => Self::Red,
            'u' | 'U' => Self::RedYellow,
            's' | 'S' => Self::Stop,
            'o' | 'O' => Self::Off,
            _ => return None,
        })
    }
}

/// What the ego policy asks of the simulator for the next step.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct EgoCommand {
    /// Speed to hold during the next step, metres per second; `None` hands control back to the simulator's
    /// own driver model. Route following stays the simulator's.
    pub target_speed_mps: Option<f64>,
}

/// The centreline the ego's route will take from the start of the lane it is on: lanes and the junction
/// connectors between them, in driving order, world frame. `speed_limits_mps[i]` holds on the segment from
/// `points[i]` to `points[i + 1]` (one entry per point; the last repeats the one before).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RoutePath {
    /// Polyline vertices, metres.
    pub points: Vec<Point2>,
    /// Speed limit from each vertex on, metres per second.
    pub speed_limits_mps: Vec<f64>,
}

//! The HD map in world coordinates: lanes, boundaries by kind, junctions, crossings, stop lines,
//! connections with their right of way.

use serde::{Deserialize, Serialize};

use crate::pose::Point2;

/// Every map element of a scenario, in the world frame.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct MapElements {
    /// Lanes, junction-internal connectors included.
    pub lanes: Vec<Lane>,
    /// Lane boundaries labelled by kind.
    pub boundaries: Vec<Boundary>,
    /// Junction areas.
    pub junctions: Vec<Junction>,
    /// Pedestrian crossings.
    pub crossings: Vec<Crossing>,
    /// Stop lines at the ends of lanes that enter a junction.
    pub stop_lines: Vec<StopLine>,
    /// Lane-to-lane connections through junctions.
    pub connections: Vec<Connection>,
}

/// What a lane is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LaneKind {
    /// A lane vehicles drive on, outside junctions.
    Driving,
    /// A lane inside a junction, connecting an incoming to an outgoing lane.
    Connector,
    /// A sidewalk (pedestrians only).
    Sidewalk,
    /// A bicycle lane.
    Bike,
}

/// One lane: centreline, polygon, width.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Lane {
    /// The simulator's lane id.
    pub id: String,
    /// What the lane is for.
    pub kind: LaneKind,
    /// Centreline in driving direction, metres.
    pub centerline: Vec<Point2>,
    /// Outline, counter-clockwise, metres.
    pub polygon: Vec<Point2>,
    /// Width, metres.
    pub width: f64,
    /// Speed limit, metres per second.
    pub speed_limit_mps: f64,
}

/// What a lane boundary separates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BoundaryKind {
    /// Between two lanes of the same direction (dashed).
    SameDirection,
    /// Between opposing directions (the centre line).
    Opposing,
    /// The edge of the road.
    RoadEdge,
}

/// A lane boundary polyline.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Boundary {
    /// What it separates.
    pub kind: BoundaryKind,
    /// Polyline, metres.
    pub points: Vec<Point2>,
}

/// How a junction is controlled (SUMO's node types, highway-env's kinds).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JunctionKind {
    /// Traffic lights.
    TrafficLight,
    /// All-way stop: every approach stops.
    AllWayStop,
    /// Priority road with stop signs on the minor roads.
    PriorityStop,
    /// Priority road; minor roads yield.
    Priority,
    /// Right before left.
    RightBeforeLeft,
    /// A roundabout's junction.
    Roundabout,
    /// Anything else (dead ends, zipper merges, unregulated).
    Other,
}

/// A junction area.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Junction {
    /// The simulator's junction id.
    pub id: String,
    /// How it is controlled.
    pub kind: JunctionKind,
    /// Outline, metres.
    pub polygon: Vec<Point2>,
}

/// A pedestrian crossing area.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Crossing {
    /// The simulator's id.
    pub id: String,
    /// Outline, metres.
    pub polygon: Vec<Point2>,
}

/// How the stop line at a lane end is controlled.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum StopControl {
    /// All-way stop sign.
    AllWayStop,
    /// Stop sign on the minor road.
    MinorStop,
    /// Yield (give way) without stopping.
    Yield,
    /// Traffic light, with the links of this lane.
    TrafficLight {
        /// Traffic light id.
        tls: String,
        /// Its link indices controlling this lane's connections.
        links: Vec<u32>,
    },
}

/// A stop line across the end of an incoming lane that must stop, yield or obey a signal (a lane with
/// priority over all its links has none).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StopLine {
    /// The lane it ends.
    pub lane: String,
    /// The junction it enters.
    pub junction: String,
    /// Segment across the lane, left end then right end, metres.
    pub points: [Point2; 2],
    /// How it is controlled.
    pub control: StopControl,
}

/// Turn direction of a connection (SUMO's `dir`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TurnDirection {
    /// `s`.
    Straight,
    /// `l` / `L`.
    Left,
    /// `r` / `R`.
    Right,
    /// `t`.
    Turnaround,
    /// Anything else.
    Other,
}

/// Right of way of a connection (SUMO's link state letter).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RightOfWay {
    /// `M`: major, has priority.
    Major,
    /// `m`: minor, yields.
    Minor,
    /// `s`: stop sign, then yield.
    Stop,
    /// `w`: all-way stop.
    AllWayStop,
    /// `=`: equal (right before left).
    Equal,
    /// `Z`: zipper merge.
    Zipper,
    /// A traffic light decides (`o`, `O`, or a light-controlled link).
    Signal,
    /// Anything else.
    Other,
}

/// A lane-to-lane connection through a junction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Connection {
    /// Incoming lane id.
    pub from_lane: String,
    /// Outgoing lane id.
    pub to_lane: String,
    /// Junction-internal lane it drives along, where there is one.
    pub via: Option<String>,
    /// Turn direction.
    pub direction: TurnDirection,
    /// Right of way.
    pub right_of_way: RightOfWay,
    /// Controlling traffic light and link index, where light-controlled.
    pub signal: Option<(String, u32)>,
}

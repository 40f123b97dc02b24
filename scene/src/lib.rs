//! Shared data types of interplay, everything that flows between the crates, and the one geometric routine
//! several crates need (rotated BEV IoU: the metrics' matching and the detector's NMS).
//!
//! Conventions (every crate shares them):
//! - World frame: metres, x east, y north; headings in radians, counter-clockwise from +x,
//!   wrapped to (-pi, pi].
//! - Actor-local frame: origin at the box centre, x along the heading.
//! - Time: seconds of simulated time; frames every 0.1 s.

mod actor;
mod frame;
mod iou;
mod map;
mod pose;

pub use actor::{ActorClass, ActorState, EgoState, OrientedBox};
pub use iou::{intersection_area, rotated_iou};
pub use frame::{EgoCommand, RoutePath, SceneFrame, SignalColor, SignalState, FRAME_DT_S};
pub use map::{
    Boundary, BoundaryKind, Connection, Crossing, Junction, JunctionKind, Lane, LaneKind,
    MapElements, RightOfWay, StopControl, StopLine, TurnDirection,
};
pub use pose::{Point2, Pose2, wrap_angle};

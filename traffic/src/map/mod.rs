//! The HD map of a scenario in world coordinates: read from a SUMO network, or sampled from highway-env's
//! analytic lanes.

mod polyline;
mod sumo_net;

pub(crate) use polyline::{lane_polygon, offset_polyline};
pub use sumo_net::{parse_sumo_net, read_sumo_net};

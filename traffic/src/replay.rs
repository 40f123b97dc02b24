//! The replay backend: plays a trace recorded from a real run by `harness record`, so downstream crates test
//! without Python. Open loop: ego commands cannot change a recording and are ignored.

use std::path::Path;

use scene::{EgoCommand, MapElements, SceneFrame};

use crate::TrafficSim;
use crate::error::TrafficError;
use crate::trace::{read_trace, read_trace_map};

/// A recorded trace played back frame by frame.
pub struct ReplaySim {
    map: MapElements,
    frames: std::vec::IntoIter<SceneFrame>,
}

impl ReplaySim {
    /// Loads `trace` and the map beside it.
    pub fn open(trace: &Path) -> Result<Self, TrafficError> {
        Ok(Self { map: read_trace_map(trace)?, frames: read_trace(trace)?.into_iter() })
    }
}

impl TrafficSim for ReplaySim {
    fn map(&self) -> &MapElements {
        &self.map
    }

    fn next_frame(&mut self, _cmd: &EgoCommand) -> Result<Option<SceneFrame>, TrafficError> {
        Ok(self.frames.next())
    }
}

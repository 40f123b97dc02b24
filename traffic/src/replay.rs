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

#[cfg(test)]
mod tests {
    use super::*;

    /// A trace recorded from a real run (`harness record 4way_stop --seed 1 --frames 10`).
    fn fixture() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/replay/trace.jsonl")
    }

    #[test]
    fn replays_every_recorded_frame_in_order_with_its_map() {
        let mut sim = ReplaySim::open(&fixture()).expect("fixture loads");
        assert!(sim.map().stop_lines.len() == 4, "4 stop lines at the 4-way stop, got {}", sim.map().stop_lines.len());
        let mut n = 0;
        while let Some(f) = sim.next_frame(&EgoCommand::default()).expect("frame") {
            assert_eq!(f.frame, n);
            assert!((f.t - (40.0 + 0.1 * n as f64)).abs() < 1e-9, "t = {}", f.t);
            assert_eq!(f.ego.id, "ego");
            n += 1;
        }
        assert_eq!(n, 10);
    }

    #[test]
    fn a_gap_in_frame_numbers_is_an_error_naming_the_line() {
        let dir = std::env::temp_dir().join(format!("interplay-replay-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("tmp");
        let text = std::fs::read_to_string(fixture()).expect("fixture");
        let lines: Vec<&str> = text.lines().enumerate().filter(|(i, _)| *i != 4).map(|(_, l)| l).collect();
        let path = dir.join("gap.jsonl");
        std::fs::write(&path, lines.join("\n")).expect("write");
        let err = read_trace(&path).expect_err("gap detected").to_string();
        assert!(err.contains("line 5") && err.contains("frame 5 follows frame 3"), "{err}");
    }
}

//! Traffic backends of interplay behind one trait: SUMO (libsumo in-process), highway-env, and the replay
//! of recorded traces; the HD map; scenario specifications; the project's Python environment.
//!
//! Every backend converts its simulator's conventions once, here, into the world frame of [`scene`]:
//! box centres, headings counter-clockwise from +x, y up.

mod error;
mod highway_env;
pub mod map;
mod netbuild;
mod pybridge;
pub mod pyenv;
mod replay;
pub mod scenario;
mod sumo;
pub mod trace;

use scene::{EgoCommand, MapElements, SceneFrame};

pub use error::TrafficError;
pub use highway_env::HighwayEnvSim;
pub use netbuild::{NETCONVERT_BASE_ARGS, ensure_net};
pub use replay::ReplaySim;
pub use scenario::{Backend, ScenarioSpec};
pub use sumo::{ReadingBench, SumoSim, sumo_args};

/// A traffic simulation stepping at 0.1 s.
pub trait TrafficSim {
    /// The scenario's HD map, world frame.
    fn map(&self) -> &MapElements;

    /// Applies `cmd` to the ego, advances one step and returns the new frame; `None` once the run is over
    /// (its duration reached, the ego gone, or the episode ended).
    fn next_frame(&mut self, cmd: &EgoCommand) -> Result<Option<SceneFrame>, TrafficError>;
}

/// Opens the scenario's simulator with `seed`, warmed up: the next frame is frame 0.
pub fn open(spec: &ScenarioSpec, seed: u64) -> Result<Box<dyn TrafficSim>, TrafficError> {
    Ok(match spec.backend {
        Backend::Sumo => Box::new(SumoSim::open(spec, seed)?),
        Backend::HighwayEnv => Box::new(HighwayEnvSim::open(spec, seed)?),
    })
}

/// Steps run in warm-up so that the first `next_frame` lands at `warmup_s`.
pub(crate) fn warmup_steps(warmup_s: f64) -> u64 {
    ((warmup_s / scene::FRAME_DT_S).round() as u64).saturating_sub(1)
}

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

use scene::{EgoCommand, MapElements, RoutePath, SceneFrame};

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

    /// Hands the ego's speed to the caller for the rest of the run: the simulator keeps its acceleration and
    /// braking limits (and stops it at red lights) but no longer slows it for leaders or right of way, so a
    /// commanded speed is the only thing keeping it out of trouble. Route following stays the simulator's.
    fn take_ego_control(&mut self) -> Result<(), TrafficError> {
        Err(TrafficError::Simulation("this backend cannot hand the ego's speed over (`--ego yield` needs a live simulator: SUMO or highway-env)".into()))
    }

    /// The centreline of the ego's route from the start of its current lane (see [`RoutePath`]).
    fn ego_path(&mut self) -> Result<RoutePath, TrafficError> {
        Err(TrafficError::Simulation("this backend does not report the ego's route (`--ego yield` needs a live simulator: SUMO or highway-env)".into()))
    }

    /// Simulates `steps` frames ahead with the ego holding `ego_speed_mps`, returns them and puts the
    /// simulation back where it was (the privileged look-ahead of the closed-loop oracle: SUMO saves and
    /// reloads its state, highway-env steps a deep copy of the env). Frames stop early when the ego leaves.
    fn rollout(&mut self, _steps: usize, _ego_speed_mps: f64) -> Result<Vec<SceneFrame>, TrafficError> {
        Err(TrafficError::Simulation("this backend cannot look ahead (the closed-loop oracle needs a live simulator: SUMO or highway-env)".into()))
    }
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

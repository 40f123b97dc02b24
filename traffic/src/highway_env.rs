//! The highway-env backend: highway, merge, intersection and roundabout envs at a true 10 Hz, turned from
//! their y-down frame into our y-up one (done in `highway_env_session.py`), with stable ids and the
//! analytic lanes sampled into the HD map.

use scene::{ActorClass, ActorState, Boundary, BoundaryKind, EgoCommand, EgoState, Lane, LaneKind, MapElements, OrientedBox, RoutePath, SceneFrame};

use crate::error::TrafficError;
use crate::pybridge::{HighwayLane, HighwayRaw, HighwaySession};
use crate::scenario::ScenarioSpec;
use crate::{TrafficSim, warmup_steps};

/// highway-env draws no heights: a passenger car's.
const VEHICLE_HEIGHT_M: f64 = 1.5;

/// A running highway-env scenario.
pub struct HighwayEnvSim {
    session: HighwaySession,
    map: MapElements,
    frame: u64,
    steps: u64,
    max_frames: u64,
    ended: bool,
}

impl HighwayEnvSim {
    /// Makes the env, resets it with `seed` and runs the warm-up.
    pub fn open(spec: &ScenarioSpec, seed: u64) -> Result<Self, TrafficError> {
        let hw = spec.highway_env.as_ref().ok_or_else(|| TrafficError::Scenario { path: spec.dir.join("scenario.toml"), message: "backend `highway_env` needs a [highway_env] table".into() })?;
        let mut config = serde_json::Map::new();
        for (k, v) in &hw.config {
            let v = serde_json::to_value(v).map_err(|e| TrafficError::Scenario { path: spec.dir.join("scenario.toml"), message: format!("field `highway_env.config.{k}`: {e}") })?;
            config.insert(k.clone(), v);
        }
        // The env's own time limit must not end the run before the scenario does.
        config.entry("duration").or_insert_with(|| serde_json::json!(spec.warmup_s + spec.duration_s + 1.0));
        let session = HighwaySession::start(&hw.env, &serde_json::Value::Object(config).to_string(), seed, hw.ego_driver.as_str())?;
        let map = map_from_lanes(&session.lanes()?);
        let mut sim = Self { session, map, frame: 0, steps: 0, max_frames: spec.num_frames(), ended: false };
        for _ in 0..warmup_steps(spec.warmup_s) {
            sim.steps += 1;
            if sim.session.step(None)? {
                return Err(TrafficError::Simulation(format!("scenario {}: the episode ended during warm-up (ego crashed or arrived); shorten warmup_s (or --lead-s)", spec.name)));
            }
        }
        Ok(sim)
    }
}

fn to_state(r: &HighwayRaw) -> OrientedBox {
    OrientedBox { x: r.x, y: r.y, heading: scene::wrap_angle(r.heading), length: r.length, width: r.width, height: VEHICLE_HEIGHT_M }
}

impl TrafficSim for HighwayEnvSim {
    fn map(&self) -> &MapElements {
        &self.map
    }

    fn next_frame(&mut self, cmd: &EgoCommand) -> Result<Option<SceneFrame>, TrafficError> {
        if self.ended || self.frame >= self.max_frames {
            return Ok(None);
        }
        if let Some(v) = cmd.target_speed_mps.filter(|v| !(v.is_finite() && *v >= 0.0)) {
            return Err(TrafficError::Simulation(format!("ego target speed must be finite and >= 0, got {v}")));
        }
        self.ended = self.session.step(cmd.target_speed_mps)?;
        self.steps += 1;
        let (_, vehicles) = self.session.read()?;
        let frame = frame_of(self.frame, self.steps, &vehicles)?;
        self.frame += 1;
        Ok(Some(frame))
    }

    fn take_ego_control(&mut self) -> Result<(), TrafficError> {
        self.session.take_ego_control()
    }

    fn ego_path(&mut self) -> Result<RoutePath, TrafficError> {
        let (points, speed_limits_mps) = self.session.ego_path(PATH_AHEAD_M)?;
        Ok(RoutePath { points, speed_limits_mps })
    }

    fn rollout(&mut self, steps: usize, ego_speed_mps: f64) -> Result<Vec<SceneFrame>, TrafficError> {
        if !(ego_speed_mps.is_finite() && ego_speed_mps >= 0.0) {
            return Err(TrafficError::Simulation(format!("rollout ego speed must be finite and >= 0, got {ego_speed_mps}")));
        }
        let frames = self.session.rollout(steps, ego_speed_mps)?;
        frames.iter().enumerate().map(|(i, vehicles)| frame_of(self.frame + i as u64, self.steps + 1 + i as u64, vehicles)).collect()
    }
}

/// How far ahead the ego's route centreline is sampled, metres (3 s at 30 m/s plus a full stop).
const PATH_AHEAD_M: f64 = 200.0;

/// A frame from the env's vehicles after `steps` steps.
fn frame_of(frame: u64, steps: u64, vehicles: &[HighwayRaw]) -> Result<SceneFrame, TrafficError> {
    {
        let ego_raw = vehicles.iter().find(|v| v.is_ego).ok_or_else(|| TrafficError::Simulation("highway-env: the ego vehicle is gone".into()))?;
        let b = to_state(ego_raw);
        let ego = EgoState { id: ego_raw.id.clone(), x: b.x, y: b.y, heading: b.heading, speed: ego_raw.speed, length: b.length, width: b.width, height: b.height };
        let mut actors: Vec<ActorState> = vehicles
            .iter()
            .filter(|v| !v.is_ego)
            .map(|v| ActorState {
                id: v.id.clone(),
                class: if v.kind.contains("Truck") { ActorClass::Truck } else { ActorClass::Car },
                bbox: to_state(v),
                speed: v.speed,
            })
            .collect();
        actors.sort_by(|a, b| a.id.cmp(&b.id));
        // The env's clock accumulates 1/f steps in floating point; count steps instead (exact tenths).
        let t = steps as f64 / 10.0;
        Ok(SceneFrame { frame, t, ego, actors, signals: vec![] })
    }
}

/// Lanes with polygons; lines become opposing dividers where a lane of the other direction runs right beside
/// them, else striped ones same-direction dividers and continuous ones road edges.
fn map_from_lanes(lanes: &[HighwayLane]) -> MapElements {
    let mut map = MapElements::default();
    for l in lanes {
        let mut polygon = l.right.clone();
        polygon.extend(l.left.iter().rev());
        map.lanes.push(Lane { id: l.id.clone(), kind: LaneKind::Driving, centerline: l.center.clone(), polygon, width: l.width, speed_limit_mps: l.speed_limit });
        for (line, points) in [(l.line_types.0, &l.left), (l.line_types.1, &l.right)] {
            // highway-env marks the centre line of two-way roads striped or continuous alike: what is on the other
            // side decides.
            let kind = match line {
                1..=3 if runs_beside_opposing(l, points, lanes) => BoundaryKind::Opposing,
                1 => BoundaryKind::SameDirection,
                2 | 3 => BoundaryKind::RoadEdge,
                _ => continue,
            };
            map.boundaries.push(Boundary { kind, points: points.clone() });
        }
    }
    map
}

fn runs_beside_opposing(lane: &HighwayLane, boundary: &[[f64; 2]], lanes: &[HighwayLane]) -> bool {
    let n = boundary.len();
    if n < 2 || lane.center.len() < 2 {
        return false;
    }
    let mid = boundary[n / 2];
    let dir = unit(lane.center[0], lane.center[lane.center.len() - 1]);
    lanes.iter().filter(|o| o.id != lane.id).any(|o| {
        o.center.windows(2).any(|w| {
            let d = unit(w[0], w[1]);
            let dist = (w[0][0] - mid[0]).hypot(w[0][1] - mid[1]);
            dist <= o.width / 2.0 + 0.6 && d[0] * dir[0] + d[1] * dir[1] < -0.7
        })
    })
}

fn unit(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len = dx.hypot(dy).max(1e-12);
    [dx / len, dy / len]
}

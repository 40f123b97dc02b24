//! The SUMO backend: a scenario's `.sumocfg` run in-process through libsumo, every road user converted
//! from SUMO's front-bumper position and navigational angle to a box centre and a math heading.

use std::collections::HashMap;
use std::path::PathBuf;

use scene::{ActorClass, ActorState, EgoCommand, EgoState, MapElements, OrientedBox, RoutePath, SceneFrame, SignalColor, SignalState, wrap_angle};

use crate::error::TrafficError;
use crate::map::read_sumo_net;
use crate::netbuild::ensure_net;
use crate::pybridge::{LibSumo, SumoRaw, TlsLinks};
use crate::pyenv::init_python;
use crate::scenario::ScenarioSpec;
use crate::{TrafficSim, warmup_steps};


/// SUMO's speed mode for an ego whose speed the caller commands (`take_ego_control`): bits 1, 2 (keep the
/// vType's acceleration and deceleration limits), 4 (brake for red lights) and 5 (disregard right of way inside
/// junctions); bits 0 (safe speed behind a leader) and 3 (right of way at junctions) cleared.
const EGO_SPEED_MODE: i32 = 0b11_0110;

/// How long an auto-selected ego may take to appear, seconds.
const AUTO_EGO_WAIT_S: f64 = 600.0;

/// The SUMO command line (after the binary name) for a scenario and seed; `sumo` run with these arguments
/// gives the same simulation as the in-process one.
pub fn sumo_args(sumocfg: &std::path::Path, seed: u64) -> Vec<String> {
    vec![
        "-c".into(),
        sumocfg.to_string_lossy().into_owned(),
        "--seed".into(),
        seed.to_string(),
        "--step-length".into(),
        scene::FRAME_DT_S.to_string(),
        "--no-step-log".into(),
        "true".into(),
    ]
}

/// A running SUMO scenario.
pub struct SumoSim {
    sim: LibSumo,
    map: MapElements,
    scenario: String,
    ego: Option<String>,
    frame: u64,
    max_frames: u64,
    tls: Vec<(String, TlsLinks)>,
    raw: Vec<SumoRaw>,
    speed_commanded: bool,
    /// Map lanes by SUMO lane id.
    lanes: HashMap<String, usize>,
    /// Whether the caller commands the ego's speed (`take_ego_control`).
    ego_controlled: bool,
    /// Where `rollout` saves the state to come back to.
    state_file: PathBuf,
}

impl SumoSim {
    /// Builds the net if needed, reads the map, starts SUMO with `seed` and runs the warm-up.
    pub fn open(spec: &ScenarioSpec, seed: u64) -> Result<Self, TrafficError> {
        let files = spec.files.as_ref().ok_or_else(|| TrafficError::Scenario { path: spec.dir.join("scenario.toml"), message: "backend `sumo` needs a [files] table".into() })?;
        let python = init_python()?;
        let net = ensure_net(files, &python)?;
        // Parse the net ourselves first: a corrupt net is reported with its file and line, before SUMO sees it.
        let map = read_sumo_net(&net)?;
        let sim = LibSumo::start(&sumo_args(&files.sumocfg, seed))?;
        // SUMO labels the state after a step with the time the step started (as its FCD output does): a
        // vehicle departing at `warmup_s` is there in the state labelled `warmup_s`, one step later.
        for _ in 0..warmup_steps(spec.warmup_s) + 1 {
            sim.step()?;
        }
        let tls = sim.tls_links()?;
        Ok(Self {
            sim,
            scenario: spec.name.clone(),
            ego: spec.ego.id.clone(),
            frame: 0,
            max_frames: spec.num_frames(),
            tls,
            raw: Vec::new(),
            speed_commanded: false,
            lanes: map.lanes.iter().enumerate().map(|(i, l)| (l.id.clone(), i)).collect(),
            map,
            ego_controlled: false,
            state_file: std::env::temp_dir().join(format!("interplay-sumo-state-{}.xml", std::process::id())),
        })
    }

    fn apply(&mut self, cmd: &EgoCommand) -> Result<(), TrafficError> {
        let Some(ego) = self.ego.as_deref() else { return Ok(()) };
        match cmd.target_speed_mps {
            Some(v) if !(v.is_finite() && v >= 0.0) => Err(TrafficError::Simulation(format!("ego target speed must be finite and >= 0, got {v}"))),
            Some(v) => {
                self.speed_commanded = true;
                self.sim.set_speed(ego, v)
            }
            None if self.speed_commanded => {
                self.speed_commanded = false;
                self.sim.set_speed(ego, -1.0)
            }
            None => Ok(()),
        }
    }

    fn pick_auto_ego(&mut self) -> Result<(), TrafficError> {
        loop {
            self.sim.read_road_users(&mut self.raw)?;
            if let Some(first) = self.raw.iter().find(|r| r.dims.vclass != "pedestrian") {
                self.ego = Some(first.id.clone());
                return Ok(());
            }
            let t = self.sim.time()?;
            if t > AUTO_EGO_WAIT_S {
                return Err(TrafficError::Simulation(format!("no vehicle appeared within {AUTO_EGO_WAIT_S} s: nothing to mount the sensor on (pass --ego-id ID)")));
            }
            self.sim.step()?;
        }
    }

    fn signals(&self) -> Result<Vec<SignalState>, TrafficError> {
        let mut out = Vec::new();
        for (tls, links) in &self.tls {
            let state = self.sim.tls_state(tls)?;
            for (link, (c, lanes)) in state.chars().zip(links).enumerate() {
                let Some((from_lane, to_lane)) = lanes else { continue };
                out.push(SignalState {
                    tls: tls.clone(),
                    link: link as u32,
                    from_lane: from_lane.clone(),
                    to_lane: to_lane.clone(),
                    state: SignalColor::from_sumo(c).unwrap_or(SignalColor::Off),
                });
            }
        }
        out.sort_by(|a, b| (&a.tls, a.link).cmp(&(&b.tls, b.link)));
        Ok(out)
    }
}

/// The time SUMO's outputs give the state after a step: `getTime()` minus one step, on SUMO's millisecond grid.
fn state_time(get_time_s: f64) -> f64 {
    ((get_time_s - scene::FRAME_DT_S) * 1000.0).round() / 1000.0
}

/// SUMO's position is the front-bumper centre and its angle is degrees clockwise from north: the box centre
/// lies half a length behind the front along the heading `radians(90 - angle)`.
pub(crate) fn box_from_sumo(r: &SumoRaw) -> OrientedBox {
    let heading = wrap_angle((90.0 - r.angle_deg).to_radians());
    let (s, c) = heading.sin_cos();
    let half = r.dims.length / 2.0;
    OrientedBox { x: r.front_x - c * half, y: r.front_y - s * half, heading, length: r.dims.length, width: r.dims.width, height: r.dims.height }
}

impl TrafficSim for SumoSim {
    fn map(&self) -> &MapElements {
        &self.map
    }

    fn next_frame(&mut self, cmd: &EgoCommand) -> Result<Option<SceneFrame>, TrafficError> {
        if self.frame >= self.max_frames {
            return Ok(None);
        }
        self.apply(cmd)?;
        self.sim.step()?;
        self.read_frame()
    }

    fn take_ego_control(&mut self) -> Result<(), TrafficError> {
        let ego = self.ego.clone().ok_or_else(|| TrafficError::Simulation("no ego to control yet".into()))?;
        self.sim.set_speed_mode(&ego, EGO_SPEED_MODE)?;
        self.ego_controlled = true;
        Ok(())
    }

    fn ego_path(&mut self) -> Result<RoutePath, TrafficError> {
        let ego = self.ego.clone().ok_or_else(|| TrafficError::Simulation("no ego yet".into()))?;
        let mut path = RoutePath::default();
        for id in self.sim.route_lanes(&ego)? {
            // Lanes the map does not hold (none expected: every lane and connector is read) are skipped; the
            // path then joins its neighbours with a straight segment.
            let Some(&i) = self.lanes.get(&id) else { continue };
            let lane = &self.map.lanes[i];
            for p in &lane.centerline {
                if path.points.last().is_some_and(|q: &[f64; 2]| (q[0] - p[0]).hypot(q[1] - p[1]) < 1e-6) {
                    continue;
                }
                path.points.push(*p);
                path.speed_limits_mps.push(lane.speed_limit_mps);
            }
        }
        Ok(path)
    }

    fn rollout(&mut self, steps: usize, ego_speed_mps: f64) -> Result<Vec<SceneFrame>, TrafficError> {
        let ego = self.ego.clone().ok_or_else(|| TrafficError::Simulation("no ego yet".into()))?;
        if !(ego_speed_mps.is_finite() && ego_speed_mps >= 0.0) {
            return Err(TrafficError::Simulation(format!("rollout ego speed must be finite and >= 0, got {ego_speed_mps}")));
        }
        // SUMO puts a vehicle that arrived inside the look-ahead back at its departure when the saved state is
        // loaded (measured: the ego reappeared at its start): the look-ahead stops short of the ego's arrival.
        let remaining = self.sim.remaining_route_m(&ego)?;
        let steps = if ego_speed_mps > 0.0 { steps.min(((remaining - 1.0).max(0.0) / (ego_speed_mps * scene::FRAME_DT_S)) as usize) } else { steps };
        if steps == 0 {
            return Ok(Vec::new());
        }
        self.sim.save_state(&self.state_file)?;
        let frame = self.frame;
        let mut out = Vec::with_capacity(steps);
        let mut result = Ok(());
        for _ in 0..steps {
            let step = self.sim.set_speed(&ego, ego_speed_mps).and_then(|()| self.sim.step()).and_then(|()| self.read_frame());
            match step {
                Ok(Some(f)) => out.push(f),
                Ok(None) => break,
                Err(e) => {
                    result = Err(e);
                    break;
                }
            }
        }
        // Back to where the look-ahead started, whatever happened in it.
        self.sim.load_state(&self.state_file)?;
        let _ = std::fs::remove_file(&self.state_file);
        self.frame = frame;
        self.speed_commanded = true; // the next command (or the hand-back) is applied afresh
        if self.ego_controlled {
            self.sim.set_speed_mode(&ego, EGO_SPEED_MODE)?;
        }
        result.map(|()| out)
    }
}

impl SumoSim {
    /// Reads the frame of the step just simulated (everything `next_frame` does after stepping).
    fn read_frame(&mut self) -> Result<Option<SceneFrame>, TrafficError> {
        if self.ego.is_none() {
            self.pick_auto_ego()?;
        }
        let t = state_time(self.sim.time()?);
        self.sim.read_road_users(&mut self.raw)?;
        let ego_id = self.ego.as_deref().unwrap_or_default();
        let Some(ego_raw) = self.raw.iter().find(|r| r.id == ego_id) else {
            if self.frame == 0 {
                return Err(TrafficError::Simulation(format!(
                    "scenario {}: ego '{ego_id}' is not in the simulation at t = {t:.1} s (it must depart by warmup_s and, with --lead-s, not arrive before the lead is over)",
                    self.scenario
                )));
            }
            return Ok(None); // the ego has arrived: the run is over
        };
        let b = box_from_sumo(ego_raw);
        let ego = EgoState { id: ego_raw.id.clone(), x: b.x, y: b.y, heading: b.heading, speed: ego_raw.speed, length: b.length, width: b.width, height: b.height };
        let mut actors: Vec<ActorState> = self
            .raw
            .iter()
            .filter(|r| r.id != ego_id)
            .map(|r| ActorState { id: r.id.clone(), class: ActorClass::from_sumo_vclass(&r.dims.vclass), bbox: box_from_sumo(r), speed: r.speed })
            .collect();
        actors.sort_by(|a, b| a.id.cmp(&b.id));
        let frame = SceneFrame { frame: self.frame, t, ego, actors, signals: self.signals()? };
        self.frame += 1;
        Ok(Some(frame))
    }

    /// Times reading every road user's state (and the signals) through this bridge, then through a pure-Python
    /// libsumo loop reading the same fields and doing the same conversion, on the same scenario, seed and
    /// steps, in this process. SUMO's own stepping is excluded from both timings.
    pub fn bench_reading(spec: &ScenarioSpec, seed: u64, steps: u64) -> Result<ReadingBench, TrafficError> {
        let mut sim = Self::open(spec, seed)?;
        let (mut bridge_s, mut actors) = (0.0, 0u64);
        for _ in 0..steps {
            sim.sim.step()?;
            let start = std::time::Instant::now();
            let frame = sim.read_frame()?;
            bridge_s += start.elapsed().as_secs_f64();
            let Some(frame) = frame else { break };
            actors += frame.actors.len() as u64 + 1;
        }
        let files = spec.files.as_ref().ok_or_else(|| TrafficError::Simulation("no [files]".into()))?;
        let args: Vec<String> = sumo_args(&files.sumocfg, seed);
        let code = PYTHON_READ_LOOP
            .replace("@ARGS@", &serde_json::to_string(&args).unwrap_or_default())
            .replace("@WARMUP@", &(warmup_steps(spec.warmup_s) + 1).to_string())
            .replace("@STEPS@", &steps.to_string())
            .replace("@EGO@", &sim.ego.as_deref().map(|e| format!("{e:?}")).unwrap_or_else(|| "None".into()));
        let (python_s, python_getters_s) = sim.sim.run_python(&code)?;
        Ok(ReadingBench { steps, actors_read: actors, bridge_s, python_s, python_getters_s })
    }
}

/// Result of [`SumoSim::bench_reading`].
#[derive(Debug, Clone, Copy)]
pub struct ReadingBench {
    /// Steps timed.
    pub steps: u64,
    /// Road-user states read through the bridge, ego included.
    pub actors_read: u64,
    /// Seconds spent reading through the Rust bridge.
    pub bridge_s: f64,
    /// Seconds the pure-Python loop spent reading and converting (what the bridge does).
    pub python_s: f64,
    /// Of those, seconds in libsumo's getters alone (a floor no binding can beat).
    pub python_getters_s: f64,
}

/// The pure-Python peer: cached bound methods, the same getters, the same conversion, sorted by id; the
/// getters are timed apart as well.
const PYTHON_READ_LOOP: &str = r#"
import math, time
libsumo.load(@ARGS@)
for _ in range(@WARMUP@):
    libsumo.simulationStep()
ego = @EGO@
v, p, tl = libsumo.vehicle, libsumo.person, libsumo.trafficlight
v_ids, v_pos, v_ang, v_spd = v.getIDList, v.getPosition, v.getAngle, v.getSpeed
v_len, v_wid, v_hgt, v_cls = v.getLength, v.getWidth, v.getHeight, v.getVehicleClass
p_ids, p_pos, p_ang, p_spd = p.getIDList, p.getPosition, p.getAngle, p.getSpeed
p_len, p_wid, p_hgt = p.getLength, p.getWidth, p.getHeight
tls = [(t, [l[0][:2] if l else None for l in tl.getControlledLinks(t)]) for t in tl.getIDList()]
tl_state = tl.getRedYellowGreenState
dims = {}
def box(vid, front, angle, length):
    h = math.radians(90.0 - angle)
    h = (h + math.pi) % (2 * math.pi) - math.pi
    c, s = math.cos(h), math.sin(h)
    return (front[0] - c * length / 2, front[1] - s * length / 2, h)
total = 0.0
getters = 0.0
for _ in range(@STEPS@):
    libsumo.simulationStep()
    t0 = time.perf_counter()
    now = libsumo.simulation.getTime()
    raw = []
    for ids, pos, ang, spd, ln, wd, hg, cls in ((v_ids, v_pos, v_ang, v_spd, v_len, v_wid, v_hgt, v_cls), (p_ids, p_pos, p_ang, p_spd, p_len, p_wid, p_hgt, None)):
        for i in ids():
            d = dims.get(i)
            if d is None:
                d = dims[i] = (ln(i), wd(i), hg(i), cls(i) if cls else "pedestrian")
            raw.append((i, pos(i), ang(i), spd(i), d))
    states = [(t, tl_state(t)) for t, _ in tls]
    t1 = time.perf_counter()
    rows = [(i, box(i, front, a, d[0]), sp, d) for i, front, a, sp, d in raw]
    ego_row = [r for r in rows if r[0] == ego]
    actors = sorted((r for r in rows if r[0] != ego), key=lambda r: r[0])
    signals = [(t, k, lanes[k], c) for (t, lanes), (_, st) in zip(tls, states) for k, c in enumerate(st) if lanes[k]]
    t2 = time.perf_counter()
    getters += t1 - t0
    total += t2 - t0
result = (total, getters)
"#;

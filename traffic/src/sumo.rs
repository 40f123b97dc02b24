//! The SUMO backend: a scenario's `.sumocfg` run in-process through libsumo, every road user converted
//! from SUMO's front-bumper position and navigational angle to a box centre and a math heading.

use scene::{ActorClass, ActorState, EgoCommand, EgoState, MapElements, OrientedBox, SceneFrame, SignalColor, SignalState, wrap_angle};

use crate::error::TrafficError;
use crate::map::read_sumo_net;
use crate::netbuild::ensure_net;
use crate::pybridge::{LibSumo, SumoRaw, TlsLinks};
use crate::pyenv::init_python;
use crate::scenario::ScenarioSpec;
use crate::{TrafficSim, warmup_steps};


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
            map,
            scenario: spec.name.clone(),
            ego: spec.ego.id.clone(),
            frame: 0,
            max_frames: spec.num_frames(),
            tls,
            raw: Vec::new(),
            speed_commanded: false,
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
                return Err(TrafficError::Simulation(format!("no vehicle appeared within {AUTO_EGO_WAIT_S} s: nothing to mount the sensor on (pass --ego ID)")));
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
                    "scenario {}: ego '{ego_id}' is not in the simulation at t = {t:.1} s (its depart time must not be later than warmup_s)",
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

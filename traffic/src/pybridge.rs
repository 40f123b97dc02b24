//! Every pyo3 call of the project: libsumo and highway-env, Python objects converted here, once, into plain
//! Rust values. The backends above this file never see a Python object.

use std::collections::HashMap;
use std::ffi::CString;

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyModule};

use crate::error::TrafficError;
use crate::pyenv::init_python;

fn py_err(backend: &'static str) -> impl Fn(PyErr) -> TrafficError {
    move |e| TrafficError::Python { backend, message: e.to_string() }
}

/// One vehicle (or person) as SUMO reports it: front-bumper centre, navigational angle.
#[derive(Debug, Clone)]
pub(crate) struct SumoRaw {
    pub id: String,
    pub front_x: f64,
    pub front_y: f64,
    /// Degrees clockwise from north.
    pub angle_deg: f64,
    pub speed: f64,
    pub dims: SumoDims,
}

/// Attributes of a SUMO road user that its vType fixes: read once per id.
#[derive(Debug, Clone)]
pub(crate) struct SumoDims {
    pub length: f64,
    pub width: f64,
    pub height: f64,
    pub vclass: String,
}

/// One traffic light's controlled links: per link index, (incoming lane, outgoing lane), or `None` where the
/// index controls nothing.
pub(crate) type TlsLinks = Vec<Option<(String, String)>>;

/// Bound methods of libsumo, looked up once (a cached bound method costs about 60 % of a fresh lookup).
struct Domain {
    id_list: Py<PyAny>,
    position: Py<PyAny>,
    angle: Py<PyAny>,
    speed: Py<PyAny>,
    length: Py<PyAny>,
    width: Py<PyAny>,
    height: Py<PyAny>,
    vclass: Py<PyAny>,
}

impl Domain {
    fn new(module: &Bound<'_, PyAny>, person: bool) -> PyResult<Self> {
        let m = |name: &str| module.getattr(name).map(Bound::unbind);
        Ok(Self {
            id_list: m("getIDList")?,
            position: m("getPosition")?,
            angle: m("getAngle")?,
            speed: m("getSpeed")?,
            length: m("getLength")?,
            width: m("getWidth")?,
            height: m("getHeight")?,
            vclass: if person { m("getTypeID")? } else { m("getVehicleClass")? },
        })
    }

    fn read(&self, py: Python<'_>, person: bool, dims: &mut HashMap<String, SumoDims>, out: &mut Vec<SumoRaw>) -> PyResult<()> {
        let ids = self.id_list.bind(py).call0()?;
        for item in ids.try_iter()? {
            let item = item?;
            let id: String = item.extract()?;
            let (front_x, front_y): (f64, f64) = self.position.bind(py).call1((&item,))?.extract()?;
            let angle_deg: f64 = self.angle.bind(py).call1((&item,))?.extract()?;
            let speed: f64 = self.speed.bind(py).call1((&item,))?.extract()?;
            let d = match dims.get(&id) {
                Some(d) => d.clone(),
                None => {
                    let d = SumoDims {
                        length: self.length.bind(py).call1((&item,))?.extract()?,
                        width: self.width.bind(py).call1((&item,))?.extract()?,
                        height: self.height.bind(py).call1((&item,))?.extract()?,
                        vclass: if person { "pedestrian".into() } else { self.vclass.bind(py).call1((&item,))?.extract()? },
                    };
                    dims.insert(id.clone(), d.clone());
                    d
                }
            };
            out.push(SumoRaw { id, front_x, front_y, angle_deg, speed, dims: d });
        }
        Ok(())
    }
}

/// An in-process SUMO simulation. libsumo runs one simulation per process: a second `start` restarts the first.
pub(crate) struct LibSumo {
    module: Py<PyAny>,
    step: Py<PyAny>,
    time: Py<PyAny>,
    vehicles: Domain,
    persons: Domain,
    set_speed: Py<PyAny>,
    tls_state: Py<PyAny>,
    dims: HashMap<String, SumoDims>,
}

impl LibSumo {
    /// `libsumo.start(["sumo", *args])`.
    pub fn start(args: &[String]) -> Result<Self, TrafficError> {
        init_python()?;
        Python::attach(|py| -> PyResult<Self> {
            let module = py.import("libsumo")?;
            let mut cmd = vec!["sumo".to_string()];
            cmd.extend(args.iter().cloned());
            module.call_method1("start", (cmd,))?;
            let sim = module.getattr("simulation")?;
            let vehicle = module.getattr("vehicle")?;
            Ok(Self {
                step: module.getattr("simulationStep")?.unbind(),
                time: sim.getattr("getTime")?.unbind(),
                vehicles: Domain::new(&vehicle, false)?,
                persons: Domain::new(&module.getattr("person")?, true)?,
                set_speed: vehicle.getattr("setSpeed")?.unbind(),
                tls_state: module.getattr("trafficlight")?.getattr("getRedYellowGreenState")?.unbind(),
                module: module.into_any().unbind(),
                dims: HashMap::new(),
            })
        })
        .map_err(py_err("libsumo"))
    }

    /// One `simulationStep()`.
    pub fn step(&self) -> Result<(), TrafficError> {
        Python::attach(|py| self.step.bind(py).call0().map(drop)).map_err(py_err("libsumo"))
    }

    /// `simulation.getTime()`, seconds.
    pub fn time(&self) -> Result<f64, TrafficError> {
        Python::attach(|py| self.time.bind(py).call0()?.extract()).map_err(py_err("libsumo"))
    }

    /// Every vehicle and person now, in SUMO's order.
    pub fn read_road_users(&mut self, out: &mut Vec<SumoRaw>) -> Result<(), TrafficError> {
        out.clear();
        let Self { vehicles, persons, dims, .. } = self;
        Python::attach(|py| {
            vehicles.read(py, false, dims, out)?;
            persons.read(py, true, dims, out)
        })
        .map_err(py_err("libsumo"))
    }

    /// Every traffic light's id and controlled links (static for a run).
    pub fn tls_links(&self) -> Result<Vec<(String, TlsLinks)>, TrafficError> {
        Python::attach(|py| -> PyResult<_> {
            let tl = self.module.bind(py).getattr("trafficlight")?;
            let ids: Vec<String> = tl.call_method0("getIDList")?.extract()?;
            let mut out = Vec::new();
            for id in ids {
                let per_link: Vec<Vec<(String, String, String)>> = tl.call_method1("getControlledLinks", (&id,))?.extract()?;
                out.push((id, per_link.into_iter().map(|l| l.into_iter().next().map(|(a, b, _)| (a, b))).collect()));
            }
            Ok(out)
        })
        .map_err(py_err("libsumo"))
    }

    /// The state string of one traffic light (`getRedYellowGreenState`).
    pub fn tls_state(&self, id: &str) -> Result<String, TrafficError> {
        Python::attach(|py| self.tls_state.bind(py).call1((id,))?.extract()).map_err(py_err("libsumo"))
    }

    /// `vehicle.setSpeed(id, speed)`; a negative speed hands control back to SUMO's driver model.
    pub fn set_speed(&self, id: &str, speed_mps: f64) -> Result<(), TrafficError> {
        Python::attach(|py| self.set_speed.bind(py).call1((id, speed_mps)).map(drop)).map_err(py_err("libsumo"))
    }

    /// `vehicle.setSpeedMode(id, mode)` (SUMO's bit set of the checks its driver model applies to a commanded
    /// speed).
    pub fn set_speed_mode(&self, id: &str, mode: i32) -> Result<(), TrafficError> {
        Python::attach(|py| self.module.bind(py).getattr("vehicle")?.call_method1("setSpeedMode", (id, mode)).map(drop)).map_err(py_err("libsumo"))
    }

    /// The lane a vehicle is on and the lanes its route takes from there: `getLaneID`, then per
    /// `getNextLinks` entry its internal (via) lane, when there is one, and the lane it leads to.
    pub fn route_lanes(&self, id: &str) -> Result<Vec<String>, TrafficError> {
        Python::attach(|py| -> PyResult<Vec<String>> {
            let v = self.module.bind(py).getattr("vehicle")?;
            let mut out: Vec<String> = vec![v.call_method1("getLaneID", (id,))?.extract()?];
            for link in v.call_method1("getNextLinks", (id,))?.try_iter()? {
                let link = link?;
                let succ: String = link.get_item(0)?.extract()?;
                let via: String = link.get_item(4)?.extract()?;
                out.extend([via, succ].into_iter().filter(|l| !l.is_empty()));
            }
            Ok(out)
        })
        .map_err(py_err("libsumo"))
    }

    /// Metres the vehicle still drives before it arrives: `getDrivingDistance` to the end of the first lane of
    /// its route's last edge.
    pub fn remaining_route_m(&self, id: &str) -> Result<f64, TrafficError> {
        Python::attach(|py| -> PyResult<f64> {
            let m = self.module.bind(py);
            let v = m.getattr("vehicle")?;
            let route: Vec<String> = v.call_method1("getRoute", (id,))?.extract()?;
            let Some(last) = route.last() else { return Ok(0.0) };
            let length: f64 = m.getattr("lane")?.call_method1("getLength", (format!("{last}_0"),))?.extract()?;
            v.call_method1("getDrivingDistance", (id, last, length))?.extract()
        })
        .map_err(py_err("libsumo"))
    }

    /// `simulation.saveState(path)`.
    pub fn save_state(&self, path: &std::path::Path) -> Result<(), TrafficError> {
        let path = path.to_string_lossy().into_owned();
        Python::attach(|py| self.module.bind(py).getattr("simulation")?.call_method1("saveState", (path,)).map(drop)).map_err(py_err("libsumo"))
    }

    /// `simulation.loadState(path)`.
    pub fn load_state(&self, path: &std::path::Path) -> Result<(), TrafficError> {
        let path = path.to_string_lossy().into_owned();
        Python::attach(|py| self.module.bind(py).getattr("simulation")?.call_method1("loadState", (path,)).map(drop)).map_err(py_err("libsumo"))
    }

    /// Runs a Python snippet with `libsumo` in its globals and returns the pair of numbers it leaves in
    /// `result` (the benchmark's pure-Python peer).
    pub fn run_python(&self, code: &str) -> Result<(f64, f64), TrafficError> {
        let code = CString::new(code).map_err(|e| TrafficError::Simulation(format!("python snippet: {e}")))?;
        Python::attach(|py| -> PyResult<(f64, f64)> {
            let globals = PyDict::new(py);
            globals.set_item("libsumo", self.module.bind(py))?;
            py.run(&code, Some(&globals), None)?;
            globals.get_item("result")?.map(|r| r.extract()).unwrap_or(Ok((f64::NAN, f64::NAN)))
        })
        .map_err(py_err("libsumo"))
    }
}

impl Drop for LibSumo {
    fn drop(&mut self) {
        let _ = Python::attach(|py| self.module.bind(py).call_method0("close").map(drop));
    }
}

const HIGHWAY_ENV_PY: &str = include_str!("highway_env_session.py");

/// One highway-env vehicle, already in the y-up world frame.
#[derive(Debug, Clone)]
pub(crate) struct HighwayRaw {
    pub id: String,
    pub x: f64,
    pub y: f64,
    pub heading: f64,
    pub speed: f64,
    pub length: f64,
    pub width: f64,
    pub kind: String,
    pub is_ego: bool,
}

/// One highway-env lane sampled every metre or two, y-up: centre, left and right edges, width, speed
/// limit, line types (left, right: 0 none, 1 striped, 2 continuous, 3 continuous line).
#[derive(Debug, Clone)]
pub(crate) struct HighwayLane {
    pub id: String,
    pub center: Vec<[f64; 2]>,
    pub left: Vec<[f64; 2]>,
    pub right: Vec<[f64; 2]>,
    pub width: f64,
    pub speed_limit: f64,
    pub line_types: (u8, u8),
}

/// One row of `Session.read()`: id, x, y, heading, speed, length, width, class name, is-ego.
type HighwayRow = (String, f64, f64, f64, f64, f64, f64, String, bool);

fn raw_of((id, x, y, heading, speed, length, width, kind, is_ego): HighwayRow) -> HighwayRaw {
    HighwayRaw { id, x, y, heading, speed, length, width, kind, is_ego }
}

/// A running highway-env environment at 10 Hz.
pub(crate) struct HighwaySession {
    session: Py<PyAny>,
}

impl HighwaySession {
    /// `gym.make(env_id, config=...)`, `reset(seed=...)`; `config_json` is a JSON object of overrides.
    pub fn start(env_id: &str, config_json: &str, seed: u64, ego_driver: &str) -> Result<Self, TrafficError> {
        init_python()?;
        Python::attach(|py| -> PyResult<Self> {
            let module = PyModule::from_code(py, &cstring(HIGHWAY_ENV_PY)?, c"highway_env_session.py", c"interplay_highway_env")?;
            let session = module.getattr("Session")?.call1((env_id, config_json, seed, ego_driver))?;
            Ok(Self { session: session.unbind() })
        })
        .map_err(py_err("highway-env"))
    }

    /// Advances 0.1 s; returns whether the episode ended (crash, arrival, time limit).
    pub fn step(&self, target_speed_mps: Option<f64>) -> Result<bool, TrafficError> {
        Python::attach(|py| self.session.bind(py).call_method1("step", (target_speed_mps,))?.extract()).map_err(py_err("highway-env"))
    }

    /// The env's clock (seconds) and every vehicle.
    pub fn read(&self) -> Result<(f64, Vec<HighwayRaw>), TrafficError> {
        Python::attach(|py| -> PyResult<_> {
            let (t, rows): (f64, Vec<HighwayRow>) = self.session.bind(py).call_method0("read")?.extract()?;
            let vehicles = rows.into_iter().map(raw_of).collect();
            Ok((t, vehicles))
        })
        .map_err(py_err("highway-env"))
    }

    /// Hands the ego's speed to the caller (`Session.take_ego_control`).
    pub fn take_ego_control(&self) -> Result<(), TrafficError> {
        Python::attach(|py| self.session.bind(py).call_method0("take_ego_control").map(drop)).map_err(py_err("highway-env"))
    }

    /// The ego's route centreline, y-up, and the speed limit at each vertex (`Session.ego_path`).
    pub fn ego_path(&self, ahead_m: f64) -> Result<(Vec<[f64; 2]>, Vec<f64>), TrafficError> {
        Python::attach(|py| self.session.bind(py).call_method1("ego_path", (ahead_m,))?.extract()).map_err(py_err("highway-env"))
    }

    /// Every vehicle at each of `steps` steps of a copy of the env, the ego holding `ego_speed_mps`
    /// (`Session.rollout`); the env itself is untouched.
    pub fn rollout(&self, steps: usize, ego_speed_mps: f64) -> Result<Vec<Vec<HighwayRaw>>, TrafficError> {
        Python::attach(|py| -> PyResult<_> {
            let frames: Vec<Vec<HighwayRow>> = self.session.bind(py).call_method1("rollout", (steps, ego_speed_mps))?.extract()?;
            Ok(frames.into_iter().map(|rows| rows.into_iter().map(raw_of).collect()).collect())
        })
        .map_err(py_err("highway-env"))
    }

    /// The road network's lanes, sampled.
    pub fn lanes(&self) -> Result<Vec<HighwayLane>, TrafficError> {
        Python::attach(|py| -> PyResult<_> {
            let rows = self.session.bind(py).call_method0("lanes")?;
            let rows = rows.cast::<PyList>()?;
            let mut out = Vec::with_capacity(rows.len());
            for row in rows.iter() {
                #[allow(clippy::type_complexity)]
                let (id, center, left, right, width, speed_limit, line_types): (String, Vec<[f64; 2]>, Vec<[f64; 2]>, Vec<[f64; 2]>, f64, f64, (u8, u8)) =
                    row.extract()?;
                out.push(HighwayLane { id, center, left, right, width, speed_limit, line_types });
            }
            Ok(out)
        })
        .map_err(py_err("highway-env"))
    }
}

fn cstring(s: &str) -> PyResult<CString> {
    CString::new(s).map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))
}

//! Scenario specifications: `scenarios/<name>/scenario.toml`, parsed once into typed structs, with every file
//! path resolved against the scenario folder.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::error::TrafficError;
use crate::pyenv::project_root;

/// Which simulator drives a scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Backend {
    /// SUMO through libsumo.
    Sumo,
    /// highway-env through gymnasium.
    HighwayEnv,
}

/// The ego vehicle of a scenario.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EgoSpec {
    /// Vehicle id in the simulation; `None` (only for `--sumocfg` runs) picks the first vehicle that appears.
    pub id: Option<String>,
}

/// SUMO sources of a scenario, relative to its folder in the file and absolute once loaded.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SumoFiles {
    /// The `.sumocfg`.
    pub sumocfg: PathBuf,
    /// The `.net.xml` (built by netconvert from `nodes` and `edges` when missing or stale).
    pub net: PathBuf,
    /// Node file.
    pub nodes: Option<PathBuf>,
    /// Edge file.
    pub edges: Option<PathBuf>,
    /// Connection file.
    pub connections: Option<PathBuf>,
    /// Traffic-light program file.
    pub tllogic: Option<PathBuf>,
    /// Route files.
    #[serde(default)]
    pub routes: Vec<PathBuf>,
    /// Extra netconvert arguments.
    #[serde(default)]
    pub netconvert_args: Vec<String>,
}

/// A highway-env environment and its configuration overrides.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HighwayEnvSpec {
    /// Gymnasium id, e.g. `intersection-v0`.
    pub env: String,
    /// Entries passed to `env.configure` (frequencies are always set to a true 10 Hz).
    #[serde(default)]
    pub config: BTreeMap<String, toml::Value>,
    /// Who drives the ego: `idm` (the env's IDM + MOBIL, like its other vehicles) or `mdp` (highway-env's
    /// controlled vehicle holding lane and target speed).
    #[serde(default = "default_ego_driver")]
    pub ego_driver: EgoDriver,
}

/// Who drives a highway-env ego.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EgoDriver {
    /// IDM + MOBIL, like the env's other vehicles.
    Idm,
    /// highway-env's MDPVehicle, always given the IDLE action.
    Mdp,
}

impl EgoDriver {
    /// The name the Python side expects.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Idm => "idm",
            Self::Mdp => "mdp",
        }
    }
}

fn default_ego_driver() -> EgoDriver {
    EgoDriver::Idm
}

/// A scenario of the library (or a user's).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSpec {
    /// Short name.
    pub name: String,
    /// What interaction it is about.
    pub description: String,
    /// Which simulator drives it.
    pub backend: Backend,
    /// Recorded seconds after warm-up.
    pub duration_s: f64,
    /// Seconds simulated before recording starts.
    pub warmup_s: f64,
    /// Evaluation seeds.
    pub seeds: Vec<u64>,
    /// Free-form tags.
    #[serde(default)]
    pub tags: Vec<String>,
    /// LiDAR profile name.
    pub lidar: String,
    /// The ego vehicle.
    pub ego: EgoSpec,
    /// SUMO sources (backend `sumo`).
    pub files: Option<SumoFiles>,
    /// highway-env environment (backend `highway_env`).
    pub highway_env: Option<HighwayEnvSpec>,
    /// The folder the scenario was loaded from (not in the file).
    #[serde(skip)]
    pub dir: PathBuf,
}

/// The library folder: `$INTERPLAY_SCENARIOS`, else `scenarios/` at the repository root.
pub fn library_dir() -> PathBuf {
    std::env::var_os("INTERPLAY_SCENARIOS").map(PathBuf::from).unwrap_or_else(|| project_root().join("scenarios"))
}

/// Names of the library's scenarios, sorted.
pub fn library_names() -> Vec<String> {
    let mut names: Vec<String> = fs::read_dir(library_dir())
        .into_iter()
        .flatten()
        .flatten()
        .filter(|e| e.path().join("scenario.toml").is_file())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

impl ScenarioSpec {
    /// A library name, a scenario folder, or the path of a `scenario.toml`.
    pub fn resolve(name_or_path: &str) -> Result<Self, TrafficError> {
        let as_path = Path::new(name_or_path);
        let file = if as_path.is_file() {
            as_path.to_path_buf()
        } else if as_path.is_dir() {
            as_path.join("scenario.toml")
        } else if name_or_path.contains('/') || name_or_path.ends_with(".toml") {
            return Err(TrafficError::Scenario { path: as_path.to_path_buf(), message: "no such file or folder".into() });
        } else {
            let file = library_dir().join(name_or_path).join("scenario.toml");
            if !file.is_file() {
                return Err(TrafficError::UnknownScenario { name: name_or_path.into(), available: library_names().join(", ") });
            }
            file
        };
        Self::load(&file)
    }

    /// Parses and validates one `scenario.toml`.
    pub fn load(file: &Path) -> Result<Self, TrafficError> {
        let text = fs::read_to_string(file).map_err(|e| TrafficError::Scenario { path: file.into(), message: e.to_string() })?;
        Self::parse(&text, file)
    }

    /// Parses and validates the text of a `scenario.toml` found at `file` (its folder resolves the files;
    /// nothing is read from disk).
    pub fn parse(text: &str, file: &Path) -> Result<Self, TrafficError> {
        let mut spec: Self = toml::from_str(text)
            .map_err(|e| TrafficError::Scenario { path: file.into(), message: e.to_string().trim_end().to_string() })?;
        spec.dir = file.parent().map(Path::to_path_buf).unwrap_or_default();
        spec.resolve_files();
        spec.validate().map_err(|message| TrafficError::Scenario { path: file.into(), message })?;
        Ok(spec)
    }

    /// An ad-hoc scenario for a user's own `.sumocfg`, run as it is; its net is read from the config.
    pub fn from_sumocfg(sumocfg: &Path, duration_s: f64, warmup_s: f64, ego: Option<String>) -> Result<Self, TrafficError> {
        let err = |message: String| TrafficError::Scenario { path: sumocfg.into(), message };
        let text = fs::read_to_string(sumocfg).map_err(|e| err(e.to_string()))?;
        let doc = roxmltree::Document::parse(&text).map_err(|e| err(format!("not valid XML: {e}")))?;
        let value_of = |tag: &str| doc.descendants().find(|n| n.has_tag_name(tag)).and_then(|n| n.attribute("value")).map(str::to_string);
        let net = value_of("net-file").ok_or_else(|| err("no <net-file value=...> in <input>".into()))?;
        let routes = value_of("route-files").map(|r| r.split(',').map(|s| PathBuf::from(s.trim())).collect()).unwrap_or_default();
        let dir = sumocfg.parent().map(Path::to_path_buf).unwrap_or_default();
        let name = sumocfg.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "sumocfg".into());
        let mut spec = Self {
            name,
            description: format!("user SUMO scenario {}", sumocfg.display()),
            backend: Backend::Sumo,
            duration_s,
            warmup_s,
            seeds: vec![1],
            tags: vec!["user".into()],
            lidar: "hdl64".into(),
            ego: EgoSpec { id: ego },
            files: Some(SumoFiles {
                sumocfg: sumocfg.file_name().map(PathBuf::from).unwrap_or_default(),
                net: PathBuf::from(net),
                nodes: None,
                edges: None,
                connections: None,
                tllogic: None,
                routes,
                netconvert_args: vec![],
            }),
            highway_env: None,
            dir,
        };
        spec.resolve_files();
        spec.validate().map_err(err)?;
        Ok(spec)
    }

    fn resolve_files(&mut self) {
        let dir = self.dir.clone();
        let abs = |p: &mut PathBuf| *p = dir.join(&*p);
        if let Some(f) = self.files.as_mut() {
            abs(&mut f.sumocfg);
            abs(&mut f.net);
            for p in [&mut f.nodes, &mut f.edges, &mut f.connections, &mut f.tllogic].into_iter().flatten() {
                abs(p);
            }
            f.routes.iter_mut().for_each(abs);
        }
    }

    fn validate(&self) -> Result<(), String> {
        if !(self.duration_s.is_finite() && self.duration_s > 0.0) {
            return Err(format!("field `duration_s`: expected a positive number of seconds, got {}", self.duration_s));
        }
        if !(self.warmup_s.is_finite() && self.warmup_s >= 0.0) {
            return Err(format!("field `warmup_s`: expected zero or more seconds, got {}", self.warmup_s));
        }
        if self.seeds.is_empty() {
            return Err("field `seeds`: expected at least one seed".into());
        }
        match self.backend {
            Backend::Sumo => {
                let f = self.files.as_ref().ok_or("backend `sumo` needs a [files] table (sumocfg, net, ...)")?;
                if !f.sumocfg.is_file() {
                    return Err(format!("field `files.sumocfg`: {} does not exist", f.sumocfg.display()));
                }
                for p in [&f.nodes, &f.edges, &f.connections, &f.tllogic].into_iter().flatten().chain(&f.routes) {
                    if !p.is_file() {
                        return Err(format!("field `files`: {} does not exist", p.display()));
                    }
                }
                if f.nodes.is_some() != f.edges.is_some() {
                    return Err("fields `files.nodes` and `files.edges`: give both (to build the net) or neither".into());
                }
                if !f.net.is_file() && f.nodes.is_none() {
                    return Err(format!("field `files.net`: {} does not exist and no `nodes`/`edges` are given to build it", f.net.display()));
                }
            }
            Backend::HighwayEnv => {
                if self.highway_env.is_none() {
                    return Err("backend `highway_env` needs a [highway_env] table with `env`".into());
                }
            }
        }
        Ok(())
    }

    /// Number of frames a full run records.
    pub fn num_frames(&self) -> u64 {
        (self.duration_s / scene::FRAME_DT_S).round() as u64
    }
}

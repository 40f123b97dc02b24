//! `harness sweep`: scenario x seed x predictor x LiDAR profile, each run in its own `harness scenario` process
//! (libsumo allows one simulation per process), `--jobs` at a time; a failing run is reported and the rest go
//! on. The summary goes to `results/<suite>/summary.{json,csv,md}` (a shard writes `summary.shard-K-of-N.*`,
//! which `harness merge` joins). `--baseline FILE --tolerance T` exits non-zero on a regression and says which
//! metric of which run moved by how much.
//!
//! Sharding is by run index (`index % N == K`, K from 0), so the shards of a Kubernetes Indexed Job
//! (`--shard $JOB_COMPLETION_INDEX/N`) or a Slurm array (`--shard $SLURM_ARRAY_TASK_ID/N`) split the suite
//! without a scheduler of our own; see `deploy/`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use anyhow::{Context, Result, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use serde::{Deserialize, Serialize};

/// A suite: the product of its lists.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Suite {
    /// Name (the output folder).
    pub name: String,
    /// Scenario names or folders.
    pub scenarios: Vec<String>,
    /// Seeds.
    pub seeds: Vec<u64>,
    /// Predictors (`harness scenario --predictor` values).
    pub predictors: Vec<String>,
    /// LiDAR profiles.
    #[serde(default = "default_lidar")]
    pub lidar: Vec<String>,
    /// Ego policies (`harness scenario --ego` values).
    #[serde(default = "default_ego")]
    pub ego: Vec<String>,
    /// Frames per run (default: each scenario's duration).
    #[serde(default)]
    pub frames: Option<u64>,
    /// Seconds past each scenario's warm-up before the first record (`harness scenario --lead-s`; default 0):
    /// one number for every scenario, or a table by scenario (`lead_s = { 4way_stop = 25, highway_merge = 20 }`,
    /// 0 for those it leaves out).
    #[serde(default)]
    pub lead_s: Option<Lead>,
    /// Checkpoint folder per learned predictor (default: `models/<variant>_cpu`), e.g.
    /// `checkpoints = { spagnn = "models/spagnn_stage2_cpu" }`.
    #[serde(default)]
    pub checkpoints: BTreeMap<String, PathBuf>,
}

/// A suite's `lead_s`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(untagged)]
pub enum Lead {
    /// The same for every scenario.
    All(f64),
    /// By scenario name (as the suite lists it); 0 for the others.
    ByScenario(BTreeMap<String, f64>),
}

impl Lead {
    fn for_scenario(&self, scenario: &str) -> f64 {
        match self {
            Lead::All(s) => *s,
            Lead::ByScenario(m) => m.get(scenario).copied().unwrap_or(0.0),
        }
    }

    fn values(&self) -> Vec<f64> {
        match self {
            Lead::All(s) => vec![*s],
            Lead::ByScenario(m) => m.values().copied().collect(),
        }
    }
}

fn default_lidar() -> Vec<String> {
    vec!["hdl64".into()]
}

fn default_ego() -> Vec<String> {
    vec!["sumo".into()]
}

fn is_sumo(e: &str) -> bool {
    e == "sumo"
}

/// The built-in suites.
/// The built-in suites' lead (`harness scenario --lead-s`) by library scenario: the egos enter 420-560 m before
/// their junctions at warm-up; after it SUMO has brought them to 100-150 m before (highway_merge's faster ego
/// gets a shorter lead). Measured with const-velocity, `--ego yield`, seed 1, 200 frames: the ego then clears the
/// 4-way stop after 9.6 s, the roundabout 9.1 s, dense_grid 6.8 s, the merge 8.3 s, and waits at the unprotected
/// left.
fn junction_leads() -> Lead {
    let leads = [("4way_stop", 25.0), ("unprotected_left", 25.0), ("car_following", 25.0), ("highway_merge", 20.0), ("roundabout", 25.0), ("dense_grid", 25.0)];
    Lead::ByScenario(leads.iter().map(|(k, v)| (k.to_string(), *v)).collect())
}

fn builtin(name: &str) -> Option<Suite> {
    let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    match name {
        "ci" => Some(Suite {
            name: "ci".into(),
            scenarios: s(&["4way_stop", "unprotected_left", "car_following", "highway_merge"]),
            seeds: vec![1],
            // The shipped model (`models/spagnn_cpu`) beside the two baselines: CI guards its metrics and the
            // closed loop it drives within 0.01 % relative (bit for bit on one machine: tests/determinism.rs).
            // 150 frames (15 s) keep the suite a few minutes on 2 cores; from the benchmark's lead, so that the
            // guarded closed loop meets the junctions (with no lead, before the thirty-eighth session, it did not).
            predictors: s(&["spagnn", "const-velocity", "oracle"]),
            lidar: s(&["hdl64"]),
            ego: s(&["sumo", "yield"]),
            frames: Some(150),
            lead_s: Some(junction_leads()),
            checkpoints: BTreeMap::new(),
        }),
        // Tables I and III with the closed loop (results/BENCHMARK.md): every predictor, both LiDAR profiles, the
        // forecast-aware ego (every metric is measured in the closed loop it drives), the held-out seed 1, 200
        // frames (20 s, 170 of them scored against a full 3 s future) from 25 s after each scenario's warm-up
        // (20 s on highway_merge): the library's egos enter 420-560 m before their junctions at warm-up, so SUMO
        // drives them for the lead (`--lead-s`) and the yield ego takes over 100-150 m before the junction, which
        // it reaches, crosses or queues at within the 20 s (with no lead, the sweep before the thirty-eighth
        // session, no ego came near a junction, and it saw 0.78 actors a frame in the median run). 156 runs,
        // 15 min on 2 cores (measured in the thirty-eighth session). `suites/benchmark_full.toml` is the full form
        // (seeds 1-3, both ego policies, whole durations after the same lead: 936 runs) for shards.
        "benchmark" => Some(Suite {
            name: "benchmark".into(),
            scenarios: s(&["4way_stop", "unprotected_left", "car_following", "highway_merge", "roundabout", "dense_grid"]),
            seeds: vec![1],
            predictors: s(&["spagnn", "mlp", "mlp-rroi", "gnn", "gnn-global-boxes", "gnn-relative-boxes", "d+t+cv", "d+t+ctrv", "e2e-slstm", "e2e-csp", "e2e-carnet", "const-velocity", "oracle"]),
            lidar: s(&["hdl64", "hdl32"]),
            ego: s(&["yield"]),
            frames: Some(200),
            lead_s: Some(junction_leads()),
            // Table III's SpAGNN row at the ablations' budget: its second stage on the same frozen backbone. The
            // detect-track-forecast rows take their detections from that checkpoint too, so every learned row of
            // the table sees through one detector (the frozen backbone the second stages were trained on),
            // whichever `models/spagnn_cpu` the main job ships.
            checkpoints: ["spagnn", "d+t+cv", "d+t+ctrv"].iter().map(|p| (p.to_string(), PathBuf::from("models/spagnn_stage2_cpu"))).collect(),
        }),
        // The forecast-aware ego across the library (hwenv_highway left out: its oracle's look-ahead steps 50
        // highway-env vehicles 30 times a frame, about 1 s per frame).
        "ego" => Some(Suite {
            name: "ego".into(),
            scenarios: s(&["4way_stop", "unprotected_left", "car_following", "highway_merge", "roundabout", "dense_grid", "hwenv_merge", "hwenv_intersection", "hwenv_roundabout"]),
            seeds: vec![1],
            predictors: s(&["spagnn", "const-velocity", "oracle"]),
            lidar: s(&["hdl64"]),
            ego: s(&["sumo", "yield"]),
            frames: None,
            lead_s: None,
            checkpoints: BTreeMap::new(),
        }),
        _ => None,
    }
}

/// One run of a suite.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub struct RunKey {
    /// Scenario.
    pub scenario: String,
    /// Seed.
    pub seed: u64,
    /// Predictor.
    pub predictor: String,
    /// LiDAR profile.
    pub lidar: String,
    /// Ego policy (absent in summaries written before the forecast-aware ego: `sumo`).
    #[serde(default = "sumo_ego", skip_serializing_if = "is_sumo")]
    pub ego: String,
}

fn sumo_ego() -> String {
    "sumo".into()
}

impl RunKey {
    /// The run id `harness scenario` would choose by default.
    fn run_id(&self) -> String {
        let ego = if is_sumo(&self.ego) { String::new() } else { format!("_{}", self.ego) };
        format!("{}_{}{ego}_s{}", self.predictor, self.lidar, self.seed)
    }

    fn label(&self) -> String {
        let ego = if is_sumo(&self.ego) { String::new() } else { format!(" ego {}", self.ego) };
        format!("{} seed {} {} {}{ego}", self.scenario, self.seed, self.predictor, self.lidar)
    }
}

/// A run's outcome in the summary.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct RunRow {
    /// Which run.
    #[serde(flatten)]
    pub key: RunKey,
    /// `ok` or `failed`.
    pub status: String,
    /// Why it failed (the last lines of its stderr).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// Its metrics, flattened (`detection.ap.0.7`, `forecast.l2_cm.3s`, ...).
    #[serde(default)]
    pub metrics: BTreeMap<String, f64>,
    /// The model behind a learned predictor's run, from its `run.json`: checkpoint folder, iteration, the
    /// weights' sha256 (first 12 digits) and the compute backend (absent for the named baselines).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<String>,
    /// Peak resident memory of its process, MiB (Linux; absent where unknown). Not in the summary (it varies
    /// from run to run, and summaries are byte-identical for the same suite): in `resources.json`.
    #[serde(skip)]
    pub peak_rss_mib: Option<f64>,
    /// Wall time of its process, seconds (in `resources.json`, like the memory).
    #[serde(skip)]
    pub wall_s: Option<f64>,
}

/// What a run cost, as `resources.json` keeps it (by run label; a `--resume` keeps the entries of runs it
/// does not redo).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
struct Resources {
    status: String,
    peak_rss_mib: Option<f64>,
    wall_s: Option<f64>,
}

/// Peak resident memory of this process, MiB.
fn own_peak_rss_mib() -> Option<f64> {
    peak_rss_mib(Path::new("/proc/self/status"))
}

/// Updates `dir/resources.json` with this invocation's runs and prints the spread of their peak memory.
fn write_resources(dir: &Path, rows: &[RunRow]) -> Result<()> {
    let path = dir.join("resources.json");
    let mut all: BTreeMap<String, Resources> = std::fs::read(&path).ok().and_then(|b| serde_json::from_slice::<serde_json::Value>(&b).ok()).and_then(|v| serde_json::from_value(v.get("runs")?.clone()).ok()).unwrap_or_default();
    for r in rows.iter().filter(|r| r.wall_s.is_some()) {
        all.insert(r.key.label(), Resources { status: r.status.clone(), peak_rss_mib: r.peak_rss_mib, wall_s: r.wall_s });
    }
    let json = serde_json::json!({"sweep_peak_rss_mib": own_peak_rss_mib(), "runs": all});
    spagnn::checkpoint::write_atomic(&path, &serde_json::to_vec_pretty(&json)?)?;
    let mut rss: Vec<f64> = rows.iter().filter_map(|r| r.peak_rss_mib).collect();
    rss.sort_by(f64::total_cmp);
    if let (Some(lo), Some(hi)) = (rss.first(), rss.last()) {
        println!(
            "peak RSS per run ({} runs): min {lo:.0} MiB, median {:.0} MiB, max {hi:.0} MiB; this sweep process {:.0} MiB ({})",
            rss.len(),
            rss[rss.len() / 2],
            own_peak_rss_mib().unwrap_or(f64::NAN),
            path.display()
        );
    }
    Ok(())
}

/// Removes what killed earlier attempts of a run left (`.<run_id>.<pid>.partial` folders): a run about to be
/// done again is not running anywhere else (the runs of one suite are disjoint across shards and jobs).
fn remove_stale_partials(runs_root: &Path, key: &RunKey) {
    let dir = runs_root.join(scenario_name(&key.scenario));
    let prefix = format!(".{}.", key.run_id());
    for e in std::fs::read_dir(&dir).into_iter().flatten().flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with(&prefix) && name.ends_with(".partial") {
            let _ = std::fs::remove_dir_all(e.path());
        }
    }
}

/// `harness sweep` arguments.
#[derive(Args, Debug)]
pub struct SweepArgs {
    /// `ci`, `benchmark`, `ego`, or a suite TOML file (name, scenarios, seeds, predictors, lidar, ego, frames,
    /// lead_s, checkpoints).
    #[arg(long)]
    suite: String,
    /// This shard only: `K/N` runs those with index % N == K (K from 0).
    #[arg(long)]
    shard: Option<String>,
    /// Runs at a time.
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// Results root: runs in `<root>/<suite>/runs/`, the summary in `<root>/<suite>/`.
    #[arg(long, default_value = "results")]
    results: PathBuf,
    /// Skip runs whose results are complete (their metrics.json exists).
    #[arg(long)]
    resume: bool,
    /// A summary.json to compare with: a metric moving past --tolerance is a regression (exit 1).
    #[arg(long)]
    baseline: Option<PathBuf>,
    /// Allowed change per metric: absolute, or relative with a trailing % (e.g. 0.02 or 5%).
    #[arg(long, default_value = "1e-9")]
    tolerance: String,
}

/// `harness merge` arguments.
#[derive(Args, Debug)]
pub struct MergeArgs {
    /// Shard summaries (`summary.shard-K-of-N.json`) to join, or a suite's summary followed by the summary of
    /// some of its runs done again: a run given by a later input replaces an earlier input's.
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
    /// Folder of the merged summary.{json,csv,md}.
    #[arg(long)]
    out: PathBuf,
    /// Merge shard summaries although some shards of the suite are not given.
    #[arg(long)]
    partial: bool,
}

fn load_suite(name: &str) -> Result<Suite> {
    if let Some(s) = builtin(name) {
        return Ok(s);
    }
    let path = Path::new(name);
    if !path.is_file() {
        bail!("--suite {name}: not a built-in suite (ci, benchmark, ego) and no such file");
    }
    let text = std::fs::read_to_string(path).with_context(|| format!("--suite {name}"))?;
    let suite: Suite = toml::from_str(&text).map_err(|e| anyhow::anyhow!("--suite {name}: {}", e.to_string().trim_end()))?;
    if suite.scenarios.is_empty() || suite.seeds.is_empty() || suite.predictors.is_empty() || suite.lidar.is_empty() || suite.ego.is_empty() {
        bail!("--suite {name}: scenarios, seeds, predictors, lidar and ego must each list at least one value");
    }
    if suite.name.is_empty() || suite.name.contains(['/', '\\']) || suite.name.starts_with('.') {
        bail!("--suite {name}: name '{}' must be a plain folder name", suite.name);
    }
    if let Some(bad) = suite.lead_s.iter().flat_map(Lead::values).find(|l| !(l.is_finite() && *l >= 0.0)) {
        bail!("--suite {name}: lead_s {bad}: expected zero or more seconds");
    }
    if let Some(Lead::ByScenario(m)) = &suite.lead_s {
        if let Some(other) = m.keys().find(|k| !suite.scenarios.contains(k)) {
            bail!("--suite {name}: lead_s names scenario '{other}', which the suite does not list");
        }
    }
    // Names checked here, once, rather than by every run failing alike. A scenario folder is only looked for:
    // what is in it is the run's to read (a broken one fails its runs and the rest finish).
    let library = traffic::scenario::library_names();
    if let Some(sc) = suite.scenarios.iter().find(|sc| !library.contains(sc) && !Path::new(sc.as_str()).exists()) {
        bail!("--suite {name}: scenario '{sc}' is neither in the library ({}) nor a folder or file", library.join(", "));
    }
    for p in &suite.predictors {
        <crate::predictors::Predictor as clap::ValueEnum>::from_str(p, false).map_err(|_| {
            let names: Vec<String> = <crate::predictors::Predictor as clap::ValueEnum>::value_variants().iter().filter_map(clap::ValueEnum::to_possible_value).map(|v| v.get_name().to_string()).collect();
            anyhow::anyhow!("--suite {name}: predictor '{p}' is not one of {}", names.join(", "))
        })?;
    }
    for e in &suite.ego {
        <crate::cmd_scenario::EgoPolicy as clap::ValueEnum>::from_str(e, false).map_err(|_| anyhow::anyhow!("--suite {name}: ego '{e}' is not sumo or yield"))?;
    }
    for l in &suite.lidar {
        sensor_sim::LidarProfile::resolve(l).map_err(|e| anyhow::anyhow!("--suite {name}: lidar '{l}': {e}"))?;
    }
    if suite.frames == Some(0) {
        bail!("--suite {name}: frames = 0: a run needs at least one frame");
    }
    Ok(suite)
}

fn parse_shard(s: &str) -> Result<(usize, usize)> {
    let (k, n) = s.split_once('/').with_context(|| format!("--shard {s}: expected K/N"))?;
    let (k, n): (usize, usize) = (k.trim().parse().with_context(|| format!("--shard {s}: K"))?, n.trim().parse().with_context(|| format!("--shard {s}: N"))?);
    if n == 0 || k >= n {
        bail!("--shard {s}: need 0 <= K < N");
    }
    Ok((k, n))
}

/// Every run of a suite, in a fixed order.
pub fn runs(suite: &Suite) -> Vec<RunKey> {
    let mut out = Vec::new();
    for scenario in &suite.scenarios {
        for &seed in &suite.seeds {
            for lidar in &suite.lidar {
                for ego in &suite.ego {
                    for predictor in &suite.predictors {
                        out.push(RunKey { scenario: scenario.clone(), seed, predictor: predictor.clone(), lidar: lidar.clone(), ego: ego.clone() });
                    }
                }
            }
        }
    }
    out
}

fn flatten(prefix: &str, v: &serde_json::Value, out: &mut BTreeMap<String, f64>) {
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                flatten(&if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") }, x, out);
            }
        }
        serde_json::Value::Number(n) => {
            if let Some(x) = n.as_f64() {
                out.insert(prefix.to_string(), x);
            }
        }
        _ => {}
    }
}

fn peak_rss_mib(status_path: &Path) -> Option<f64> {
    let text = std::fs::read_to_string(status_path).ok()?;
    let line = text.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

fn run_one(key: &RunKey, suite: &Suite, runs_root: &Path) -> RunRow {
    let exe = match std::env::current_exe() {
        Ok(e) => e,
        Err(e) => return RunRow { key: key.clone(), status: "failed".into(), error: Some(format!("locating the harness binary: {e}")), metrics: BTreeMap::new(), model: None, peak_rss_mib: None, wall_s: None },
    };
    remove_stale_partials(runs_root, key);
    let started = std::time::Instant::now();
    let mut cmd = Command::new(exe);
    cmd.args(["scenario", &key.scenario, "--seed", &key.seed.to_string(), "--predictor", &key.predictor, "--lidar", &key.lidar, "--ego", &key.ego, "--pictures", "0"]);
    cmd.arg("--results").arg(runs_root).args(["--run-id", &key.run_id()]);
    if let Some(f) = suite.frames {
        cmd.args(["--frames", &f.to_string()]);
    }
    if let Some(lead) = suite.lead_s.as_ref().map(|l| l.for_scenario(&key.scenario)).filter(|&l| l != 0.0) {
        cmd.args(["--lead-s", &lead.to_string()]);
    }
    if let Some(dir) = suite.checkpoints.get(&key.predictor) {
        // A relative folder is the working directory's, else the repository's (`models/...` from anywhere).
        let dir = if dir.is_relative() && !dir.exists() { traffic::pyenv::project_root().join(dir) } else { dir.clone() };
        cmd.arg("--checkpoint").arg(dir);
    }
    let child = cmd.stdin(Stdio::null()).stdout(Stdio::null()).stderr(Stdio::piped()).spawn();
    let mut child = match child {
        Ok(c) => c,
        Err(e) => return RunRow { key: key.clone(), status: "failed".into(), error: Some(format!("starting harness scenario: {e}")), metrics: BTreeMap::new(), model: None, peak_rss_mib: None, wall_s: None },
    };
    let status_path = PathBuf::from(format!("/proc/{}/status", child.id()));
    let stderr = child.stderr.take();
    let reader = std::thread::spawn(move || stderr.map(|e| std::io::read_to_string(e).unwrap_or_default()).unwrap_or_default());
    // Sample the child's high-water mark while it runs (it is gone from /proc once reaped).
    let mut rss = None;
    let status = loop {
        if let Some(r) = peak_rss_mib(&status_path) {
            rss = Some(r);
        }
        match child.try_wait() {
            Ok(Some(s)) => break Ok(s),
            Ok(None) => std::thread::sleep(std::time::Duration::from_millis(200)),
            Err(e) => break Err(e),
        }
    };
    let err_text = reader.join().unwrap_or_default();
    let wall_s = Some(started.elapsed().as_secs_f64());
    let tail = |t: &str| t.lines().rev().take(3).collect::<Vec<_>>().into_iter().rev().collect::<Vec<_>>().join(" | ");
    match status {
        Ok(s) if s.success() => {
            let dir = runs_root.join(scenario_name(&key.scenario)).join(key.run_id());
            match run_metrics(&dir) {
                Ok((metrics, model)) => RunRow { key: key.clone(), status: "ok".into(), error: None, metrics, model, peak_rss_mib: rss, wall_s },
                Err(e) => RunRow { key: key.clone(), status: "failed".into(), error: Some(format!("{}: {e:#}", dir.display())), metrics: BTreeMap::new(), model: None, peak_rss_mib: rss, wall_s },
            }
        }
        Ok(s) => RunRow { key: key.clone(), status: "failed".into(), error: Some(format!("{s}: {}", tail(&err_text))), metrics: BTreeMap::new(), model: None, peak_rss_mib: rss, wall_s },
        Err(e) => RunRow { key: key.clone(), status: "failed".into(), error: Some(format!("waiting: {e}")), metrics: BTreeMap::new(), model: None, peak_rss_mib: rss, wall_s },
    }
}

/// The folder name a scenario's runs go to (its name; a folder path's last component).
fn scenario_name(s: &str) -> String {
    match traffic::ScenarioSpec::resolve(s) {
        Ok(spec) => spec.name,
        Err(_) => Path::new(s).file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_else(|| s.to_string()),
    }
}

/// Recall of the second operating point of the tables (the paper reports 80 % and 95 %).
pub const SECOND_RECALL: f64 = 0.95;

/// A finished run's metrics, flattened: its `metrics.json` (at the run's recall, 80 % by default) and, under
/// `recall_95.`, the same report recomputed from its `frames.jsonl` at [`SECOND_RECALL`]; and the model it ran
/// (see [`RunRow::model`]).
fn run_metrics(dir: &Path) -> Result<(BTreeMap<String, f64>, Option<String>)> {
    let path = dir.join("metrics.json");
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&path).with_context(|| format!("reading {}", path.display()))?).with_context(|| path.display().to_string())?;
    let mut metrics = BTreeMap::new();
    flatten("", &v, &mut metrics);
    let frames = crate::results::read_frames(&dir.join("frames.jsonl"))?;
    let cfg = metrics::EvalConfig { recall: SECOND_RECALL, ..metrics::EvalConfig::default() };
    let at = serde_json::to_value(metrics::evaluate(&frames, &cfg)?)?;
    flatten("recall_95", &at, &mut metrics);
    drop_undefined_all(&mut metrics);
    Ok((metrics, run_model(dir)))
}

/// Leaves out of a run's flattened metrics (under `prefix`) the means over an empty set, which `metrics.json`
/// writes as 0.0 to stay finite: AP and recall without ground truth (`detection.num_gt` 0) and the forecast errors without a
/// matched detection (`forecast.num_matched` 0). A table's mean over runs then skips them instead of counting a
/// scene without actors as a detector that found nothing (or forecast perfectly). The counts stay; so do the
/// collision rates, which are defined (0) without trajectories.
fn drop_undefined(prefix: &str, metrics: &mut BTreeMap<String, f64>) {
    let zero = |m: &BTreeMap<String, f64>, k: &str| m.get(&format!("{prefix}{k}")) == Some(&0.0);
    let no_gt = zero(metrics, "detection.num_gt");
    let no_match = zero(metrics, "forecast.num_matched");
    metrics.retain(|k, _| {
        let Some(rest) = k.strip_prefix(prefix) else { return true };
        if prefix.is_empty() && rest.starts_with("recall_95.") {
            return true;
        }
        let detection = rest.starts_with("detection.ap.") || rest == "operating_point.achieved_recall";
        !(no_gt && detection || no_match && rest.starts_with("forecast.") && rest != "forecast.num_matched")
    });
}

/// [`drop_undefined`] at both operating points (the run's, and `recall_95.`).
fn drop_undefined_all(metrics: &mut BTreeMap<String, f64>) {
    drop_undefined("", metrics);
    drop_undefined("recall_95.", metrics);
}

/// `<checkpoint folder, from the repository root> iteration N sha256 <12 digits> on <backend>` from a run's `run.json`.
fn run_model(dir: &Path) -> Option<String> {
    let run: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("run.json")).ok()?).ok()?;
    let ck = run.get("checkpoint")?;
    let ck_dir = PathBuf::from(ck.get("dir")?.as_str()?);
    let root = traffic::pyenv::project_root();
    let name = ck_dir.strip_prefix(&root).unwrap_or(&ck_dir).display().to_string();
    let sha = ck.get("sha256").and_then(serde_json::Value::as_str).unwrap_or_default();
    // The iteration the run recorded; runs written before run.json carried it: the checkpoint's state.json now.
    let iteration = ck.get("iteration").and_then(serde_json::Value::as_u64).or_else(|| std::fs::read(ck_dir.join("state.json")).ok().and_then(|b| serde_json::from_slice::<serde_json::Value>(&b).ok()).and_then(|v| v.get("iteration")?.as_u64()));
    let backend = run.get("backend").and_then(serde_json::Value::as_str).unwrap_or("?");
    Some(format!("{name}{} sha256 {} on {backend}", iteration.map(|i| format!(" iteration {i}")).unwrap_or_default(), &sha[..sha.len().min(12)]))
}

/// Metrics in the tables, in order.
const TABLE: [(&str, &str); 14] = [
    ("detection.ap.0.5", "AP.5"),
    ("detection.ap.0.7", "AP.7"),
    ("forecast.l2_cm.0s", "L2 0s cm"),
    ("forecast.l2_cm.1s", "L2 1s cm"),
    ("forecast.l2_cm.3s", "L2 3s cm"),
    ("forecast.heading_deg.3s", "head 3s deg"),
    ("forecast.nll.centroid_3s", "NLL 3s"),
    ("collision_permille.0-1s", "coll 0-1s"),
    ("collision_permille.0-3s", "coll 0-3s"),
    ("ego.collisions", "ego coll"),
    ("ego.progress_m", "ego prog m"),
    ("ego.time_to_clear_junction_s", "ego clear s"),
    ("ego.min_ttc_s", "ego min TTC s"),
    ("forecast.num_matched", "matched"),
];

/// A shard's place in its suite, as a shard summary records it (so that `merge` can tell a shard is missing).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
struct ShardOf {
    index: usize,
    count: usize,
    /// The runs of the whole suite.
    suite_runs: usize,
}

fn write_summary(dir: &Path, stem: &str, suite: &str, rows: &[RunRow], shard: Option<ShardOf>) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut v = serde_json::json!({"suite": suite, "runs": rows});
    if let Some(sh) = shard {
        v["shard"] = serde_json::to_value(sh)?;
    }
    let json = serde_json::to_vec_pretty(&v)?;
    spagnn::checkpoint::write_atomic(&dir.join(format!("{stem}.json")), &json)?;
    let mut csv = String::from("scenario,seed,predictor,lidar,ego,status");
    for (k, _) in TABLE {
        csv.push(',');
        csv.push_str(k);
    }
    csv.push('\n');
    let mut md = format!("# {suite}\n\n| scenario | seed | predictor | lidar | ego | status |");
    for (_, h) in TABLE {
        md.push_str(&format!(" {h} |"));
    }
    md.push_str("\n|---|---|---|---|---|---|");
    md.push_str(&"---|".repeat(TABLE.len()));
    md.push('\n');
    for r in rows {
        csv.push_str(&format!("{},{},{},{},{},{}", r.key.scenario, r.key.seed, r.key.predictor, r.key.lidar, r.key.ego, r.status));
        md.push_str(&format!("| {} | {} | {} | {} | {} | {} |", r.key.scenario, r.key.seed, r.key.predictor, r.key.lidar, r.key.ego, r.status));
        for (k, _) in TABLE {
            let v = r.metrics.get(k).map(|v| format!("{v:.3}")).unwrap_or_default();
            csv.push(',');
            csv.push_str(&v);
            md.push_str(&format!(" {v} |"));
        }
        csv.push('\n');
        md.push('\n');
    }
    let failed: Vec<&RunRow> = rows.iter().filter(|r| r.status != "ok").collect();
    if !failed.is_empty() {
        md.push_str("\nFailed runs:\n\n");
        for r in failed {
            md.push_str(&format!("- {}: {}\n", r.key.label(), r.error.as_deref().unwrap_or("?")));
        }
    }
    spagnn::checkpoint::write_atomic(&dir.join(format!("{stem}.csv")), csv.as_bytes())?;
    spagnn::checkpoint::write_atomic(&dir.join(format!("{stem}.md")), md.as_bytes())?;
    Ok(())
}

/// Compares rows with a baseline summary; returns the regressions in words.
pub fn regressions(rows: &[RunRow], baseline: &[RunRow], tolerance: &str) -> Result<Vec<String>> {
    let (relative, tol) = match tolerance.strip_suffix('%') {
        Some(p) => (true, p.trim().parse::<f64>().with_context(|| format!("--tolerance {tolerance}"))? / 100.0),
        None => (false, tolerance.trim().parse::<f64>().with_context(|| format!("--tolerance {tolerance}"))?),
    };
    if !(tol >= 0.0) {
        bail!("--tolerance {tolerance}: must be >= 0");
    }
    let mut out = Vec::new();
    for b in baseline {
        let Some(r) = rows.iter().find(|r| r.key == b.key) else { continue };
        if r.status != "ok" {
            out.push(format!("{}: failed ({}), the baseline passed", r.key.label(), r.error.as_deref().unwrap_or("?")));
            continue;
        }
        for (k, bv) in &b.metrics {
            let Some(v) = r.metrics.get(k) else {
                out.push(format!("{}: {k} missing (baseline {bv})", r.key.label()));
                continue;
            };
            let allowed = if relative { tol * bv.abs() } else { tol };
            if (v - bv).abs() > allowed {
                out.push(format!("{}: {k} {bv} -> {v} ({:+.6}, allowed +-{allowed:.6})", r.key.label(), v - bv));
            }
        }
    }
    Ok(out)
}

fn read_rows(path: &Path) -> Result<Vec<RunRow>> {
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(path).with_context(|| format!("reading {}", path.display()))?).with_context(|| format!("{}: not JSON", path.display()))?;
    let mut rows: Vec<RunRow> = serde_json::from_value(v.get("runs").cloned().unwrap_or_default()).with_context(|| format!("{}: no 'runs' list of sweep rows", path.display()))?;
    // Summaries written before the empty means were left out read as if they had been.
    for r in &mut rows {
        drop_undefined_all(&mut r.metrics);
    }
    Ok(rows)
}

/// `harness sweep`.
pub fn sweep(a: &SweepArgs) -> Result<()> {
    let suite = load_suite(&a.suite)?;
    let tol_check = regressions(&[], &[], &a.tolerance);
    tol_check?;
    let baseline = a.baseline.as_deref().map(read_rows).transpose()?;
    let all = runs(&suite);
    let shard = a.shard.as_deref().map(parse_shard).transpose()?;
    let mine: Vec<RunKey> = all.iter().enumerate().filter(|(i, _)| shard.is_none_or(|(k, n)| i % n == k)).map(|(_, r)| r.clone()).collect();
    let out_dir = a.results.join(&suite.name);
    let runs_root = out_dir.join("runs");
    std::fs::create_dir_all(&runs_root).with_context(|| format!("creating {}", runs_root.display()))?;
    let done = |k: &RunKey| runs_root.join(scenario_name(&k.scenario)).join(k.run_id()).join("metrics.json").is_file();
    if !a.resume {
        // A run is never overwritten: without --resume, runs there already would each fail.
        let there: Vec<&RunKey> = mine.iter().filter(|k| runs_root.join(scenario_name(&k.scenario)).join(k.run_id()).exists()).collect();
        if let Some(k) = there.first() {
            bail!(
                "{} of this sweep's {} runs are in {} already (e.g. {}): add --resume to keep them and run the rest, or give another --results",
                there.len(),
                mine.len(),
                runs_root.display(),
                k.label()
            );
        }
    }
    let todo: Vec<RunKey> = mine.iter().filter(|k| !(a.resume && done(k))).cloned().collect();
    eprintln!(
        "sweep {}: {} runs{}, {} to do ({} complete already), {} at a time",
        suite.name,
        mine.len(),
        shard.map(|(k, n)| format!(" (shard {k}/{n} of {})", all.len())).unwrap_or_default(),
        todo.len(),
        mine.len() - todo.len(),
        a.jobs.max(1)
    );
    let bar = ProgressBar::new(mine.len() as u64).with_style(ProgressStyle::with_template("sweep [{bar:40}] {pos}/{len} runs eta {eta} {msg}").unwrap_or_else(|_| ProgressStyle::default_bar()));
    bar.set_position((mine.len() - todo.len()) as u64);
    // Existing complete runs (with --resume) are read back, not rerun.
    let mut rows: Vec<RunRow> = Vec::new();
    for k in mine.iter().filter(|k| !todo.contains(k)) {
        let path = runs_root.join(scenario_name(&k.scenario)).join(k.run_id()).join("metrics.json");
        let (metrics, model) = run_metrics(path.parent().unwrap_or(&runs_root))?;
        rows.push(RunRow { key: k.clone(), status: "ok".into(), error: None, metrics, model, peak_rss_mib: None, wall_s: None });
    }
    let queue = std::sync::Mutex::new(todo.into_iter());
    let results = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..a.jobs.max(1) {
            s.spawn(|| {
                loop {
                    let Some(k) = queue.lock().map(|mut q| q.next()).unwrap_or(None) else { break };
                    bar.set_message(k.label());
                    let row = run_one(&k, &suite, &runs_root);
                    if row.status != "ok" {
                        bar.suspend(|| eprintln!("run failed: {}: {}", k.label(), row.error.as_deref().unwrap_or("?")));
                    }
                    bar.inc(1);
                    if let Ok(mut r) = results.lock() {
                        r.push(row);
                    }
                }
            });
        }
    });
    bar.finish_and_clear();
    rows.extend(results.into_inner().unwrap_or_default());
    rows.sort_by(|x, y| x.key.cmp(&y.key));
    let stem = shard.map(|(k, n)| format!("summary.shard-{k}-of-{n}")).unwrap_or_else(|| "summary".into());
    write_summary(&out_dir, &stem, &suite.name, &rows, shard.map(|(index, count)| ShardOf { index, count, suite_runs: all.len() }))?;
    write_resources(&out_dir, &rows)?;
    if shard.is_none() {
        write_tables(&out_dir, &suite.name, &format!("harness sweep --suite {}", a.suite), Some(run_window(&suite)), &rows)?;
    }
    let failed = rows.iter().filter(|r| r.status != "ok").count();
    println!("sweep {}: {} runs, {} ok, {failed} failed; summary in {}", suite.name, rows.len(), rows.len() - failed, out_dir.join(format!("{stem}.md")).display());
    if let Some(b) = baseline {
        let unguarded: Vec<&RunRow> = rows.iter().filter(|r| !b.iter().any(|x| x.key == r.key)).collect();
        if !rows.is_empty() && unguarded.len() == rows.len() {
            bail!("the baseline {} holds none of this sweep's {} runs: nothing to compare", a.baseline.as_ref().map(|p| p.display().to_string()).unwrap_or_default(), rows.len());
        }
        if !unguarded.is_empty() {
            eprintln!("sweep: {} run(s) not in the baseline, not compared: {}", unguarded.len(), unguarded.iter().map(|r| r.key.label()).collect::<Vec<_>>().join(", "));
        }
        let regs = regressions(&rows, &b, &a.tolerance)?;
        if !regs.is_empty() {
            for r in &regs {
                println!("regression: {r}");
            }
            bail!("{} regression(s) against {}", regs.len(), a.baseline.as_ref().map(|p| p.display().to_string()).unwrap_or_default());
        }
        println!("no regression against {} (tolerance {})", a.baseline.as_ref().map(|p| p.display().to_string()).unwrap_or_default(), a.tolerance);
    }
    if failed > 0 {
        bail!("{failed} run(s) failed (listed in the summary)");
    }
    Ok(())
}

/// A suite folder's `table.md` and trade-off pictures; for `benchmark`, also `BENCHMARK.md` beside the folder
/// (`results/benchmark` -> `results/BENCHMARK.md`).
/// `regenerate`: the command that makes them again; `window`: [`run_window`] of the suite when known (a merge
/// knows a built-in suite's only).
fn write_tables(dir: &Path, suite: &str, regenerate: &str, window: Option<String>, rows: &[RunRow]) -> Result<()> {
    let lidars: std::collections::BTreeSet<&str> = rows.iter().map(|r| r.key.lidar.as_str()).collect();
    for lidar in lidars {
        if let Some(png) = crate::bench_table::tradeoff_png(rows, lidar) {
            spagnn::checkpoint::write_atomic(&dir.join(crate::bench_table::tradeoff_name(lidar)), &png)?;
        }
    }
    spagnn::checkpoint::write_atomic(&dir.join("table.md"), crate::bench_table::markdown(suite, rows, Some(""), regenerate, window.as_deref()).as_bytes())?;
    if suite == "benchmark" {
        let root = dir.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
        let folder = dir.file_name().map(|f| format!("{}/", f.to_string_lossy())).unwrap_or_default();
        spagnn::checkpoint::write_atomic(&root.join("BENCHMARK.md"), crate::bench_table::markdown(suite, rows, Some(&folder), regenerate, window.as_deref()).as_bytes())?;
    }
    Ok(())
}

/// One sentence on a suite's runs: their length and, with a lead, where they start.
fn run_window(suite: &Suite) -> String {
    let length = match suite.frames {
        Some(f) => format!("{f} frames ({} s)", (f as f64 * scene::FRAME_DT_S * 1000.0).round() / 1000.0),
        None => "each scenario's whole duration".to_string(),
    };
    let lead = match &suite.lead_s {
        None => String::new(),
        Some(Lead::All(s)) if *s == 0.0 => String::new(),
        Some(Lead::All(s)) => format!(", recorded from {s} s past each scenario's warm-up"),
        Some(Lead::ByScenario(m)) => {
            // The most common lead, then the scenarios with another (0 for a scenario the table leaves out).
            let of = |sc: &String| m.get(sc).copied().unwrap_or(0.0);
            let mut counts: Vec<(f64, usize)> = Vec::new();
            for sc in &suite.scenarios {
                match counts.iter_mut().find(|(v, _)| *v == of(sc)) {
                    Some(c) => c.1 += 1,
                    None => counts.push((of(sc), 1)),
                }
            }
            let common = counts.iter().fold((0.0, 0), |best, &c| if c.1 > best.1 { c } else { best }).0;
            let others: Vec<String> = suite.scenarios.iter().filter(|sc| of(sc) != common).map(|sc| format!("{sc} {} s", of(sc))).collect();
            let others = if others.is_empty() { String::new() } else { format!(" ({})", others.join(", ")) };
            format!(", recorded from {common} s past each scenario's warm-up{others}")
        }
    };
    let handover = if lead.is_empty() { "" } else { ": the simulator's own driver takes the ego there (`harness scenario --lead-s`), the ego policy drives it from the first record" };
    format!("Each run: {length}{lead}{handover}.")
}

/// `harness merge`.
pub fn merge(a: &MergeArgs) -> Result<()> {
    let mut by_key: BTreeMap<RunKey, RunRow> = BTreeMap::new();
    let mut replaced = 0usize;
    let mut suite = String::new();
    let mut shard_of: Vec<(&PathBuf, Option<ShardOf>)> = Vec::new();
    for p in &a.inputs {
        let v: serde_json::Value = serde_json::from_slice(&std::fs::read(p).with_context(|| format!("reading {}", p.display()))?).with_context(|| format!("{}: not JSON", p.display()))?;
        let sh = v.get("shard").map(|s| serde_json::from_value::<ShardOf>(s.clone())).transpose().with_context(|| format!("{}: a 'shard' that is not index, count, suite_runs", p.display()))?;
        shard_of.push((p, sh));
        let name = v.get("suite").and_then(serde_json::Value::as_str).unwrap_or_default().to_string();
        if !suite.is_empty() && name != suite {
            bail!("{}: suite '{name}', the others are '{suite}'", p.display());
        }
        suite = name;
        for r in read_rows(p)? {
            replaced += usize::from(by_key.insert(r.key.clone(), r).is_some());
        }
    }
    if replaced > 0 {
        eprintln!("merge: {replaced} run(s) given again by a later input replace the earlier one's");
    }
    let rows: Vec<RunRow> = by_key.into_values().collect();
    // Shard summaries must all be there, unless --partial says a part is wanted.
    let shards: Vec<(&PathBuf, ShardOf)> = shard_of.iter().filter_map(|(p, s)| s.map(|s| (*p, s))).collect();
    if let Some(&(first, sh)) = shards.first() {
        if let Some((p, other)) = shards.iter().find(|(_, o)| (o.count, o.suite_runs) != (sh.count, sh.suite_runs)) {
            bail!("{}: shard {}/{} of {} runs, but {} is shard {}/{} of {} runs: not one sharding of one suite", p.display(), other.index, other.count, other.suite_runs, first.display(), sh.index, sh.count, sh.suite_runs);
        }
        let missing: Vec<String> = (0..sh.count).filter(|k| !shards.iter().any(|(_, o)| o.index == *k)).map(|k| format!("{k}/{}", sh.count)).collect();
        if !missing.is_empty() && !a.partial {
            bail!("shard(s) {} of suite {suite} not given (summary.shard-K-of-{}.json); give every shard, or --partial to merge only these", missing.join(", "), sh.count);
        }
        if rows.len() < sh.suite_runs {
            eprintln!("merge: {} of the suite's {} runs", rows.len(), sh.suite_runs);
        }
    }
    write_summary(&a.out, "summary", &suite, &rows, None)?;
    let (regenerate, window) = match builtin(&suite) {
        Some(b) => (format!("harness sweep --suite {suite}"), Some(run_window(&b))),
        None => (format!("harness sweep --suite SUITE.toml` (the TOML of suite `{suite}`), then `harness merge"), None),
    };
    write_tables(&a.out, &suite, &regenerate, window, &rows)?;
    println!("merge: {} runs of suite {suite} into {}", rows.len(), a.out.join("summary.md").display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(predictor: &str, l2: f64) -> RunRow {
        RunRow {
            key: RunKey { scenario: "4way_stop".into(), seed: 1, predictor: predictor.into(), lidar: "hdl64".into(), ego: "sumo".into() },
            status: "ok".into(),
            error: None,
            metrics: BTreeMap::from([("forecast.l2_cm.3s".to_string(), l2)]),
            model: None,
            peak_rss_mib: None,
            wall_s: None,
        }
    }

    #[test]
    fn regressions_name_the_metric_and_the_change() {
        let base = [row("oracle", 100.0)];
        assert!(regressions(&[row("oracle", 100.0)], &base, "0").unwrap().is_empty());
        let r = regressions(&[row("oracle", 104.0)], &base, "5%").unwrap();
        assert!(r.is_empty(), "{r:?}");
        let r = regressions(&[row("oracle", 106.0)], &base, "5%").unwrap();
        assert_eq!(r.len(), 1);
        assert!(r[0].contains("forecast.l2_cm.3s 100 -> 106") && r[0].contains("+6.0"), "{}", r[0]);
        assert!(regressions(&[], &base, "-1").is_err());
    }

    #[test]
    fn means_over_empty_sets_are_left_out_at_both_recalls() {
        let flat = |pairs: &[(&str, f64)]| pairs.iter().map(|(k, v)| (k.to_string(), *v)).collect::<BTreeMap<_, _>>();
        // A scene without actors at 80 %; at 95 % (recomputed) the same run with actors and matches.
        let mut m = flat(&[
            ("detection.num_gt", 0.0),
            ("detection.ap.0.7", 0.0),
            ("operating_point.achieved_recall", 0.0),
            ("operating_point.score_threshold", 0.05),
            ("forecast.num_matched", 0.0),
            ("forecast.l2_cm.3s", 0.0),
            ("collision_permille.0-3s", 0.0),
            ("recall_95.detection.num_gt", 4.0),
            ("recall_95.detection.ap.0.7", 0.0),
            ("recall_95.forecast.num_matched", 3.0),
            ("recall_95.forecast.l2_cm.3s", 0.0),
        ]);
        drop_undefined("", &mut m);
        drop_undefined("recall_95.", &mut m);
        let keys: Vec<&str> = m.keys().map(String::as_str).collect();
        assert_eq!(
            keys,
            [
                "collision_permille.0-3s",
                "detection.num_gt",
                "forecast.num_matched",
                "operating_point.score_threshold",
                "recall_95.detection.ap.0.7",
                "recall_95.detection.num_gt",
                "recall_95.forecast.l2_cm.3s",
                "recall_95.forecast.num_matched"
            ]
        );
        // A scene with actors but no match at 95 %: only its forecast errors go.
        let mut m = flat(&[("recall_95.detection.num_gt", 2.0), ("recall_95.detection.ap.0.5", 0.0), ("recall_95.forecast.num_matched", 0.0), ("recall_95.forecast.nll.centroid_3s", 0.0)]);
        drop_undefined("recall_95.", &mut m);
        assert_eq!(m.keys().map(String::as_str).collect::<Vec<_>>(), ["recall_95.detection.ap.0.5", "recall_95.detection.num_gt", "recall_95.forecast.num_matched"]);
    }

    #[test]
    fn a_suite_says_how_long_its_runs_are_and_where_they_start() {
        let bench = builtin("benchmark").unwrap();
        assert_eq!(
            run_window(&bench),
            "Each run: 200 frames (20 s), recorded from 25 s past each scenario's warm-up (highway_merge 20 s): the simulator's own driver takes the ego there (`harness scenario --lead-s`), the ego policy drives it from the first record."
        );
        assert_eq!(run_window(&builtin("ego").unwrap()), "Each run: each scenario's whole duration.");
        let mut one = builtin("ci").unwrap();
        one.lead_s = Some(Lead::All(5.0));
        assert!(run_window(&one).starts_with("Each run: 150 frames (15 s), recorded from 5 s past each scenario's warm-up: "));
        // A table leaving a scenario out gives it no lead.
        one.lead_s = Some(Lead::ByScenario([("4way_stop".to_string(), 5.0)].into_iter().collect()));
        assert!(run_window(&one).contains("recorded from 0 s past each scenario's warm-up (4way_stop 5 s)"), "{}", run_window(&one));
        assert_eq!(one.lead_s.as_ref().map(|l| l.for_scenario("car_following")), Some(0.0));
    }

    #[test]
    fn every_committed_suite_file_loads() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../suites");
        let mut n = 0;
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "toml") {
                let suite = load_suite(path.to_str().unwrap()).unwrap_or_else(|e| panic!("{}: {e:#}", path.display()));
                assert!(!runs(&suite).is_empty());
                n += 1;
            }
        }
        assert!(n >= 3, "suites/ holds benchmark_full, benchmark_main and table3_seed1");
        let full = load_suite(dir.join("benchmark_full.toml").to_str().unwrap()).unwrap();
        assert_eq!(runs(&full).len(), 936);
        assert_eq!(full.lead_s.as_ref().map(|l| (l.for_scenario("4way_stop"), l.for_scenario("highway_merge"))), Some((25.0, 20.0)));
    }

    #[test]
    fn shards_partition_the_suite() {
        let suite = builtin("benchmark").unwrap();
        let all = runs(&suite);
        assert_eq!(all.len(), 6 * 13 * 2);
        let mut seen = Vec::new();
        for k in 0..7 {
            seen.extend(all.iter().enumerate().filter(|(i, _)| i % 7 == k).map(|(_, r)| r.clone()));
        }
        seen.sort();
        let mut sorted = all.clone();
        sorted.sort();
        assert_eq!(seen, sorted);
        assert!(parse_shard("3/3").is_err() && parse_shard("0/0").is_err() && parse_shard("x").is_err());
        assert_eq!(parse_shard("2/5").unwrap(), (2, 5));
    }
}

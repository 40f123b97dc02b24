//! `harness bench` (each benchmark beside its peer, printing both and the ratio) and `harness setup`.

use anyhow::{Result, bail};
use clap::{Args, Subcommand};
use traffic::{ScenarioSpec, SumoSim};

/// Arguments of `harness bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    #[command(subcommand)]
    what: BenchWhat,
}

#[derive(Subcommand, Debug)]
enum BenchWhat {
    /// Reading every actor's state through the pyo3 bridge vs a pure-Python libsumo loop, same run.
    Traffic {
        /// SUMO scenario to read.
        #[arg(long, default_value = "dense_grid")]
        scenario: String,
        /// Seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Steps to time.
        #[arg(long, default_value_t = 600)]
        steps: u64,
        /// Repetitions (the best of each side is reported).
        #[arg(long, default_value_t = 3)]
        repeat: u32,
    },
    /// Ray casting of one sweep through sensor_sim vs Open3D's RaycastingScene, same scene and rays, 2 threads
    /// each; checks that both see the same hits.
    Lidar {
        /// LiDAR profiles to cast, comma-separated.
        #[arg(long, value_delimiter = ',', default_value = "hdl64,hdl32")]
        profile: Vec<String>,
        /// Timed casts per side (the best is reported).
        #[arg(long, default_value_t = 10)]
        repeat: u32,
        /// Seed of the benchmark scene (ground, 50 cars, 6 buildings).
        #[arg(long, default_value_t = 0)]
        seed: u64,
    },
    /// Forward and train step per sample of the model on burn vs the identical network in PyTorch CPU.
    Model {
        /// Presets, comma-separated.
        #[arg(long, value_delimiter = ',', default_value = "cpu,paper")]
        preset: Vec<String>,
        /// Second-stage variant.
        #[arg(long, default_value = "spagnn")]
        variant: String,
        /// Boxes fed to the second stage.
        #[arg(long, default_value_t = 20)]
        actors: usize,
        /// Untimed repetitions first.
        #[arg(long, default_value_t = 5)]
        warmup: usize,
        /// Timed repetitions (the median is reported).
        #[arg(long, default_value_t = 5)]
        iters: usize,
        /// Skip the PyTorch side.
        #[arg(long)]
        no_peer: bool,
        /// Our side's compute backend (flex; libtorch, cuda, wgpu in builds with those features).
        #[arg(long)]
        backend: Option<String>,
        /// The input's BEV grid: `cpu` (both sides), or `paper_hdl64` / `paper_hdl32` / a grid TOML (burn only,
        /// with --no-peer: the PyTorch script builds the cpu grid's input).
        #[arg(long, default_value = "cpu")]
        grid: String,
    },
}

/// `harness bench`.
pub fn bench(a: &BenchArgs) -> Result<()> {
    // A count of 0 would time nothing (or feed the model an empty scene) and still print a figure.
    let zero = match &a.what {
        BenchWhat::Traffic { steps, repeat, .. } => [("--steps", *steps as usize), ("--repeat", *repeat as usize)].into_iter().find(|(_, v)| *v == 0),
        BenchWhat::Lidar { repeat, .. } => (*repeat == 0).then_some(("--repeat", 0)),
        BenchWhat::Model { actors, iters, .. } => [("--actors", *actors), ("--iters", *iters)].into_iter().find(|(_, v)| *v == 0),
    };
    if let Some((flag, _)) = zero {
        bail!("{flag} 0: expected at least 1");
    }
    match &a.what {
        BenchWhat::Traffic { scenario, seed, steps, repeat } => bench_traffic(scenario, *seed, *steps, *repeat),
        BenchWhat::Lidar { profile, repeat, seed } => crate::bench_lidar::bench_lidar(profile, *repeat, *seed),
        BenchWhat::Model { preset, variant, actors, warmup, iters, no_peer, backend, grid } => {
            crate::bench_model::bench_model(preset, variant, *actors, *warmup, *iters, *no_peer, backend.as_deref(), grid)
        }
    }
}

fn bench_traffic(scenario: &str, seed: u64, steps: u64, repeat: u32) -> Result<()> {
    let spec = ScenarioSpec::resolve(scenario)?;
    if spec.backend != traffic::Backend::Sumo {
        bail!("bench traffic: scenario {scenario} is not a SUMO scenario");
    }
    let (mut bridge, mut python, mut getters, mut read) = (f64::INFINITY, f64::INFINITY, f64::INFINITY, 0);
    for _ in 0..repeat.max(1) {
        let r = SumoSim::bench_reading(&spec, seed, steps)?;
        bridge = bridge.min(r.bridge_s);
        python = python.min(r.python_s);
        getters = getters.min(r.python_getters_s);
        read = r.actors_read;
    }
    let per = |s: f64| s / read.max(1) as f64 * 1e9;
    println!("bench traffic: {scenario} seed {seed}, {steps} steps, {read} actor states read (best of {repeat})");
    println!("  rust bridge (pyo3)   {:>9.1} ms  {:>7.0} ns/actor", bridge * 1e3, per(bridge));
    println!("  pure-python libsumo  {:>9.1} ms  {:>7.0} ns/actor", python * 1e3, per(python));
    println!("    of which getters   {:>9.1} ms  {:>7.0} ns/actor", getters * 1e3, per(getters));
    println!("  ratio bridge/python  {:>9.3}  (overhead {:+.1} %; target <= +5 %)", bridge / python, (bridge / python - 1.0) * 100.0);
    println!("  ratio bridge/getters {:>9.3}  (the bridge against Python's getter calls alone, no conversion)", bridge / getters);
    Ok(())
}

/// Arguments of `harness setup`.
#[derive(Args, Debug)]
pub struct SetupArgs {}

/// `harness setup`: makes the venv and prints its paths as JSON.
pub fn setup(_a: &SetupArgs) -> Result<()> {
    let env = traffic::pyenv::ensure_venv()?;
    println!(
        "{}",
        serde_json::json!({
            "venv": env.venv, "python": env.python, "site_packages": env.site_packages,
            "sumo_home": env.sumo_home(), "sumo": env.sumo_binary("sumo"), "netconvert": env.sumo_binary("netconvert"),
        })
    );
    Ok(())
}

//! `harness bench model`: forward and train step per sample of the model on burn, beside the identical
//! architecture in PyTorch CPU (`python/bench_model_torch.py`, in its own venv `.venv-bench-torch`, installed
//! on first use), both on 2 threads, printed side by side with the ratio and the parameter counts (equal counts
//! are the check that the two are the same network).
//!
//! Both sides take the same input: the cpu BEV grid (50 x 100 x 175 LiDAR + 17 map channels; `--grid` another,
//! burn alone), about 2 % of LiDAR cells occupied, a random 0/1 map, and `--actors` boxes of 4.5 x 2 m on a
//! regular grid over the extent with headings spread over the circle. Forward = backbone + header + the second
//! stage on those boxes (no decoding); train step = forward + detection targets, hard negative mining, losses,
//! backward, Adam.

use std::process::{Command, Stdio};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use burn::module::Module;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sensor_sim::BevGrid;
use spagnn::train::Trainer;
use spagnn::{ActorTarget, BevBox, Device, SampleInput, Spagnn, SpagnnConfig, TrainSample, Variant};

use crate::model_io::input_config;

fn fixed_boxes(cfg: &SpagnnConfig, n: usize) -> Vec<BevBox> {
    let i = &cfg.input;
    let (ext_x, ext_y) = (i.nx as f32 * i.voxel_m, i.ny as f32 * i.voxel_m);
    let k = ((n as f32 * ext_x / ext_y).sqrt().ceil() as usize).max(1);
    let r = n.div_ceil(k).max(1);
    (0..n)
        .map(|a| {
            let (row, col) = (a / k, a % k);
            BevBox {
                x: i.x_min_m + ext_x * (col as f32 + 0.5) / k as f32,
                y: i.y_min_m + ext_y * (row as f32 + 0.5) / r as f32,
                heading: -std::f32::consts::PI + 2.0 * std::f32::consts::PI * (a as f32 + 0.5) / n as f32,
                length: 4.5,
                width: 2.0,
            }
        })
        .collect()
}

fn sample(cfg: &SpagnnConfig, actors: usize) -> TrainSample {
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let i = &cfg.input;
    let plane = i.nx * i.ny;
    let lidar = (0..i.lidar_channels * plane).map(|_| f32::from(u8::from(rng.random_bool(0.02)))).collect();
    let map = (0..i.map_channels * plane).map(|_| f32::from(u8::from(rng.random_bool(0.5)))).collect();
    let actors = fixed_boxes(cfg, actors)
        .into_iter()
        .map(|b| ActorTarget { bbox: b, future: vec![Some([b.x, b.y, b.heading]); cfg.future_steps], speed_mps: Some(0.0) })
        .collect();
    TrainSample { input: SampleInput { lidar, map }, actors }
}

fn median_ms(mut f: impl FnMut(), warmup: usize, iters: usize) -> f64 {
    for _ in 0..warmup {
        f();
    }
    let mut t: Vec<f64> = (0..iters.max(1))
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

struct Side {
    params: usize,
    forward_ms: f64,
    /// The forward's parts: input tensors (ours only; 0 for the peer), backbone + header, second stage, ms.
    split: Option<[f64; 3]>,
    train_ms: f64,
}

/// Our side, timed on a thread of rayon's pool as the model's entry points run (`spagnn::compute::on_pool`).
fn ours(cfg: &SpagnnConfig, actors: usize, warmup: usize, iters: usize, device: &Device) -> Side {
    spagnn::compute::on_pool(|| ours_on_pool(cfg, actors, warmup, iters, device))
}

fn ours_on_pool(cfg: &SpagnnConfig, actors: usize, warmup: usize, iters: usize, device: &Device) -> Side {
    let device = device.clone();
    let s = sample(cfg, actors);
    let boxes: Vec<BevBox> = s.actors.iter().map(|a| a.bbox).collect();
    device.seed(0);
    let model = Spagnn::new(cfg, &device);
    let params = model.num_params();
    // Where the forward's time goes: the input tensors, backbone + header, the second stage, each alone.
    let (lidar, map) = Spagnn::input_tensors(cfg, &[&s.input], &device);
    let input_ms = median_ms(
        || {
            let (l, m) = Spagnn::input_tensors(cfg, &[&s.input], &device);
            let _ = (l.into_data(), m.into_data());
        },
        warmup,
        iters,
    );
    let header_ms = median_ms(
        || {
            let _ = model.header(lidar.clone(), map.clone()).features.into_data();
        },
        warmup,
        iters,
    );
    let features = model.header(lidar, map).features;
    let second_ms = median_ms(
        || {
            let _ = model.forecast_states(features.clone(), &boxes).into_data();
        },
        warmup,
        iters,
    );
    // The whole forward last, after its parts have warmed the allocator and the caches, as the peer does.
    let forward_ms = median_ms(
        || {
            let (lidar, map) = Spagnn::input_tensors(cfg, &[&s.input], &device);
            let out = model.header(lidar, map);
            let states = model.forecast_states(out.features, &boxes);
            let _ = states.into_data();
        },
        warmup,
        iters,
    );
    let mut trainer = Trainer::new(cfg.clone(), &device);
    let train_ms = median_ms(
        || {
            let _ = trainer.step(&[&s]);
        },
        warmup,
        iters,
    );
    Side { params, forward_ms, train_ms, split: Some([input_ms, header_ms, second_ms]) }
}

fn peer(cfg: &SpagnnConfig, actors: usize, warmup: usize, iters: usize) -> Result<(Side, String)> {
    let env = traffic::pyenv::ensure_torch_bench_venv()?;
    let script = traffic::pyenv::project_root().join("python").join("bench_model_torch.py");
    let i = &cfg.input;
    let out = Command::new(&env.python)
        .arg(&script)
        .args(["--preset", &cfg.preset, "--variant", cfg.variant.name(), "--threads", "2"])
        .args(["--warmup", &warmup.to_string(), "--iters", &iters.to_string(), "--actors", &actors.to_string()])
        .args(["--lidar-channels", &i.lidar_channels.to_string(), "--map-channels", &i.map_channels.to_string()])
        .args(["--ny", &i.ny.to_string(), "--nx", &i.nx.to_string(), "--voxel-m", &i.voxel_m.to_string()])
        .args(["--x-min-m", &i.x_min_m.to_string(), "--y-min-m", &i.y_min_m.to_string()])
        .stdin(Stdio::null())
        .stderr(Stdio::inherit())
        .output()
        .with_context(|| format!("running {}", script.display()))?;
    if !out.status.success() {
        bail!("{} failed ({})", script.display(), out.status);
    }
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).with_context(|| format!("{}: not one JSON line: {}", script.display(), String::from_utf8_lossy(&out.stdout)))?;
    let num = |k: &str| v.get(k).and_then(serde_json::Value::as_f64).with_context(|| format!("{}: no '{k}'", script.display()));
    let torch = v.get("torch").and_then(serde_json::Value::as_str).unwrap_or("?").to_string();
    // The peer's parts (no input-tensor step: its input is built once, outside the timing).
    let split = match (num("backbone_ms"), num("second_ms")) {
        (Ok(b), Ok(s)) => Some([0.0, b, s]),
        _ => None,
    };
    Ok((Side { params: num("params")? as usize, forward_ms: num("forward_ms")?, train_ms: num("train_step_ms")?, split }, torch))
}

/// `harness bench model`.
#[allow(clippy::too_many_arguments)]
pub fn bench_model(presets: &[String], variant: &str, actors: usize, warmup: usize, iters: usize, no_peer: bool, backend: Option<&str>, grid_name: &str) -> Result<()> {
    let grid = crate::cmd_generate::grid_preset(grid_name)?;
    if grid != BevGrid::cpu() && !no_peer {
        bail!("--grid {grid_name}: the PyTorch peer builds the cpu grid's input only; add --no-peer to time burn alone on this grid");
    }
    let variant = Variant::parse(variant).with_context(|| format!("--variant {variant}: unknown"))?;
    let (compute, device) = crate::model_io::compute(backend)?;
    let input = input_config(&grid, sensor_sim::MAP_CHANNELS.len());
    println!("bench model: one sample of the {grid_name} grid ({} x {} x {} + {} map channels), {actors} actors, variant {}, 2 threads, median of {iters} after {warmup} warm-up", input.lidar_channels, input.ny, input.nx, input.map_channels, variant.name());
    for p in presets {
        let mut cfg = SpagnnConfig::preset(p, input.clone())?;
        cfg.variant = variant;
        let o = ours(&cfg, actors, warmup, iters, &device);
        println!("  {p:<6} burn {:<8} params {:>10}  forward {:>8.1} ms  train step {:>8.1} ms", compute.name(), o.params, o.forward_ms, o.train_ms);
        if let Some([input, header, second]) = o.split {
            println!("  {p:<6} burn forward, each part timed alone: input tensors {input:.1} ms, backbone + header {header:.1} ms, second stage {second:.1} ms");
        }
        if no_peer {
            continue;
        }
        let (t, version) = peer(&cfg, actors, warmup, iters)?;
        println!("  {p:<6} torch {version:<7} params {:>10}  forward {:>8.1} ms  train step {:>8.1} ms", t.params, t.forward_ms, t.train_ms);
        if let Some([_, header, second]) = t.split {
            println!("  {p:<6} torch forward, each part timed alone:                    backbone + header {header:.1} ms, second stage {second:.1} ms");
        }
        println!(
            "  {p:<6} ratio burn/torch          forward {:>8.2}     train step {:>8.2}     (target <= 1.00){}",
            o.forward_ms / t.forward_ms,
            o.train_ms / t.train_ms,
            if o.params == t.params { String::new() } else { format!("  PARAMETER COUNTS DIFFER: {} vs {}", o.params, t.params) }
        );
    }
    Ok(())
}

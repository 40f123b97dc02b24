//! Loops one part of the model, for a profiler and for A/B timing of kernel changes: `header` (backbone +
//! header), `second` (the second stage on 20 fixed boxes), `forward` (both), `train` (one Adam step, batch
//! 1) or `adam` / `burn-adam` (the optimizer's update alone, fused or burn's own), on a random cpu-grid input
//! like `harness bench model`'s, and prints the median and the minimum.
//!
//! ```text
//! cargo build -p spagnn --example profile_parts && cp target/debug/examples/profile_parts /tmp/pp_a
//! /tmp/pp_a second 40                                           # ... and a second build as /tmp/pp_b, alternated
//! perf record -F 999 -o /tmp/perf.data /tmp/pp_a header 150 && perf report -i /tmp/perf.data --no-children
//! ```
//! Add `paper` after the count for the paper preset.

use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use spagnn::adam::FusedAdam;
use spagnn::model::TrainSample;
use spagnn::train::Trainer;
use spagnn::{ActorTarget, BevBox, Device, SampleInput, Spagnn, SpagnnConfig};

fn main() {
    // As the model's entry points run: on a rayon worker (`on_pool`).
    spagnn::compute::on_pool(run);
}

fn run() {
    let args: Vec<String> = std::env::args().collect();
    let part = args.get(1).map(String::as_str).unwrap_or("forward");
    let iters: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(100);
    if !["header", "second", "forward", "train", "adam", "burn-adam"].contains(&part) || iters == 0 {
        eprintln!("usage: profile_parts header|second|forward|train|adam|burn-adam [ITERATIONS >= 1] [paper]");
        std::process::exit(2);
    }
    let input = spagnn::InputConfig { lidar_channels: 50, map_channels: 17, nx: 175, ny: 100, x_min_m: -35.0, y_min_m: -20.0, voxel_m: 0.4 };
    let cfg = if args.get(3).map(String::as_str) == Some("paper") { SpagnnConfig::paper(input) } else { SpagnnConfig::cpu(input) };
    let plane = 175 * 100;
    let mut state = 12345u64;
    let mut bit = |p: f64| {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        f32::from(u8::from(((state >> 33) as f64 / (1u64 << 31) as f64) < p))
    };
    let lidar: Vec<f32> = (0..50 * plane).map(|_| bit(0.02)).collect();
    let map: Vec<f32> = (0..17 * plane).map(|_| bit(0.5)).collect();
    let boxes: Vec<BevBox> = (0..20)
        .map(|a| BevBox { x: -30.0 + 12.0 * (a % 5) as f32, y: -15.0 + 8.0 * (a / 5) as f32, heading: -3.0 + 0.3 * a as f32, length: 4.5, width: 2.0 })
        .collect();
    let s = TrainSample {
        input: SampleInput { lidar, map },
        actors: boxes.iter().map(|b| ActorTarget { bbox: *b, future: vec![Some([b.x, b.y, b.heading]); cfg.future_steps], speed_mps: Some(0.0) }).collect(),
    };
    let tracked = ["train", "adam", "burn-adam"].contains(&part);
    let device = if tracked { Device::flex().autodiff() } else { Device::flex() };
    device.seed(0);
    if part.ends_with("adam") {
        let mut optim = if part == "adam" { ModuleOptimizer::from(FusedAdam::default()) } else { AdamConfig::new().init() };
        let mut model = Spagnn::new(&cfg, &device);
        let mut times = Vec::new();
        for _ in 0..iters {
            let grads = model.loss(&cfg, &[&s], &[true], &device).total.backward();
            let grads = GradientsParams::from_grads(grads, &model);
            let t0 = std::time::Instant::now();
            model = optim.step(cfg.learning_rate(), model, grads);
            times.push(t0.elapsed().as_secs_f64() * 1e3);
        }
        times.sort_by(f64::total_cmp);
        println!("{part}: median {:.2} ms, min {:.2} over {iters}", times[times.len() / 2], times[0]);
        return;
    }
    if tracked {
        let mut trainer = Trainer::new(cfg.clone(), &device);
        let mut times = Vec::new();
        for _ in 0..iters {
            let t0 = std::time::Instant::now();
            let _ = trainer.step(&[&s]);
            times.push(t0.elapsed().as_secs_f64() * 1e3);
        }
        times.sort_by(f64::total_cmp);
        println!("train: median {:.2} ms, min {:.2} over {iters}", times[times.len() / 2], times[0]);
        return;
    }
    let model = Spagnn::new(&cfg, &device);
    let (lidar, map) = Spagnn::input_tensors(&cfg, &[&s.input], &device);
    let features = model.header(lidar.clone(), map.clone()).features;
    let mut times = Vec::new();
    for _ in 0..iters {
        let t0 = std::time::Instant::now();
        match part {
            "header" => drop(model.header(lidar.clone(), map.clone()).features.into_data()),
            "second" => drop(model.forecast_states(features.clone(), &boxes).into_data()),
            _ => {
                let (lidar, map) = Spagnn::input_tensors(&cfg, &[&s.input], &device);
                let out = model.header(lidar, map);
                drop(model.forecast_states(out.features, &boxes).into_data());
            }
        }
        times.push(t0.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    println!("{part}: median {:.2} ms, min {:.2} over {iters}", times[times.len() / 2], times[0]);
}

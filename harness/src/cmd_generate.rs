//! `harness generate`: the synthetic training set (layout in `sensor_sim::dataset`). Each (scenario, seed) is
//! one sequence, generated in its own process (libsumo runs one simulation per process), several at a time;
//! finished sequences are skipped on a rerun, so an interrupted generation resumes.

use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Command, Stdio};

use anyhow::{Context, Result, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use scene::{EgoCommand, SceneFrame};
use sensor_sim::dataset::{DatasetDir, PointPrecision, SequenceInfo, sample_id, sequence_name};
use sensor_sim::{BevGrid, EgoFromLidar, FlatGround, LidarProfile, MAP_CHANNELS, MapRasterizer, SweepHistory, cast_sweep, frame_labels, openpcdet_class};
use traffic::ScenarioSpec;

/// Arguments of `harness generate`.
#[derive(Args, Debug)]
pub struct GenerateArgs {
    /// Scenarios, comma-separated (library names or folders).
    #[arg(long, value_delimiter = ',', required = true)]
    scenario: Vec<String>,
    /// Seeds: `1-20`, `1,2,5` or a mix (`1-3,7`). Seeds in a scenario's evaluation `seeds` go to `val`, the
    /// rest to `train`.
    #[arg(long)]
    seeds: String,
    /// Frames per sequence (at most the scenario's duration).
    #[arg(long)]
    frames: u64,
    /// LiDAR profile: `hdl64`, `hdl32` or a profile TOML file.
    #[arg(long, default_value = "hdl64")]
    lidar: String,
    /// BEV grid of the labels' `in_grid` and the map rasters: `cpu`, `paper_hdl64`, `paper_hdl32`, or a TOML
    /// file with the grid's fields (x_min_m, x_max_m, y_min_m, y_max_m, z_min_m, z_max_m, voxel_xy_m,
    /// voxel_z_m, sweeps).
    #[arg(long, default_value = "cpu")]
    grid: String,
    /// Output folder.
    #[arg(long)]
    out: PathBuf,
    /// Sequences generated at once, each in its own process.
    #[arg(long, default_value_t = 2)]
    jobs: usize,
    /// How points are stored: `f32` (DESIGN.md's float32, what OpenPCDet reads as is) or `f16` (half the
    /// points' bytes, ~40 % of a set's; within 8 mm at 16-32 m, 16 mm at 32-64 m; the loader widens it).
    #[arg(long, default_value = "f32", value_parser = ["f32", "f16"])]
    points: String,
    /// Seconds past each scenario's warm-up to start recording (`harness scenario --lead-s`): the library's egos
    /// enter 420-560 m before their junctions, and about the first 25 s of a sequence see 0-2 actors a frame
    /// (1-8 after). The sequences say it (`lead_s` in the manifest); a set holds one lead.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    lead_s: f64,
}

/// `--points f32|f16`.
fn precision(name: &str) -> PointPrecision {
    if name == "f16" { PointPrecision::F16 } else { PointPrecision::F32 }
}

/// Arguments of the hidden `harness generate-sequence` (one sequence, run by `generate` in a child process).
#[derive(Args, Debug)]
pub struct SequenceArgs {
    #[arg(long)]
    scenario: String,
    #[arg(long)]
    seed: u64,
    #[arg(long)]
    frames: u64,
    #[arg(long)]
    lidar: String,
    #[arg(long)]
    grid: String,
    #[arg(long)]
    out: PathBuf,
    #[arg(long, default_value = "f32", value_parser = ["f32", "f16"])]
    points: String,
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    lead_s: f64,
}

/// The most seeds one `--seeds` may name (each is a whole sequence of simulation).
const MAX_SEEDS: usize = 100_000;

/// Parses `1-20`, `1,2,5`, `1-3,7`.
pub fn parse_seeds(s: &str) -> Result<Vec<u64>> {
    let mut out = Vec::new();
    for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let num = |v: &str| v.trim().parse::<u64>().with_context(|| format!("--seeds {s}: '{v}' is not a seed"));
        match part.split_once('-') {
            Some((a, b)) => {
                let (a, b) = (num(a)?, num(b)?);
                if a > b {
                    bail!("--seeds {s}: range {a}-{b} is empty");
                }
                if b - a >= MAX_SEEDS as u64 || out.len() + (b - a) as usize >= MAX_SEEDS {
                    bail!("--seeds {s}: more than {MAX_SEEDS} seeds in one command (shard a larger set over several)");
                }
                out.extend(a..=b);
            }
            None => out.push(num(part)?),
        }
    }
    out.sort_unstable();
    out.dedup();
    if out.is_empty() {
        bail!("--seeds {s}: no seed given");
    }
    Ok(out)
}

/// A grid preset name, or a TOML file with `BevGrid`'s fields; validated.
pub fn grid_preset(name: &str) -> Result<BevGrid> {
    let path = std::path::Path::new(name);
    let grid = if path.is_file() {
        let text = std::fs::read_to_string(path).with_context(|| format!("--grid {name}"))?;
        toml::from_str::<BevGrid>(&text).map_err(|e| anyhow::anyhow!("--grid {name}: {}", e.to_string().trim_end()))?
    } else {
        BevGrid::preset(name).with_context(|| format!("--grid {name}: unknown preset (cpu, paper_hdl64, paper_hdl32) and no such file"))?
    };
    grid.validate().with_context(|| format!("--grid {name}"))?;
    Ok(grid)
}

/// `harness generate`.
pub fn generate(a: &GenerateArgs) -> Result<()> {
    let seeds = parse_seeds(&a.seeds)?;
    let profile = LidarProfile::resolve(&a.lidar)?;
    let grid = grid_preset(&a.grid)?;
    if a.frames == 0 {
        bail!("--frames 0: nothing to generate");
    }
    if a.jobs == 0 {
        bail!("--jobs 0: expected at least 1 sequence at a time");
    }
    let specs: Vec<ScenarioSpec> = a.scenario.iter().map(|s| ScenarioSpec::resolve(s)).collect::<Result<_, _>>()?;
    // The frames each scenario records: --frames, or fewer where the scenario ends first (said, not silent).
    let mut records: Vec<u64> = Vec::new();
    for s in &specs {
        // Refused here, before any folder is made, rather than in every child.
        let mut led = s.clone();
        crate::scenario_arg::apply_lead(&mut led, a.lead_s)?;
        if a.frames > led.num_frames() {
            eprintln!("generate: scenario {} holds {} frames to record; --frames {} records those", s.name, led.num_frames(), a.frames);
        }
        records.push(a.frames.min(led.num_frames()));
    }
    let dir = DatasetDir::create(&a.out).with_context(|| format!("--out {}", a.out.display()))?;
    // A set holds one profile and one grid: a sequence finished earlier with other settings is refused, not mixed.
    for s in &specs {
        for &seed in &seeds {
            if let Some(done) = dir.done_info(&sequence_name(&s.name, seed))?.filter(|d| d.lidar != profile.name || d.grid != grid || d.points != precision(&a.points) || d.lead_s != a.lead_s) {
                bail!(
                    "--out {}: sequence {} was made with LiDAR {}, points {}, lead {} s and its own grid; use the same --lidar/--grid/--points/--lead-s or another --out",
                    a.out.display(),
                    done.name,
                    done.lidar,
                    done.points.name(),
                    done.lead_s
                );
            }
        }
    }
    for (s, &asked) in specs.iter().zip(&records) {
        for &seed in &seeds {
            if let Some(done) = dir.done_info(&sequence_name(&s.name, seed))?.filter(|d| d.frames < asked) {
                eprintln!("generate: sequence {} is kept as it was made, with {} frames (--frames asks {}): remove it to make it again", done.name, done.frames, a.frames);
            }
        }
    }
    let todo: Vec<(String, u64)> = specs
        .iter()
        .flat_map(|s| seeds.iter().map(move |&seed| (s.name.clone(), seed)))
        .filter(|(name, seed)| !dir.is_done(&sequence_name(name, *seed)))
        .collect();
    let total = specs.len() * seeds.len();
    eprintln!("generate: {} of {total} sequences to do ({} done already) into {}", todo.len(), total - todo.len(), a.out.display());
    let bar = ProgressBar::new(todo.len() as u64 * a.frames).with_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} frames {per_sec} eta {eta}").unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let exe = std::env::current_exe().context("locating the harness binary")?;
    let mut failures = Vec::new();
    for batch in todo.chunks(a.jobs) {
        let mut children = Vec::new();
        for (scenario, seed) in batch {
            let scenario_arg = specs.iter().find(|s| &s.name == scenario).map(|s| s.dir.to_string_lossy().into_owned()).unwrap_or_else(|| scenario.clone());
            let child = Command::new(&exe)
                .args(["generate-sequence", "--scenario", &scenario_arg, "--seed", &seed.to_string(), "--frames", &a.frames.to_string(), "--lidar", &a.lidar, "--grid", &a.grid, "--points", &a.points, "--lead-s", &a.lead_s.to_string()])
                .arg("--out")
                .arg(&a.out)
                .stdin(Stdio::null())
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .context("starting a generate-sequence process")?;
            children.push((sequence_name(scenario, *seed), child));
        }
        bar.set_message(children.iter().map(|c| c.0.as_str()).collect::<Vec<_>>().join(" "));
        let mut readers = Vec::new();
        for (name, child) in &mut children {
            let stdout = child.stdout.take();
            let bar = bar.clone();
            readers.push((name.clone(), std::thread::spawn(move || {
                if let Some(out) = stdout {
                    for _ in BufReader::new(out).lines().map_while(Result::ok) {
                        bar.inc(1);
                    }
                }
            })));
        }
        for ((name, mut child), (_, reader)) in children.into_iter().zip(readers) {
            let _ = reader.join();
            let stderr = child.stderr.take().map(|e| std::io::read_to_string(e).unwrap_or_default()).unwrap_or_default();
            let status = child.wait().context("waiting for a generate-sequence process")?;
            if !status.success() {
                bar.suspend(|| eprintln!("sequence {name} failed ({status}): {}", stderr.trim()));
                failures.push(name);
            }
        }
    }
    bar.finish_and_clear();
    // The manifest says the set is complete: it is (re)written only when every sequence is.
    if !failures.is_empty() {
        bail!("{} sequence(s) failed: {}; rerun the same command to retry only those", failures.len(), failures.join(", "));
    }
    let manifest = dir.write_manifest(serde_json::to_value(&profile)?, grid, &MAP_CHANNELS)?;
    eprintln!(
        "generate: {} sequences complete, {} train / {} val samples in {}",
        manifest.sequences.len(),
        manifest.counts.train,
        manifest.counts.val,
        a.out.display()
    );
    Ok(())
}

/// `harness generate-sequence`: one sequence, prints one line per frame written (the parent's progress).
pub fn generate_sequence(a: &SequenceArgs) -> Result<()> {
    let mut spec = ScenarioSpec::resolve(&a.scenario)?;
    crate::scenario_arg::apply_lead(&mut spec, a.lead_s)?;
    let profile = LidarProfile::resolve(&a.lidar)?;
    let grid = grid_preset(&a.grid)?;
    let dir = DatasetDir::create(&a.out)?;
    let name = sequence_name(&spec.name, a.seed);
    let mut sim = traffic::open(&spec, a.seed).with_context(|| format!("opening {} with seed {}", spec.name, a.seed))?;
    let rasterizer = MapRasterizer::new(sim.map());
    let m = profile.mount;
    let mount = EgoFromLidar::new(m.x_m, m.y_m, m.z_m, m.yaw_deg.to_radians());
    // Labels look 3 s ahead: simulate that much beyond the last labelled frame.
    let wanted = a.frames.min(spec.num_frames());
    let mut frames: Vec<SceneFrame> = Vec::new();
    while (frames.len() as u64) < wanted + sensor_sim::FUTURE_STEPS as u64 {
        match sim.next_frame(&EgoCommand::default())? {
            Some(f) => frames.push(f),
            None => break,
        }
    }
    let labelled = (frames.len() as u64).min(wanted);
    let mut history = SweepHistory::for_grid(&grid);
    let mut poses = Vec::with_capacity(labelled as usize);
    let ground = FlatGround(0.0);
    for k in 0..labelled as usize {
        let frame = &frames[k];
        let prev = k.checked_sub(1).map(|p| &frames[p]);
        history.push(cast_sweep(&profile, prev, frame, &[], a.seed));
        let labels = frame_labels(&frames, k, &history, &grid, &mount, &ground)?;
        let lines: Vec<String> = labels.actors.iter().filter(|l| l.visible && l.in_grid).map(|l| l.bbox.label_line(openpcdet_class(l.class))).collect();
        let raster = rasterizer.rasterize(&grid, frame.ego.pose(), &mount, &frame.signals)?;
        let points = history.current().map(|s| s.points.as_slice()).unwrap_or_default();
        let id = sample_id(&name, k as u64);
        dir.write_frame(&id, points, precision(&a.points), &lines, &serde_json::to_vec(&labels)?, (&raster.shape, &raster.data))?;
        let e = frame.ego.pose();
        let (sin, cos) = e.heading.sin_cos();
        poses.push([cos, -sin, 0.0, e.x, sin, cos, 0.0, e.y, 0.0, 0.0, 1.0, ground.0]);
        println!("{id}");
    }
    if labelled == 0 {
        bail!("{name}: the simulation produced no frame");
    }
    let split = if spec.seeds.contains(&a.seed) { "val" } else { "train" };
    let info = SequenceInfo { name, scenario: spec.name.clone(), seed: a.seed, frames: labelled, split: split.into(), lidar: profile.name.clone(), grid, points: precision(&a.points), lead_s: a.lead_s };
    dir.finish_sequence(&info, &poses)?;
    Ok(())
}

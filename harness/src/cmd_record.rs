//! `harness record` (run a scenario, write its trace and map) and `harness inspect` (its interaction
//! statistics).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use scene::EgoCommand;
use traffic::trace::{TraceWriter, read_trace, read_trace_map};

use crate::interaction::analyze;
use crate::scenario_arg::ScenarioArg;

/// Arguments of `harness record`.
#[derive(Args, Debug)]
pub struct RecordArgs {
    #[command(flatten)]
    scenario: ScenarioArg,
    /// Simulation seed (default: the scenario's first seed).
    #[arg(long)]
    seed: Option<u64>,
    /// Frames to record (default: the scenario's whole duration).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    frames: Option<u64>,
    /// Command this target speed to the ego every step, metres per second (default: the simulator drives it).
    #[arg(long, value_name = "MPS")]
    ego_speed: Option<f64>,
    /// Trace file to write (JSON Lines); the map goes beside it as `<name>.map.json`.
    #[arg(long)]
    out: PathBuf,
}

/// Arguments of `harness inspect`.
#[derive(Args, Debug)]
pub struct InspectArgs {
    /// A trace written by `harness record` (its `.map.json` beside it).
    trace: PathBuf,
}

/// Refuses an output path whose folder does not exist, that is a folder, or that is one of the command's
/// `inputs` (writing it would destroy what is read).
pub fn check_output(out: &Path, inputs: &[&Path]) -> Result<()> {
    if out.is_dir() {
        bail!("--out {}: is a folder; give a file name", out.display());
    }
    if let Some(input) = inputs.iter().find(|i| same_file(out, i)) {
        bail!("--out {} is the input {}: writing it would destroy it; give another file name", out.display(), input.display());
    }
    let parent = out.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if !parent.is_dir() {
        bail!("--out {}: folder {} does not exist", out.display(), parent.display());
    }
    Ok(())
}

/// Whether two paths name one existing file (through links and `..`).
pub fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}

/// `harness record`.
pub fn record(a: &RecordArgs) -> Result<()> {
    let spec = a.scenario.load()?;
    check_output(&a.out, &[])?;
    // As `scenario` never overwrites a run, `record` never overwrites a trace.
    for f in [a.out.clone(), traffic::trace::map_path(&a.out)] {
        if f.exists() {
            bail!("--out {}: {} exists already; remove it or give another name", a.out.display(), f.display());
        }
    }
    let seed = a.seed.unwrap_or(spec.seeds[0]);
    if let Some(v) = a.ego_speed.filter(|v| !(v.is_finite() && *v >= 0.0)) {
        bail!("--ego-speed {v}: expected a speed of 0 m/s or more");
    }
    let command = EgoCommand { target_speed_mps: a.ego_speed };
    let frames = a.frames.unwrap_or_else(|| spec.num_frames());
    let mut sim = traffic::open(&spec, seed).with_context(|| format!("opening scenario {} with seed {seed}", spec.name))?;
    let mut writer = TraceWriter::create(&a.out)?;
    let bar = ProgressBar::new(frames).with_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} frames {per_sec} eta {eta}").unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_message(format!("{} seed {seed}", spec.name));
    let (mut written, mut first_t, mut last_t) = (0u64, f64::NAN, f64::NAN);
    while written < frames {
        let Some(frame) = sim.next_frame(&command)? else { break };
        if written == 0 {
            first_t = frame.t;
        }
        last_t = frame.t;
        writer.write(&frame)?;
        written += 1;
        bar.inc(1);
    }
    bar.finish_and_clear();
    if written == 0 {
        bail!("scenario {}: the simulation produced no frame", spec.name);
    }
    writer.finish(sim.map())?;
    let ended_early = if written < frames { " (the run ended early: the ego left or the episode ended)" } else { "" };
    eprintln!(
        "recorded {written} frames of {} (seed {seed}, t = {first_t:.1} .. {last_t:.1} s){ended_early} to {}; map in {}",
        spec.name,
        a.out.display(),
        traffic::trace::map_path(&a.out).display()
    );
    Ok(())
}

/// `harness inspect`: prints the statistics as JSON.
pub fn inspect(a: &InspectArgs) -> Result<()> {
    let frames = read_trace(&a.trace)?;
    let map = read_trace_map(&a.trace)?;
    let stats = analyze(&frames, &map);
    println!("{}", serde_json::to_string_pretty(&stats)?);
    Ok(())
}

//! `harness render`: one frame of a scenario, or of a recorded trace, as a bird's-eye-view PNG.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use scene::EgoCommand;
use traffic::TrafficSim;

use crate::cmd_record::check_output;
use crate::render::{RenderOptions, fit_map, render_scene};
use crate::scenario_arg::ScenarioArg;

/// Arguments of `harness render`.
#[derive(Args, Debug)]
pub struct RenderArgs {
    #[command(flatten)]
    scenario: ScenarioArg,
    /// Render a frame of this recorded trace instead of running a scenario.
    #[arg(long, conflicts_with_all = ["scenario", "sumocfg"])]
    trace: Option<PathBuf>,
    /// Simulation seed (default: the scenario's first seed).
    #[arg(long)]
    seed: Option<u64>,
    /// Frame index to render (0 = the end of warm-up).
    #[arg(long, default_value_t = 0)]
    frame: u64,
    /// Side of the square view around the ego, metres.
    #[arg(long, default_value_t = 120.0)]
    range: f64,
    /// Centre the view on this world point (`X,Y`, metres) instead of the ego.
    #[arg(long, value_parser = parse_point, allow_hyphen_values = true)]
    center: Option<[f64; 2]>,
    /// Show the whole map instead of the view around the ego.
    #[arg(long)]
    whole_map: bool,
    /// Draw what this LiDAR profile sees (`hdl64`, `hdl32` or a profile file) over the ego-centric map raster,
    /// instead of the vector map.
    #[arg(long)]
    lidar: Option<String>,
    /// BEV grid of the sensor view (with --lidar): `cpu`, `paper_hdl64`, `paper_hdl32`.
    #[arg(long, default_value = "cpu")]
    grid: String,
    /// With --lidar: shade the cells the sweep did not see through (the model's free-space channel: occupied,
    /// or behind the first return of their azimuth).
    #[arg(long, requires = "lidar")]
    free_space: bool,
    /// Image size in pixels (square).
    #[arg(long, default_value_t = 1000)]
    size: u32,
    /// PNG file to write.
    #[arg(long)]
    out: PathBuf,
}

/// `harness render`.
pub fn render(a: &RenderArgs) -> Result<()> {
    let inputs: Vec<PathBuf> = a.trace.iter().flat_map(|t| [t.clone(), traffic::trace::map_path(t)]).collect();
    check_output(&a.out, &inputs.iter().map(PathBuf::as_path).collect::<Vec<_>>())?;
    if let Some(t) = a.trace.as_ref().filter(|t| !t.is_file()) {
        bail!("--trace {}: no such trace file (write one with `harness record`)", t.display());
    }
    if a.size < 64 || a.size > 8192 {
        bail!("--size {}: expected 64 to 8192 pixels", a.size);
    }
    if !(a.range.is_finite() && a.range > 1.0) {
        bail!("--range {}: expected more than 1 metre", a.range);
    }
    let (mut sim, label): (Box<dyn TrafficSim>, String) = match &a.trace {
        Some(t) => (Box::new(traffic::ReplaySim::open(t)?), t.display().to_string()),
        None => {
            let spec = a.scenario.load()?;
            let seed = a.seed.unwrap_or(spec.seeds[0]);
            (traffic::open(&spec, seed).with_context(|| format!("opening scenario {} with seed {seed}", spec.name))?, format!("{} seed {seed}", spec.name))
        }
    };
    let (mut prev, mut frame) = (None, None);
    for _ in 0..=a.frame {
        prev = frame.take();
        frame = sim.next_frame(&EgoCommand::default())?;
        if frame.is_none() {
            bail!("{label}: the run has fewer than {} frames", a.frame + 1);
        }
    }
    let frame = frame.context("no frame")?;
    if let Some(lidar) = &a.lidar {
        let profile = sensor_sim::LidarProfile::resolve(lidar)?;
        let grid = crate::cmd_generate::grid_preset(&a.grid)?;
        let m = profile.mount;
        let mount = sensor_sim::EgoFromLidar::new(m.x_m, m.y_m, m.z_m, m.yaw_deg.to_radians());
        let sweep = sensor_sim::cast_sweep(&profile, prev.as_ref(), &frame, &[], a.seed.unwrap_or(1));
        let raster = sensor_sim::MapRasterizer::new(sim.map()).rasterize(&grid, frame.ego.pose(), &mount, &frame.signals)?;
        let mut title = format!("{label}  frame {}  t={:.1} s  {}: {} points", frame.frame, frame.t, profile.name, sweep.points.len());
        let free = if a.free_space {
            title.push_str("  shaded: not seen through");
            Some(free_space_map(&grid, &sweep, &mount)?)
        } else {
            None
        };
        let png = crate::render_lidar::render_sensor_view(&grid, &raster.data, &sweep, m.z_m, free.as_deref(), &title).map_err(anyhow::Error::msg)?;
        traffic::trace::write_atomic(&a.out, &png)?;
        eprintln!("rendered {title} to {}", a.out.display());
        return Ok(());
    }
    let opts = if a.whole_map {
        fit_map(sim.map(), a.size, a.size)
    } else {
        RenderOptions { width_px: a.size, height_px: a.size, metres_per_px: a.range / f64::from(a.size), center: a.center, ..RenderOptions::default() }
    };
    let png = render_scene(sim.map(), &frame, &opts)?;
    traffic::trace::write_atomic(&a.out, &png)?;
    eprintln!("rendered {label} frame {} (t = {:.1} s) to {}", frame.frame, frame.t, a.out.display());
    Ok(())
}

/// The model's free-space channel of one sweep on `grid`: the sweep voxelized alone, then
/// [`spagnn::free_space::FreeSpace`] over its height slices.
fn free_space_map(grid: &sensor_sim::BevGrid, sweep: &sensor_sim::Sweep, mount: &sensor_sim::EgoFromLidar) -> Result<Vec<f32>> {
    let one = sensor_sim::BevGrid { sweeps: 1, ..*grid };
    let mut history = sensor_sim::SweepHistory::for_grid(&one);
    history.push(sweep.clone());
    let (bev, _) = sensor_sim::voxelize(&one, &history, mount, &sensor_sim::FlatGround(0.0))?;
    let input = crate::model_io::input_config(&one, 0);
    let cfg = spagnn::config::FreeSpaceConfig::for_slices(one.nz());
    let mut free = vec![0.0f32; one.nx() * one.ny()];
    spagnn::free_space::FreeSpace::new(&input, &cfg).visible_into(&bev.data, &mut free);
    Ok(free)
}

fn parse_point(s: &str) -> Result<[f64; 2], String> {
    let parts: Vec<f64> = s.split(',').map(|v| v.trim().parse::<f64>()).collect::<Result<_, _>>().map_err(|e| format!("'{s}': {e}; expected X,Y in metres"))?;
    match parts[..] {
        [x, y] if x.is_finite() && y.is_finite() => Ok([x, y]),
        _ => Err(format!("'{s}': expected X,Y in metres")),
    }
}

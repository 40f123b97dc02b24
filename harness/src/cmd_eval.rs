//! `harness eval`: recomputes `metrics.json` from any `frames.jsonl`, so every published number can be
//! recomputed and forecasts from other tools scored; draws the PR curve, the collision rate against recall
//! and L2 against the horizon beside it.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use metrics::{EvalConfig, FrameRecord, MetricsReport, evaluate, pr_curve_at_iou};

use crate::plot::{Chart, PALETTE, Series, render_chart};
use crate::results::{read_frames, to_json};

/// Arguments of `harness eval`.
#[derive(Args, Debug)]
pub struct EvalArgs {
    /// The `frames.jsonl` to score.
    #[arg(long)]
    frames: PathBuf,
    /// Target recall of the operating point (IoU 0.5) at which forecasts and collisions are scored.
    #[arg(long, default_value_t = 0.8)]
    recall: f64,
    /// Where to write metrics.json (default: beside the frames file).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Do not draw the plots.
    #[arg(long)]
    no_plots: bool,
}

/// Recall targets of the collision-against-recall plot.
const RECALLS: [f64; 8] = [0.5, 0.6, 0.7, 0.75, 0.8, 0.85, 0.9, 0.95];

/// `harness eval`.
pub fn eval(a: &EvalArgs) -> Result<()> {
    if !(a.recall > 0.0 && a.recall <= 1.0) {
        bail!("--recall {}: expected a fraction in (0, 1]", a.recall);
    }
    let dir = a.frames.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new(".")).to_path_buf();
    let out = a.out.clone().unwrap_or_else(|| dir.join("metrics.json"));
    eval_to(&a.frames, a.recall, &out, !a.no_plots)
}

/// Scores `frames_path` at `recall`, writes `out` (and the plots beside it when `plots`).
pub fn eval_to(frames_path: &Path, recall: f64, out: &Path, with_plots: bool) -> Result<()> {
    let frames = read_frames(frames_path)?;
    if frames.is_empty() {
        bail!("{}: no frames to score", frames_path.display());
    }
    let cfg = EvalConfig { recall, ..EvalConfig::default() };
    let report = evaluate(&frames, &cfg).with_context(|| format!("scoring {}", frames_path.display()))?;
    write_report(&frames, &report, &cfg, out, with_plots)
}

/// Writes `report` (of `frames` under `cfg`) to `out`, and with `with_plots` its three pictures beside it.
pub fn write_report(frames: &[FrameRecord], report: &MetricsReport, cfg: &EvalConfig, out: &Path, with_plots: bool) -> Result<()> {
    traffic::trace::write_atomic(out, &to_json(report)?)?;
    eprintln!("wrote {}", out.display());
    if with_plots {
        let plot_dir = out.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
        for (name, png) in plots(frames, report, cfg)? {
            let path = plot_dir.join(name);
            traffic::trace::write_atomic(&path, &png)?;
            eprintln!("wrote {}", path.display());
        }
    }
    Ok(())
}

/// The three pictures of a run's metrics.
pub fn plots(frames: &[FrameRecord], report: &MetricsReport, cfg: &EvalConfig) -> Result<Vec<(&'static str, Vec<u8>)>> {
    let mut out = Vec::new();
    let pr = |iou: f64, rgb| -> Result<Series> {
        let curve = pr_curve_at_iou(frames, iou)?.points;
        Ok(Series { label: format!("IoU {iou}"), points: curve.iter().map(|p| (p.recall, p.precision)).collect(), rgb })
    };
    let chart = Chart {
        title: format!("PR curve   AP {:.3} at IoU 0.5, {:.3} at IoU 0.7", report.detection.ap.iou_0_5, report.detection.ap.iou_0_7),
        x_label: "recall".into(),
        y_label: "precision".into(),
        x_range: Some((0.0, 1.0)),
        y_range: Some((0.0, 1.0)),
        series: vec![pr(0.5, PALETTE[0])?, pr(0.7, PALETTE[1])?],
        scatter: false,
    };
    out.push(("pr_curve.png", render_chart(&chart).map_err(anyhow::Error::msg)?));
    let (mut c1, mut c3) = (Vec::new(), Vec::new());
    for r in RECALLS {
        let rep = evaluate(frames, &EvalConfig { recall: r, ..*cfg })?;
        if rep.operating_point.achieved_recall + 1e-12 >= r {
            c1.push((r, rep.collision_permille.within_1s));
            c3.push((r, rep.collision_permille.within_3s));
        }
    }
    let chart = Chart {
        title: "collision rate against recall".into(),
        x_label: "recall at IoU 0.5".into(),
        y_label: "collisions (per mille)".into(),
        x_range: Some((0.5, 1.0)),
        y_range: None,
        series: vec![Series { label: "0-1 s".into(), points: c1, rgb: PALETTE[0] }, Series { label: "0-3 s".into(), points: c3, rgb: PALETTE[1] }],
        scatter: false,
    };
    out.push(("collision_vs_recall.png", render_chart(&chart).map_err(anyhow::Error::msg)?));
    let l2 = &report.forecast.l2_cm;
    let chart = Chart {
        title: format!("L2 against horizon ({} matched)", report.forecast.num_matched),
        x_label: "horizon (s)".into(),
        y_label: "L2 (cm)".into(),
        x_range: Some((0.0, 3.0)),
        y_range: None,
        series: vec![Series { label: "centroid".into(), points: vec![(0.0, l2.at_0s), (1.0, l2.at_1s), (3.0, l2.at_3s)], rgb: PALETTE[2] }],
        scatter: false,
    };
    out.push(("l2_vs_horizon.png", render_chart(&chart).map_err(anyhow::Error::msg)?));
    Ok(out)
}

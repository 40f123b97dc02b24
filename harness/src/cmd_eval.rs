//! `harness eval`: recomputes `metrics.json` from any `frames.jsonl`, so every published number can be
//! recomputed and forecasts from other tools scored; draws the PR curve, the collision rate against recall
//! and L2 against the horizon beside it, and the forecast error by true speed beside constant velocity.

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
    /// Write metrics.json only: no plots, no `forecast_by_speed.json`, no `box_errors.json`.
    #[arg(long)]
    no_plots: bool,
    /// Seconds between the two boxes that `forecast_by_speed.json`'s constant-velocity baseline differences (0.5:
    /// the cpu grid's five sweeps; 1.0: the paper's ten). A multiple of the frame interval.
    #[arg(long, default_value_t = metrics::CV_LAG_S)]
    cv_lag: f64,
}

/// Recall targets of the collision-against-recall plot.
const RECALLS: [f64; 8] = [0.5, 0.6, 0.7, 0.75, 0.8, 0.85, 0.9, 0.95];

/// `harness eval`.
pub fn eval(a: &EvalArgs) -> Result<()> {
    if !(a.recall > 0.0 && a.recall <= 1.0) {
        bail!("--recall {}: expected a fraction in (0, 1]", a.recall);
    }
    if !(a.cv_lag.is_finite() && a.cv_lag > 0.0) {
        bail!("--cv-lag {}: expected a positive number of seconds", a.cv_lag);
    }
    let steps = a.cv_lag / scene::FRAME_DT_S;
    if (steps - steps.round()).abs() > 1e-6 {
        bail!("--cv-lag {}: expected a multiple of the frame interval, {} s", a.cv_lag, scene::FRAME_DT_S);
    }
    let out = a.out.clone().unwrap_or_else(|| folder_of(&a.frames).join("metrics.json"));
    if crate::cmd_record::same_file(&out, &a.frames) {
        bail!("--out {} is the frames file read: writing it would destroy it; give another file name", out.display());
    }
    let (frames, report) = eval_to(&a.frames, a.recall, &out, !a.no_plots)?;
    if !a.no_plots {
        println!("{}", write_by_speed(&frames, &report, folder_of(&out), a.cv_lag)?);
        println!("{}", crate::cmd_train::write_box_errors(&frames, &report, folder_of(&out))?);
    }
    Ok(())
}

/// The folder a file lies in, `.` for a bare file name: where the pictures beside it go.
fn folder_of(file: &Path) -> &Path {
    file.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."))
}

/// Writes `forecast_by_speed.json` and `l2_by_speed.png` into `dir`: the forecast error of `report`'s operating
/// point by true speed beside the constant-velocity extrapolation of the same detections
/// ([`metrics::forecast_by_speed`]), its boxes `cv_lag_s` apart. Returns the table it also makes, in Markdown.
pub fn write_by_speed(frames: &[FrameRecord], report: &MetricsReport, dir: &Path, cv_lag_s: f64) -> Result<String> {
    let matching = metrics::match_frames(frames, report.operating_point.iou);
    let by_speed = metrics::forecast_by_speed(frames, &matching, report.operating_point.score_threshold, cv_lag_s);
    if by_speed.all.pairs_1s == 0 && by_speed.without_history > 0 {
        // Not an error (the forecast's own columns stand), but a column of nothing should not pass unremarked.
        eprintln!(
            "eval: no true positive has the same actor's detection {cv_lag_s} s earlier ({} without): forecast_by_speed.json compares on pairs that have one, so it is empty; a shorter --cv-lag fills it",
            by_speed.without_history
        );
    }
    for (name, bytes) in [
        ("forecast_by_speed.json", to_json(&by_speed)?),
        ("l2_by_speed.png", render_chart(&speed_chart(&by_speed)).map_err(anyhow::Error::msg)?),
    ] {
        let path = dir.join(name);
        traffic::trace::write_atomic(&path, &bytes)?;
        eprintln!("wrote {}", path.display());
    }
    Ok(speed_table(&by_speed))
}

/// Scores `frames_path` at `recall`, writes `out` (and the plots beside it when `plots`); returns the frames and
/// the report.
pub fn eval_to(frames_path: &Path, recall: f64, out: &Path, with_plots: bool) -> Result<(Vec<FrameRecord>, MetricsReport)> {
    let frames = read_frames(frames_path)?;
    if frames.is_empty() {
        bail!("{}: no frames to score", frames_path.display());
    }
    let cfg = EvalConfig { recall, ..EvalConfig::default() };
    let report = evaluate(&frames, &cfg).with_context(|| format!("scoring {}", frames_path.display()))?;
    write_report(&frames, &report, &cfg, out, with_plots)?;
    Ok((frames, report))
}

/// Writes `report` (of `frames` under `cfg`) to `out`, and with `with_plots` its three pictures beside it.
pub fn write_report(frames: &[FrameRecord], report: &MetricsReport, cfg: &EvalConfig, out: &Path, with_plots: bool) -> Result<()> {
    traffic::trace::write_atomic(out, &to_json(report)?)?;
    eprintln!("wrote {}", out.display());
    if with_plots {
        let plot_dir = folder_of(out);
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

/// Forecast error by true speed as a Markdown table, the forecast beside constant velocity of its own boxes.
fn speed_table(r: &metrics::ForecastBySpeed) -> String {
    let mut t = String::from(
        "| true speed (m/s) | pairs 1 s / 3 s | L2 1 s (cm): forecast / const. velocity | L2 3 s (cm): forecast / const. velocity | speed bias (m/s): forecast / const. velocity | forecast colliding 0-3 s (per mille) |\n|---|---|---|---|---|---|\n",
    );
    let range = |b: &metrics::SpeedBucket| match b.speed_below_mps {
        Some(h) => format!("{}-{h}", b.speed_from_mps),
        None => format!("{}+", b.speed_from_mps),
    };
    for (name, b) in r.buckets.iter().map(|b| (range(b), b)).chain(std::iter::once(("all".to_string(), &r.all))) {
        t.push_str(&format!(
            "| {name} | {} / {} | {:.0} / {:.0} | {:.0} / {:.0} | {:+.2} / {:+.2} | {:.1} |\n",
            b.pairs_1s, b.pairs_3s, b.l2_1s_cm, b.cv_l2_1s_cm, b.l2_3s_cm, b.cv_l2_3s_cm, b.speed_bias_mps, b.cv_speed_bias_mps, b.collision_3s_permille
        ));
    }
    t.push_str(&format!(
        "(constant velocity: each detection's centre moved at (its centre - the same actor's detection {lag} s earlier) / {lag} s, an oracle association; {} true positives without that history left out)\n",
        r.without_history,
        lag = r.cv_lag_s
    ));
    t
}

/// L2 at 1 s and 3 s against true speed, the forecast beside constant velocity of its own boxes.
fn speed_chart(r: &metrics::ForecastBySpeed) -> Chart {
    // Each bucket at its middle (the open last one 2.5 m/s above its edge).
    let mid = |b: &metrics::SpeedBucket| b.speed_below_mps.map(|h| 0.5 * (b.speed_from_mps + h)).unwrap_or(b.speed_from_mps + 2.5);
    let line = |label: &str, rgb: [u8; 3], v: fn(&metrics::SpeedBucket) -> (usize, f64)| Series {
        label: label.into(),
        points: r.buckets.iter().filter(|b| v(b).0 > 0).map(|b| (mid(b), v(b).1)).collect(),
        rgb,
    };
    Chart {
        title: format!("L2 by true speed, model and CV of its own boxes ({} pairs)", r.all.pairs_1s),
        x_label: "true speed over the next second (m/s)".into(),
        y_label: "L2 (cm)".into(),
        x_range: None,
        y_range: None,
        series: vec![
            line("model 1 s", PALETTE[0], |b| (b.pairs_1s, b.l2_1s_cm)),
            line("CV 1 s", PALETTE[3], |b| (b.pairs_1s, b.cv_l2_1s_cm)),
            line("model 3 s", PALETTE[1], |b| (b.pairs_3s, b.l2_3s_cm)),
            line("CV 3 s", PALETTE[4], |b| (b.pairs_3s, b.cv_l2_3s_cm)),
        ],
        scatter: false,
    }
}

//! `harness curve`: how a forecaster's held-out metrics move with something the user varied (the training
//! budget, a backbone's iteration, the size of the mix), one line per forecaster. Each point is one or more
//! validation runs (`harness validate` folders, or any folder holding `frames.jsonl`), scored as `harness eval`
//! scores them: detection AP at IoU 0.5 and 0.7, L2 at 1 s and 3 s, collisions 0-1 s and 0-3 s at the operating
//! point of `--recall`. A point of several runs (one forecaster trained with several seeds) is drawn at their mean
//! with a bar from the lowest to the highest run; its runs are listed in the table.
//!
//! Writes `curve.md` (the table), `curve.json` and one picture per statistic (`ap_0_7.png`, `l2_3s.png`,
//! `collision_0_3s.png`, ...) into `--out`. It gives no intervals: for whether two points differ beyond the
//! choice of frames, `harness compare` the same runs.

use std::collections::BTreeMap;
use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use metrics::{EvalConfig, evaluate};
use rayon::prelude::*;
use serde::Serialize;

use crate::cmd_compare::{join_sets, parse_members};
use crate::plot::{Chart, PALETTE, Series, render_chart};
use crate::results::to_json;

/// Arguments of `harness curve`.
#[derive(Args, Debug)]
pub struct CurveArgs {
    /// A point: LABEL@X=RUN. LABEL names the line (a forecaster), X is the point's place on the x axis (a number,
    /// e.g. the training iteration). RUN is a folder holding `frames.jsonl` (or the file); DIR+DIR+... is one run
    /// over several validation sets, their frames joined in that order (as `harness compare`); RUN,RUN,... is a
    /// point of several runs (training seeds), drawn at their mean. Give every point the same sets.
    #[arg(long = "point", required = true)]
    points: Vec<String>,
    /// Target recall of each run's operating point (IoU 0.5), as `harness eval`.
    #[arg(long, default_value_t = 0.8)]
    recall: f64,
    /// The x axis' name.
    #[arg(long, default_value = "training iterations")]
    x_label: String,
    /// The pictures' title, before the statistic's name.
    #[arg(long, default_value = "")]
    title: String,
    /// Fit each picture's y axis to its points (default: from zero), to see lines that lie close together.
    #[arg(long)]
    y_fit: bool,
    /// Draw points whose runs are over different frames (other sets, or other lengths): refused by default,
    /// since such a curve mixes the model's change with the frames'.
    #[arg(long)]
    mixed_frames: bool,
    /// Folder to write curve.md, curve.json and the pictures into (created if missing).
    #[arg(long)]
    out: PathBuf,
}

/// The statistics of a run, in the order of [`STATISTICS`].
type Values = [f64; 6];

/// Each statistic: its key in `curve.json`, its picture's file name, its axis label, decimals in the table.
const STATISTICS: [(&str, &str, &str, usize); 6] = [
    ("ap_0_5", "ap_0_5.png", "AP at IoU 0.5", 3),
    ("ap_0_7", "ap_0_7.png", "AP at IoU 0.7", 3),
    ("l2_cm_1s", "l2_1s.png", "L2 at 1 s (cm)", 1),
    ("l2_cm_3s", "l2_3s.png", "L2 at 3 s (cm)", 1),
    ("collision_permille_1s", "collision_0_1s.png", "collisions 0-1 s (per mille)", 1),
    ("collision_permille_3s", "collision_0_3s.png", "collisions 0-3 s (per mille)", 1),
];

/// One run of a point as `curve.json` lists it.
#[derive(Debug, Serialize)]
struct MemberRow {
    /// Its frames.jsonl files, one a set, joined in this order.
    sets: Vec<PathBuf>,
    frames: usize,
    num_matched: usize,
    values: BTreeMap<&'static str, f64>,
}

/// One point: a label at an x, the mean of its runs.
#[derive(Debug, Serialize)]
struct PointRow {
    label: String,
    x: f64,
    members: Vec<MemberRow>,
    /// The mean over `members` of each statistic.
    values: BTreeMap<&'static str, f64>,
}

/// `curve.json`.
#[derive(Debug, Serialize)]
struct CurveReport {
    recall: f64,
    x_label: String,
    points: Vec<PointRow>,
}

/// `LABEL@X=RUN` -> (label, x, runs' frames.jsonl paths).
fn parse_point(spec: &str) -> Result<(String, f64, Vec<Vec<PathBuf>>)> {
    let bad = || anyhow::anyhow!("--point {spec}: expected LABEL@X=RUN (e.g. spagnn@20000=val/s2/spagnn+val/s3/spagnn)");
    let (head, paths) = spec.split_once('=').ok_or_else(bad)?;
    let (label, x) = head.rsplit_once('@').ok_or_else(bad)?;
    if label.trim().is_empty() || paths.is_empty() {
        return Err(bad());
    }
    let x: f64 = x.trim().parse().map_err(|_| anyhow::anyhow!("--point {spec}: X `{x}` is not a number"))?;
    if !x.is_finite() {
        bail!("--point {spec}: X must be finite");
    }
    Ok((label.trim().to_string(), x, parse_members(&format!("--point {spec}"), paths)?))
}

/// A run's statistics, as `harness eval` computes them, and the digest of its frames ([`metrics::frames_digest`]).
fn score(sets: &[PathBuf], recall: f64) -> Result<(usize, usize, Values, u64)> {
    let frames = join_sets(sets)?;
    let names = sets.iter().map(|f| f.display().to_string()).collect::<Vec<_>>().join(" + ");
    let r = evaluate(&frames, &EvalConfig { recall, ..EvalConfig::default() }).with_context(|| format!("scoring {names}"))?;
    let (l2, c) = (&r.forecast.l2_cm, &r.collision_permille);
    Ok((frames.len(), r.forecast.num_matched, [r.detection.ap.iou_0_5, r.detection.ap.iou_0_7, l2.at_1s, l2.at_3s, c.within_1s, c.within_3s], metrics::frames_digest(&frames)))
}

fn as_map(v: &Values) -> BTreeMap<&'static str, f64> {
    STATISTICS.iter().zip(v).map(|(s, &x)| (s.0, x)).collect()
}

/// The table: one row per point, lines in the order first given, each line's points by x.
fn markdown(r: &CurveReport) -> String {
    let mut md = format!("Each point scored as `harness eval` scores it, at {:.0} % recall (IoU 0.5); a point of several runs is their mean, its runs in brackets. No intervals: `harness compare` the runs for those.\n\n", r.recall * 100.0);
    md.push_str(&format!("| line | {} | runs | frames | matched |", r.x_label));
    for s in STATISTICS {
        md.push_str(&format!(" {} |", s.2));
    }
    md.push_str("\n|---|---|---|---|---|");
    md.push_str(&"---|".repeat(STATISTICS.len()));
    md.push('\n');
    for p in &r.points {
        let frames: Vec<String> = p.members.iter().map(|m| m.frames.to_string()).collect();
        let matched: Vec<String> = p.members.iter().map(|m| m.num_matched.to_string()).collect();
        md.push_str(&format!("| {} | {} | {} | {} | {} |", p.label, p.x, p.members.len(), frames.join(", "), matched.join(", ")));
        for s in STATISTICS {
            let each: Vec<String> = p.members.iter().map(|m| format!("{:.*}", s.3, m.values[s.0])).collect();
            let mean = format!("{:.*}", s.3, p.values[s.0]);
            md.push_str(&if each.len() > 1 { format!(" {mean} ({}) |", each.join(", ")) } else { format!(" {mean} |") });
        }
        md.push('\n');
    }
    md
}

/// The lowest and highest of `values` (infinite ends when there are none).
fn span(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)))
}

/// One statistic's picture: a line per label through its points' means, and for a point of several runs a
/// bar from its lowest to its highest run (drawn as an unlabelled two-point series).
fn chart(r: &CurveReport, labels: &[String], k: usize, title: &str, y_fit: bool) -> Chart {
    let key = STATISTICS[k].0;
    let mut series = Vec::new();
    for (i, label) in labels.iter().enumerate() {
        let rgb = PALETTE[i % PALETTE.len()];
        let pts: Vec<&PointRow> = r.points.iter().filter(|p| &p.label == label).collect();
        series.push(Series { label: label.clone(), points: pts.iter().map(|p| (p.x, p.values[key])).collect(), rgb });
        for p in pts.iter().filter(|p| p.members.len() > 1) {
            let (lo, hi) = span(p.members.iter().map(|m| m.values[key]));
            series.push(Series { label: String::new(), points: vec![(p.x, lo), (p.x, hi)], rgb });
        }
    }
    let name = STATISTICS[k].2;
    let title = if title.is_empty() { name.to_string() } else { format!("{title}: {name}") };
    let y_range = if y_fit {
        let (lo, hi) = span(r.points.iter().flat_map(|p| p.members.iter().map(|m| m.values[key])).filter(|v| v.is_finite()));
        let pad = if hi > lo { 0.08 * (hi - lo) } else { 1.0 };
        (lo.is_finite() && hi.is_finite()).then(|| (lo - pad, hi + pad))
    } else {
        None
    };
    Chart { title, x_label: r.x_label.clone(), y_label: name.to_string(), x_range: None, y_range, series, scatter: false }
}

/// `harness curve`.
pub fn curve(a: &CurveArgs) -> Result<()> {
    if !(a.recall > 0.0 && a.recall <= 1.0) {
        bail!("--recall {}: expected a fraction in (0, 1]", a.recall);
    }
    let specs: Vec<(String, f64, Vec<Vec<PathBuf>>)> = a.points.iter().map(|s| parse_point(s)).collect::<Result<_>>()?;
    for (i, (l, x, _)) in specs.iter().enumerate() {
        if specs[..i].iter().any(|(m, y, _)| m == l && y == x) {
            bail!("two points of line `{l}` are at x = {x}: give a point several runs with --point {l}@{x}=RUN,RUN");
        }
    }
    // A run may stand in several points (a seed-0 run in every "first k seeds" point): each is scored once.
    let mut runs: Vec<&Vec<PathBuf>> = Vec::new();
    for sets in specs.iter().flat_map(|s| s.2.iter()) {
        if !runs.contains(&sets) {
            runs.push(sets);
        }
    }
    eprintln!("scoring {} runs ...", runs.len());
    let scored: Vec<(usize, usize, Values, u64)> = runs.par_iter().map(|sets| score(sets, a.recall)).collect::<Result<_>>()?;
    if !a.mixed_frames {
        if let Some(k) = scored.iter().position(|s| s.3 != scored[0].3) {
            let name = |sets: &Vec<PathBuf>| sets.iter().map(|f| f.display().to_string()).collect::<Vec<_>>().join(" + ");
            bail!(
                "{} ({} frames) and {} ({} frames) are not over the same frames: give every point the same sets, or --mixed-frames to draw them anyway",
                name(runs[0]),
                scored[0].0,
                name(runs[k]),
                scored[k].0
            );
        }
    }
    let scored_of = |sets: &Vec<PathBuf>| {
        let s = scored[runs.iter().position(|r| *r == sets).expect("every run was scored")];
        (s.0, s.1, s.2)
    };
    let mut points: Vec<PointRow> = specs
        .iter()
        .map(|(label, x, members)| {
            let members: Vec<MemberRow> = members
                .iter()
                .map(|sets| {
                    let (frames, num_matched, v) = scored_of(sets);
                    MemberRow { sets: sets.clone(), frames, num_matched, values: as_map(&v) }
                })
                .collect();
            let mut mean = [0.0; 6];
            for (k, s) in STATISTICS.iter().enumerate() {
                mean[k] = members.iter().map(|m| m.values[s.0]).sum::<f64>() / members.len() as f64;
            }
            PointRow { label: label.clone(), x: *x, members, values: as_map(&mean) }
        })
        .collect();
    let mut labels: Vec<String> = Vec::new();
    for (l, _, _) in &specs {
        if !labels.contains(l) {
            labels.push(l.clone());
        }
    }
    points.sort_by(|p, q| {
        let rank = |l: &String| labels.iter().position(|m| m == l);
        rank(&p.label).cmp(&rank(&q.label)).then(p.x.total_cmp(&q.x))
    });
    let report = CurveReport { recall: a.recall, x_label: a.x_label.clone(), points };
    let md = markdown(&report);
    println!("{md}");
    let mut files: Vec<(String, Vec<u8>)> = vec![("curve.json".into(), to_json(&report)?), ("curve.md".into(), md.into_bytes())];
    for (k, s) in STATISTICS.iter().enumerate() {
        files.push((s.1.to_string(), render_chart(&chart(&report, &labels, k, &a.title, a.y_fit)).map_err(anyhow::Error::msg)?));
    }
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    for (name, bytes) in files {
        let path = a.out.join(name);
        traffic::trace::write_atomic(&path, &bytes)?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_names_its_line_its_x_and_its_runs() {
        let dir = std::env::temp_dir().join(format!("interplay-curve-{}", std::process::id()));
        for s in ["a", "b"] {
            std::fs::create_dir_all(dir.join(s)).unwrap();
            std::fs::write(dir.join(s).join("frames.jsonl"), "").unwrap();
        }
        let (a, b) = (dir.join("a").display().to_string(), dir.join("b").display().to_string());
        let (label, x, runs) = parse_point(&format!("GNN+R@20000={a}+{b}")).unwrap();
        assert_eq!((label.as_str(), x, runs.len(), runs[0].len()), ("GNN+R", 20000.0, 1, 2));
        let (_, x, runs) = parse_point(&format!("v@1.5e4={a},{b}")).unwrap();
        assert_eq!((x, runs.len()), (15000.0, 2));
        for bad in [format!("v={a}"), format!("@3={a}"), format!("v@x={a}"), format!("v@inf={a}"), format!("v@3={a},{a}"), "v@3=".to_string(), format!("v@3={}", dir.join("c").display())] {
            assert!(parse_point(&bad).is_err(), "{bad} accepted");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

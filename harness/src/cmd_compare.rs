//! `harness compare`: is one forecaster better than another on the same frames, beyond what the choice of
//! frames explains? Reads two or more runs over the same frames (`harness validate` folders of one set, or
//! `harness scenario --ego sumo` runs of one scenario and seed, whose frames do not depend on the predictor),
//! and gives every difference of L2 at 1 s and 3 s and of the collision rates with its paired block-bootstrap
//! interval (`metrics::compare`): printed, and with `--out` written as `compare.json`, `compare.md` and the
//! picture `compare.png`.
//!
//! A label may name several runs (`--run LABEL=DIR,DIR,...`: one forecaster trained with several seeds); it is
//! then compared as a group, by the mean of its runs, with the runs resampled too (`metrics::compare_groups`).
//!
//! One run may also span several validation sets (`--run LABEL=DIR+DIR`: the same checkpoint validated on, say,
//! seeds 2 and 3): their frames are joined in the order given into one run, with one operating point over all of
//! them, as if they were one set. The join keeps every set's frames apart: set k's frame numbers and times are
//! moved past set k-1's, with a gap, so no resampling block and no future-truth lookup crosses from one set
//! into the next. The same sets in the same order therefore give every run the same joined frames.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use metrics::{BootstrapConfig, Comparison, FrameRecord, RunDraws, RunItems, SpeedRange, Statistic, blocks, compare_groups, run_items_at_speed};
use rayon::prelude::*;
use serde::Serialize;

use crate::plot::{IntervalRow, render_intervals};
use crate::results::{read_frames, to_json};

/// Arguments of `harness compare`.
#[derive(Args, Debug)]
pub struct CompareArgs {
    /// A run: a folder holding `frames.jsonl` (or the file itself), as DIR or LABEL=DIR; at least two, all over
    /// the same frames. The label defaults to the folder's name. LABEL=DIR,DIR,... makes a group of runs (one
    /// forecaster trained with several seeds), compared by the mean of its runs with the runs resampled as well.
    /// DIR+DIR+... is one run over several validation sets, their frames joined in that order (give every run
    /// the same sets in the same order); a path that exists as written is taken whole, `+` and all.
    #[arg(long = "run", required = true)]
    runs: Vec<String>,
    /// The label of the run the others are compared against (A in A - B); default the first.
    #[arg(long)]
    reference: Option<String>,
    /// The k-th run of every group was trained with the same seed (`train --seed`: the same sample order and
    /// augmentations) as the k-th run of every other group: two groups of one size are then drawn together, so
    /// what a seed did to both cancels. Groups of other sizes are still drawn independently (the table says which).
    #[arg(long)]
    paired_seeds: bool,
    /// Compare every pair of runs, not only the reference against each other run.
    #[arg(long)]
    all_pairs: bool,
    /// Target recall of each run's operating point (IoU 0.5), as `harness eval`.
    #[arg(long, default_value_t = 0.8)]
    recall: f64,
    /// Longest resampling block, frames: runs of consecutive frames are cut into blocks of at most this many
    /// (60 = one validation window of `harness validate`).
    #[arg(long, default_value_t = BootstrapConfig::default().block_frames)]
    block_frames: usize,
    /// Bootstrap resamples.
    #[arg(long, default_value_t = BootstrapConfig::default().resamples)]
    resamples: usize,
    /// Seed of the resampling (the same seed gives the same intervals).
    #[arg(long, default_value_t = BootstrapConfig::default().seed)]
    seed: u64,
    /// Only the actors whose true speed over the next second lies in LO-HI m/s (`LO-` for no upper bound; the
    /// buckets of `forecast_by_speed.json`, e.g. `0-0.5` for those standing, `5-10`, `25-`): L2 over their pairs,
    /// collisions over their own trajectories (the detections matched to them), every trajectory still a partner.
    /// Where in the traffic one forecaster collides more than another.
    #[arg(long, value_parser = parse_speed_range)]
    true_speed: Option<SpeedRange>,
    /// Folder to write compare.json, compare.md and compare.png into (created if missing).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// `LO-HI` or `LO-`, m/s: 0 <= LO < HI, both finite.
fn parse_speed_range(s: &str) -> Result<SpeedRange, String> {
    let bad = || format!("'{s}': expected LO-HI or LO- in m/s, 0 <= LO < HI (e.g. 0-0.5, 5-10, 25-)");
    let (lo, hi) = s.split_once('-').ok_or_else(bad)?;
    let lo: f64 = lo.trim().parse().map_err(|_| bad())?;
    let hi: Option<f64> = if hi.trim().is_empty() { None } else { Some(hi.trim().parse().map_err(|_| bad())?) };
    if !(lo.is_finite() && lo >= 0.0) || hi.is_some_and(|h| !(h.is_finite() && h > lo)) {
        return Err(bad());
    }
    Ok(SpeedRange { from_mps: lo, below_mps: hi })
}

/// One run as `compare.json` lists it: its own values over all of its items.
#[derive(Debug, Serialize)]
struct MemberRow {
    /// The run's first (usually only) frames.jsonl.
    frames_jsonl: PathBuf,
    /// Every frames.jsonl joined into the run, in order (`DIR+DIR`); the one file of a run over one set.
    sets: Vec<PathBuf>,
    score_threshold: f64,
    achieved_recall: f64,
    num_matched: usize,
    l2_cm_1s: f64,
    l2_cm_3s: f64,
    collision_permille_1s: f64,
    collision_permille_3s: f64,
}

/// One label as `compare.json` lists it: its runs (one, or a group's) and the mean of their values.
#[derive(Debug, Serialize)]
struct RunRow {
    label: String,
    members: Vec<MemberRow>,
    l2_cm_1s: f64,
    l2_cm_3s: f64,
    collision_permille_1s: f64,
    collision_permille_3s: f64,
}

impl RunRow {
    fn values(&self) -> [f64; 4] {
        [self.l2_cm_1s, self.l2_cm_3s, self.collision_permille_1s, self.collision_permille_3s]
    }
}

/// A - B for every statistic.
#[derive(Debug, Serialize)]
struct PairRow {
    a: String,
    b: String,
    /// How the two groups' runs were drawn.
    runs_drawn: RunDraws,
    statistics: Vec<Comparison>,
}

/// `compare.json`.
#[derive(Debug, Serialize)]
struct CompareReport {
    recall: f64,
    bootstrap: BootstrapConfig,
    /// `--true-speed`: the actors the statistics are restricted to (`null`: all).
    true_speed: Option<SpeedRange>,
    frames: usize,
    blocks: usize,
    reference: String,
    runs: Vec<RunRow>,
    comparisons: Vec<PairRow>,
}

/// `LABEL=DIR`, `DIR`, `LABEL=DIR,DIR,...` or with `DIR+DIR` members -> (label, each run's frames.jsonl paths,
/// one a set).
fn parse_run(spec: &str) -> Result<(String, Vec<Vec<PathBuf>>)> {
    let (label, paths) = match spec.split_once('=') {
        Some((l, p)) if !l.is_empty() && !l.contains('/') => (Some(l.to_string()), p),
        _ => (None, spec),
    };
    let runs = parse_members(&format!("--run {spec}"), paths)?;
    if runs.len() > 1 && label.is_none() {
        bail!("--run {spec}: a group of runs needs a label (--run LABEL=DIR,DIR,...)");
    }
    let label = match label {
        Some(l) => l,
        None => {
            let path = &runs[0][0];
            let dir = path.parent().unwrap_or(Path::new("."));
            let name = dir.canonicalize().ok().and_then(|d| d.file_name().map(|n| n.to_string_lossy().into_owned()));
            name.unwrap_or_else(|| spec.to_string())
        }
    };
    Ok((label, runs))
}

/// The runs of `paths` (`DIR`, `DIR,DIR,...`, each member `DIR` or `DIR+DIR+...`) -> each run's frames.jsonl
/// paths, one a set. A path that exists as written is one set. `spec` is the whole argument with its flag
/// (`--run ...`), for the messages.
pub(crate) fn parse_members(spec: &str, paths: &str) -> Result<Vec<Vec<PathBuf>>> {
    let members: Vec<&str> = if Path::new(paths).exists() { vec![paths] } else { paths.split(',').collect() };
    let mut runs: Vec<Vec<PathBuf>> = Vec::with_capacity(members.len());
    let mut seen: Vec<PathBuf> = Vec::new();
    for member in members {
        let sets: Vec<&str> = if Path::new(member).exists() { vec![member] } else { member.split('+').collect() };
        let mut files = Vec::with_capacity(sets.len());
        for set in sets {
            if set.is_empty() {
                bail!("{spec}: an empty folder name");
            }
            let path = Path::new(set);
            let file = if path.is_dir() { path.join("frames.jsonl") } else { path.to_path_buf() };
            if !file.is_file() {
                bail!("{spec}: no {} (expected a run folder holding frames.jsonl, or the file)", file.display());
            }
            if seen.contains(&file) {
                bail!("{spec}: {} is listed twice", file.display());
            }
            seen.push(file.clone());
            files.push(file);
        }
        runs.push(files);
    }
    Ok(runs)
}

/// Frame numbers between two joined sets: no 60-frame block spans it.
const JOIN_GAP_FRAMES: u64 = 1_000_000;
/// Seconds between two joined sets: far past the longest forecast horizon, so a future-truth lookup (by time)
/// never reaches the next set.
const JOIN_GAP_S: f64 = 1000.0;

/// One run's frames from its sets, joined in order: set k's frames moved to start `JOIN_GAP_FRAMES` frames and
/// `JOIN_GAP_S` seconds after set k-1's last.
pub(crate) fn join_sets(files: &[PathBuf]) -> Result<Vec<FrameRecord>> {
    let mut joined: Vec<FrameRecord> = Vec::new();
    for file in files {
        let mut frames = read_frames(file)?;
        if frames.is_empty() {
            bail!("{}: no frames", file.display());
        }
        metrics::validate(&frames).map_err(|e| anyhow::anyhow!("{}: {e}", file.display()))?;
        if let Some(last) = joined.last() {
            let (first_frame, first_t) = (frames[0].frame, frames[0].t);
            let frame_base = last.frame + JOIN_GAP_FRAMES;
            let t_shift = last.t + JOIN_GAP_S - first_t;
            for f in &mut frames {
                // In order (validated above): f.frame >= first_frame.
                f.frame = frame_base + (f.frame - first_frame);
                f.t += t_shift;
            }
        }
        joined.extend(frames);
    }
    Ok(joined)
}

/// A group's value of one statistic: the mean, then its runs' values (`137.2 (136.0, 138.4)`); a lone run's value.
fn group_cell(mean: f64, members: impl Iterator<Item = f64>) -> String {
    let each: Vec<String> = members.map(|v| format!("{v:.1}")).collect();
    if each.len() > 1 { format!("{mean:.1} ({})", each.join(", ")) } else { format!("{mean:.1}") }
}

/// A value over a group's runs: one number where they agree, else `min-max`.
fn span<T: PartialOrd + Copy>(values: impl Iterator<Item = T>, fmt: impl Fn(T) -> String) -> String {
    let v: Vec<T> = values.collect();
    let (lo, hi) = v.iter().fold((v[0], v[0]), |(l, h), &x| (if x < l { x } else { l }, if x > h { x } else { h }));
    if lo == hi { fmt(lo) } else { format!("{}-{}", fmt(lo), fmt(hi)) }
}

/// `+12.3` / `-4.5`: signed, one decimal.
fn signed(v: f64) -> String {
    format!("{v:+.1}")
}

/// The markdown of the report.
fn markdown(r: &CompareReport) -> String {
    let mut md = String::new();
    md.push_str(&format!(
        "Paired block bootstrap over {} frames in {} blocks of at most {} consecutive frames, {} resamples (seed {}); \
         each run at its own {:.0} % recall operating point (IoU 0.5). L2 is over the actors both runs matched, \
         collisions over each run's own trajectories. A cell reads A - B [95 % interval] and P(A < B); bold where \
         the interval excludes 0. Lower is better for all four.\n\n",
        r.frames,
        r.blocks,
        r.bootstrap.block_frames,
        r.bootstrap.resamples,
        r.bootstrap.seed,
        100.0 * r.recall
    ));
    if let Some(v) = r.true_speed {
        let range = match v.below_mps {
            Some(b) => format!("{} to {} m/s", v.from_mps, b),
            None => format!("{} m/s or more", v.from_mps),
        };
        md.push_str(&format!(
            "Only the actors whose true speed over the next second is {range} (`--true-speed`): L2 over their pairs, \
             collisions over the trajectories of the detections matched to them, every trajectory of the frame still \
             a partner.\n\n"
        ));
    }
    if r.runs.iter().any(|g| g.members.len() > 1) {
        md.push_str(
            "A label with several runs (one forecaster trained with several seeds) is a group: its value is the mean \
             of its runs' (each listed in parentheses), L2 is over the actors every run matched, and each resample also \
             draws each group's runs with replacement, so an interval holds the seed-to-seed spread as well as the \
             frames'. With n runs a group the seed part is too narrow by the factor sqrt((n - 1) / n) (0.71 for two, \
             0.82 for three): read a separated cell of a two-seed group as a lead, not a verdict. With \
             --paired-seeds two groups of one size draw their k-th runs together (they share a training seed).\n\n",
        );
    }
    if r.runs.iter().any(|g| g.members.iter().any(|m| m.sets.len() > 1)) {
        md.push_str(
            "A run written DIR+DIR spans several validation sets: their frames are joined in the order given, with \
             one operating point over all of them, and no resampling block spans two sets.\n\n",
        );
    }
    md.push_str("| run | runs | matched | score threshold | L2 1 s (cm) | L2 3 s (cm) | coll. 0-1 s (per mille) | coll. 0-3 s (per mille) |\n");
    md.push_str("|---|---|---|---|---|---|---|---|\n");
    for run in &r.runs {
        let m = &run.members;
        md.push_str(&format!(
            "| {} | {} | {} | {} |",
            run.label,
            m.len(),
            span(m.iter().map(|x| x.num_matched), |v| v.to_string()),
            span(m.iter().map(|x| x.score_threshold), |v| format!("{v:.3}"))
        ));
        for (k, mean) in run.values().into_iter().enumerate() {
            let each = m.iter().map(|x| [x.l2_cm_1s, x.l2_cm_3s, x.collision_permille_1s, x.collision_permille_3s][k]);
            md.push_str(&format!(" {} |", group_cell(mean, each)));
        }
        md.push('\n');
    }
    md.push_str("\n| A - B | paired actors (3 s) |");
    for s in Statistic::ALL {
        md.push_str(&format!(" {} |", s.label()));
    }
    md.push_str("\n|---|---|---|---|---|---|\n");
    for p in &r.comparisons {
        // items_a sums over A's runs, which all have the same paired actors.
        let runs_a = r.runs.iter().find(|g| g.label == p.a).map_or(1, |g| g.members.len());
        let pairs = p.statistics.iter().find(|c| c.statistic == Statistic::L2Cm3s).map_or(0, |c| c.items_a / runs_a);
        let paired = if p.runs_drawn == RunDraws::Paired && runs_a > 1 { " (seeds paired)" } else { "" };
        md.push_str(&format!("| {} - {}{} | {} |", p.a, p.b, paired, pairs));
        for c in &p.statistics {
            let cell = format!("{} [{}, {}] {:.2}", signed(c.diff), signed(c.ci95[0]), signed(c.ci95[1]), c.p_a_lower);
            if c.separated() {
                md.push_str(&format!(" **{cell}** |"));
            } else {
                md.push_str(&format!(" {cell} |"));
            }
        }
        md.push('\n');
    }
    md
}

/// The picture: one panel per statistic, one row per comparison.
fn picture(r: &CompareReport) -> Result<Vec<u8>> {
    let panels: Vec<(String, Vec<IntervalRow>)> = Statistic::ALL
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let rows = r
                .comparisons
                .iter()
                .map(|p| {
                    let c = &p.statistics[k];
                    IntervalRow { label: format!("{} - {}", p.a, p.b), estimate: c.diff, lo: c.ci95[0], hi: c.ci95[1] }
                })
                .collect();
            (s.label().to_string(), rows)
        })
        .collect();
    let title = format!("A - B with 95 % paired block-bootstrap intervals ({} frames, {} blocks)", r.frames, r.blocks);
    render_intervals(&title, &panels).map_err(anyhow::Error::msg)
}

/// `harness compare`.
pub fn compare_runs(a: &CompareArgs) -> Result<()> {
    if !(a.recall > 0.0 && a.recall <= 1.0) {
        bail!("--recall {}: expected a fraction in (0, 1]", a.recall);
    }
    if a.block_frames == 0 {
        bail!("--block-frames 0: expected a block of at least 1 frame");
    }
    if a.resamples == 0 {
        bail!("--resamples 0: expected at least 1 bootstrap resample");
    }
    let specs: Vec<(String, Vec<Vec<PathBuf>>)> = a.runs.iter().map(|s| parse_run(s)).collect::<Result<_>>()?;
    if specs.len() < 2 {
        bail!("compare needs at least two --run, got {}", specs.len());
    }
    for (i, (l, _)) in specs.iter().enumerate() {
        if specs[..i].iter().any(|(m, _)| m == l) {
            bail!("two runs are labelled `{l}`: give them labels with --run LABEL=DIR");
        }
    }
    let reference = match &a.reference {
        Some(r) => specs.iter().position(|(l, _)| l == r).with_context(|| {
            format!("--reference {r}: no run has that label (labels: {})", specs.iter().map(|s| s.0.as_str()).collect::<Vec<_>>().join(", "))
        })?,
        None => 0,
    };
    let files: Vec<(&str, &Vec<PathBuf>)> = specs.iter().flat_map(|(l, fs)| fs.iter().map(move |f| (l.as_str(), f))).collect();
    eprintln!("reading {} runs ...", files.len());
    let flat: Vec<RunItems> = files
        .par_iter()
        .map(|&(label, sets)| -> Result<RunItems> {
            let frames = join_sets(sets)?;
            let names = sets.iter().map(|f| f.display().to_string()).collect::<Vec<_>>().join(" + ");
            let items = run_items_at_speed(&frames, a.recall, a.true_speed).with_context(|| format!("scoring run `{label}` ({names})"))?;
            eprintln!("  {label}: {} frames, {} matched", items.num_frames(), items.num_matched());
            Ok(items)
        })
        .collect::<Result<_>>()?;
    let mut flat = flat.into_iter();
    let items: Vec<Vec<RunItems>> = specs.iter().map(|(_, fs)| flat.by_ref().take(fs.len()).collect()).collect();
    let cfg = BootstrapConfig { block_frames: a.block_frames, resamples: a.resamples, seed: a.seed };
    let mut pairs: Vec<(usize, usize)> = (0..specs.len()).filter(|&j| j != reference).map(|j| (reference, j)).collect();
    if a.all_pairs {
        for i in 0..specs.len() {
            for j in i + 1..specs.len() {
                if i != reference && j != reference {
                    pairs.push((i, j));
                }
            }
        }
    }
    let comparisons = pairs
        .par_iter()
        .map(|&(i, j)| -> Result<PairRow> {
            let paired = a.paired_seeds && items[i].len() == items[j].len();
            let draws = if paired { RunDraws::Paired } else { RunDraws::Independent };
            let statistics = compare_groups(&items[i], &items[j], draws, &cfg)
                .with_context(|| format!("comparing `{}` with `{}`", specs[i].0, specs[j].0))?;
            Ok(PairRow { a: specs[i].0.clone(), b: specs[j].0.clone(), runs_drawn: draws, statistics })
        })
        .collect::<Result<Vec<_>>>()?;
    let runs = specs
        .iter()
        .zip(&items)
        .map(|((label, files), group)| {
            let members: Vec<MemberRow> = files
                .iter()
                .zip(group)
                .map(|(file, it)| {
                    let v = it.values();
                    MemberRow {
                        frames_jsonl: file[0].clone(),
                        sets: file.clone(),
                        score_threshold: it.score_threshold,
                        achieved_recall: it.achieved_recall,
                        num_matched: it.num_matched(),
                        l2_cm_1s: v[0],
                        l2_cm_3s: v[1],
                        collision_permille_1s: v[2],
                        collision_permille_3s: v[3],
                    }
                })
                .collect();
            let mean = |f: fn(&MemberRow) -> f64| members.iter().map(f).sum::<f64>() / members.len() as f64;
            RunRow {
                label: label.clone(),
                l2_cm_1s: mean(|m| m.l2_cm_1s),
                l2_cm_3s: mean(|m| m.l2_cm_3s),
                collision_permille_1s: mean(|m| m.collision_permille_1s),
                collision_permille_3s: mean(|m| m.collision_permille_3s),
                members,
            }
        })
        .collect();
    let frames = items[reference][0].frame_numbers();
    let report = CompareReport {
        recall: a.recall,
        bootstrap: cfg,
        true_speed: a.true_speed,
        frames: frames.len(),
        blocks: blocks(frames, cfg.block_frames).1,
        reference: specs[reference].0.clone(),
        runs,
        comparisons,
    };
    let md = markdown(&report);
    println!("{md}");
    if let Some(out) = &a.out {
        std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
        let png = picture(&report)?;
        for (name, bytes) in [("compare.json", to_json(&report)?), ("compare.md", md.into_bytes()), ("compare.png", png)] {
            let path = out.join(name);
            traffic::trace::write_atomic(&path, &bytes)?;
            eprintln!("wrote {}", path.display());
        }
    }
    Ok(())
}

//! Is run A's forecast better than run B's beyond what the choice of frames explains? A paired block bootstrap
//! of the L2 errors and collision rates of two runs over the same frames.
//!
//! A metric of a few hundred matched actors moves by tens of centimetres when the frames change; two variants
//! ranked by their means alone are often ranked by chance. The method:
//! - The resampling unit is a block of consecutive frames ([`blocks`]): a maximal run of consecutive frame
//!   numbers (one validation window of `harness validate`, one scenario run), cut into pieces of at most
//!   `block_frames`. Items of one block share actors and their forecasts overlap in time, so they are not
//!   independent; blocks nearly are. Resampling items would make the intervals far too narrow.
//! - L2 at 1 s and 3 s is taken over the pairs (frame, actor id) that both runs matched at their own operating
//!   points, so a difference is one of forecasts on the same actors, not of which actors were found. When both
//!   runs share their detections (the Table III variants share one detector), these are all of each run's pairs
//!   and the means are `metrics.json`'s (to rounding: the sums run block by block).
//! - The collision rates within 1 s and 3 s are over each run's own trajectories, per block each run's colliding
//!   count and trajectory count.
//! - A resample draws as many blocks as there are, uniformly with replacement (ChaCha8 seeded with `seed`; the
//!   same draws for every statistic), and takes each statistic as the ratio of the drawn sums, the metric's own
//!   pooled definition. The interval is the 2.5th and 97.5th percentile of A - B over the resamples, and
//!   `p_a_lower` the share of resamples in which A is below B.
//!
//! - [`run_items_at_speed`] restricts both to the actors whose true speed over the next second lies in a range
//!   (the buckets of [`crate::forecast_by_speed`]): L2 over their pairs, and collisions over their own
//!   trajectories (true positives at the operating point), every trajectory of the frame still a partner. Where in
//!   the traffic one forecaster collides more than another, with an interval.
//!
//! Sums run in frame, then A's detection order, so the same inputs and seed give the same bits.

use std::collections::HashMap;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::collision::{COLLISION_HORIZONS_S, FrameCollisions, collision_counts, first_collision_times};
use crate::error::MetricsError;
use crate::forecast::{forecast_pairs, frame_at};
use crate::matching::{MatchOutcome, match_frames};
use crate::precision_recall::{operating_point, pr_curve};
use crate::records::FrameRecord;
use crate::report::OPERATING_IOU;
use crate::validate::validate;

/// The statistics a comparison reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Statistic {
    /// Mean centre error at 1 s over the paired actors, cm.
    #[serde(rename = "l2_cm_1s")]
    L2Cm1s,
    /// Mean centre error at 3 s over the paired actors, cm.
    #[serde(rename = "l2_cm_3s")]
    L2Cm3s,
    /// Trajectories colliding within 0-1 s, per mille.
    #[serde(rename = "collision_permille_1s")]
    CollisionPermille1s,
    /// Trajectories colliding within 0-3 s, per mille.
    #[serde(rename = "collision_permille_3s")]
    CollisionPermille3s,
}

impl Statistic {
    /// Every statistic, in report order.
    pub const ALL: [Statistic; 4] =
        [Statistic::L2Cm1s, Statistic::L2Cm3s, Statistic::CollisionPermille1s, Statistic::CollisionPermille3s];

    /// A short human label with the unit.
    pub fn label(self) -> &'static str {
        match self {
            Statistic::L2Cm1s => "L2 1 s (cm)",
            Statistic::L2Cm3s => "L2 3 s (cm)",
            Statistic::CollisionPermille1s => "collisions 0-1 s (per mille)",
            Statistic::CollisionPermille3s => "collisions 0-3 s (per mille)",
        }
    }
}

/// How to resample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct BootstrapConfig {
    /// Longest block, frames (a run of consecutive frames is cut into blocks of at most this many).
    pub block_frames: usize,
    /// Resamples drawn.
    pub resamples: usize,
    /// Seed of the resampling.
    pub seed: u64,
}

impl Default for BootstrapConfig {
    /// Blocks of 60 frames (6 s at 10 Hz, one validation window), 2000 resamples, seed 20240601.
    fn default() -> Self {
        Self { block_frames: 60, resamples: 2000, seed: 20_240_601 }
    }
}

/// What one run brings to a comparison, at its own operating point.
#[derive(Debug, Clone, PartialEq)]
pub struct RunItems {
    /// Frame numbers, in order.
    frames: Vec<u64>,
    /// Each frame's actor ids (the ground truth both runs must share).
    actor_ids: Vec<Vec<String>>,
    /// Each frame's ground-truth boxes, digested ([`truth_digest`]): two runs over other scenes whose frame
    /// numbers and actor ids happen to agree (one scenario's seeds name their vehicles alike) still differ here.
    truth: Vec<u64>,
    /// The matched pairs in frame, then detection order: frame index, actor index, L2 at 1 s and 3 s (cm).
    pairs: Vec<(usize, usize, [Option<f64>; 2])>,
    /// Per frame, its trajectories and collisions.
    collisions: Vec<FrameCollisions>,
    /// The operating point's score threshold.
    pub score_threshold: f64,
    /// The recall reached there.
    pub achieved_recall: f64,
}

impl RunItems {
    /// The run's own value of each [`Statistic`] (over all of its pairs and trajectories): `metrics.json`'s.
    pub fn values(&self) -> [f64; 4] {
        let mean = |h: usize| {
            let e: Vec<f64> = self.pairs.iter().filter_map(|p| p.2[h]).collect();
            ratio(e.iter().sum(), e.len() as f64, 1.0)
        };
        let trajectories = self.collisions.iter().map(|c| c.trajectories).sum::<usize>() as f64;
        let rate = |n: usize| ratio(n as f64, trajectories, 1000.0);
        [
            mean(0),
            mean(1),
            rate(self.collisions.iter().map(|c| c.colliding_1s).sum()),
            rate(self.collisions.iter().map(|c| c.colliding_3s).sum()),
        ]
    }

    /// Frames of the run.
    pub fn num_frames(&self) -> usize {
        self.frames.len()
    }

    /// The frame numbers of the run, in order.
    pub fn frame_numbers(&self) -> &[u64] {
        &self.frames
    }

    /// Matched pairs at the operating point (the 0 s pairs).
    pub fn num_matched(&self) -> usize {
        self.pairs.len()
    }
}

/// A range of true speeds, m/s: `[from_mps, below_mps)`, `below_mps` `None` for no upper bound.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SpeedRange {
    /// Lowest speed in the range.
    pub from_mps: f64,
    /// One past the highest (`None`: open).
    pub below_mps: Option<f64>,
}

impl SpeedRange {
    /// Whether `v` lies in the range.
    pub fn contains(&self, v: f64) -> bool {
        v >= self.from_mps && self.below_mps.is_none_or(|b| v < b)
    }
}

/// Validates `frames` and takes its items at the operating point of target `recall` (IoU 0.5), as `evaluate`.
pub fn run_items(frames: &[FrameRecord], recall: f64) -> Result<RunItems, MetricsError> {
    run_items_at_speed(frames, recall, None)
}

/// [`run_items`], restricted with `speed` to the actors whose true speed over the next second (the distance
/// their centre covers, as [`crate::forecast_by_speed`] buckets them) lies in the range: the L2 pairs of those
/// actors that have a truth 1 s later, and per frame the trajectories of the detections matched to them (true
/// positives at the operating point) with their collisions against every trajectory of the frame. `None` is
/// [`run_items`].
pub fn run_items_at_speed(frames: &[FrameRecord], recall: f64, speed: Option<SpeedRange>) -> Result<RunItems, MetricsError> {
    validate(frames)?;
    if !(recall > 0.0 && recall <= 1.0) {
        return Err(MetricsError::InvalidConfig { field: "recall", value: recall, expected: "a fraction in (0, 1]" });
    }
    let matching = match_frames(frames, OPERATING_IOU);
    let op = operating_point(&pr_curve(frames, &matching), recall);
    // The actor's speed over the next second, where the truth then is known.
    let speed_of = |f: usize, actor: usize| {
        let now = &frames[f].actors[actor];
        let later = frame_at(frames, frames[f].t + 1.0)?.actors.iter().find(|a| a.id == now.id)?;
        Some((later.bbox.x - now.bbox.x).hypot(later.bbox.y - now.bbox.y))
    };
    let in_range = |f: usize, actor: usize| speed.is_none_or(|r| speed_of(f, actor).is_some_and(|v| r.contains(v)));
    let pairs = forecast_pairs(frames, &matching, op.score_threshold)
        .into_iter()
        .filter(|p| in_range(p.frame, p.actor))
        .map(|p| (p.frame, p.actor, [p.l2_cm[1], p.l2_cm[2]]))
        .collect();
    let collisions = match speed {
        None => collision_counts(frames, op.score_threshold),
        Some(_) => {
            let [h1, h3] = COLLISION_HORIZONS_S;
            frames
                .iter()
                .enumerate()
                .map(|(f, frame)| {
                    let outcomes = &matching.outcomes[f];
                    let mut c = FrameCollisions::default();
                    for t in first_collision_times(&frame.detections, op.score_threshold, h3) {
                        let MatchOutcome::TruePositive { actor } = outcomes[t.detection] else { continue };
                        if !in_range(f, actor) {
                            continue;
                        }
                        c.trajectories += 1;
                        c.colliding_1s += usize::from(t.first_collision_s.is_some_and(|s| s <= h1 + 1e-9));
                        c.colliding_3s += usize::from(t.first_collision_s.is_some());
                    }
                    c
                })
                .collect()
        }
    };
    Ok(RunItems {
        frames: frames.iter().map(|f| f.frame).collect(),
        actor_ids: frames.iter().map(|f| f.actors.iter().map(|a| a.id.clone()).collect()).collect(),
        truth: frames.iter().map(truth_digest).collect(),
        pairs,
        collisions,
        score_threshold: op.score_threshold,
        achieved_recall: op.achieved_recall,
    })
}

/// The block of each frame: a new block starts where the frame number is not the previous one's + 1, or where
/// the current block holds `block_frames` frames already. Returns the block indices and their count.
pub fn blocks(frame_numbers: &[u64], block_frames: usize) -> (Vec<usize>, usize) {
    let mut out = Vec::with_capacity(frame_numbers.len());
    let (mut block, mut len) = (0usize, 0usize);
    for (i, &n) in frame_numbers.iter().enumerate() {
        if i > 0 && (n != frame_numbers[i - 1] + 1 || len == block_frames) {
            block += 1;
            len = 0;
        }
        out.push(block);
        len += 1;
    }
    let count = if frame_numbers.is_empty() { 0 } else { block + 1 };
    (out, count)
}

/// A - B for one statistic.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    /// What is compared.
    pub statistic: Statistic,
    /// Items of A the statistic is over (paired actors for L2, A's trajectories for collisions; summed over a
    /// group's runs).
    pub items_a: usize,
    /// Items of B (equal to `items_a` for L2).
    pub items_b: usize,
    /// A's value over all blocks (a group's: the mean of its runs').
    pub a: f64,
    /// B's value over all blocks.
    pub b: f64,
    /// `a - b`.
    pub diff: f64,
    /// The 95 % percentile interval of A - B over the resamples.
    pub ci95: [f64; 2],
    /// Share of resamples with A below B.
    pub p_a_lower: f64,
}

impl Comparison {
    /// Whether the interval excludes 0 (A and B differ at the 95 % level).
    pub fn separated(&self) -> bool {
        self.ci95[0] > 0.0 || self.ci95[1] < 0.0
    }
}

/// Per block sums of one statistic of one run: numerator and denominator.
type Sums = [f64; 2];

fn ratio(num: f64, den: f64, scale: f64) -> f64 {
    if den == 0.0 { 0.0 } else { scale * num / den }
}

/// FNV-1a, 64-bit: a digest of bits, cheap and the same on every machine.
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }

    fn eat(&mut self, bytes: &[u8]) {
        for &byte in bytes {
            self.0 = (self.0 ^ u64::from(byte)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

/// FNV-1a over the bits of a frame's time and of every actor box, in order: runs over one set read the same
/// labels, so their digests agree exactly.
fn truth_digest(frame: &FrameRecord) -> u64 {
    let mut h = Fnv::new();
    h.eat(&frame.t.to_bits().to_le_bytes());
    for a in &frame.actors {
        let b = &a.bbox;
        for v in [b.x, b.y, b.heading, b.length, b.width] {
            h.eat(&v.to_bits().to_le_bytes());
        }
    }
    h.0
}

/// What a run's frames are, whatever the forecaster: each frame's number, actor ids and [`truth_digest`], in
/// order, as one digest. Two runs over the same frames of the same sets share it; a run over other sets or of
/// another length does not (what [`compare`] checks frame by frame, for a whole run at once).
pub fn frames_digest(frames: &[FrameRecord]) -> u64 {
    let mut h = Fnv::new();
    for f in frames {
        h.eat(&f.frame.to_le_bytes());
        h.eat(&truth_digest(f).to_le_bytes());
        for a in &f.actors {
            h.eat(a.id.as_bytes());
            h.eat(&[0]);
        }
    }
    h.0
}

fn check_same_frames(a: &RunItems, b: &RunItems) -> Result<(), MetricsError> {
    let different = |detail: String| Err(MetricsError::DifferentFrames { detail });
    if a.frames.len() != b.frames.len() {
        return different(format!("{} frames against {}", a.frames.len(), b.frames.len()));
    }
    for (i, (fa, fb)) in a.frames.iter().zip(&b.frames).enumerate() {
        if fa != fb {
            return different(format!("frames[{i}] is frame {fa} against {fb}"));
        }
        if a.actor_ids[i] != b.actor_ids[i] {
            return different(format!("frames[{i}] (frame {fa}) has other actors"));
        }
        if a.truth[i] != b.truth[i] {
            return different(format!("frames[{i}] (frame {fa}) has the same actors in other places (another scene?)"));
        }
    }
    Ok(())
}

/// A - B for every [`Statistic`], with its paired block bootstrap interval.
pub fn compare(a: &RunItems, b: &RunItems, cfg: &BootstrapConfig) -> Result<Vec<Comparison>, MetricsError> {
    compare_groups(std::slice::from_ref(a), std::slice::from_ref(b), RunDraws::Independent, cfg)
}

/// How [`compare_groups`] draws the runs of its two groups.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RunDraws {
    /// Each group's runs on their own: the groups' seeds have nothing in common.
    Independent,
    /// The k-th run of A and the k-th run of B were trained with the same seed (the same sample order and
    /// augmentations), so they share whatever that seed's data did to both: the same indices are drawn for both
    /// groups, and what the seed did to both cancels from A - B. Needs groups of one size.
    Paired,
}

/// A - B for every [`Statistic`] between two groups of runs over the same frames, typically one forecaster
/// trained with several seeds each: a group's value is the mean of its runs' values, and each resample draws,
/// besides the blocks (the same for every run), each group's runs uniformly with replacement. The interval so
/// holds both what the choice of frames and what the choice of training seed explain. L2 is over the pairs
/// (frame, actor id) that every run of both groups matched; `items_a` and `items_b` sum over a group's runs.
///
/// With one run a group this is [`compare`] (no run draws are made). With [`RunDraws::Paired`] the k-th runs of
/// the two groups are drawn together. With few runs a group the seed part of the interval is too narrow: the
/// bootstrap's spread of a mean of `n` values is that of `n` draws from their plug-in distribution, `(n - 1) / n`
/// of the unbiased variance (1/2 for two seeds, 2/3 for three).
pub fn compare_groups(
    a: &[RunItems],
    b: &[RunItems],
    draws: RunDraws,
    cfg: &BootstrapConfig,
) -> Result<Vec<Comparison>, MetricsError> {
    if a.is_empty() || b.is_empty() {
        return Err(MetricsError::InvalidConfig {
            field: "runs",
            value: 0.0,
            expected: "at least one run in each group",
        });
    }
    if draws == RunDraws::Paired && a.len() != b.len() {
        return Err(MetricsError::InvalidConfig {
            field: "runs",
            value: b.len() as f64,
            expected: "as many runs in B as in A, to pair them",
        });
    }
    let runs: Vec<&RunItems> = a.iter().chain(b).collect();
    for r in &runs[1..] {
        check_same_frames(runs[0], r)?;
    }
    if cfg.block_frames == 0 || cfg.resamples == 0 {
        return Err(MetricsError::InvalidConfig {
            field: if cfg.block_frames == 0 { "block_frames" } else { "resamples" },
            value: 0.0,
            expected: "at least 1",
        });
    }
    let first = runs[0];
    let (block_of, n_blocks) = blocks(&first.frames, cfg.block_frames);
    if n_blocks < 2 {
        return Err(MetricsError::InvalidConfig {
            field: "block_frames",
            value: cfg.block_frames as f64,
            expected: "blocks short enough that the runs hold at least two",
        });
    }
    let side = |r: usize| usize::from(r >= a.len());
    // sums[block][statistic][run]
    let mut sums = vec![vec![vec![[0.0f64; 2]; runs.len()]; 4]; n_blocks];
    let mut items = [[0usize; 2]; 4];
    let others: Vec<HashMap<(usize, &str), [Option<f64>; 2]>> = runs[1..]
        .iter()
        .map(|r| r.pairs.iter().map(|&(f, actor, e)| ((f, r.actor_ids[f][actor].as_str()), e)).collect())
        .collect();
    let mut errors = vec![[None; 2]; runs.len()];
    'pairs: for &(f, actor, e0) in &first.pairs {
        errors[0] = e0;
        for (k, m) in others.iter().enumerate() {
            let Some(&e) = m.get(&(f, first.actor_ids[f][actor].as_str())) else { continue 'pairs };
            errors[k + 1] = e;
        }
        for h in 0..2 {
            if errors.iter().all(|e| e[h].is_some()) {
                for (r, e) in errors.iter().enumerate() {
                    let s: &mut Sums = &mut sums[block_of[f]][h][r];
                    s[0] += e[h].unwrap_or_default();
                    s[1] += 1.0;
                    items[h][side(r)] += 1;
                }
            }
        }
    }
    for (r, run) in runs.iter().enumerate() {
        for (f, c) in run.collisions.iter().enumerate() {
            for (k, n) in [c.colliding_1s, c.colliding_3s].into_iter().enumerate() {
                let s: &mut Sums = &mut sums[block_of[f]][2 + k][r];
                s[0] += n as f64;
                s[1] += c.trajectories as f64;
                items[2 + k][side(r)] += c.trajectories;
            }
        }
    }
    let scale = |k: usize| if k < 2 { 1.0 } else { 1000.0 };
    // The mean over the drawn runs (`picks` index into `runs`) of each run's value from its `total`.
    let group_value = |total: &[Sums], picks: &[usize], k: usize| {
        picks.iter().map(|&r| ratio(total[r][0], total[r][1], scale(k))).sum::<f64>() / picks.len() as f64
    };
    let all_a: Vec<usize> = (0..a.len()).collect();
    let all_b: Vec<usize> = (a.len()..runs.len()).collect();
    let mut diffs = vec![Vec::with_capacity(cfg.resamples); 4];
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed);
    let (mut picks_a, mut picks_b) = (all_a.clone(), all_b.clone());
    let mut total = vec![vec![[0.0f64; 2]; runs.len()]; 4];
    for _ in 0..cfg.resamples {
        total.iter_mut().flatten().for_each(|x| *x = [0.0; 2]);
        for _ in 0..n_blocks {
            let drawn = &sums[rng.random_range(0..n_blocks)];
            for (t, s) in total.iter_mut().zip(drawn) {
                for (x, y) in t.iter_mut().zip(s) {
                    x[0] += y[0];
                    x[1] += y[1];
                }
            }
        }
        match draws {
            RunDraws::Independent => {
                for (picks, all) in [(&mut picks_a, &all_a), (&mut picks_b, &all_b)] {
                    if all.len() > 1 {
                        for p in picks.iter_mut() {
                            *p = all[rng.random_range(0..all.len())];
                        }
                    }
                }
            }
            RunDraws::Paired if a.len() > 1 => {
                for (pa, pb) in picks_a.iter_mut().zip(picks_b.iter_mut()) {
                    let k = rng.random_range(0..a.len());
                    (*pa, *pb) = (all_a[k], all_b[k]);
                }
            }
            RunDraws::Paired => {}
        }
        for (k, d) in diffs.iter_mut().enumerate() {
            d.push(group_value(&total[k], &picks_a, k) - group_value(&total[k], &picks_b, k));
        }
    }
    let mut out = Vec::with_capacity(4);
    for (k, d) in diffs.iter_mut().enumerate() {
        let mut total = vec![[0.0f64; 2]; runs.len()];
        for s in &sums {
            for (x, y) in total.iter_mut().zip(&s[k]) {
                x[0] += y[0];
                x[1] += y[1];
            }
        }
        let (va, vb) = (group_value(&total, &all_a, k), group_value(&total, &all_b, k));
        d.sort_by(f64::total_cmp);
        let n = d.len();
        let lo = ((0.025 * n as f64).floor() as usize).min(n - 1);
        let hi = ((0.975 * n as f64).ceil() as usize).clamp(1, n) - 1;
        out.push(Comparison {
            statistic: Statistic::ALL[k],
            items_a: items[k][0],
            items_b: items[k][1],
            a: va,
            b: vb,
            diff: va - vb,
            ci95: [d[lo], d[hi]],
            p_a_lower: d.iter().filter(|&&x| x < 0.0).count() as f64 / n as f64,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::matching::tests::{actor, car, frame};
    use crate::records::{DetectionRecord, ForecastStep};
    use crate::{EvalConfig, evaluate};

    fn step(t: f64, x: f64, y: f64) -> ForecastStep {
        ForecastStep { t, mu_x: x, mu_y: y, sigma_x: 0.5, sigma_y: 0.5, rho: 0.0, eta: 0.0, kappa: 20.0 }
    }

    /// `windows` windows of 40 frames (frame numbers 1000 apart between windows), actor "v" driving east at
    /// 10 m/s; every frame has one detection of it, whose forecast at 1 s and 3 s is off in y by
    /// `err(window, frame in window)` metres.
    fn run(windows: u64, err: impl Fn(u64, u64) -> f64) -> Vec<FrameRecord> {
        let mut frames = Vec::new();
        for w in 0..windows {
            for i in 0..40 {
                let n = w * 1000 + i;
                let t = n as f64 * 0.1;
                let x = 10.0 * t;
                let e = err(w, i);
                let forecast = (1..=30).map(|k| step(k as f64 * 0.1, x + k as f64, if k == 10 || k == 30 { e } else { 0.0 })).collect();
                let d = DetectionRecord { score: 0.9, bbox: car(x, 0.0), gt_id: None, forecast };
                frames.push(frame(n, vec![actor("v", car(x, 0.0), 40)], vec![d]));
            }
        }
        frames
    }

    #[test]
    fn blocks_cut_at_gaps_and_at_the_length() {
        assert_eq!(blocks(&[0, 1, 2, 5, 6, 100], 2), (vec![0, 0, 1, 2, 2, 3], 4));
        assert_eq!(blocks(&[3, 4, 5], 60), (vec![0, 0, 0], 1));
        assert_eq!(blocks(&[], 60), (vec![], 0));
    }

    #[test]
    fn a_run_against_itself_differs_by_nothing() {
        let frames = run(4, |w, i| 0.1 * (w + i) as f64);
        let items = run_items(&frames, 0.8).unwrap();
        for c in compare(&items, &items, &BootstrapConfig::default()).unwrap() {
            assert_eq!((c.diff, c.ci95, c.p_a_lower), (0.0, [0.0, 0.0], 0.0), "{c:?}");
        }
    }

    #[test]
    fn means_are_the_metrics_and_a_uniformly_better_run_is_separated() {
        // A is off by 0.2 m everywhere, B by 0.2 + 0.1 * window m: B is worse in all but window 0.
        let fa = run(6, |_, _| 0.2);
        let fb = run(6, |w, _| 0.2 + 0.1 * w as f64);
        let (a, b) = (run_items(&fa, 0.8).unwrap(), run_items(&fb, 0.8).unwrap());
        let c = compare(&a, &b, &BootstrapConfig::default()).unwrap();
        let (ma, mb) = (evaluate(&fa, &EvalConfig::default()).unwrap(), evaluate(&fb, &EvalConfig::default()).unwrap());
        assert_eq!(c[0].statistic, Statistic::L2Cm1s);
        let close = |x: f64, y: f64| (x - y).abs() < 1e-9;
        assert!(close(c[0].a, ma.forecast.l2_cm.at_1s) && close(c[0].b, mb.forecast.l2_cm.at_1s), "{:?}", c[0]);
        assert!(close(c[1].a, ma.forecast.l2_cm.at_3s) && close(c[1].b, mb.forecast.l2_cm.at_3s), "{:?}", c[1]);
        // 3 s: only the first 10 frames of each 40-frame window have a truth 3 s later; 1 s: the first 30.
        assert_eq!((c[0].items_a, c[1].items_a), (6 * 30, 6 * 10));
        // B's mean excess is 0.1 m * mean window (2.5) = 25 cm.
        assert!((c[1].diff + 25.0).abs() < 1e-9, "{:?}", c[1]);
        assert!(c[1].separated() && c[1].ci95[1] < 0.0 && c[1].p_a_lower > 0.99, "{:?}", c[1]);
        // The interval of a mean over 6 blocks spans the resampled means: within [-50, 0] cm.
        assert!(c[1].ci95[0] >= -50.0 - 1e-9 && c[1].ci95[0] < -25.0, "{:?}", c[1]);
        let va = a.values();
        assert!(close(va[1], ma.forecast.l2_cm.at_3s) && va[3] == ma.collision_permille.within_3s, "{va:?}");
        // One actor per frame: no collisions anywhere, and every frame's detection is a trajectory.
        assert_eq!((c[3].a, c[3].b, c[3].items_a), (0.0, 0.0, 240));
    }

    #[test]
    fn a_speed_range_keeps_its_actors_pairs_and_trajectories() {
        // A car standing at x = 0 and one closing on it from behind at 12 m/s, both detected exactly, each forecast
        // at its true velocity: the moving car's forecast runs into the standing one's, so every collision has
        // one trajectory in each range.
        let frames: Vec<FrameRecord> = (0..40)
            .map(|n| {
                let t = n as f64 * 0.1;
                let xm = -30.0 + 12.0 * t;
                let det = |x: f64, v: f64| DetectionRecord { score: 0.9, bbox: car(x, 0.0), gt_id: None, forecast: (1..=30).map(|k| step(k as f64 * 0.1, x + v * k as f64 * 0.1, 0.0)).collect() };
                frame(n, vec![actor("s", car(0.0, 0.0), 40), actor("m", car(xm, 0.0), 40)], vec![det(0.0, 0.0), det(xm, 12.0)])
            })
            .collect();
        let at = |from: f64, below: Option<f64>| run_items_at_speed(&frames, 0.8, Some(SpeedRange { from_mps: from, below_mps: below })).unwrap();
        let (standing, closing, fast, all) = (at(0.0, Some(0.5)), at(10.0, Some(15.0)), at(20.0, None), run_items(&frames, 0.8).unwrap());
        // Frames 0-29 have the truth 1 s later: 30 pairs and 30 trajectories in each range, none at 20+ m/s.
        for (r, actor) in [(&standing, 0), (&closing, 1)] {
            assert_eq!(r.num_matched(), 30);
            assert!(r.pairs.iter().all(|p| p.1 == actor), "{:?}", r.pairs);
            assert_eq!(r.collisions.iter().map(|c| c.trajectories).sum::<usize>(), 30);
        }
        assert_eq!((fast.num_matched(), fast.collisions.iter().map(|c| c.trajectories).sum::<usize>()), (0, 0));
        assert_eq!(fast.values(), [0.0; 4]);
        // Each collision is the closing car's into the standing one: as many in each range, every one of them
        // also counted by the whole run; the frames stay the whole run's (same frame checks).
        let colliding = |r: &RunItems| r.collisions.iter().map(|c| c.colliding_3s).sum::<usize>();
        assert!(colliding(&standing) > 0 && colliding(&standing) == colliding(&closing), "{} {}", colliding(&standing), colliding(&closing));
        assert!(colliding(&standing) + colliding(&closing) <= colliding(&all));
        assert_eq!((standing.num_frames(), standing.truth.clone()), (all.num_frames(), all.truth.clone()));
        assert!(compare(&standing, &all, &BootstrapConfig { block_frames: 10, ..BootstrapConfig::default() }).is_ok());
    }

    #[test]
    fn an_error_in_one_window_only_is_not_separated() {
        // B is worse only in one window of six: the (5/6)^6 = 33 % of resamples without that window have B = A,
        // so the interval reaches 0 and A is lower in about 67 % of them.
        let fa = run(6, |_, _| 0.2);
        let fb = run(6, |w, _| if w == 3 { 2.0 } else { 0.2 });
        let c = compare(&run_items(&fa, 0.8).unwrap(), &run_items(&fb, 0.8).unwrap(), &BootstrapConfig::default()).unwrap();
        assert!(c[1].diff < -25.0, "{:?}", c[1]);
        assert_eq!(c[1].ci95[1], 0.0, "{:?}", c[1]);
        assert!(!c[1].separated() && c[1].p_a_lower > 0.6 && c[1].p_a_lower < 0.75, "{:?}", c[1]);
    }

    #[test]
    fn the_same_seed_gives_the_same_bits_and_another_seed_other_draws() {
        let fa = run(5, |w, i| 0.05 * ((w * 7 + i) % 5) as f64);
        let fb = run(5, |w, i| 0.04 * ((w * 3 + i) % 7) as f64);
        let (a, b) = (run_items(&fa, 0.8).unwrap(), run_items(&fb, 0.8).unwrap());
        let cfg = BootstrapConfig { block_frames: 20, ..BootstrapConfig::default() };
        let first = compare(&a, &b, &cfg).unwrap();
        assert_eq!(first, compare(&a, &b, &cfg).unwrap());
        let other = compare(&a, &b, &BootstrapConfig { seed: 7, ..cfg }).unwrap();
        assert_eq!(first[1].diff, other[1].diff);
        assert_ne!(first[1].ci95, other[1].ci95);
    }

    #[test]
    fn a_group_whose_seeds_disagree_carries_their_spread_into_the_interval() {
        // A's two seeds are off by 0.2 and 0.6 m, B's two by 0.5 m, alike in every block: A's mean is 10 cm
        // better and the frames explain nothing. Drawing A's seeds gives {0.2, 0.2} in a quarter of the
        // resamples (A - B = -30 cm), {0.6, 0.6} in a quarter (+10 cm) and a mixed pair otherwise (-10 cm).
        let items = |e: f64| run_items(&run(6, move |_, _| e), 0.8).unwrap();
        let (a, b) = ([items(0.2), items(0.6)], [items(0.5), items(0.5)]);
        let c = compare_groups(&a, &b, RunDraws::Independent, &BootstrapConfig::default()).unwrap();
        let close = |x: f64, y: f64| (x - y).abs() < 1e-6;
        for s in &c[..2] {
            assert!(close(s.a, 40.0) && close(s.b, 50.0) && close(s.diff, -10.0), "{s:?}");
            assert!(close(s.ci95[0], -30.0) && close(s.ci95[1], 10.0) && !s.separated(), "{s:?}");
            assert!(s.p_a_lower > 0.7 && s.p_a_lower < 0.8, "{s:?}");
        }
        // One seed a side, the frames alone: no spread at all.
        let one = compare(&a[0], &b[0], &BootstrapConfig::default()).unwrap();
        assert!(close(one[1].ci95[0], -30.0) && close(one[1].ci95[1], -30.0), "{:?}", one[1]);
        assert_eq!((c[1].items_a, c[1].items_b), (2 * 6 * 10, 2 * 6 * 10));
    }

    #[test]
    fn paired_seeds_cancel_what_a_seed_did_to_both_groups() {
        // Seed 0 gives 0.2 m (A) and 0.3 m (B), seed 1 0.6 and 0.7: B is 10 cm worse under either seed. Drawn
        // together, every resample says -10 cm; drawn independently, the seeds' 40 cm spread hides it.
        let items = |e: f64| run_items(&run(6, move |_, _| e), 0.8).unwrap();
        let (a, b) = ([items(0.2), items(0.6)], [items(0.3), items(0.7)]);
        let close = |x: f64, y: f64| (x - y).abs() < 1e-6;
        let paired = compare_groups(&a, &b, RunDraws::Paired, &BootstrapConfig::default()).unwrap();
        assert!(close(paired[1].ci95[0], -10.0) && close(paired[1].ci95[1], -10.0), "{:?}", paired[1]);
        let independent = compare_groups(&a, &b, RunDraws::Independent, &BootstrapConfig::default()).unwrap();
        assert!(close(independent[1].diff, -10.0) && !independent[1].separated(), "{:?}", independent[1]);
        let e = compare_groups(&a, &b[..1], RunDraws::Paired, &BootstrapConfig::default()).unwrap_err();
        assert!(e.to_string().contains("to pair them"), "{e}");
    }

    #[test]
    fn group_l2_is_over_the_actors_every_run_matched_and_collisions_over_each_runs_own() {
        let full = run(6, |_, _| 0.2);
        let mut blind = full.clone();
        for f in &mut blind[..40] {
            f.detections.clear();
        }
        let (a, b) = (run_items(&full, 0.8).unwrap(), run_items(&blind, 0.8).unwrap());
        let c = compare_groups(&[a.clone(), a], &[b], RunDraws::Independent, &BootstrapConfig::default()).unwrap();
        // Window 0 is dropped from L2 (B found nobody there); 10 frames a window have a truth 3 s later.
        assert_eq!((c[1].items_a, c[1].items_b), (2 * 5 * 10, 5 * 10));
        assert_eq!((c[3].items_a, c[3].items_b), (2 * 240, 200));
        assert!(compare_groups(&[], &[run_items(&full, 0.8).unwrap()], RunDraws::Independent, &BootstrapConfig::default()).is_err());
    }

    #[test]
    fn runs_over_other_frames_or_one_block_are_refused() {
        let a = run_items(&run(3, |_, _| 0.2), 0.8).unwrap();
        let b = run_items(&run(2, |_, _| 0.2), 0.8).unwrap();
        let e = compare(&a, &b, &BootstrapConfig::default()).unwrap_err();
        assert!(e.to_string().contains("120 frames against 80"), "{e}");
        let one = run_items(&run(1, |_, _| 0.2), 0.8).unwrap();
        let e = compare(&one, &one, &BootstrapConfig::default()).unwrap_err();
        assert!(e.to_string().contains("block_frames"), "{e}");
        let e = compare(&a, &a, &BootstrapConfig { resamples: 0, ..BootstrapConfig::default() }).unwrap_err();
        assert!(e.to_string().contains("resamples"), "{e}");
        assert!(run_items(&run(1, |_, _| 0.2), 1.5).is_err());
        // The same frame numbers and actor ids in another scene (one actor 1 cm elsewhere): refused too.
        let mut moved = run(3, |_, _| 0.2);
        moved[70].actors[0].bbox.y += 0.01;
        let e = compare(&a, &run_items(&moved, 0.8).unwrap(), &BootstrapConfig::default()).unwrap_err();
        assert!(e.to_string().contains("frames[70] (frame 1030) has the same actors in other places"), "{e}");
    }
}

//! Interaction statistics of a recorded run, from its frames and map alone: do vehicles stop at stop lines,
//! yield at entries and on permissive lefts, brake in platoons, change lanes? Each library scenario is
//! checked against the statistic of the interaction it is about.

use std::collections::{BTreeMap, HashMap};

use scene::{LaneKind, MapElements, OrientedBox, SceneFrame, StopControl, StopLine, wrap_angle};
use serde::Serialize;

use crate::geometry::{bounds, point_in_polygon};

/// A stop line "is reached" when the front bumper is this close before it, metres.
const STOP_WINDOW_M: f64 = 3.0;
/// Below this a vehicle counts as stopped, metres per second.
const STOPPED_MPS: f64 = 0.1;
/// A yield is a slow-down below this within `YIELD_WINDOW_M` of a yield line, metres per second.
const YIELD_MPS: f64 = 2.0;
const YIELD_WINDOW_M: f64 = 5.0;
/// Harder braking than this counts, metres per second squared.
const HARD_BRAKE_MPS2: f64 = 2.0;
/// Boxes must interpenetrate by more than this to count as overlapping, metres.
const OVERLAP_MARGIN_M: f64 = 0.05;

/// How many vehicles that passed a kind of stop line did what the line asks.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct LineStats {
    /// Vehicles that reached such a line and drove past it during the recording.
    pub passed: u32,
    /// Of those, the ones that stopped (stop lines) or slowed (yield lines) before it.
    pub complied: u32,
}

/// Statistics of one recorded run.
#[derive(Debug, Clone, Default, Serialize)]
pub struct InteractionStats {
    /// Frames in the trace.
    pub frames: usize,
    /// Distinct road users seen, ego included.
    pub vehicles_seen: usize,
    /// Most road users present at once, ego included.
    pub peak_simultaneous: usize,
    /// All-way and minor-road stop lines: passed, and stopped (< 0.1 m/s) with the front within 3 m.
    pub stop_lines: LineStats,
    /// Yield lines (minor links, roundabout entries): passed, and slowed below 2 m/s within 5 m.
    pub yield_lines: LineStats,
    /// Vehicles that turned left (heading +60 deg or more).
    pub left_turns: u32,
    /// Of those, the ones that waited (< 1 m/s) inside a junction: yielding to oncoming traffic.
    pub left_turns_waiting_in_junction: u32,
    /// Vehicles that braked harder than 2 m/s^2.
    pub hard_brakers: u32,
    /// Lane changes between lanes of the same road.
    pub lane_changes: u32,
    /// Lane changes out of the rightmost lane of a road with 3 or more lanes (merges from an acceleration lane).
    pub merges: u32,
    /// (frame, pair) instances of boxes overlapping by more than 5 cm.
    pub box_overlaps: u32,
}

struct Track<'a> {
    states: Vec<(usize, OrientedBox, f64)>, // (frame index, box, speed)
    _id: &'a str,
}

/// Computes every statistic; pure.
pub fn analyze(frames: &[SceneFrame], map: &MapElements) -> InteractionStats {
    let mut tracks: BTreeMap<&str, Track> = BTreeMap::new();
    let mut stats = InteractionStats { frames: frames.len(), ..Default::default() };
    for (i, f) in frames.iter().enumerate() {
        let all = std::iter::once((f.ego.id.as_str(), f.ego.bbox(), f.ego.speed)).chain(f.actors.iter().map(|a| (a.id.as_str(), a.bbox, a.speed)));
        let mut present = Vec::new();
        for (id, b, v) in all {
            tracks.entry(id).or_insert_with(|| Track { states: vec![], _id: id }).states.push((i, b, v));
            present.push(b);
        }
        stats.peak_simultaneous = stats.peak_simultaneous.max(present.len());
        for a in 0..present.len() {
            for b in a + 1..present.len() {
                stats.box_overlaps += u32::from(overlap_deeper_than(&present[a], &present[b], OVERLAP_MARGIN_M));
            }
        }
    }
    stats.vehicles_seen = tracks.len();
    let lanes = LaneIndex::new(map);
    let junctions: Vec<(&[scene::Point2], [f64; 4])> = map.junctions.iter().map(|j| (j.polygon.as_slice(), bounds(&j.polygon))).collect();
    for track in tracks.values() {
        let s = &track.states;
        for line in &map.stop_lines {
            let (window, limit, into) = match line.control {
                StopControl::AllWayStop | StopControl::MinorStop => (STOP_WINDOW_M, STOPPED_MPS, &mut stats.stop_lines),
                StopControl::Yield => (YIELD_WINDOW_M, YIELD_MPS, &mut stats.yield_lines),
                _ => continue,
            };
            if let Some(complied) = passes_line(s, line, window, limit) {
                into.passed += 1;
                into.complied += u32::from(complied);
            }
        }
        let turned: f64 = s.windows(2).filter(|w| w[1].0 == w[0].0 + 1).map(|w| wrap_angle(w[1].1.heading - w[0].1.heading)).sum();
        if turned > 60f64.to_radians() {
            stats.left_turns += 1;
            let waited = s.iter().any(|(_, b, v)| *v < 1.0 && junctions.iter().any(|(poly, bb)| inside_bounds([b.x, b.y], bb) && point_in_polygon([b.x, b.y], poly)));
            stats.left_turns_waiting_in_junction += u32::from(waited);
        }
        if s.windows(2).any(|w| w[1].0 == w[0].0 + 1 && (w[0].2 - w[1].2) / scene::FRAME_DT_S > HARD_BRAKE_MPS2) {
            stats.hard_brakers += 1;
        }
        let (changes, merges) = lanes.count_changes(s);
        stats.lane_changes += changes;
        stats.merges += merges;
    }
    stats
}

/// Boxes interpenetrating by more than `margin_m` (bounding circles first, then the separating-axis test).
fn overlap_deeper_than(a: &OrientedBox, b: &OrientedBox, margin_m: f64) -> bool {
    let reach = metrics::bounding_radius(a) + metrics::bounding_radius(b);
    (a.x - b.x).hypot(a.y - b.y) < reach && metrics::separation(a, b) < -margin_m
}

fn inside_bounds(p: scene::Point2, b: &[f64; 4]) -> bool {
    p[0] >= b[0] && p[0] <= b[2] && p[1] >= b[1] && p[1] <= b[3]
}

/// `Some(complied)` if the track reaches the line (front within `window` before it, driving along its lane)
/// and later drives past it; `complied` when its speed dropped below `limit` inside the window.
fn passes_line(states: &[(usize, OrientedBox, f64)], line: &StopLine, window: f64, limit: f64) -> Option<bool> {
    let [a, b] = line.points;
    let mid = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
    let half_width = (a[0] - b[0]).hypot(a[1] - b[1]) / 2.0;
    let across = [(a[0] - b[0]) / (2.0 * half_width.max(1e-9)), (a[1] - b[1]) / (2.0 * half_width.max(1e-9))];
    let along = [across[1], -across[0]]; // driving direction: the left end is to the left of it
    let mut reached = false;
    let mut complied = false;
    for (_, bx, v) in states {
        let f = bx.front_center();
        let d = [f[0] - mid[0], f[1] - mid[1]];
        let s = d[0] * along[0] + d[1] * along[1];
        let lateral = (d[0] * across[0] + d[1] * across[1]).abs();
        let aligned = bx.heading.cos() * along[0] + bx.heading.sin() * along[1] > 0.7;
        if !reached || s < 0.5 {
            if aligned && lateral <= half_width + 0.5 && (-window..=0.5).contains(&s) {
                reached = true;
                complied |= *v < limit;
            }
        } else if s > 1.0 && lateral < half_width + 10.0 {
            return Some(complied);
        }
    }
    None
}

/// Driving lanes with bounds, to find which lane a vehicle is on.
struct LaneIndex<'a> {
    lanes: Vec<(&'a str, &'a [scene::Point2], [f64; 4])>,
    lanes_per_road: HashMap<&'a str, usize>,
}

fn road_of(lane: &str) -> &str {
    lane.rsplit_once('_').map_or(lane, |(r, _)| r)
}

impl<'a> LaneIndex<'a> {
    fn new(map: &'a MapElements) -> Self {
        let lanes: Vec<_> = map.lanes.iter().filter(|l| l.kind == LaneKind::Driving).map(|l| (l.id.as_str(), l.polygon.as_slice(), bounds(&l.polygon))).collect();
        let mut lanes_per_road = HashMap::new();
        for (id, _, _) in &lanes {
            *lanes_per_road.entry(road_of(id)).or_insert(0) += 1;
        }
        Self { lanes, lanes_per_road }
    }

    fn lane_at(&self, p: scene::Point2, prefer: Option<usize>) -> Option<usize> {
        let inside = |i: usize| inside_bounds(p, &self.lanes[i].2) && point_in_polygon(p, self.lanes[i].1);
        if let Some(i) = prefer.filter(|&i| inside(i)) {
            return Some(i); // stay on the current lane while still inside it (no flapping on the boundary)
        }
        (0..self.lanes.len()).find(|&i| inside(i))
    }

    /// (lane changes, merges out of the rightmost of 3+ lanes) along one track.
    fn count_changes(&self, states: &[(usize, OrientedBox, f64)]) -> (u32, u32) {
        let (mut changes, mut merges, mut current) = (0, 0, None);
        for (_, b, _) in states {
            let Some(now) = self.lane_at([b.x, b.y], current) else { continue };
            if let Some(prev) = current.filter(|&p| p != now) {
                let (from, to) = (self.lanes[prev].0, self.lanes[now].0);
                if road_of(from) == road_of(to) {
                    changes += 1;
                    let rightmost = from.ends_with("_0");
                    merges += u32::from(rightmost && self.lanes_per_road.get(road_of(from)).copied().unwrap_or(0) >= 3);
                }
            }
            current = Some(now);
        }
        (changes, merges)
    }
}

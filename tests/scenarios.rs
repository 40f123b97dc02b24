//! Every library scenario runs its whole duration and shows the interaction it is about, measured by
//! `harness inspect` on the recorded trace (seed 1; the note of the traffic-spine issue has all seeds).

use crate::util::{harness, ok, read_frames, record, scratch};

fn stats(scenario: &str) -> (serde_json::Value, usize, String) {
    let dir = scratch(&format!("scenario_{scenario}"));
    let trace = record(scenario, 1, None, &dir, "trace.jsonl");
    let frames = read_frames(&trace).len();
    let out = ok(harness(&["inspect", trace.to_str().expect("utf-8")]), "inspect");
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    (serde_json::from_str(&text).expect("inspect prints JSON"), frames, text)
}

fn n(v: &serde_json::Value, path: &str) -> f64 {
    path.split('.').fold(v, |v, k| &v[k]).as_f64().unwrap_or_else(|| panic!("no number at {path} in {v}"))
}

/// (scenario, frames of its whole duration, check on its statistics).
type Check = (&'static str, usize, fn(&serde_json::Value) -> Result<(), String>);

fn require(ok: bool, what: String) -> Result<(), String> {
    if ok { Ok(()) } else { Err(what) }
}

const CHECKS: &[Check] = &[
    ("4way_stop", 600, |s| {
        let (passed, stopped) = (n(s, "stop_lines.passed"), n(s, "stop_lines.complied"));
        require(passed >= 10.0 && stopped / passed >= 0.9, format!("{stopped}/{passed} stopped within 3 m of the stop line"))
    }),
    ("unprotected_left", 0, |s| {
        require(n(s, "left_turns_waiting_in_junction") >= 1.0, format!("{} left turners waited in the junction", n(s, "left_turns_waiting_in_junction")))
    }),
    ("car_following", 0, |s| {
        require(n(s, "hard_brakers") >= 3.0 && n(s, "box_overlaps") == 0.0, format!("{} hard brakers, {} overlaps", n(s, "hard_brakers"), n(s, "box_overlaps")))
    }),
    ("highway_merge", 0, |s| require(n(s, "merges") >= 1.0, format!("{} merges", n(s, "merges")))),
    ("roundabout", 0, |s| {
        require(n(s, "yield_lines.complied") >= 1.0, format!("{} of {} entering vehicles slowed at a yield line", n(s, "yield_lines.complied"), n(s, "yield_lines.passed")))
    }),
    ("dense_grid", 0, |s| {
        require(n(s, "peak_simultaneous") >= 50.0 && n(s, "stop_lines.complied") >= 1.0, format!("peak {} vehicles, {} stops", n(s, "peak_simultaneous"), n(s, "stop_lines.complied")))
    }),
    ("hwenv_highway", 400, |s| require(n(s, "lane_changes") >= 1.0, format!("{} lane changes", n(s, "lane_changes")))),
    ("hwenv_merge", 160, |s| require(n(s, "lane_changes") >= 1.0, format!("{} lane changes", n(s, "lane_changes")))),
    ("hwenv_intersection", 80, |s| require(n(s, "hard_brakers") >= 1.0, format!("{} vehicles braked hard", n(s, "hard_brakers")))),
    ("hwenv_roundabout", 300, |s| require(n(s, "lane_changes") + n(s, "left_turns") >= 1.0, format!("{} lane changes", n(s, "lane_changes")))),
];

fn check(name: &str) {
    let (scenario, want_frames, f) = CHECKS.iter().find(|c| c.0 == name).expect("scenario in CHECKS");
    let (s, frames, text) = stats(scenario);
    let want = if *want_frames == 0 { frames_of(scenario) } else { *want_frames };
    assert_eq!(frames, want, "{scenario}: recorded {frames} frames, its duration is {want}");
    if let Err(e) = f(&s) {
        panic!("{scenario} does not show its interaction: {e}\n{text}");
    }
    eprintln!("{scenario}: {}", text.split_whitespace().collect::<String>());
}

fn frames_of(scenario: &str) -> usize {
    let toml = std::fs::read_to_string(crate::util::repo().join("scenarios").join(scenario).join("scenario.toml")).expect("scenario.toml");
    let d: f64 = toml.lines().find_map(|l| l.strip_prefix("duration_s = ")).and_then(|v| v.trim().parse().ok()).expect("duration_s");
    (d / 0.1).round() as usize
}

#[test]
fn four_way_stop() {
    check("4way_stop");
}
#[test]
fn unprotected_left() {
    check("unprotected_left");
}
#[test]
fn car_following() {
    check("car_following");
}
#[test]
fn highway_merge() {
    check("highway_merge");
}
#[test]
fn roundabout() {
    check("roundabout");
}
#[test]
fn dense_grid() {
    check("dense_grid");
}
#[test]
fn hwenv_highway() {
    check("hwenv_highway");
}
#[test]
fn hwenv_merge() {
    check("hwenv_merge");
}
#[test]
fn hwenv_intersection() {
    check("hwenv_intersection");
}
#[test]
fn hwenv_roundabout() {
    check("hwenv_roundabout");
}

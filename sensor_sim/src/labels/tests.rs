//! Hand-built frames and sweeps for the box transform, the visibility rule and the tracks.

use std::f64::consts::FRAC_PI_2;

use scene::{EgoState, OrientedBox};

use super::*;
use crate::frames::FlatGround;

const MOUNT: EgoFromLidar = EgoFromLidar { x_m: 1.2, y_m: 0.0, z_m: 1.8, yaw_rad: 0.0 };

fn ego_state(x: f64, y: f64, heading: f64) -> EgoState {
    EgoState { id: "ego".into(), x, y, heading, speed: 0.0, length: 4.5, width: 1.9, height: 1.6 }
}

fn actor(id: &str, x: f64, y: f64, heading: f64) -> ActorState {
    ActorState {
        id: id.into(),
        class: ActorClass::Car,
        bbox: OrientedBox { x, y, heading, length: 4.6, width: 1.8, height: 1.5 },
        speed: 0.0,
    }
}

fn frame(n: u64, actors: Vec<ActorState>) -> SceneFrame {
    SceneFrame { frame: n, t: n as f64 * 0.1, ego: ego_state(0.0, 0.0, FRAC_PI_2), actors, signals: vec![] }
}

fn sweep_with_hits(t: f64, hits: Vec<Hit>) -> Sweep {
    let n = hits.len();
    Sweep {
        t,
        ego: Pose2::new(0.0, 0.0, FRAC_PI_2),
        points: vec![[0.0; 4]; n],
        ranges: vec![0.0; n],
        hits,
        fire_dt: vec![0.0; n],
    }
}

fn grid(sweeps: usize) -> BevGrid {
    BevGrid { sweeps, ..BevGrid::cpu() }
}

#[test]
fn visibility_rule_reading() {
    assert!(is_visible(1, &[0, 0]), "one point now");
    assert!(is_visible(0, &[1, 1]), "one point in each of two past sweeps");
    assert!(is_visible(0, &[0, 3, 0, 1]), "any two past sweeps");
    assert!(!is_visible(0, &[2, 0]), "two points in one past sweep");
    assert!(!is_visible(0, &[]), "nothing");
}

#[test]
fn actor_ten_metres_ahead_of_an_ego_heading_north() {
    let frames = vec![frame(0, vec![actor("a", 0.0, 10.0, FRAC_PI_2)])];
    let mut history = SweepHistory::new(1);
    history.push(sweep_with_hits(0.0, vec![Hit::Actor(0), Hit::Ground]));
    let labels = frame_labels(&frames, 0, &history, &grid(1), &MOUNT, &FlatGround(0.0)).expect("labelled");
    let a = &labels.actors[0];
    let want = LidarBox { x: 10.0 - 1.2, y: 0.0, z: 1.5 / 2.0 - 1.8, dx: 4.6, dy: 1.8, dz: 1.5, heading: 0.0 };
    for (got, want, what) in [
        (a.bbox.x, want.x, "x"),
        (a.bbox.y, want.y, "y"),
        (a.bbox.z, want.z, "z"),
        (a.bbox.heading, want.heading, "heading"),
    ] {
        assert!((got - want).abs() < 1e-9, "{what}: got {got}, want {want}");
    }
    assert_eq!((a.bbox.dx, a.bbox.dy, a.bbox.dz), (4.6, 1.8, 1.5));
    assert_eq!(a.points, 1);
    assert!(a.visible && a.in_grid);
    assert_eq!(a.bbox.label_line(openpcdet_class(a.class)), "8.800 0.000 -1.050 4.600 1.800 1.500 0.0000 Vehicle");
}

#[test]
fn visibility_on_a_hand_built_three_sweep_history() {
    // Frame 2 is now. The past frames list the actors in other orders (and an extra one), so counts must be
    // matched by id, not index.
    let a = || actor("a", 0.0, 10.0, 0.0);
    let b = || actor("b", 5.0, 10.0, 0.0);
    let c = || actor("c", -5.0, 10.0, 0.0);
    let x = || actor("x", 0.0, -10.0, 0.0);
    let frames = vec![frame(0, vec![x(), c(), b()]), frame(1, vec![b(), c(), a()]), frame(2, vec![a(), b(), c()])];
    let mut history = SweepHistory::new(3);
    // t = 0.0: b once (index 2), x twice.
    history.push(sweep_with_hits(0.0, vec![Hit::Actor(2), Hit::Actor(0), Hit::Actor(0)]));
    // t = 0.1: b once (index 0), c twice (index 1).
    history.push(sweep_with_hits(0.1, vec![Hit::Actor(0), Hit::Actor(1), Hit::Actor(1), Hit::Ground]));
    // t = 0.2 (now): a once.
    history.push(sweep_with_hits(0.2, vec![Hit::Actor(0), Hit::Static(3)]));
    let labels = frame_labels(&frames, 2, &history, &grid(3), &MOUNT, &FlatGround(0.0)).expect("labelled");
    let got: Vec<_> =
        labels.actors.iter().map(|l| (l.id.as_str(), l.points, l.past_points.clone(), l.visible)).collect();
    assert_eq!(
        got,
        vec![
            ("a", 1, vec![0, 0], true),  // 1 point now
            ("b", 0, vec![1, 1], true),  // 1 + 1 in two past sweeps
            ("c", 0, vec![2, 0], false), // 2 in one past sweep
        ]
    );
    // With T = 2 the model sees one past sweep only: b is no longer visible.
    let labels = frame_labels(&frames, 2, &history, &grid(2), &MOUNT, &FlatGround(0.0)).expect("labelled");
    assert!(!labels.actors[1].visible);
}

#[test]
fn tracks_hold_past_and_future_poses_with_gaps() {
    // Actor "m" drives north at 10 m/s from world y = 10 at frame 10 (now); it exists from frame 5 on.
    let frames: Vec<SceneFrame> = (0..=40)
        .map(|n| {
            let y = 10.0 + (n as f64 - 10.0);
            let actors = if n >= 5 { vec![actor("m", 0.0, y, FRAC_PI_2)] } else { vec![] };
            frame(n, actors)
        })
        .collect();
    let mut history = SweepHistory::new(1);
    history.push(sweep_with_hits(1.0, vec![]));
    // The buffer ends at frame 35: t + 2.5 s.
    let labels = frame_labels(&frames[..36], 10, &history, &grid(1), &MOUNT, &FlatGround(0.0)).expect("labelled");
    let m = &labels.actors[0];
    assert_eq!((m.past.len(), m.future.len()), (PAST_STEPS, FUTURE_STEPS));
    // past[k] is at t - (10 - k) * 0.1 s: frames 0..=4 lack the actor.
    assert!(m.past[..5].iter().all(Option::is_none), "{:?}", m.past);
    let p = m.past[5].expect("frame 5");
    assert!((p.x - (5.0 - 1.2)).abs() < 1e-9 && p.y.abs() < 1e-9 && p.heading.abs() < 1e-9, "{p:?}");
    let f = m.future[0].expect("frame 11");
    assert!((f.x - (11.0 - 1.2)).abs() < 1e-9, "{f:?}");
    assert!(m.future[24].is_some() && m.future[25..].iter().all(Option::is_none), "{:?}", m.future);
    assert!(!m.visible, "no points");
}

#[test]
fn mismatched_or_incomplete_inputs_are_errors() {
    let frames = vec![frame(0, vec![]), frame(1, vec![])];
    let mut history = SweepHistory::new(3);
    history.push(sweep_with_hits(0.0, vec![]));
    let err = frame_labels(&frames, 1, &history, &grid(3), &MOUNT, &FlatGround(0.0));
    assert!(matches!(err, Err(LabelError::SweepMismatch { frame: 1, .. })), "{err:?}");
    history.push(sweep_with_hits(0.1, vec![]));
    let err = frame_labels(&frames[1..], 0, &history, &grid(3), &MOUNT, &FlatGround(0.0));
    assert!(matches!(err, Err(LabelError::MissingFrame { .. })), "{err:?}");
    let err = frame_labels(&frames, 5, &history, &grid(3), &MOUNT, &FlatGround(0.0));
    assert_eq!(err, Err(LabelError::NoFrame { current: 5, len: 2 }));
}

#[test]
fn labels_serialize_with_null_for_missing_poses() {
    let frames = vec![frame(0, vec![actor("a", 0.0, 10.0, FRAC_PI_2)])];
    let mut history = SweepHistory::new(1);
    history.push(sweep_with_hits(0.0, vec![]));
    let labels = frame_labels(&frames, 0, &history, &grid(1), &MOUNT, &FlatGround(0.0)).expect("labelled");
    let json = serde_json::to_value(&labels).expect("serializable");
    assert_eq!(json["actors"][0]["id"], "a");
    assert_eq!(json["actors"][0]["box"]["dx"], 4.6);
    assert!(json["actors"][0]["past"][0].is_null() && json["actors"][0]["future"][29].is_null());
}

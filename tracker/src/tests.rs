//! The tracker on hand-built detection sequences.

use super::*;
use imm::State;

fn det(x: f64, y: f64, heading: f64, score: f64) -> Measurement {
    Measurement { bbox: OrientedBox { x, y, heading, length: 4.5, width: 1.9, height: 0.0 }, score }
}

/// The track whose box is nearest `(x, y)`, among the confirmed.
fn nearest(t: &Tracker, x: f64, y: f64) -> Option<&Track> {
    t.confirmed().min_by(|a, b| {
        let d = |k: &Track| (k.bbox().x - x).hypot(k.bbox().y - y);
        d(a).total_cmp(&d(b))
    })
}

#[test]
fn a_passing_pair_and_a_crossing_pair_keep_their_ids() {
    // Opposite lanes 3.6 m apart at 10 m/s each, meeting at x = 0 at t = 2 s.
    let mut t = Tracker::new(TrackerConfig::default());
    let mut ids = None;
    for k in 0..=40 {
        let s = f64::from(k) * 0.1;
        let (a, b) = ((-20.0 + 10.0 * s, 1.8), (20.0 - 10.0 * s, -1.8));
        t.step(0.1, &[det(a.0, a.1, 0.0, 0.95), det(b.0, b.1, std::f64::consts::PI, 0.95)]);
        let ia = nearest(&t, a.0, a.1).map(|k| k.id).expect("a tracked");
        let ib = nearest(&t, b.0, b.1).map(|k| k.id).expect("b tracked");
        assert_ne!(ia, ib);
        match ids {
            None => ids = Some((ia, ib)),
            Some(p) => assert_eq!(p, (ia, ib), "ids swapped at t = {s}"),
        }
        assert_eq!(t.confirmed().count(), 2, "t = {s}");
    }
    // An X crossing: one car east along y = 0, one north along x = 0, through the same point 0.8 s apart.
    let mut t = Tracker::new(TrackerConfig::default());
    let mut ids = None;
    for k in 0..=50 {
        let s = f64::from(k) * 0.1;
        let (a, b) = ((-25.0 + 10.0 * s, 0.0), (0.0, -33.0 + 10.0 * s));
        t.step(0.1, &[det(a.0, a.1, 0.0, 0.95), det(b.0, b.1, std::f64::consts::FRAC_PI_2, 0.95)]);
        let ia = nearest(&t, a.0, a.1).map(|k| k.id).expect("a");
        let ib = nearest(&t, b.0, b.1).map(|k| k.id).expect("b");
        match ids {
            None => ids = Some((ia, ib)),
            Some(p) => assert_eq!(p, (ia, ib), "ids swapped at t = {s}"),
        }
    }
    assert_eq!(t.tracks().len(), 2, "no track born or lost in the crossing");
}

#[test]
fn a_five_frame_occlusion_is_bridged() {
    let mut t = Tracker::new(TrackerConfig::default());
    let pos = |k: u32| (-10.0 + 8.0 * f64::from(k) * 0.1, 3.0);
    let mut id = None;
    for k in 0..30u32 {
        let (x, y) = pos(k);
        let occluded = (12..17).contains(&k);
        let dets = if occluded { vec![] } else { vec![det(x, y, 0.0, 0.8)] };
        t.step(0.1, &dets);
        if k < 2 {
            assert_eq!(t.confirmed().count(), 0, "a 0.8 detection is not confirmed before its third match (frame {k})");
            continue;
        }
        let track = t.confirmed().next().unwrap_or_else(|| panic!("frame {k}: no confirmed track"));
        assert_eq!(t.confirmed().count(), 1);
        match id {
            None => id = Some(track.id),
            Some(i) => assert_eq!(i, track.id, "frame {k}: a new id"),
        }
        if occluded {
            let b = track.bbox();
            assert!((b.x - x).abs() < 1.0 && (b.y - y).abs() < 0.5, "frame {k}: coasting at ({}, {}), truth ({x}, {y})", b.x, b.y);
            assert!(track.lost > 0);
        }
    }
}

#[test]
fn a_lost_track_is_kept_nine_cycles_then_deleted() {
    let mut t = Tracker::new(TrackerConfig::default());
    t.step(0.1, &[det(0.0, 0.0, 0.0, 0.95)]);
    for k in 1..=9 {
        t.step(0.1, &[]);
        assert_eq!(t.confirmed().count(), 1, "after {k} misses");
    }
    t.step(0.1, &[]);
    assert_eq!(t.tracks().len(), 0, "deleted after the tenth miss");
}

#[test]
fn a_single_false_positive_never_births_a_track() {
    let mut t = Tracker::new(TrackerConfig::default());
    for k in 0..20 {
        // One 0.85 false positive at frame 5, a 0.45 one every frame (dropped), nothing else.
        let mut dets = vec![det(30.0, 30.0, 1.0, 0.45)];
        if k == 5 {
            dets.push(det(-5.0, 8.0, 0.3, 0.85));
        }
        t.step(0.1, &dets);
        assert_eq!(t.confirmed().count(), 0, "frame {k}");
    }
    assert!(t.tracks().is_empty(), "the tentative track died at its first miss");
    // Controls: 0.95 births at once; 0.7 births at its third consecutive match, not before.
    let mut t = Tracker::new(TrackerConfig::default());
    t.step(0.1, &[det(0.0, 0.0, 0.0, 0.95)]);
    assert_eq!(t.confirmed().count(), 1);
    let mut t = Tracker::new(TrackerConfig::default());
    for (k, want) in [(0, 0), (1, 0), (2, 1)] {
        t.step(0.1, &[det(0.5 * f64::from(k), 0.0, 0.0, 0.7)]);
        assert_eq!(t.confirmed().count(), want, "after {} matches", k + 1);
    }
}

#[test]
fn forecasts_follow_each_model_and_widen_with_the_horizon() {
    let mut t = Tracker::new(TrackerConfig::default());
    // A car turning left at 0.25 rad/s and 10 m/s.
    let mut s = State::new(0.0, 0.0, 0.0, 10.0, 0.25);
    for _ in 0..50 {
        t.step(0.1, &[det(s[0], s[1], s[2], 0.95)]);
        s = propagate(Motion::ConstantTurnRate, &s, 0.1);
    }
    let track = t.confirmed().next().expect("a track");
    let noise = Noise::default();
    let ctrv = forecast(track, Motion::ConstantTurnRate, 30, 0.1, &noise);
    let cv = forecast(track, Motion::ConstantVelocity, 30, 0.1, &noise);
    // The truth 3 s ahead of the last measurement (which was s propagated back one step).
    let mut truth = s;
    for _ in 0..29 {
        truth = propagate(Motion::ConstantTurnRate, &truth, 0.1);
    }
    let err = |p: &ForecastPoint| (p.mean.0 - truth[0]).hypot(p.mean.1 - truth[1]);
    // A straight line misses the turn by ~v w t^2 / 2 = 11 m; the turn-rate model follows it.
    assert!(err(&ctrv[29]) < 2.0, "constant turn rate 3 s error {} m", err(&ctrv[29]));
    assert!(err(&cv[29]) > 8.0, "a straight line misses a turn: {} m", err(&cv[29]));
    for f in [&ctrv, &cv] {
        assert!(f[29].cov[0][0] + f[29].cov[1][1] > f[0].cov[0][0] + f[0].cov[1][1], "uncertainty grows");
    }
}

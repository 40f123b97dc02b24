//! Ego samples derived from `frames.jsonl` records alone, for when the harness has no richer ego data.
//!
//! The records carry only the ego's pose and the actors' boxes, so this fills in what they lack:
//! - the ego's box: centred at the ego pose, of the given length and width (metres);
//! - speeds along the heading, metres per second, by finite differences of the box centre between neighbouring
//!   records (`(p_next - p_now) . heading_direction / (t_next - t_now)`): forward to the next record, backward
//!   from the previous one at the last record (or when an actor is missing from the next one), 0 when an actor
//!   appears in a single record.

use std::collections::BTreeMap;

use scene::{OrientedBox, Pose2};

use crate::ego::{EgoSample, MovingBox};
use crate::records::{BoxRecord, FrameRecord};

/// Speed along `heading` between two centres `dt_s` apart; 0 for a non-positive `dt_s`.
fn speed_along(heading: f64, from: (f64, f64), to: (f64, f64), dt_s: f64) -> f64 {
    if dt_s > 0.0 {
        let d = Pose2::new(0.0, 0.0, heading).direction();
        ((to.0 - from.0) * d[0] + (to.1 - from.1) * d[1]) / dt_s
    } else {
        0.0
    }
}

fn actor_boxes(frame: &FrameRecord) -> BTreeMap<&str, &BoxRecord> {
    frame.actors.iter().map(|a| (a.id.as_str(), &a.bbox)).collect()
}

/// One [`EgoSample`] per record, with an ego box of `ego_length_m` x `ego_width_m` and finite-difference speeds
/// (see the module docs). Records are expected in increasing time, as [`validate`](crate::validate) checks.
pub fn ego_samples_from_frames(frames: &[FrameRecord], ego_length_m: f64, ego_width_m: f64) -> Vec<EgoSample> {
    let by_id: Vec<BTreeMap<&str, &BoxRecord>> = frames.iter().map(actor_boxes).collect();
    frames
        .iter()
        .enumerate()
        .map(|(i, frame)| {
            let next = frames.get(i + 1).map(|f| (f, &by_id[i + 1]));
            let prev = i.checked_sub(1).map(|p| (&frames[p], &by_id[p]));
            let e = &frame.ego;
            let ego_speed_mps = match (next, prev) {
                (Some((n, _)), _) => speed_along(e.heading, (e.x, e.y), (n.ego.x, n.ego.y), n.t - frame.t),
                (None, Some((p, _))) => speed_along(e.heading, (p.ego.x, p.ego.y), (e.x, e.y), frame.t - p.t),
                (None, None) => 0.0,
            };
            let actors = frame
                .actors
                .iter()
                .map(|a| {
                    let b = &a.bbox;
                    let forward = next.and_then(|(n, ids)| ids.get(a.id.as_str()).map(|nb| (n.t, nb)));
                    let backward = prev.and_then(|(p, ids)| ids.get(a.id.as_str()).map(|pb| (p.t, pb)));
                    let speed_mps = match (forward, backward) {
                        (Some((t, nb)), _) => speed_along(b.heading, (b.x, b.y), (nb.x, nb.y), t - frame.t),
                        (None, Some((t, pb))) => speed_along(b.heading, (pb.x, pb.y), (b.x, b.y), frame.t - t),
                        (None, None) => 0.0,
                    };
                    MovingBox { id: a.id.clone(), bbox: b.to_oriented_box(), speed_mps }
                })
                .collect();
            let ego = OrientedBox {
                x: e.x,
                y: e.y,
                heading: e.heading,
                length: ego_length_m,
                width: ego_width_m,
                height: 0.0,
            };
            EgoSample { t: frame.t, ego, ego_speed_mps, actors }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::records::{ActorRecord, EgoPose};

    fn frame(i: u64, ego_x: f64, actors: Vec<ActorRecord>) -> FrameRecord {
        FrameRecord {
            frame: i,
            t: i as f64 * 0.1,
            ego: EgoPose { x: ego_x, y: 0.0, heading: 0.0, in_junction: false },
            actors,
            detections: vec![],
        }
    }

    fn actor(id: &str, x: f64, heading: f64) -> ActorRecord {
        ActorRecord {
            id: id.into(),
            bbox: BoxRecord { x, y: 10.0, heading, length: 4.0, width: 2.0 },
            visible: true,
            points: 5,
            in_range: true,
        }
    }

    #[test]
    fn speeds_by_finite_differences() {
        let pi = std::f64::consts::PI;
        let frames = vec![
            frame(0, 0.0, vec![actor("a", 0.0, 0.0), actor("r", 0.0, pi)]),
            frame(1, 1.0, vec![actor("a", 0.5, 0.0), actor("r", -2.0, pi), actor("new", 3.0, 0.0)]),
            frame(2, 2.5, vec![actor("a", 1.0, 0.0)]),
        ];
        let s = ego_samples_from_frames(&frames, 4.6, 1.85);
        let close = |got: f64, want: f64| assert!((got - want).abs() < 1e-9, "got {got}, want {want}");
        close(s[0].ego_speed_mps, 10.0);
        close(s[1].ego_speed_mps, 15.0);
        close(s[2].ego_speed_mps, 15.0); // backward at the last record
        close(s[0].actors[0].speed_mps, 5.0);
        close(s[0].actors[1].speed_mps, 20.0); // moving west, heading west: forward
        close(s[1].actors[1].speed_mps, 20.0); // gone next: backward
        close(s[1].actors[2].speed_mps, 0.0); // a single record
        assert_eq!((s[0].ego.length, s[0].ego.width), (4.6, 1.85));
    }
}

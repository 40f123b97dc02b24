//! Closed-loop outcomes of the ego vehicle: collisions, progress, and the minimum time to collision.
//!
//! Input is a sequence of samples (one per frame), world frame: the ego's box and speed, and every other actor's
//! box and speed. Speeds are along each box's heading, metres per second (negative when reversing).
//!
//! - Collisions: the number of distinct actor ids whose box overlaps the ego's box (an intersection of positive
//!   area, as in [`boxes_overlap`]) in at least one sample.
//! - Progress: the path length of the ego's box centre, the sum of the straight distances between consecutive
//!   samples, metres.
//! - Minimum time to collision (nuPlan-style): at each sample, the ego box and every actor box are projected
//!   forward at constant speed along their headings every `step_s` from 0 up to `horizon_s`; the sample's TTC is the
//!   first projected time at which the ego overlaps some actor. The result is the minimum over samples, seconds, or
//!   `None` when no projection ever overlaps. An actor overlapping the ego now gives TTC 0 (unlike nuPlan, which
//!   leaves colliding and stopped-ego cases out; here they stay in so that TTC never hides a collision).

use std::collections::BTreeSet;

use scene::OrientedBox;
use serde::{Deserialize, Serialize};

use crate::error::MetricsError;
use crate::overlap::{bounding_radius, boxes_overlap};

/// An actor's box and its speed along the box heading.
#[derive(Debug, Clone, PartialEq)]
pub struct MovingBox {
    /// The actor's id, stable over the run.
    pub id: String,
    /// Its box, world frame.
    pub bbox: OrientedBox,
    /// Speed along `bbox.heading`, metres per second.
    pub speed_mps: f64,
}

/// The ego and the other actors at one instant.
#[derive(Debug, Clone, PartialEq)]
pub struct EgoSample {
    /// Time, seconds, strictly increasing along the sequence.
    pub t: f64,
    /// The ego's box, world frame.
    pub ego: OrientedBox,
    /// The ego's speed along its heading, metres per second.
    pub ego_speed_mps: f64,
    /// Every other actor.
    pub actors: Vec<MovingBox>,
}

/// Projection settings of the time to collision.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TtcConfig {
    /// Longest projection, seconds (>= 0).
    pub horizon_s: f64,
    /// Projection step, seconds (> 0).
    pub step_s: f64,
}

impl Default for TtcConfig {
    /// 3 s in steps of 0.1 s.
    fn default() -> Self {
        Self { horizon_s: 3.0, step_s: 0.1 }
    }
}

/// Outcomes of one closed-loop run for the ego.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EgoOutcome {
    /// Distinct actors the ego's box overlapped at some sample.
    pub collisions: usize,
    /// Path length of the ego's box centre, metres.
    pub progress_m: f64,
    /// Minimum projected time to collision, seconds; `None` when never.
    pub min_ttc_s: Option<f64>,
}

/// `b` moved `distance_m` along its heading.
fn advanced(b: &OrientedBox, distance_m: f64) -> OrientedBox {
    let (s, c) = b.heading.sin_cos();
    OrientedBox { x: b.x + c * distance_m, y: b.y + s * distance_m, ..*b }
}

/// The first projected time in `0, step, 2 step, ... <= horizon` at which the ego overlaps the actor, both moving
/// at constant speed along their headings; `None` if they never do within the horizon.
pub fn time_to_collision(ego: &OrientedBox, ego_speed_mps: f64, actor: &MovingBox, ttc: &TtcConfig) -> Option<f64> {
    // Broad phase: centres can close by at most (|v_ego| + |v_actor|) * horizon.
    let reach = bounding_radius(ego)
        + bounding_radius(&actor.bbox)
        + (ego_speed_mps.abs() + actor.speed_mps.abs()) * ttc.horizon_s;
    if (actor.bbox.x - ego.x).hypot(actor.bbox.y - ego.y) >= reach {
        return None;
    }
    let steps = (ttc.horizon_s / ttc.step_s + 1e-9).floor() as usize;
    (0..=steps)
        .map(|k| k as f64 * ttc.step_s)
        .find(|&t| boxes_overlap(&advanced(ego, ego_speed_mps * t), &advanced(&actor.bbox, actor.speed_mps * t)))
}

fn check(
    sample: usize,
    actor: Option<usize>,
    field: &'static str,
    value: f64,
    ok: bool,
    expected: &'static str,
) -> Result<(), MetricsError> {
    if ok { Ok(()) } else { Err(MetricsError::InvalidEgoSample { sample, actor, field, value, expected }) }
}

fn check_box(sample: usize, actor: Option<usize>, b: &OrientedBox) -> Result<(), MetricsError> {
    const FINITE: &str = "a finite number";
    const POSITIVE: &str = "a finite number > 0";
    check(sample, actor, "box.x", b.x, b.x.is_finite(), FINITE)?;
    check(sample, actor, "box.y", b.y, b.y.is_finite(), FINITE)?;
    check(sample, actor, "box.heading", b.heading, b.heading.is_finite(), FINITE)?;
    check(sample, actor, "box.length", b.length, b.length.is_finite() && b.length > 0.0, POSITIVE)?;
    check(sample, actor, "box.width", b.width, b.width.is_finite() && b.width > 0.0, POSITIVE)
}

fn validate_samples(samples: &[EgoSample], ttc: &TtcConfig) -> Result<(), MetricsError> {
    if !(ttc.horizon_s.is_finite() && ttc.horizon_s >= 0.0) {
        return Err(MetricsError::InvalidConfig {
            field: "ttc_horizon_s",
            value: ttc.horizon_s,
            expected: "a finite number >= 0",
        });
    }
    if !(ttc.step_s.is_finite() && ttc.step_s > 0.0) {
        return Err(MetricsError::InvalidConfig {
            field: "ttc_step_s",
            value: ttc.step_s,
            expected: "a finite number > 0",
        });
    }
    for (i, s) in samples.iter().enumerate() {
        let increasing = i == 0 || s.t > samples[i - 1].t;
        check(i, None, "t", s.t, s.t.is_finite() && increasing, "a finite time, strictly increasing")?;
        check_box(i, None, &s.ego)?;
        check(i, None, "ego_speed_mps", s.ego_speed_mps, s.ego_speed_mps.is_finite(), "a finite number")?;
        for (a, actor) in s.actors.iter().enumerate() {
            check_box(i, Some(a), &actor.bbox)?;
            check(i, Some(a), "speed_mps", actor.speed_mps, actor.speed_mps.is_finite(), "a finite number")?;
        }
    }
    Ok(())
}

/// The ego outcomes of a run (see the module docs); an error names the sample, actor and field out of range.
pub fn ego_outcome(samples: &[EgoSample], ttc: &TtcConfig) -> Result<EgoOutcome, MetricsError> {
    validate_samples(samples, ttc)?;
    let mut hit: BTreeSet<&str> = BTreeSet::new();
    let mut min_ttc_s: Option<f64> = None;
    for s in samples {
        for actor in &s.actors {
            if boxes_overlap(&s.ego, &actor.bbox) {
                hit.insert(&actor.id);
            }
            if let Some(t) = time_to_collision(&s.ego, s.ego_speed_mps, actor, ttc) {
                min_ttc_s = Some(min_ttc_s.map_or(t, |m| m.min(t)));
            }
        }
    }
    let progress_m = samples.windows(2).map(|w| (w[1].ego.x - w[0].ego.x).hypot(w[1].ego.y - w[0].ego.y)).sum();
    Ok(EgoOutcome { collisions: hit.len(), progress_m, min_ttc_s })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn car(x: f64, y: f64, heading: f64) -> OrientedBox {
        OrientedBox { x, y, heading, length: 4.0, width: 2.0, height: 1.5 }
    }

    fn moving(id: &str, b: OrientedBox, speed_mps: f64) -> MovingBox {
        MovingBox { id: id.into(), bbox: b, speed_mps }
    }

    #[test]
    fn time_to_collision_of_a_closing_pair() {
        let ttc = TtcConfig::default();
        // Ego at 10 m/s behind a stopped car, 14 m between centres: bumpers 10 m apart, touching at 1.0 s,
        // overlapping from 1.1 s.
        let stopped = moving("lead", car(14.0, 0.0, 0.0), 0.0);
        let t = time_to_collision(&car(0.0, 0.0, 0.0), 10.0, &stopped, &ttc).expect("closing");
        assert!((t - 1.1).abs() < 1e-12, "{t}");
        // Same speed: never.
        let lead = moving("lead", car(14.0, 0.0, 0.0), 10.0);
        assert_eq!(time_to_collision(&car(0.0, 0.0, 0.0), 10.0, &lead, &ttc), None);
        // Beyond the horizon: the gap closes after 3 s.
        let far = moving("far", car(44.0, 0.0, 0.0), 0.0);
        assert_eq!(time_to_collision(&car(0.0, 0.0, 0.0), 10.0, &far, &ttc), None);
        // Overlapping now.
        let on = moving("on", car(3.0, 0.0, 0.0), 0.0);
        assert_eq!(time_to_collision(&car(0.0, 0.0, 0.0), 0.0, &on, &ttc), Some(0.0));
    }

    #[test]
    fn outcome_of_a_short_run() {
        // Ego drives east 1 m per sample; actor "a" sits across its path at x = 5 and is hit; "b" is far away.
        let samples: Vec<EgoSample> = (0..6)
            .map(|i| EgoSample {
                t: i as f64 * 0.1,
                ego: car(i as f64, 0.0, 0.0),
                ego_speed_mps: 10.0,
                actors: vec![
                    moving("a", car(5.0, 0.0, std::f64::consts::FRAC_PI_2), 0.0),
                    moving("b", car(0.0, 50.0, 0.0), 0.0),
                ],
            })
            .collect();
        let out = ego_outcome(&samples, &TtcConfig::default()).expect("valid samples");
        assert_eq!(out.collisions, 1, "{out:?}");
        assert!((out.progress_m - 5.0).abs() < 1e-12, "{out:?}");
        assert_eq!(out.min_ttc_s, Some(0.0), "{out:?}");
        assert_eq!(ego_outcome(&[], &TtcConfig::default()), Ok(EgoOutcome::default()));
    }

    #[test]
    fn bad_input_names_the_sample_and_field() {
        let mut s = EgoSample {
            t: 0.0,
            ego: car(0.0, 0.0, 0.0),
            ego_speed_mps: 0.0,
            actors: vec![moving("a", car(9.0, 0.0, 0.0), 1.0)],
        };
        s.actors[0].speed_mps = f64::NAN;
        let err = ego_outcome(&[s], &TtcConfig::default()).expect_err("NaN speed");
        assert_eq!(err.to_string(), "ego samples[0] actors[0]: field `speed_mps` = NaN, expected a finite number");
        let err = ego_outcome(&[], &TtcConfig { horizon_s: 3.0, step_s: 0.0 }).expect_err("zero step");
        assert!(matches!(err, MetricsError::InvalidConfig { field: "ttc_step_s", .. }), "{err}");
    }
}

//! Range checks of `frames.jsonl` records before any metric is computed from them.

use std::collections::BTreeMap;

use crate::error::{Item, Location, MetricsError};
use crate::records::{BoxRecord, ForecastStep, FrameRecord};

/// Checks every frame record, returning the first violation found (in frame, then item, then step order).
///
/// Requirements:
/// - every number is finite;
/// - frames are in strictly increasing order of `frame` and of `t`;
/// - box `length` and `width` > 0 (actors and detections);
/// - actor ids are unique within a frame (the future truth of a match is looked up by id);
/// - detection `score` in [0, 1];
/// - forecast `sigma_x`, `sigma_y` >= 1e-6 m, |`rho`| < 1, `kappa` >= 0, and `t` strictly increasing along the forecast.
pub fn validate(frames: &[FrameRecord]) -> Result<(), MetricsError> {
    for (record, frame) in frames.iter().enumerate() {
        let at = Location::frame(record, frame.frame);
        finite(at, "t", frame.t)?;
        if record > 0 {
            let prev = &frames[record - 1];
            if frame.frame <= prev.frame {
                return Err(MetricsError::FramesOutOfOrder {
                    at,
                    field: "frame",
                    value: frame.frame as f64,
                    previous: prev.frame as f64,
                });
            }
            if frame.t <= prev.t {
                return Err(MetricsError::FramesOutOfOrder { at, field: "t", value: frame.t, previous: prev.t });
            }
        }
        let ego = at.item(Item::Ego);
        finite(ego, "ego.x", frame.ego.x)?;
        finite(ego, "ego.y", frame.ego.y)?;
        finite(ego, "ego.heading", frame.ego.heading)?;
        let mut first_of_id: BTreeMap<&str, usize> = BTreeMap::new();
        for (i, actor) in frame.actors.iter().enumerate() {
            let at = at.item(Item::Actor(i));
            check_box(at, &actor.bbox)?;
            if let Some(&first) = first_of_id.get(actor.id.as_str()) {
                return Err(MetricsError::DuplicateActorId { at, id: actor.id.clone(), first });
            }
            first_of_id.insert(&actor.id, i);
        }
        for (i, det) in frame.detections.iter().enumerate() {
            let at = at.item(Item::Detection(i));
            check(at, "score", det.score, "a number in [0, 1]", |s| (0.0..=1.0).contains(&s))?;
            check_box(at, &det.bbox)?;
            for (k, step) in det.forecast.iter().enumerate() {
                let at = at.step(k);
                check_step(at, step)?;
                if k > 0 && step.t <= det.forecast[k - 1].t {
                    return Err(MetricsError::StepsOutOfOrder { at, value: step.t, previous: det.forecast[k - 1].t });
                }
            }
        }
    }
    Ok(())
}

fn check_box(at: Location, b: &BoxRecord) -> Result<(), MetricsError> {
    finite(at, "box.x", b.x)?;
    finite(at, "box.y", b.y)?;
    finite(at, "box.heading", b.heading)?;
    positive(at, "box.length", b.length)?;
    positive(at, "box.width", b.width)
}

fn check_step(at: Location, s: &ForecastStep) -> Result<(), MetricsError> {
    finite(at, "t", s.t)?;
    finite(at, "mu_x", s.mu_x)?;
    finite(at, "mu_y", s.mu_y)?;
    sigma(at, "sigma_x", s.sigma_x)?;
    sigma(at, "sigma_y", s.sigma_y)?;
    check(at, "rho", s.rho, "a number in (-1, 1)", |r| r.abs() < 1.0)?;
    finite(at, "eta", s.eta)?;
    check(at, "kappa", s.kappa, "a finite number >= 0", |k| k.is_finite() && k >= 0.0)
}

fn finite(at: Location, field: &'static str, value: f64) -> Result<(), MetricsError> {
    check(at, field, value, "a finite number", f64::is_finite)
}

/// Standard deviations below a micrometre would overflow the NLL's squared z-score (to an infinity that JSON
/// cannot hold) for errors of a few kilometres; no forecaster is that sure.
const MIN_SIGMA_M: f64 = 1e-6;

fn sigma(at: Location, field: &'static str, value: f64) -> Result<(), MetricsError> {
    check(at, field, value, "a finite number >= 1e-6 (metres)", |v| v.is_finite() && v >= MIN_SIGMA_M)
}

fn positive(at: Location, field: &'static str, value: f64) -> Result<(), MetricsError> {
    check(at, field, value, "a finite number > 0", |v| v.is_finite() && v > 0.0)
}

/// NaN fails every comparison, so each predicate rejects it.
fn check(
    at: Location,
    field: &'static str,
    value: f64,
    expected: &'static str,
    ok: impl Fn(f64) -> bool,
) -> Result<(), MetricsError> {
    if ok(value) { Ok(()) } else { Err(MetricsError::InvalidValue { at, field, value, expected }) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::records::{ActorRecord, DetectionRecord, EgoPose};

    fn step(t: f64) -> ForecastStep {
        ForecastStep { t, mu_x: 1.0, mu_y: 2.0, sigma_x: 0.5, sigma_y: 0.5, rho: 0.1, eta: 0.0, kappa: 10.0 }
    }

    fn frame(index: u64) -> FrameRecord {
        let bbox = BoxRecord { x: 1.0, y: 2.0, heading: 0.0, length: 4.0, width: 2.0 };
        FrameRecord {
            frame: index,
            t: index as f64 * 0.1,
            ego: EgoPose { x: 0.0, y: 0.0, heading: 0.0, in_junction: false },
            actors: vec![ActorRecord { id: "veh1".into(), bbox, visible: true, points: 10, in_range: true }],
            detections: vec![
                DetectionRecord {
                    score: 0.9,
                    bbox,
                    gt_id: None,
                    forecast: (1..=30).map(|k| step(k as f64 * 0.1)).collect(),
                },
                DetectionRecord {
                    score: 0.5,
                    bbox,
                    gt_id: None,
                    forecast: (1..=30).map(|k| step(k as f64 * 0.1)).collect(),
                },
            ],
        }
    }

    #[test]
    fn accepts_valid_frames() {
        assert_eq!(validate(&[frame(0), frame(1), frame(5)]), Ok(()));
        assert_eq!(validate(&[]), Ok(()));
    }

    #[test]
    fn nan_in_a_forecast_names_frame_detection_step_and_field() {
        let mut frames = vec![frame(0), frame(1), frame(2)];
        frames[2].detections[1].forecast[7].sigma_y = f64::NAN;
        let err = validate(&frames).expect_err("NaN sigma must be refused");
        let msg = err.to_string();
        assert_eq!(
            msg,
            "frames[2] (frame 2) detections[1] forecast[7]: field `sigma_y` = NaN, expected a finite number >= 1e-6 (metres)"
        );
        match err {
            MetricsError::InvalidValue { at, field, .. } => {
                assert_eq!((at.record, at.frame, at.item, at.step), (2, 2, Some(Item::Detection(1)), Some(7)));
                assert_eq!(field, "sigma_y");
            }
            other => panic!("unexpected error {other:?}"),
        }
    }

    #[test]
    fn each_range_is_checked() {
        type Edit = fn(&mut FrameRecord);
        let cases: [(Edit, &str); 9] = [
            (|f| f.detections[0].forecast[3].mu_x = f64::INFINITY, "mu_x"),
            (|f| f.detections[0].forecast[3].rho = 1.0, "rho"),
            (|f| f.detections[0].forecast[3].kappa = -0.1, "kappa"),
            (|f| f.detections[0].forecast[3].sigma_x = 0.0, "sigma_x"),
            (|f| f.detections[0].score = 1.5, "score"),
            (|f| f.detections[0].bbox.width = 0.0, "box.width"),
            (|f| f.actors[0].bbox.length = -1.0, "box.length"),
            (|f| f.ego.heading = f64::NAN, "ego.heading"),
            (|f| f.t = f64::NAN, "t"),
        ];
        for (edit, want) in cases {
            let mut f = frame(3);
            edit(&mut f);
            match validate(&[f]) {
                Err(MetricsError::InvalidValue { field, .. }) => assert_eq!(field, want),
                other => panic!("editing {want}: got {other:?}"),
            }
        }
    }

    #[test]
    fn order_and_ids_are_checked() {
        let err = validate(&[frame(3), frame(3)]).expect_err("repeated frame index");
        assert!(matches!(err, MetricsError::FramesOutOfOrder { field: "frame", .. }), "{err}");
        let mut late = frame(4);
        late.t = 0.0;
        let err = validate(&[frame(3), late]).expect_err("time going back");
        assert!(matches!(err, MetricsError::FramesOutOfOrder { field: "t", .. }), "{err}");
        let mut f = frame(0);
        f.detections[0].forecast[4].t = f.detections[0].forecast[3].t;
        let err = validate(&[f]).expect_err("repeated step time");
        assert!(matches!(err, MetricsError::StepsOutOfOrder { at: Location { step: Some(4), .. }, .. }), "{err}");
        let mut f = frame(0);
        f.actors.push(f.actors[0].clone());
        let err = validate(&[f]).expect_err("duplicate id");
        assert_eq!(
            err.to_string(),
            "frames[0] (frame 0) actors[1]: actor id `veh1` also used by actors[0] of the same frame, expected unique ids"
        );
    }
}

//! `evaluate` end to end: the `metrics.json` layout of DESIGN.md, a small hand-built run, determinism.

use metrics::{ActorRecord, Item};
use metrics::{BoxRecord, DetectionRecord, EgoPose, EvalConfig, ForecastStep, FrameRecord, MetricsError, evaluate};

/// The layout exactly as DESIGN.md ("File contracts") writes it.
const DESIGN_LAYOUT: &str = r#"
  {"detection": {"ap": {"0.5": 0.0, "0.7": 0.0}, "num_gt": 0, "num_det": 0},
   "operating_point": {"recall": 0.8, "iou": 0.5, "score_threshold": 0.0, "achieved_recall": 0.0},
   "forecast": {"l2_cm": {"0s": 0.0, "1s": 0.0, "3s": 0.0}, "heading_deg": {"0s": 0.0, "1s": 0.0, "3s": 0.0},
                "nll": {"centroid_3s": 0.0, "heading_3s": 0.0}, "entropy": {"centroid_3s": 0.0, "heading_3s": 0.0},
                "num_matched": 0},
   "collision_permille": {"0-1s": 0.0, "0-3s": 0.0},
   "ego": {"collisions": 0, "progress_m": 0.0, "min_ttc_s": null}}"#;

#[test]
fn an_empty_run_gives_exactly_the_documented_layout() {
    let report = evaluate(&[], &EvalConfig::default()).expect("empty input is valid");
    let got = serde_json::to_value(report).expect("serializable");
    let want: serde_json::Value = serde_json::from_str(DESIGN_LAYOUT).expect("DESIGN.md's layout is JSON");
    assert_eq!(got, want, "got {got:#}");
    let back: metrics::MetricsReport = serde_json::from_value(want).expect("the layout reads back");
    assert_eq!(back, report);
}

fn car(x: f64, y: f64) -> BoxRecord {
    BoxRecord { x, y, heading: 0.0, length: 4.0, width: 2.0 }
}

/// 41 frames at 0.1 s: actor "v" drives east at 10 m/s on y = 0, "p" is parked at (20, 6) with no LiDAR point,
/// the ego follows "v" 15 m behind at 10 m/s. Every frame has a perfect detection of "v" with an exact
/// constant-velocity forecast, and a 0.3 detection on the parked car.
fn run() -> Vec<FrameRecord> {
    (0..=40)
        .map(|i| {
            let t = 12.0 + i as f64 * 0.1;
            let x = 10.0 * (t - 12.0);
            let forecast = (1..=30)
                .map(|k| {
                    let h = k as f64 * 0.1;
                    ForecastStep {
                        t: h,
                        mu_x: x + 10.0 * h,
                        mu_y: 0.0,
                        sigma_x: 0.5,
                        sigma_y: 0.5,
                        rho: 0.0,
                        eta: 0.0,
                        kappa: 100.0,
                    }
                })
                .collect();
            let parked_forecast = (1..=30)
                .map(|k| ForecastStep {
                    t: k as f64 * 0.1,
                    mu_x: 20.0,
                    mu_y: 6.0,
                    sigma_x: 0.5,
                    sigma_y: 0.5,
                    rho: 0.0,
                    eta: 0.0,
                    kappa: 100.0,
                })
                .collect();
            FrameRecord {
                frame: 120 + i,
                t,
                ego: EgoPose { x: x - 15.0, y: 0.0, heading: 0.0, in_junction: false },
                actors: vec![
                    ActorRecord { id: "v".into(), bbox: car(x, 0.0), visible: true, points: 40, in_range: true },
                    ActorRecord { id: "p".into(), bbox: car(20.0, 6.0), visible: false, points: 0, in_range: true },
                ],
                detections: vec![
                    DetectionRecord { score: 0.9, bbox: car(x, 0.0), gt_id: Some("v".into()), forecast },
                    DetectionRecord { score: 0.3, bbox: car(20.0, 6.0), gt_id: None, forecast: parked_forecast },
                ],
            }
        })
        .collect()
}

#[test]
fn a_perfect_predictor_on_a_small_run() {
    let frames = run();
    let r = evaluate(&frames, &EvalConfig::default()).expect("valid run");
    assert_eq!((r.detection.num_gt, r.detection.num_det), (41, 82));
    assert_eq!((r.detection.ap.iou_0_5, r.detection.ap.iou_0_7), (1.0, 1.0), "the parked car's detection is ignored");
    assert_eq!((r.operating_point.score_threshold, r.operating_point.achieved_recall), (0.9, 1.0));
    assert_eq!(r.forecast.num_matched, 41);
    assert_eq!((r.forecast.l2_cm.at_0s, r.forecast.heading_deg.at_3s), (0.0, 0.0));
    assert!(r.forecast.l2_cm.at_3s < 1e-9, "{:?}", r.forecast.l2_cm);
    // NLL of an exact mean: ln(2 pi) + 2 ln 0.5, and the Von Mises one ln(2 pi) + ln I0(100) - 100.
    let want = (2.0 * std::f64::consts::PI).ln() + 2.0 * 0.5_f64.ln();
    assert!((r.forecast.nll.centroid_3s - want).abs() < 1e-9, "{:?}", r.forecast.nll);
    assert_eq!(r.collision_permille.within_3s, 0.0);
    // The ego runs 4 s at 10 m/s and never touches anyone; "v" is 15 m ahead at the same speed.
    assert!((r.ego.progress_m - 40.0).abs() < 1e-9, "{:?}", r.ego);
    assert_eq!((r.ego.collisions, r.ego.min_ttc_s), (0, None));
}

#[test]
fn the_same_input_gives_the_same_bits() {
    let frames = run();
    let a = serde_json::to_string(&evaluate(&frames, &EvalConfig::default()).expect("valid")).expect("json");
    let b = serde_json::to_string(&evaluate(&frames, &EvalConfig::default()).expect("valid")).expect("json");
    assert_eq!(a, b);
}

#[test]
fn frames_read_from_jsonl_evaluate_and_errors_name_their_place() {
    let jsonl: String = run().iter().map(|f| serde_json::to_string(f).expect("json") + "\n").collect();
    let frames: Vec<FrameRecord> =
        jsonl.lines().map(|l| serde_json::from_str(l).expect("a frames.jsonl line")).collect();
    assert_eq!(frames, run());
    let mut bad = frames;
    bad[7].detections[1].forecast[29].kappa = f64::NAN;
    match evaluate(&bad, &EvalConfig::default()) {
        Err(MetricsError::InvalidValue { at, field: "kappa", .. }) => {
            assert_eq!((at.record, at.frame, at.item, at.step), (7, 127, Some(Item::Detection(1)), Some(29)));
        }
        other => panic!("expected an invalid kappa, got {other:?}"),
    }
    let cfg = EvalConfig { recall: 0.0, ..EvalConfig::default() };
    assert!(matches!(evaluate(&run(), &cfg), Err(MetricsError::InvalidConfig { field: "recall", .. })));
}

#[test]
fn a_config_reads_with_defaults() {
    let cfg: EvalConfig = serde_json::from_str(r#"{"recall": 0.95}"#).expect("partial config");
    assert_eq!(cfg, EvalConfig { recall: 0.95, ..EvalConfig::default() });
}

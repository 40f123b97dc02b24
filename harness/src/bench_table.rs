//! The paper's Tables I and III on a sweep's rows: one row per predictor (Table I's detect-track-forecast and
//! end-to-end baselines, Table III's ablations in its order, then the named baselines), one section per LiDAR
//! profile.
//!
//! - Forecasting and detection, at 80 % and at 95 % recall (the second recomputed from each run's
//!   `frames.jsonl`): from the `--ego sumo` runs, where the ego's motion does not depend on the predictor, so
//!   every predictor is scored on the same traffic (from the `--ego yield` runs when a suite has no others).
//! - The closed loop: ego outcomes of the `--ego yield` runs.
//!
//! A value is the unweighted mean over the runs (scenario x seed) that have it; `runs` says how many. Where the
//! requested recall is out of a predictor's reach its operating point keeps every detection, and the
//! "recall" column (the recall reached) says so.

use std::collections::BTreeSet;
use std::fmt::Write as _;

use crate::cmd_sweep::RunRow;
use crate::plot::{Chart, PALETTE, Series, render_chart};

/// Table I's baselines, Table III's rows, then the named baselines: (predictor, name in the table).
const ORDER: [(&str, &str); 13] = [
    ("d+t+cv", "D+T+CV"),
    ("d+t+ctrv", "D+T+CTRV"),
    ("e2e-slstm", "E2E S-LSTM"),
    ("e2e-csp", "E2E CSP"),
    ("e2e-carnet", "E2E CAR-Net"),
    ("mlp", "MLP"),
    ("mlp-rroi", "MLP+RRoI"),
    ("gnn", "GNN"),
    ("gnn-global-boxes", "GNN+G"),
    ("gnn-relative-boxes", "GNN+R"),
    ("spagnn", "SpAGNN"),
    ("const-velocity", "constant velocity"),
    ("oracle", "oracle"),
];

fn mean(rows: &[&RunRow], key: &str) -> Option<f64> {
    let v: Vec<f64> = rows.iter().filter_map(|r| r.metrics.get(key).copied()).collect();
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

fn cell(v: Option<f64>, digits: usize) -> String {
    v.map(|x| format!("{x:.digits$}")).unwrap_or_else(|| "-".into())
}

/// Predictors in table order: Table III's, the baselines, then any other in name order.
fn predictors(rows: &[RunRow]) -> Vec<(String, String)> {
    let present: BTreeSet<&str> = rows.iter().map(|r| r.key.predictor.as_str()).collect();
    let mut out: Vec<(String, String)> = ORDER.iter().filter(|(p, _)| present.contains(p)).map(|(p, n)| (p.to_string(), n.to_string())).collect();
    out.extend(present.iter().filter(|p| !ORDER.iter().any(|(q, _)| q == *p)).map(|p| (p.to_string(), p.to_string())));
    out
}

/// The runs a forecasting row is scored on: the `--ego sumo` runs, else the `--ego yield` ones.
fn forecast_runs<'a>(ok: &[&'a RunRow], lidar: &str, predictor: &str) -> Vec<&'a RunRow> {
    let of = |ego: &str| -> Vec<&'a RunRow> { ok.iter().copied().filter(|r| r.key.lidar == lidar && r.key.predictor == predictor && r.key.ego == ego).collect() };
    let rs = of("sumo");
    if rs.is_empty() { of("yield") } else { rs }
}

/// File name of a LiDAR profile's trade-off picture (see [`tradeoff_png`]).
pub fn tradeoff_name(lidar: &str) -> String {
    format!("tradeoff_{lidar}.png")
}

/// One LiDAR profile's trade-off as a picture: each predictor at (L2 at 3 s, collision rate 0-3 s), 80 % recall,
/// the means of its table row (lower left is better). `None` when no predictor has both values.
pub fn tradeoff_png(rows: &[RunRow], lidar: &str) -> Option<Vec<u8>> {
    let series = tradeoff_series(rows, lidar);
    if series.is_empty() {
        return None;
    }
    let chart = Chart { title: format!("{lidar}, 80 % recall: lower left is better"), x_label: "L2 at 3 s (m)".into(), y_label: "collisions 0-3 s (per mille)".into(), x_range: None, y_range: None, series, scatter: true };
    render_chart(&chart).ok()
}

/// The points of [`tradeoff_png`], one series per predictor that has both values.
fn tradeoff_series(rows: &[RunRow], lidar: &str) -> Vec<Series> {
    let ok: Vec<&RunRow> = rows.iter().filter(|r| r.status == "ok").collect();
    predictors(rows)
        .iter()
        .enumerate()
        .filter_map(|(i, (p, name))| {
            let rs = forecast_runs(&ok, lidar, p);
            let (x, y) = (mean(&rs, "forecast.l2_cm.3s")?, mean(&rs, "collision_permille.0-3s")?);
            Some(Series { label: name.clone(), points: vec![(x / 100.0, y)], rgb: PALETTE[i % PALETTE.len()] })
        })
        .collect()
}

/// The tables as Markdown; with `pictures`, each LiDAR section shows its trade-off picture from that folder
/// (relative to where the Markdown file is written, e.g. `""` beside it or `"benchmark/"`).
/// `regenerate` is the command that makes the file again; `window`, when given, a sentence on the runs' length and
/// start, printed under the first line.
pub fn markdown(suite: &str, rows: &[RunRow], pictures: Option<&str>, regenerate: &str, window: Option<&str>) -> String {
    let ok: Vec<&RunRow> = rows.iter().filter(|r| r.status == "ok").collect();
    let failed = rows.len() - ok.len();
    let mut md = format!("# {suite}: Tables I and III on our scenarios\n\n");
    let scenarios: BTreeSet<&str> = ok.iter().map(|r| r.key.scenario.as_str()).collect();
    let seeds: BTreeSet<u64> = ok.iter().map(|r| r.key.seed).collect();
    let _ = writeln!(
        md,
        "{} runs ({failed} failed, left out): scenarios {}; seeds {}. Regenerate with `{regenerate}`. Each value is the mean over the runs that have it.\n",
        ok.len(),
        scenarios.iter().copied().collect::<Vec<_>>().join(", "),
        seeds.iter().map(u64::to_string).collect::<Vec<_>>().join(", ")
    );
    if let Some(w) = window {
        let _ = writeln!(md, "{w}\n");
    }
    let lidars: BTreeSet<&str> = ok.iter().map(|r| r.key.lidar.as_str()).collect();
    let names = predictors(rows);
    // Which weights each learned row ran (a stale checkpoint shows here, not only in the runs' run.json).
    let mut models = String::new();
    for (p, name) in &names {
        let used: BTreeSet<&str> = ok.iter().filter(|r| &r.key.predictor == p).filter_map(|r| r.model.as_deref()).collect();
        if !used.is_empty() {
            let _ = writeln!(models, "- {name}: {}", used.into_iter().collect::<Vec<_>>().join("; "));
        }
    }
    if !models.is_empty() {
        let _ = writeln!(md, "Models:\n\n{models}");
    }
    for lidar in lidars {
        let of = |p: &str, ego: &str| -> Vec<&RunRow> { ok.iter().copied().filter(|r| r.key.lidar == lidar && r.key.predictor == p && r.key.ego == ego).collect() };
        if let Some(dir) = pictures.filter(|_| !tradeoff_series(rows, lidar).is_empty()) {
            let _ = writeln!(md, "## {lidar}: forecasting error against collisions\n\n![{lidar} trade-off]({dir}{})\n", tradeoff_name(lidar));
        }
        for (recall, prefix) in [(80, ""), (95, "recall_95.")] {
            let _ = writeln!(md, "## {lidar}, {recall} % recall: detection and forecasting\n");
            md.push_str("| predictor | runs | recall | AP 0.5 | AP 0.7 | coll 0-1 s (per mille) | coll 0-3 s (per mille) | L2 0 s (cm) | L2 1 s | L2 3 s | heading 0 s (deg) | heading 1 s | heading 3 s | NLL 3 s | entropy 3 s |\n");
            md.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
            for (p, name) in &names {
                let rs = forecast_runs(&ok, lidar, p);
                if rs.is_empty() {
                    continue;
                }
                let m = |k: &str, d: usize| cell(mean(&rs, &format!("{prefix}{k}")), d);
                let _ = writeln!(
                    md,
                    "| {name} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                    rs.len(),
                    m("operating_point.achieved_recall", 2),
                    m("detection.ap.0.5", 3),
                    m("detection.ap.0.7", 3),
                    m("collision_permille.0-1s", 1),
                    m("collision_permille.0-3s", 1),
                    m("forecast.l2_cm.0s", 0),
                    m("forecast.l2_cm.1s", 0),
                    m("forecast.l2_cm.3s", 0),
                    m("forecast.heading_deg.0s", 1),
                    m("forecast.heading_deg.1s", 1),
                    m("forecast.heading_deg.3s", 1),
                    m("forecast.nll.centroid_3s", 2),
                    m("forecast.entropy.centroid_3s", 2),
                );
            }
            md.push('\n');
        }
        let yields: Vec<&(String, String)> = names.iter().filter(|(p, _)| !of(p, "yield").is_empty()).collect();
        if !yields.is_empty() {
            let _ = writeln!(md, "## {lidar}: the closed loop, `--ego yield`\n");
            md.push_str("| predictor | runs | ego collisions (total) | runs with a collision | progress (m, mean) | junction cleared (runs) | time to clear (s, mean of cleared) | min TTC (s, lowest) |\n");
            md.push_str("|---|---|---|---|---|---|---|---|\n");
            for (p, name) in yields {
                let rs = of(p, "yield");
                let coll: Vec<f64> = rs.iter().filter_map(|r| r.metrics.get("ego.collisions").copied()).collect();
                let cleared: Vec<f64> = rs.iter().filter_map(|r| r.metrics.get("ego.time_to_clear_junction_s").copied()).collect();
                let ttc = rs.iter().filter_map(|r| r.metrics.get("ego.min_ttc_s").copied()).fold(None, |m: Option<f64>, t| Some(m.map_or(t, |m| m.min(t))));
                let _ = writeln!(
                    md,
                    "| {name} | {} | {:.0} | {} | {} | {} | {} | {} |",
                    rs.len(),
                    coll.iter().sum::<f64>(),
                    coll.iter().filter(|&&c| c > 0.0).count(),
                    cell(mean(&rs, "ego.progress_m"), 0),
                    cleared.len(),
                    cell((!cleared.is_empty()).then(|| cleared.iter().sum::<f64>() / cleared.len() as f64), 1),
                    cell(ttc, 1),
                );
            }
            md.push('\n');
        }
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cmd_sweep::RunKey;
    use std::collections::BTreeMap;

    fn row(predictor: &str, ego: &str, scenario: &str, l2: f64, coll: f64) -> RunRow {
        let metrics: BTreeMap<String, f64> = [("forecast.l2_cm.3s", l2), ("recall_95.forecast.l2_cm.3s", l2 * 2.0), ("ego.collisions", coll), ("ego.progress_m", 100.0), ("collision_permille.0-3s", 10.0)].into_iter().map(|(k, v)| (k.to_string(), v)).collect();
        RunRow { key: RunKey { scenario: scenario.into(), seed: 1, predictor: predictor.into(), lidar: "hdl64".into(), ego: ego.into() }, status: "ok".into(), error: None, metrics, model: None, peak_rss_mib: None, wall_s: None }
    }

    #[test]
    fn rows_in_table_order_means_over_runs_and_the_closed_loop_apart() {
        let rows = vec![
            row("oracle", "sumo", "a", 0.0, 0.0),
            row("spagnn", "sumo", "a", 100.0, 0.0),
            row("spagnn", "sumo", "b", 300.0, 0.0),
            row("mlp", "sumo", "a", 500.0, 0.0),
            row("spagnn", "yield", "a", 999.0, 1.0),
            row("spagnn", "yield", "b", 999.0, 0.0),
        ];
        let mut rows = rows;
        rows[1].model = Some("models/x_cpu iteration 3 sha256 abc on flex".into());
        rows[2].model = rows[1].model.clone();
        let md = markdown("t", &rows, Some("p/"), "harness sweep --suite t", None);
        // The weights of each learned row, once each; none for the baselines.
        assert!(md.contains("Models:\n\n- SpAGNN: models/x_cpu iteration 3 sha256 abc on flex\n\n"), "{md}");
        let (mlp, spagnn, oracle) = (md.find("| MLP |").unwrap(), md.find("| SpAGNN |").unwrap(), md.find("| oracle |").unwrap());
        assert!(mlp < spagnn && spagnn < oracle, "{md}");
        // The mean L2 at 3 s of the sumo runs, not the yield ones; twice that at 95 %.
        assert!(md.contains("| SpAGNN | 2 | - | - | - | - | 10.0 | - | - | 200 |"), "{md}");
        assert!(md.contains("| SpAGNN | 2 | - | - | - | - | - | - | - | 400 |"), "{md}");
        // The picture of each LiDAR profile, linked from its folder; it draws.
        assert!(md.contains("![hdl64 trade-off](p/tradeoff_hdl64.png)"), "{md}");
        assert!(tradeoff_png(&rows, "hdl64").is_some() && tradeoff_png(&rows, "hdl32").is_none());
        // The closed loop: one collision over two runs.
        assert!(md.contains("| SpAGNN | 2 | 1 | 1 | 100 | 0 | - | - |"), "{md}");
    }
}

//! Reads a SUMO `.net.xml` into [`MapElements`]: lanes and connectors, boundaries by kind, junctions,
//! crossings, stop lines with their control, connections with their right of way.

use std::collections::{BTreeMap, HashMap, HashSet};
use std::path::Path;

use roxmltree::{Document, Node};
use scene::{
    Boundary, BoundaryKind, Connection, Crossing, Junction, JunctionKind, Lane, LaneKind, MapElements, Point2,
    RightOfWay, StopControl, StopLine, TurnDirection,
};

use super::{lane_polygon, offset_polyline};
use crate::error::TrafficError;

/// SUMO's default lane width, metres (used where a lane has no `width`).
const DEFAULT_LANE_WIDTH_M: f64 = 3.2;

/// Parses the network file at `path`.
pub fn read_sumo_net(path: &Path) -> Result<MapElements, TrafficError> {
    let text = std::fs::read_to_string(path).map_err(|e| TrafficError::Net { path: path.into(), message: e.to_string() })?;
    parse_sumo_net(&text).map_err(|message| TrafficError::Net { path: path.into(), message })
}

struct RawLane {
    id: String,
    index: u32,
    width: f64,
    speed: f64,
    shape: Vec<Point2>,
    kind: LaneKind,
}

struct RawEdge {
    from: String,
    to: String,
    lanes: Vec<RawLane>,
}

/// Parses the text of a network file; the error is the message (line and element) without the path.
pub fn parse_sumo_net(text: &str) -> Result<MapElements, String> {
    let doc = Document::parse(text).map_err(|e| format!("not valid XML: {e}"))?;
    let root = doc.root_element();
    if !root.has_tag_name("net") {
        return Err(format!("expected a <net> root element, found <{}>", root.tag_name().name()));
    }
    let mut map = MapElements::default();
    let mut edges = Vec::new();
    for edge in root.children().filter(|n| n.has_tag_name("edge")) {
        let function = edge.attribute("function").unwrap_or("normal");
        let lanes = edge.children().filter(|n| n.has_tag_name("lane")).map(|l| raw_lane(&doc, l, function)).collect::<Result<Vec<_>, _>>()?;
        match function {
            "internal" => map.lanes.extend(lanes.into_iter().map(into_lane)),
            "crossing" => map.crossings.extend(
                lanes.into_iter().map(|l| Crossing { id: l.id.clone(), polygon: lane_polygon(&l.shape, l.width) }),
            ),
            "walkingarea" => {}
            _ => edges.push(RawEdge {
                from: attr(&doc, edge, "from")?.to_string(),
                to: attr(&doc, edge, "to")?.to_string(),
                lanes,
            }),
        }
    }
    let roundabout_nodes: HashSet<&str> = root
        .children()
        .filter(|n| n.has_tag_name("roundabout"))
        .flat_map(|n| n.attribute("nodes").unwrap_or("").split_whitespace())
        .collect();
    map.boundaries = boundaries(&edges);
    let connections = connections(&doc, root)?;
    let mut junction_types = HashMap::new();
    for j in root.children().filter(|n| n.has_tag_name("junction")) {
        let id = attr(&doc, j, "id")?;
        let jtype = j.attribute("type").unwrap_or("unknown");
        if jtype == "internal" {
            continue;
        }
        let kind = if roundabout_nodes.contains(id) { JunctionKind::Roundabout } else { junction_kind(jtype) };
        junction_types.insert(id.to_string(), jtype.to_string());
        if let Some(shape) = j.attribute("shape") {
            let polygon = parse_shape(shape).map_err(|e| at(&doc, j, &format!("junction '{id}' shape: {e}")))?;
            if polygon.len() >= 3 {
                map.junctions.push(Junction { id: id.to_string(), kind, polygon });
            }
        }
    }
    map.stop_lines = stop_lines(&edges, &connections, &junction_types);
    map.lanes.extend(edges.into_iter().flat_map(|e| e.lanes).map(into_lane));
    map.lanes.sort_by(|a, b| a.id.cmp(&b.id));
    map.connections = connections;
    Ok(map)
}

fn raw_lane(doc: &Document, lane: Node, function: &str) -> Result<RawLane, String> {
    let id = attr(doc, lane, "id")?.to_string();
    let shape = parse_shape(attr(doc, lane, "shape")?).map_err(|e| at(doc, lane, &format!("lane '{id}' shape: {e}")))?;
    if shape.len() < 2 {
        return Err(at(doc, lane, &format!("lane '{id}' shape: expected at least 2 points")));
    }
    let number = |name: &str, default: f64| -> Result<f64, String> {
        match lane.attribute(name) {
            None => Ok(default),
            Some(v) => v.parse::<f64>().ok().filter(|x| x.is_finite()).ok_or_else(|| at(doc, lane, &format!("lane '{id}' {name}: '{v}' is not a number"))),
        }
    };
    let allow = lane.attribute("allow").unwrap_or("");
    let kind = match (function, allow) {
        ("internal", _) => LaneKind::Connector,
        (_, "pedestrian") => LaneKind::Sidewalk,
        (_, "bicycle") => LaneKind::Bike,
        _ => LaneKind::Driving,
    };
    Ok(RawLane {
        index: number("index", 0.0)? as u32,
        width: number("width", DEFAULT_LANE_WIDTH_M)?,
        speed: number("speed", 13.89)?,
        id,
        shape,
        kind,
    })
}

fn into_lane(l: RawLane) -> Lane {
    Lane { polygon: lane_polygon(&l.shape, l.width), id: l.id, kind: l.kind, centerline: l.shape, width: l.width, speed_limit_mps: l.speed }
}

/// Right edge of the rightmost driving lane, dividers between driving lanes, and the left edge of the
/// leftmost: opposing where the reverse edge exists (emitted once per pair), else a road edge.
fn boundaries(edges: &[RawEdge]) -> Vec<Boundary> {
    let pairs: HashSet<(&str, &str)> = edges.iter().map(|e| (e.from.as_str(), e.to.as_str())).collect();
    let mut out = Vec::new();
    for e in edges {
        let mut driving: Vec<&RawLane> = e.lanes.iter().filter(|l| l.kind != LaneKind::Sidewalk).collect();
        driving.sort_by_key(|l| l.index);
        let (Some(first), Some(last)) = (driving.first(), driving.last()) else { continue };
        out.push(Boundary { kind: BoundaryKind::RoadEdge, points: offset_polyline(&first.shape, -first.width / 2.0) });
        for l in &driving[..driving.len() - 1] {
            out.push(Boundary { kind: BoundaryKind::SameDirection, points: offset_polyline(&l.shape, l.width / 2.0) });
        }
        let left = offset_polyline(&last.shape, last.width / 2.0);
        let has_reverse = pairs.contains(&(e.to.as_str(), e.from.as_str())) && e.from != e.to;
        if !has_reverse {
            out.push(Boundary { kind: BoundaryKind::RoadEdge, points: left });
        } else if (e.from.as_str(), e.to.as_str()) < (e.to.as_str(), e.from.as_str()) {
            out.push(Boundary { kind: BoundaryKind::Opposing, points: left });
        }
    }
    out
}

fn connections(doc: &Document, root: Node) -> Result<Vec<Connection>, String> {
    let mut out = Vec::new();
    for c in root.children().filter(|n| n.has_tag_name("connection")) {
        let from = attr(doc, c, "from")?;
        if from.starts_with(':') {
            continue; // internal-to-internal continuation inside a junction
        }
        let lane_index = |name: &str| -> Result<&str, String> { attr(doc, c, name) };
        let signal = match (c.attribute("tl"), c.attribute("linkIndex")) {
            (Some(tl), Some(idx)) => Some((tl.to_string(), idx.parse::<u32>().map_err(|_| at(doc, c, &format!("linkIndex '{idx}' is not an index")))?)),
            _ => None,
        };
        let state = c.attribute("state").unwrap_or("");
        out.push(Connection {
            from_lane: format!("{from}_{}", lane_index("fromLane")?),
            to_lane: format!("{}_{}", attr(doc, c, "to")?, lane_index("toLane")?),
            via: c.attribute("via").map(str::to_string),
            direction: match c.attribute("dir").unwrap_or("") {
                "s" => TurnDirection::Straight,
                "l" | "L" => TurnDirection::Left,
                "r" | "R" => TurnDirection::Right,
                "t" => TurnDirection::Turnaround,
                _ => TurnDirection::Other,
            },
            right_of_way: if signal.is_some() { RightOfWay::Signal } else { right_of_way(state) },
            signal,
        });
    }
    Ok(out)
}

fn right_of_way(state: &str) -> RightOfWay {
    match state {
        "M" => RightOfWay::Major,
        "m" => RightOfWay::Minor,
        "s" => RightOfWay::Stop,
        "w" => RightOfWay::AllWayStop,
        "=" => RightOfWay::Equal,
        "Z" => RightOfWay::Zipper,
        "o" | "O" => RightOfWay::Signal,
        _ => RightOfWay::Other,
    }
}

fn junction_kind(jtype: &str) -> JunctionKind {
    match jtype {
        "traffic_light" | "traffic_light_unregulated" | "traffic_light_right_on_red" => JunctionKind::TrafficLight,
        "allway_stop" => JunctionKind::AllWayStop,
        "priority_stop" => JunctionKind::PriorityStop,
        "priority" => JunctionKind::Priority,
        "right_before_left" | "left_before_right" => JunctionKind::RightBeforeLeft,
        _ => JunctionKind::Other,
    }
}

/// One stop line at the end of every driving lane whose links into a junction stop, yield or are signalled.
fn stop_lines(edges: &[RawEdge], connections: &[Connection], junction_types: &HashMap<String, String>) -> Vec<StopLine> {
    let mut by_lane: BTreeMap<&str, Vec<&Connection>> = BTreeMap::new();
    for c in connections {
        by_lane.entry(c.from_lane.as_str()).or_default().push(c);
    }
    let mut out = Vec::new();
    for e in edges {
        let Some(jtype) = junction_types.get(&e.to) else { continue };
        for l in e.lanes.iter().filter(|l| l.kind == LaneKind::Driving) {
            let Some(conns) = by_lane.get(l.id.as_str()) else { continue };
            // A lane with priority over every link has no line to stop at.
            let Some(control) = stop_control(jtype, conns) else { continue };
            let n = l.shape.len();
            let (a, b) = (l.shape[n - 2], l.shape[n - 1]);
            let len = (b[0] - a[0]).hypot(b[1] - a[1]).max(1e-9);
            let left = [-(b[1] - a[1]) / len * l.width / 2.0, (b[0] - a[0]) / len * l.width / 2.0];
            out.push(StopLine {
                lane: l.id.clone(),
                junction: e.to.clone(),
                points: [[b[0] + left[0], b[1] + left[1]], [b[0] - left[0], b[1] - left[1]]],
                control,
            });
        }
    }
    out
}

fn stop_control(jtype: &str, conns: &[&Connection]) -> Option<StopControl> {
    let signals: Vec<&(String, u32)> = conns.iter().filter_map(|c| c.signal.as_ref()).collect();
    if let Some((tls, _)) = signals.first() {
        let mut links: Vec<u32> = signals.iter().map(|(_, i)| *i).collect();
        links.sort_unstable();
        links.dedup();
        return Some(StopControl::TrafficLight { tls: tls.clone(), links });
    }
    let has = |r: RightOfWay| conns.iter().any(|c| c.right_of_way == r);
    if jtype == "allway_stop" || has(RightOfWay::AllWayStop) {
        Some(StopControl::AllWayStop)
    } else if has(RightOfWay::Stop) {
        Some(StopControl::MinorStop)
    } else if has(RightOfWay::Minor) || has(RightOfWay::Equal) || has(RightOfWay::Zipper) {
        Some(StopControl::Yield)
    } else {
        None
    }
}

/// SUMO shapes: `x,y[,z] x,y[,z] ...`.
fn parse_shape(s: &str) -> Result<Vec<Point2>, String> {
    s.split_whitespace()
        .map(|pt| {
            let mut it = pt.split(',').map(|v| v.parse::<f64>().ok().filter(|x| x.is_finite()));
            match (it.next().flatten(), it.next().flatten()) {
                (Some(x), Some(y)) => Ok([x, y]),
                _ => Err(format!("'{pt}' is not an x,y point")),
            }
        })
        .collect()
}

fn attr<'a>(doc: &Document, node: Node<'a, '_>, name: &str) -> Result<&'a str, String> {
    node.attribute(name).ok_or_else(|| at(doc, node, &format!("<{}> has no `{name}` attribute", node.tag_name().name())))
}

fn at(doc: &Document, node: Node, msg: &str) -> String {
    let pos = doc.text_pos_at(node.range().start);
    format!("line {}: {msg}", pos.row)
}

#[cfg(test)]
mod tests {
    use super::*;

    const NET: &str = r#"<net version="1.20">
  <location netOffset="0.00,0.00"/>
  <edge id=":C_0" function="internal"><lane id=":C_0_0" index="0" speed="6" length="10" shape="98.4,90.0 98.4,110.0"/></edge>
  <edge id="S2C" from="S" to="C" priority="-1"><lane id="S2C_0" index="0" speed="13.89" length="90" shape="101.6,0.0 101.6,90.0"/></edge>
  <edge id="C2S" from="C" to="S" priority="-1"><lane id="C2S_0" index="0" speed="13.89" length="90" shape="98.4,90.0 98.4,0.0"/></edge>
  <junction id="C" type="allway_stop" x="100" y="100" incLanes="S2C_0" intLanes=":C_0_0" shape="95,90 105,90 105,110 95,110"/>
  <connection from="S2C" to="C2S" fromLane="0" toLane="0" via=":C_0_0" dir="t" state="w"/>
</net>"#;

    #[test]
    fn reads_lanes_boundaries_stop_lines_and_connections() {
        let map = parse_sumo_net(NET).expect("valid net");
        assert_eq!(map.lanes.iter().map(|l| (l.id.as_str(), l.kind)).collect::<Vec<_>>(),
            vec![(":C_0_0", LaneKind::Connector), ("C2S_0", LaneKind::Driving), ("S2C_0", LaneKind::Driving)]);
        // Two road edges (one per direction) and one opposing divider for the pair.
        let kinds: Vec<BoundaryKind> = map.boundaries.iter().map(|b| b.kind).collect();
        assert_eq!(kinds.iter().filter(|k| **k == BoundaryKind::RoadEdge).count(), 2, "{kinds:?}");
        assert_eq!(kinds.iter().filter(|k| **k == BoundaryKind::Opposing).count(), 1, "{kinds:?}");
        let opposing = map.boundaries.iter().find(|b| b.kind == BoundaryKind::Opposing).expect("opposing");
        assert!(opposing.points.iter().all(|p| (p[0] - 100.0).abs() < 1e-9), "centre line at x=100: {:?}", opposing.points);
        assert_eq!(map.junctions[0].kind, JunctionKind::AllWayStop);
        assert_eq!(map.stop_lines.len(), 1);
        let sl = &map.stop_lines[0];
        assert_eq!((sl.lane.as_str(), &sl.control), ("S2C_0", &StopControl::AllWayStop));
        assert!((sl.points[0][0] - 100.0).abs() < 1e-9 && (sl.points[1][0] - 103.2).abs() < 1e-9 && sl.points[0][1] == 90.0, "{:?}", sl.points);
        assert_eq!(map.connections[0].right_of_way, RightOfWay::AllWayStop);
        assert_eq!(map.connections[0].via.as_deref(), Some(":C_0_0"));
    }

    #[test]
    fn malformed_input_names_the_line_and_field() {
        let err = parse_sumo_net(&NET.replace(r#"shape="101.6,0.0 101.6,90.0""#, r#"shape="101.6,zero 101.6,90.0""#)).expect_err("bad number");
        assert!(err.contains("line 4") && err.contains("S2C_0"), "{err}");
        let err = parse_sumo_net("<net><edge").expect_err("truncated");
        assert!(err.contains("not valid XML"), "{err}");
        let err = parse_sumo_net("<routes/>").expect_err("wrong root");
        assert!(err.contains("<net>"), "{err}");
    }
}

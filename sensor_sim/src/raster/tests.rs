//! A hand-built map: one straight lane heading north into an all-way-stop junction, and a signalized
//! approach with two links.

use std::f64::consts::FRAC_PI_2;

use scene::{Connection, Junction, JunctionKind, Lane, LaneKind, RightOfWay, StopLine, TurnDirection};

use super::*;

/// x in [-20, 40), y in [-10, 10) at 0.5 m: column ix has its centre at x = -19.75 + 0.5 ix, row iy at
/// y = -9.75 + 0.5 iy.
fn grid() -> BevGrid {
    BevGrid {
        x_min_m: -20.0,
        x_max_m: 40.0,
        y_min_m: -10.0,
        y_max_m: 10.0,
        z_min_m: 0.0,
        z_max_m: 5.0,
        voxel_xy_m: 0.5,
        voxel_z_m: 0.5,
        sweeps: 1,
    }
}

const MOUNT: EgoFromLidar = EgoFromLidar { x_m: 1.0, y_m: 0.0, z_m: 1.8, yaw_rad: 0.0 };

/// Ego at world (0, 19) heading north: the LiDAR sits at world (0, 20), so LiDAR x = world y - 20 and
/// LiDAR y = -world x.
fn ego() -> Pose2 {
    Pose2::new(0.0, 19.0, FRAC_PI_2)
}

fn lane(id: &str, kind: LaneKind, polygon: Vec<Point2>, centerline: Vec<Point2>) -> Lane {
    Lane { id: id.into(), kind, centerline, polygon, width: 3.2, speed_limit_mps: 13.9 }
}

fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<Point2> {
    vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
}

/// The lane spans world x in [-1.6, 1.6], y in [5, 49.9] (LiDAR x in [-15, 29.9], y in [-1.6, 1.6]);
/// its centreline runs at world x = -0.1 (LiDAR y = 0.1, so no cell centre is exactly half a cell away).
fn stop_map() -> MapElements {
    MapElements {
        lanes: vec![lane("in", LaneKind::Driving, rect(-1.6, 5.0, 1.6, 49.9), vec![[-0.1, 5.0], [-0.1, 49.9]])],
        junctions: vec![Junction {
            id: "J".into(),
            kind: JunctionKind::AllWayStop,
            polygon: rect(-5.0, 50.0, 5.0, 56.0),
        }],
        stop_lines: vec![StopLine {
            lane: "in".into(),
            junction: "J".into(),
            points: [[-1.6, 49.75], [1.6, 49.75]],
            control: StopControl::AllWayStop,
        }],
        ..MapElements::default()
    }
}

fn cells(raster: &Tensor3<u8>, name: &str) -> Vec<(usize, usize)> {
    let c = map_channel(name).unwrap_or_else(|| panic!("no channel {name}"));
    let [_, ny, nx] = raster.shape;
    let mut found = Vec::new();
    for iy in 0..ny {
        for ix in 0..nx {
            if raster.data[raster.index(c, iy, ix)] != 0 {
                found.push((ix, iy));
            }
        }
    }
    found
}

fn block(ix: std::ops::RangeInclusive<usize>, iy: std::ops::RangeInclusive<usize>) -> Vec<(usize, usize)> {
    let mut v: Vec<_> = iy.flat_map(|y| ix.clone().map(move |x| (x, y))).collect();
    v.sort_by_key(|&(x, y)| (y, x));
    v
}

#[test]
fn channel_list_has_the_papers_seventeen_unique_names() {
    assert_eq!(MAP_CHANNELS.len(), 17);
    for (i, name) in MAP_CHANNELS.iter().enumerate() {
        assert_eq!(map_channel(name), Some(i), "{name} listed twice");
    }
}

#[test]
fn lane_junction_and_stop_line_land_in_their_channels() {
    let raster = MapRasterizer::new(&stop_map()).rasterize(&grid(), ego(), &MOUNT, &[]).expect("valid grid");
    assert_eq!(raster.shape, [17, 40, 120]);
    // Lane: centres x in [-15, 29.9) -> ix 10..=99; y in [-1.6, 1.6] -> iy 17..=22.
    let lane_cells = block(10..=99, 17..=22);
    assert_eq!(cells(&raster, "lane_driving"), lane_cells);
    assert_eq!(cells(&raster, "approach_stop"), lane_cells, "the lane ends at an all-way stop");
    // Centreline at LiDAR y = 0.1: only row 20 (centre 0.25) is within 0.25 m.
    assert_eq!(cells(&raster, "centerline"), block(10..=99, 20..=20));
    // Junction: LiDAR x in [30, 36] -> ix 100..=111; y in [-5, 5] -> iy 10..=29.
    let junction_cells = block(100..=111, 10..=29);
    assert_eq!(cells(&raster, "junction"), junction_cells);
    let mut drivable = lane_cells.clone();
    drivable.extend(&junction_cells);
    drivable.sort_by_key(|&(x, y)| (y, x));
    assert_eq!(cells(&raster, "drivable"), drivable);
    // Stop line at LiDAR x = 29.75 (column 99's centre), y in [-1.6, 1.6] widened by a quarter metre.
    assert_eq!(cells(&raster, "stop_line_all_way"), block(99..=99, 16..=23));
    for name in ["stop_line_minor", "yield_line", "lane_connector", "crossing", "signal_green", "signal_red"] {
        assert!(cells(&raster, name).is_empty(), "{name} should be empty");
    }
    // Row 16 at the stop line holds only the stop line: nothing else leaks into that cell.
    let set: Vec<&str> =
        MAP_CHANNELS.iter().enumerate().filter(|(c, _)| raster.get(*c, 16, 99) == Some(1)).map(|(_, n)| *n).collect();
    assert_eq!(set, vec!["stop_line_all_way"]);
    // Far cells are empty in every channel.
    assert!((0..17).all(|c| raster.get(c, 2, 50) == Some(0) && raster.get(c, 20, 3) == Some(0)));
}

#[test]
fn signal_colours_mark_the_incoming_lane_and_each_links_connector() {
    let mut map = MapElements {
        lanes: vec![
            lane("in", LaneKind::Driving, rect(-1.6, 5.0, 1.6, 49.9), vec![]),
            // Connectors inside the junction: c_straight north of the lane, c_left to its west.
            lane("c_straight", LaneKind::Connector, rect(-1.6, 50.0, 1.6, 55.0), vec![]),
            lane("c_left", LaneKind::Connector, rect(-8.0, 50.0, -2.0, 53.0), vec![]),
        ],
        ..MapElements::default()
    };
    map.stop_lines.push(StopLine {
        lane: "in".into(),
        junction: "J".into(),
        points: [[-1.6, 49.75], [1.6, 49.75]],
        control: StopControl::TrafficLight { tls: "J".into(), links: vec![0, 1] },
    });
    for (to, via, link, direction) in
        [("out_n", "c_straight", 0, TurnDirection::Straight), ("out_w", "c_left", 1, TurnDirection::Left)]
    {
        map.connections.push(Connection {
            from_lane: "in".into(),
            to_lane: to.into(),
            via: Some(via.into()),
            direction,
            right_of_way: RightOfWay::Signal,
            signal: Some(("J".into(), link)),
        });
    }
    let signal = |link, to: &str, state| SignalState {
        tls: "J".into(),
        link,
        from_lane: "in".into(),
        to_lane: to.into(),
        state,
    };
    let signals = [signal(0, "out_n", SignalColor::GreenMinor), signal(1, "out_w", SignalColor::RedYellow)];
    let raster = MapRasterizer::new(&map).rasterize(&grid(), ego(), &MOUNT, &signals).expect("valid grid");
    let lane_cells = block(10..=99, 17..=22);
    // c_straight: LiDAR x in [30, 35] -> ix 100..=109, y in [-1.6, 1.6] -> iy 17..=22.
    let straight = block(100..=109, 17..=22);
    // c_left: LiDAR x in [30, 33] -> ix 100..=105, y in [2, 8] -> iy 24..=35.
    let left = block(100..=105, 24..=35);
    let sorted = |mut v: Vec<(usize, usize)>| {
        v.sort_by_key(|&(x, y)| (y, x));
        v
    };
    assert_eq!(cells(&raster, "signal_green"), sorted([lane_cells.clone(), straight.clone()].concat()));
    assert_eq!(cells(&raster, "signal_red"), sorted([lane_cells.clone(), left.clone()].concat()));
    assert!(cells(&raster, "signal_yellow").is_empty());
    assert!(cells(&raster, "approach_stop").is_empty(), "a light is not a stop sign");
    assert_eq!(cells(&raster, "lane_connector"), sorted([straight, left].concat()));

    let off = [signal(0, "out_n", SignalColor::Off), signal(1, "out_w", SignalColor::Yellow)];
    let raster = MapRasterizer::new(&map).rasterize(&grid(), ego(), &MOUNT, &off).expect("valid grid");
    assert!(cells(&raster, "signal_green").is_empty() && cells(&raster, "signal_red").is_empty());
    assert_eq!(cells(&raster, "signal_yellow").len(), lane_cells.len() + 6 * 12);
}

#[test]
fn signal_colour_mapping() {
    let name = |c| signal_channel(c).map(|i| MAP_CHANNELS[i]);
    assert_eq!(name(SignalColor::Green), Some("signal_green"));
    assert_eq!(name(SignalColor::GreenMinor), Some("signal_green"));
    assert_eq!(name(SignalColor::Yellow), Some("signal_yellow"));
    assert_eq!(name(SignalColor::Red), Some("signal_red"));
    assert_eq!(name(SignalColor::RedYellow), Some("signal_red"));
    assert_eq!(name(SignalColor::Stop), Some("approach_stop"));
    assert_eq!(name(SignalColor::Off), None);
}

#[test]
fn wrong_buffer_length_is_an_error() {
    let mut out = vec![0u8; 5];
    let err = MapRasterizer::new(&stop_map()).rasterize_into(&grid(), ego(), &MOUNT, &[], &mut out);
    assert_eq!(err, Err(GridError::BufferLen { what: "map raster", got: 5, want: 17 * 40 * 120 }));
}

/// A 2 x 2 km Manhattan grid: roads every 100 m both ways, 4 lanes each (two per direction) in 100 m
/// pieces with 11-point centrelines, boundaries, a junction per crossing with an all-way stop line per
/// approach: 3 360 lanes, as many boundary and stop lines, 441 junctions.
fn manhattan() -> MapElements {
    let mut map = MapElements::default();
    for road in 0..=20 {
        let c = road as f64 * 100.0 - 1000.0;
        for piece in 0..20 {
            let a = piece as f64 * 100.0 - 1000.0 + 6.0;
            let b = a + 88.0;
            for lane_k in 0..4 {
                let (o0, o1) = (lane_k as f64 * 3.2 - 6.4, lane_k as f64 * 3.2 - 3.2);
                let along = |s: f64, o: f64, horizontal: bool| if horizontal { [s, c + o] } else { [c + o, s] };
                for horizontal in [true, false] {
                    let mid = 0.5 * (o0 + o1);
                    let line: Vec<Point2> =
                        (0..=10).map(|i| along(a + (b - a) * i as f64 / 10.0, mid, horizontal)).collect();
                    let mut poly: Vec<Point2> =
                        line.iter().map(|p| if horizontal { [p[0], c + o0] } else { [c + o0, p[1]] }).collect();
                    poly.extend(line.iter().rev().map(|p| if horizontal { [p[0], c + o1] } else { [c + o1, p[1]] }));
                    let id = format!("{road}_{piece}_{lane_k}_{horizontal}");
                    map.boundaries.push(scene::Boundary {
                        kind: [
                            BoundaryKind::RoadEdge,
                            BoundaryKind::SameDirection,
                            BoundaryKind::Opposing,
                            BoundaryKind::SameDirection,
                        ][lane_k],
                        points: vec![along(a, o0, horizontal), along(b, o0, horizontal)],
                    });
                    map.stop_lines.push(StopLine {
                        lane: id.clone(),
                        junction: "j".into(),
                        points: [along(b, o0, horizontal), along(b, o1, horizontal)],
                        control: StopControl::AllWayStop,
                    });
                    map.lanes.push(lane(&id, LaneKind::Driving, poly, line));
                }
            }
        }
        for k in 0..=20 {
            let d = k as f64 * 100.0 - 1000.0;
            map.junctions.push(Junction {
                id: format!("j{road}_{k}"),
                kind: JunctionKind::AllWayStop,
                polygon: rect(c - 6.4, d - 6.4, c + 6.4, d + 6.4),
            });
        }
    }
    map
}

/// Timing, not a check: `cargo test -p sensor_sim -j1 -- --ignored --nocapture raster_timing`.
#[test]
#[ignore]
fn raster_timing_on_a_city_map() {
    let map = manhattan();
    let start = std::time::Instant::now();
    let rasterizer = MapRasterizer::new(&map);
    let prepare_ms = start.elapsed().as_secs_f64() * 1e3;
    for grid in [BevGrid::cpu(), BevGrid::paper_hdl64()] {
        let mut out = vec![0u8; MAP_CHANNELS.len() * grid.ny() * grid.nx()];
        let best = (0..20)
            .map(|k| {
                let ego = Pose2::new(3.0 * k as f64, 1.0, 0.3);
                let start = std::time::Instant::now();
                let _ = rasterizer.rasterize_into(&grid, ego, &MOUNT, &[], &mut out);
                start.elapsed().as_secs_f64() * 1e3
            })
            .fold(f64::INFINITY, f64::min);
        let set: usize = out.iter().map(|&v| usize::from(v)).sum();
        println!(
            "map raster {:?}: {} lanes, {} boundaries, {} junctions (prepared once in {prepare_ms:.1} ms): {best:.2} ms, {set} cells set",
            [MAP_CHANNELS.len(), grid.ny(), grid.nx()],
            map.lanes.len(),
            map.boundaries.len(),
            map.junctions.len(),
        );
    }
}

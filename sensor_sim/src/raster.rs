//! The HD-map raster: one binary channel per map semantic on the BEV grid's x/y cells (the paper's 17
//! channels, following IntentNet: roads, lanes, intersections, crossings, traffic signs, traffic lights,
//! with yellow (opposing) and white (same-direction) markings apart).
//!
//! # Shapes
//! `[MAP_CHANNELS.len(), ny, nx]` `u8` (0 or 1), [`Tensor3`]'s order: row `iy` = 0 at `y_min_m`, column
//! `ix` = 0 at `x_min_m`, in the current LiDAR frame, the same cells as the BEV tensor's.
//!
//! # Drawing
//! Polygons cover the cells whose centres they contain (scanline, even-odd). Polylines (centrelines,
//! boundaries, stop lines) cover the cells whose centres are within half a cell of them: lines one cell wide.
//! Each element's world bounding box is computed once ([`MapRasterizer::new`]); per frame only the elements
//! overlapping the grid are transformed and drawn, each only over its own bounding box.

mod fill;

use std::collections::HashMap;

use scene::{BoundaryKind, LaneKind, MapElements, Point2, Pose2, SignalColor, SignalState, StopControl};

use crate::frames::EgoFromLidar;
use crate::grid::{BevGrid, GridError};
use crate::tensor::Tensor3;

/// The raster's channels, in order (dataset manifests record this list).
///
/// - `drivable`: driving and connector lane polygons and junction areas;
/// - `lane_driving`, `lane_connector` (junction-internal), `sidewalk_bike` (sidewalks and bicycle lanes);
/// - `crossing`: pedestrian crossings;
/// - `centerline`: centrelines of driving and connector lanes;
/// - `boundary_same_direction` (white), `boundary_opposing` (yellow), `boundary_road_edge`;
/// - `junction`: every junction area;
/// - `stop_line_all_way`, `stop_line_minor` (stop signs), `yield_line`: stop lines by their control;
/// - `approach_stop`: lanes that end at a stop sign (all-way or minor), and lanes whose signal shows SUMO's
///   `s` (stop, then go);
/// - `signal_green`, `signal_yellow`, `signal_red`: traffic-light-controlled lanes by the current state of
///   their links. Green and green-minor (permissive) are green; red and red-yellow are red (red-yellow still
///   means stop); off or blinking lights mark nothing. A link colours both its incoming lane and its
///   junction-internal connector, so an approach lane with a green straight and a red left link is in both
///   channels while each connector has one colour.
///
/// Traffic-light stop lines are not drawn as lines: the signal channels mark those lanes up to the line.
pub const MAP_CHANNELS: [&str; 17] = [
    "drivable",
    "lane_driving",
    "lane_connector",
    "sidewalk_bike",
    "crossing",
    "centerline",
    "boundary_same_direction",
    "boundary_opposing",
    "boundary_road_edge",
    "junction",
    "stop_line_all_way",
    "stop_line_minor",
    "yield_line",
    "approach_stop",
    "signal_green",
    "signal_yellow",
    "signal_red",
];

/// Index of a channel in [`MAP_CHANNELS`].
pub fn map_channel(name: &str) -> Option<usize> {
    MAP_CHANNELS.iter().position(|&c| c == name)
}

const DRIVABLE: u32 = 1 << 0;
const LANE_DRIVING: u32 = 1 << 1;
const LANE_CONNECTOR: u32 = 1 << 2;
const SIDEWALK_BIKE: u32 = 1 << 3;
const CROSSING: u32 = 1 << 4;
const CENTERLINE: u32 = 1 << 5;
const BOUNDARY_SAME: u32 = 1 << 6;
const BOUNDARY_OPPOSING: u32 = 1 << 7;
const BOUNDARY_EDGE: u32 = 1 << 8;
const JUNCTION: u32 = 1 << 9;
const STOP_ALL_WAY: u32 = 1 << 10;
const STOP_MINOR: u32 = 1 << 11;
const YIELD: u32 = 1 << 12;
const APPROACH_STOP: u32 = 1 << 13;
const SIGNAL_GREEN: u32 = 1 << 14;
const SIGNAL_YELLOW: u32 = 1 << 15;
const SIGNAL_RED: u32 = 1 << 16;

/// Polylines are drawn one cell wide: cells whose centre is within half a cell.
const LINE_RADIUS_CELLS: f64 = 0.5;

/// The channel (index into [`MAP_CHANNELS`]) a signal colour marks, `None` for a light that is off.
pub fn signal_channel(color: SignalColor) -> Option<usize> {
    let bit = match color {
        SignalColor::Green | SignalColor::GreenMinor => SIGNAL_GREEN,
        SignalColor::Yellow => SIGNAL_YELLOW,
        SignalColor::Red | SignalColor::RedYellow => SIGNAL_RED,
        SignalColor::Stop => APPROACH_STOP,
        SignalColor::Off => return None,
    };
    Some(bit.trailing_zeros() as usize)
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Geometry {
    Polygon,
    Polyline,
}

/// One drawable element: world points, world bounding box, its fixed channels.
#[derive(Debug, Clone)]
struct Shape {
    geometry: Geometry,
    points: Vec<Point2>,
    /// `[x_min, y_min, x_max, y_max]`, world metres.
    bounds: [f64; 4],
    channels: u32,
}

/// A map prepared for rasterizing many frames: shapes with bounds, and the lookups the signal channels need.
#[derive(Debug, Clone)]
pub struct MapRasterizer {
    shapes: Vec<Shape>,
    /// Lane id -> index of its polygon shape.
    lane_polygon: HashMap<String, usize>,
    /// From lane -> (to lane, polygon shape of the connector driven along).
    via_polygon: HashMap<String, Vec<(String, usize)>>,
}

impl MapRasterizer {
    /// Prepares `map`: sorts every element into its channels and bounds it.
    pub fn new(map: &MapElements) -> Self {
        let mut shapes = Vec::new();
        let mut lane_polygon = HashMap::new();
        let push = |shapes: &mut Vec<Shape>, geometry, points: &[Point2], channels| {
            shapes.push(Shape { geometry, points: points.to_vec(), bounds: bounds(points), channels });
            shapes.len() - 1
        };
        for lane in &map.lanes {
            let (area, line) = match lane.kind {
                LaneKind::Driving => (DRIVABLE | LANE_DRIVING, CENTERLINE),
                LaneKind::Connector => (DRIVABLE | LANE_CONNECTOR, CENTERLINE),
                LaneKind::Sidewalk | LaneKind::Bike => (SIDEWALK_BIKE, 0),
            };
            lane_polygon.insert(lane.id.clone(), push(&mut shapes, Geometry::Polygon, &lane.polygon, area));
            if line != 0 {
                push(&mut shapes, Geometry::Polyline, &lane.centerline, line);
            }
        }
        for boundary in &map.boundaries {
            let channels = match boundary.kind {
                BoundaryKind::SameDirection => BOUNDARY_SAME,
                BoundaryKind::Opposing => BOUNDARY_OPPOSING,
                BoundaryKind::RoadEdge => BOUNDARY_EDGE,
            };
            push(&mut shapes, Geometry::Polyline, &boundary.points, channels);
        }
        for junction in &map.junctions {
            push(&mut shapes, Geometry::Polygon, &junction.polygon, DRIVABLE | JUNCTION);
        }
        for crossing in &map.crossings {
            push(&mut shapes, Geometry::Polygon, &crossing.polygon, CROSSING);
        }
        for stop in &map.stop_lines {
            let (line, approach) = match stop.control {
                StopControl::AllWayStop => (STOP_ALL_WAY, APPROACH_STOP),
                StopControl::MinorStop => (STOP_MINOR, APPROACH_STOP),
                StopControl::Yield => (YIELD, 0),
                StopControl::TrafficLight { .. } => (0, 0),
            };
            if line != 0 {
                push(&mut shapes, Geometry::Polyline, &stop.points, line);
            }
            if let Some(&i) = lane_polygon.get(&stop.lane) {
                shapes[i].channels |= approach;
            }
        }
        let mut via_polygon: HashMap<String, Vec<(String, usize)>> = HashMap::new();
        for c in &map.connections {
            if let Some(&via) = c.via.as_ref().and_then(|v| lane_polygon.get(v)) {
                via_polygon.entry(c.from_lane.clone()).or_default().push((c.to_lane.clone(), via));
            }
        }
        Self { shapes, lane_polygon, via_polygon }
    }

    /// Rasterizes into a fresh tensor; see [`MapRasterizer::rasterize_into`].
    pub fn rasterize(
        &self,
        grid: &BevGrid,
        world_from_ego: Pose2,
        mount: &EgoFromLidar,
        signals: &[SignalState],
    ) -> Result<Tensor3<u8>, GridError> {
        grid.validate()?;
        let mut raster = Tensor3::filled([MAP_CHANNELS.len(), grid.ny(), grid.nx()], 0u8);
        self.rasterize_into(grid, world_from_ego, mount, signals, &mut raster.data)?;
        Ok(raster)
    }

    /// Rasterizes the map around an ego at `world_from_ego` (box centre) into `out` (cleared first), with
    /// the signal channels from the frame's `signals`.
    ///
    /// # Shapes
    /// `out`: `MAP_CHANNELS.len() * ny * nx` elements, the module's order.
    ///
    /// # Errors
    /// An invalid grid or `out` of the wrong length.
    pub fn rasterize_into(
        &self,
        grid: &BevGrid,
        world_from_ego: Pose2,
        mount: &EgoFromLidar,
        signals: &[SignalState],
        out: &mut [u8],
    ) -> Result<(), GridError> {
        grid.validate()?;
        let (nx, ny) = (grid.nx(), grid.ny());
        let plane = nx * ny;
        let want = MAP_CHANNELS.len() * plane;
        if out.len() != want {
            return Err(GridError::BufferLen { what: "map raster", got: out.len(), want });
        }
        out.fill(0);
        let mut dynamic = vec![0u32; self.shapes.len()];
        for signal in signals {
            let Some(channel) = signal_channel(signal.state) else { continue };
            let via = self.via_polygon.get(&signal.from_lane).into_iter().flatten();
            let via = via.filter(|(to, _)| *to == signal.to_lane).map(|(_, i)| i);
            for &i in self.lane_polygon.get(&signal.from_lane).into_iter().chain(via) {
                dynamic[i] |= 1 << channel;
            }
        }
        let world_from_lidar = mount.world_from_lidar(world_from_ego);
        let lidar_from_world = world_from_lidar.inverse();
        let view = grid_world_bounds(grid, &world_from_lidar);
        let inv = 1.0 / grid.voxel_xy_m;
        let (mut cells, mut xs) = (Vec::new(), Vec::new());
        for (shape, extra) in self.shapes.iter().zip(&dynamic) {
            let channels = shape.channels | extra;
            if channels == 0 || !overlaps(&shape.bounds, &view) {
                continue;
            }
            cells.clear();
            cells.extend(shape.points.iter().map(|p| {
                let [x, y] = lidar_from_world.apply(p[0], p[1]);
                [(x - grid.x_min_m) * inv, (y - grid.y_min_m) * inv]
            }));
            let mut set = |iy: usize, ix0: usize, ix1: usize| {
                let mut bits = channels;
                while bits != 0 {
                    let c = bits.trailing_zeros() as usize;
                    bits &= bits - 1;
                    let row = c * plane + iy * nx;
                    out[row + ix0..row + ix1].fill(1);
                }
            };
            match shape.geometry {
                Geometry::Polygon => fill::fill_polygon(&cells, nx, ny, &mut xs, &mut set),
                Geometry::Polyline => fill::stroke_polyline(&cells, LINE_RADIUS_CELLS, nx, ny, &mut set),
            }
        }
        Ok(())
    }
}

fn bounds(points: &[Point2]) -> [f64; 4] {
    points.iter().fold([f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY], |b, p| {
        [b[0].min(p[0]), b[1].min(p[1]), b[2].max(p[0]), b[3].max(p[1])]
    })
}

/// World bounding box of the grid rectangle, widened by a cell so that lines along its edge are kept.
fn grid_world_bounds(grid: &BevGrid, world_from_lidar: &crate::frames::Rigid2) -> [f64; 4] {
    let m = grid.voxel_xy_m;
    let corners = [
        world_from_lidar.apply(grid.x_min_m - m, grid.y_min_m - m),
        world_from_lidar.apply(grid.x_max_m + m, grid.y_min_m - m),
        world_from_lidar.apply(grid.x_max_m + m, grid.y_max_m + m),
        world_from_lidar.apply(grid.x_min_m - m, grid.y_max_m + m),
    ];
    bounds(&corners)
}

fn overlaps(a: &[f64; 4], b: &[f64; 4]) -> bool {
    a[0] <= b[2] && b[0] <= a[2] && a[1] <= b[3] && b[1] <= a[3]
}

#[cfg(test)]
mod tests;

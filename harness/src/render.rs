//! Bird's-eye-view PNG rendering of one scene frame over its HD map, north up, for looking at runs by eye.
//!
//! Drawn back to front: background, junctions, lanes by kind, crossings, lane boundaries, stop lines
//! (traffic-light ones in the current colour of each of their links), actors, the ego, ids, then the
//! title, legend, north arrow and scale bar. The palette follows the light map colours of the SpAGNN
//! paper's figures, so that the road users stand out. Geometry with non-finite or absurdly distant
//! coordinates is skipped, not drawn, so that a broken frame still renders.

use std::collections::HashMap;

use scene::{
    ActorClass, BoundaryKind, Crossing, Lane, LaneKind, MapElements, OrientedBox, Point2, SceneFrame, SignalColor,
    StopControl, StopLine,
};
use tiny_skia::{
    Color, FillRule, LineCap, Mask, Paint, Path, PathBuilder, Pixmap, Rect, Stroke, StrokeDash, Transform,
};

use super::font::{GLYPH_H, draw_text, text_width};

/// How to frame and annotate the picture.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderOptions {
    /// Image width, pixels.
    pub width_px: u32,
    /// Image height, pixels.
    pub height_px: u32,
    /// Ground resolution, metres per pixel along both axes.
    pub metres_per_px: f64,
    /// World point at the image centre; `None` centres the ego.
    pub center: Option<[f64; 2]>,
    /// Whether to write each actor's id next to its box.
    pub show_ids: bool,
}

impl Default for RenderOptions {
    /// 1000 x 1000 px at 0.12 m/px (a 120 m square around the ego), with ids.
    fn default() -> Self {
        Self { width_px: 1000, height_px: 1000, metres_per_px: 0.12, center: None, show_ids: true }
    }
}

/// Largest image side accepted: keeps one picture's pixel buffer at 1 GiB or less.
pub const MAX_SIDE_PX: u32 = 16_384;

/// Why no picture could be made.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// A side is zero or larger than [`MAX_SIDE_PX`].
    #[error("image size {width}x{height} px is not drawable: each side must be 1 to {MAX_SIDE_PX} px")]
    BadSize {
        /// Requested width, pixels.
        width: u32,
        /// Requested height, pixels.
        height: u32,
    },
    /// `metres_per_px` is zero, negative or not finite.
    #[error("metres per pixel must be finite and positive, got {0}")]
    BadScale(f64),
    /// An explicit `center` is not finite.
    #[error("image centre must be finite, got {0:?}")]
    BadCenter([f64; 2]),
    /// The PNG encoder failed.
    #[error("PNG encoding failed: {0}")]
    Encode(String),
}

/// Renders `frame` over `map` as seen from above, and returns the PNG file's bytes.
pub fn render_scene(map: &MapElements, frame: &SceneFrame, opts: &RenderOptions) -> Result<Vec<u8>, RenderError> {
    render_pixmap(map, frame, opts, None)?.encode_png().map_err(|e| RenderError::Encode(e.to_string()))
}

/// One forecast step's 1-sigma ellipse: mean, standard deviations, correlation (world frame), time.
#[derive(Debug, Clone, Copy)]
pub struct ForecastEllipse {
    /// Mean x, metres.
    pub x: f64,
    /// Mean y, metres.
    pub y: f64,
    /// Standard deviation along world x, metres.
    pub sigma_x: f64,
    /// Standard deviation along world y, metres.
    pub sigma_y: f64,
    /// Correlation.
    pub rho: f64,
    /// Seconds ahead (colours it from blue at 0 s to pink at 3 s).
    pub t: f64,
}

/// What a run's picture adds to the scene, as in the paper's figures: LiDAR points, detections with their
/// forecasts; ground truth is drawn in grey.
#[derive(Debug, Clone, Copy)]
pub struct ForecastOverlay<'a> {
    /// LiDAR returns above the ground, world x, y.
    pub points: &'a [[f64; 2]],
    /// Detection boxes and their forecast ellipses.
    pub detections: &'a [(OrientedBox, Vec<ForecastEllipse>)],
    /// The forecast-aware ego's planned boxes (`--ego yield`) and whether it is yielding (braking or holding
    /// back for a forecast).
    pub ego_plan: Option<(&'a [OrientedBox], bool)>,
}

/// [`render_scene`] with the run's overlay; returns the pixmap (for PNG or GIF frames).
pub fn render_forecast(map: &MapElements, frame: &SceneFrame, opts: &RenderOptions, overlay: &ForecastOverlay) -> Result<Pixmap, RenderError> {
    render_pixmap(map, frame, opts, Some(overlay))
}

fn render_pixmap(map: &MapElements, frame: &SceneFrame, opts: &RenderOptions, overlay: Option<&ForecastOverlay>) -> Result<Pixmap, RenderError> {
    let view = view_for(map, frame, opts)?;
    let mut pixmap = Pixmap::new(opts.width_px, opts.height_px)
        .ok_or(RenderError::BadSize { width: opts.width_px, height: opts.height_px })?;
    pixmap.fill(colour(BACKGROUND));
    draw_map(&mut pixmap, &view, map, &signal_states(frame));
    match overlay {
        None => draw_road_users(&mut pixmap, &view, frame, opts.show_ids),
        Some(o) => draw_forecast_overlay(&mut pixmap, &view, frame, o),
    }
    draw_overlay(&mut pixmap, &view, frame);
    Ok(pixmap)
}

const GROUND_TRUTH: Rgb = [170, 170, 176];
const POINT: Rgb = [60, 64, 72];
const DETECTION: Rgb = [20, 60, 160];
const FORECAST_START: Rgb = [40, 90, 230];
const FORECAST_END: Rgb = [235, 60, 180];
const PLAN_FREE: Rgb = [30, 150, 70];
const PLAN_YIELDING: Rgb = [235, 130, 20];

/// Ground truth in grey, points, forecast ellipses from blue (now) to pink (3 s), detection outlines, the ego.
fn draw_forecast_overlay(pixmap: &mut Pixmap, view: &View, frame: &SceneFrame, o: &ForecastOverlay) {
    for actor in &frame.actors {
        draw_road_user(pixmap, view, &actor.bbox, GROUND_TRUTH, actor.class == ActorClass::Pedestrian);
    }
    let (w, h) = (pixmap.width() as f32, pixmap.height() as f32);
    for p in o.points {
        if let Some((x, y)) = view.px(*p).filter(|&(x, y)| x >= 1.0 && y >= 1.0 && x < w - 1.0 && y < h - 1.0) {
            fill_rect(pixmap, x - 1.25, y - 1.25, 2.5, 2.5, POINT, 230);
        }
    }
    for (det, ellipses) in o.detections {
        for e in ellipses {
            let u = (e.t / 3.0).clamp(0.0, 1.0) as f32;
            let c = [0, 1, 2].map(|k| (f32::from(FORECAST_START[k]) * (1.0 - u) + f32::from(FORECAST_END[k]) * u) as u8);
            if let Some(path) = ellipse_path(view, e) {
                pixmap.stroke_path(&path, &paint(c, 170), &Stroke { width: 1.2, ..Stroke::default() }, Transform::identity(), None);
            }
        }
        let corners = det.corners();
        let mut b = PathBuilder::new();
        for (i, c) in corners.iter().enumerate() {
            let Some((x, y)) = view.px(*c) else { continue };
            if i == 0 { b.move_to(x, y) } else { b.line_to(x, y) }
        }
        b.close();
        if let Some(path) = b.finish() {
            stroke(pixmap, &path, DETECTION, 1.5, None);
        }
    }
    if let Some((boxes, yielding)) = o.ego_plan {
        let c = if yielding { PLAN_YIELDING } else { PLAN_FREE };
        for b in boxes {
            let mut pb = PathBuilder::new();
            for (i, p) in b.corners().iter().enumerate() {
                let Some((x, y)) = view.px(*p) else { continue };
                if i == 0 { pb.move_to(x, y) } else { pb.line_to(x, y) }
            }
            pb.close();
            if let Some(path) = pb.finish() {
                stroke(pixmap, &path, c, 1.2, None);
            }
        }
    }
    if let Some(sb) = draw_road_user(pixmap, view, &frame.ego.bbox(), EGO, false)
        && let Some(path) = sb.outline()
    {
        stroke(pixmap, &path, darker(EGO, 0.45), 2.0, None);
    }
}

/// The 1-sigma ellipse of a bivariate Gaussian as a closed path (eigen-axes of its covariance).
fn ellipse_path(view: &View, e: &ForecastEllipse) -> Option<Path> {
    let (a, d, b) = (e.sigma_x * e.sigma_x, e.sigma_y * e.sigma_y, e.rho * e.sigma_x * e.sigma_y);
    let half_trace = (a + d) / 2.0;
    let disc = (((a - d) / 2.0).powi(2) + b * b).sqrt();
    let (l1, l2) = ((half_trace + disc).max(0.0).sqrt(), (half_trace - disc).max(0.0).sqrt());
    let angle = 0.5 * (2.0 * b).atan2(a - d);
    let (s, c) = angle.sin_cos();
    let mut pb = PathBuilder::new();
    for k in 0..=24 {
        let th = f64::from(k) / 24.0 * std::f64::consts::TAU;
        let (u, v) = (l1 * th.cos(), l2 * th.sin());
        let (x, y) = view.px([e.x + c * u - s * v, e.y + s * u + c * v])?;
        if k == 0 { pb.move_to(x, y) } else { pb.line_to(x, y) }
    }
    pb.close();
    pb.finish()
}

/// Options that show the whole map: the bounding box of lane and junction outlines plus a 5 % margin on
/// each side, ids on. An empty map gets the default scale centred on the ego.
pub fn fit_map(map: &MapElements, width_px: u32, height_px: u32) -> RenderOptions {
    let base = RenderOptions { width_px, height_px, ..RenderOptions::default() };
    let Some(bounds) = map_bounds(map) else { return base };
    let [w, h] = bounds.size();
    let mpp = (w / f64::from(width_px.max(1))).max(h / f64::from(height_px.max(1))) * FIT_MARGIN;
    // A map that is a single point has no extent to fit; keep the default scale there.
    let metres_per_px = if mpp.is_finite() && mpp > 0.0 { mpp } else { base.metres_per_px };
    RenderOptions { metres_per_px, center: Some(bounds.center()), ..base }
}

/// Scale factor that turns the map's extent into the view's: 5 % margin on each side.
const FIT_MARGIN: f64 = 1.1;

// ---- Palette -------------------------------------------------------------------------------------

type Rgb = [u8; 3];

const BACKGROUND: Rgb = [250, 250, 248];
const JUNCTION: Rgb = [214, 216, 222];
const LANE_DRIVING: Rgb = [196, 207, 224];
const LANE_CONNECTOR: Rgb = [209, 218, 232];
const LANE_SIDEWALK: Rgb = [238, 227, 206];
const LANE_BIKE: Rgb = [200, 228, 196];
const CROSSING_BASE: Rgb = [176, 180, 190];
const CROSSING_STRIPE: Rgb = [255, 255, 255];
const LINE_SAME_DIRECTION: Rgb = [252, 252, 252];
const LINE_OPPOSING: Rgb = [236, 164, 24];
const LINE_ROAD_EDGE: Rgb = [92, 96, 106];
const STOP_SIGN: Rgb = [214, 38, 38];
const STOP_YIELD: Rgb = [242, 140, 24];
const SIGNAL_GREEN: Rgb = [30, 168, 64];
const SIGNAL_GREEN_MINOR: Rgb = [130, 204, 96];
const SIGNAL_YELLOW: Rgb = [240, 200, 0];
const SIGNAL_RED_YELLOW: Rgb = [244, 120, 0];
const SIGNAL_RED: Rgb = [214, 38, 38];
const SIGNAL_OFF: Rgb = [130, 130, 136];
const CAR: Rgb = [58, 110, 200];
const HEAVY: Rgb = [26, 50, 118];
const MOTORCYCLE: Rgb = [130, 76, 190];
const BICYCLE: Rgb = [226, 110, 20];
const PEDESTRIAN: Rgb = [212, 50, 120];
const OTHER_ACTOR: Rgb = [112, 112, 120];
const EGO: Rgb = [0, 168, 142];
const TEXT: Rgb = [32, 34, 42];
const PANEL: Rgb = [255, 255, 255];

fn colour([r, g, b]: Rgb) -> Color {
    Color::from_rgba8(r, g, b, 255)
}

/// `c` scaled towards black by `f` (0 = unchanged, 1 = black): outlines one shade darker than fills.
fn darker(c: Rgb, f: f32) -> Rgb {
    c.map(|v| (f32::from(v) * (1.0 - f)).round() as u8)
}

fn lane_colour(kind: LaneKind) -> Rgb {
    match kind {
        LaneKind::Driving => LANE_DRIVING,
        LaneKind::Connector => LANE_CONNECTOR,
        LaneKind::Sidewalk => LANE_SIDEWALK,
        LaneKind::Bike => LANE_BIKE,
    }
}

fn actor_colour(class: ActorClass) -> Rgb {
    match class {
        ActorClass::Car => CAR,
        ActorClass::Truck | ActorClass::Bus => HEAVY,
        ActorClass::Motorcycle => MOTORCYCLE,
        ActorClass::Bicycle => BICYCLE,
        ActorClass::Pedestrian => PEDESTRIAN,
        ActorClass::Other => OTHER_ACTOR,
    }
}

fn signal_colour(state: SignalColor) -> Rgb {
    match state {
        SignalColor::Green => SIGNAL_GREEN,
        SignalColor::GreenMinor => SIGNAL_GREEN_MINOR,
        SignalColor::Yellow => SIGNAL_YELLOW,
        SignalColor::RedYellow => SIGNAL_RED_YELLOW,
        SignalColor::Red | SignalColor::Stop => SIGNAL_RED,
        SignalColor::Off => SIGNAL_OFF,
    }
}

// ---- World to image ------------------------------------------------------------------------------

/// Points farther than this many pixels from the image are dropped: they cannot be seen, and f32 pixel
/// coordinates lose the precision tiny-skia needs there.
const FAR_PX: f64 = 1.0e6;

/// The world-to-image mapping: north up, `metres_per_px` metres per pixel, `center` at the image centre.
#[derive(Debug, Clone, Copy)]
struct View {
    center: Point2,
    metres_per_px: f64,
    half_w: f64,
    half_h: f64,
}

impl View {
    /// Image position of world point `p`; `None` where it is non-finite or absurdly far away.
    fn px(&self, p: Point2) -> Option<(f32, f32)> {
        // In f64 until the end, so that large world coordinates (UTM-like) keep their precision.
        let x = self.half_w + (p[0] - self.center[0]) / self.metres_per_px;
        // Image rows grow downwards while world y grows northwards.
        let y = self.half_h - (p[1] - self.center[1]) / self.metres_per_px;
        // `abs() < FAR_PX` is false for NaN too.
        (x.abs() < FAR_PX && y.abs() < FAR_PX).then_some((x as f32, y as f32))
    }

    /// A world length in pixels.
    fn len(&self, metres: f64) -> f32 {
        (metres / self.metres_per_px) as f32
    }
}

fn view_for(map: &MapElements, frame: &SceneFrame, opts: &RenderOptions) -> Result<View, RenderError> {
    let (width, height) = (opts.width_px, opts.height_px);
    if width == 0 || height == 0 || width > MAX_SIDE_PX || height > MAX_SIDE_PX {
        return Err(RenderError::BadSize { width, height });
    }
    let metres_per_px = opts.metres_per_px;
    if !(metres_per_px.is_finite() && metres_per_px > 0.0) {
        return Err(RenderError::BadScale(metres_per_px));
    }
    let ego = [frame.ego.x, frame.ego.y];
    let center = match opts.center {
        Some(c) if is_finite(c) => c,
        Some(c) => return Err(RenderError::BadCenter(c)),
        None if is_finite(ego) => ego,
        // A frame whose ego went non-finite is still worth a look: fall back to the map's middle.
        None => map_bounds(map).map_or([0.0, 0.0], |b| b.center()),
    };
    Ok(View { center, metres_per_px, half_w: f64::from(width) / 2.0, half_h: f64::from(height) / 2.0 })
}

fn is_finite(p: Point2) -> bool {
    p[0].is_finite() && p[1].is_finite()
}

/// An axis-aligned box in the world frame.
#[derive(Debug, Clone, Copy)]
struct Bounds {
    min: Point2,
    max: Point2,
}

impl Bounds {
    fn center(&self) -> Point2 {
        [(self.min[0] + self.max[0]) / 2.0, (self.min[1] + self.max[1]) / 2.0]
    }

    fn size(&self) -> [f64; 2] {
        [self.max[0] - self.min[0], self.max[1] - self.min[1]]
    }
}

/// Bounding box of the finite points of lane outlines, centrelines and junction outlines.
fn map_bounds(map: &MapElements) -> Option<Bounds> {
    let lanes = map.lanes.iter().flat_map(|l| l.polygon.iter().chain(&l.centerline));
    let junctions = map.junctions.iter().flat_map(|j| &j.polygon);
    lanes.chain(junctions).copied().filter(|p| is_finite(*p)).fold(None, |acc: Option<Bounds>, p| {
        Some(match acc {
            None => Bounds { min: p, max: p },
            Some(b) => {
                Bounds { min: [b.min[0].min(p[0]), b.min[1].min(p[1])], max: [b.max[0].max(p[0]), b.max[1].max(p[1])] }
            }
        })
    })
}

// ---- Paths and paint -----------------------------------------------------------------------------

/// A closed outline; `None` with fewer than three points or any unusable one, since an outline with a
/// vertex missing would be a different shape.
fn polygon(view: &View, points: &[Point2]) -> Option<Path> {
    if points.len() < 3 {
        return None;
    }
    let mut b = PathBuilder::new();
    for (i, p) in points.iter().enumerate() {
        let (x, y) = view.px(*p)?;
        if i == 0 { b.move_to(x, y) } else { b.line_to(x, y) }
    }
    b.close();
    b.finish()
}

/// An open polyline; an unusable point breaks it, and the runs either side are still drawn.
fn polyline(view: &View, points: &[Point2]) -> Option<Path> {
    let mut b = PathBuilder::new();
    let mut pen_down = false;
    for p in points {
        match view.px(*p) {
            Some((x, y)) if pen_down => b.line_to(x, y),
            Some((x, y)) => {
                b.move_to(x, y);
                pen_down = true;
            }
            None => pen_down = false,
        }
    }
    b.finish()
}

fn segment(from: (f32, f32), to: (f32, f32)) -> Option<Path> {
    let mut b = PathBuilder::new();
    b.move_to(from.0, from.1);
    b.line_to(to.0, to.1);
    b.finish()
}

fn paint(c: Rgb, alpha: u8) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color_rgba8(c[0], c[1], c[2], alpha);
    p.anti_alias = true;
    p
}

fn fill(pixmap: &mut Pixmap, path: &Path, c: Rgb) {
    pixmap.fill_path(path, &paint(c, 255), FillRule::Winding, Transform::identity(), None);
}

fn fill_rect(pixmap: &mut Pixmap, x: f32, y: f32, w: f32, h: f32, c: Rgb, alpha: u8) {
    if let Some(rect) = Rect::from_xywh(x, y, w, h) {
        pixmap.fill_rect(rect, &paint(c, alpha), Transform::identity(), None);
    }
}

fn stroke(pixmap: &mut Pixmap, path: &Path, c: Rgb, width: f32, dash: Option<StrokeDash>) {
    let s = Stroke { width, line_cap: LineCap::Butt, dash, ..Stroke::default() };
    pixmap.stroke_path(path, &paint(c, 255), &s, Transform::identity(), None);
}

/// A line's look: world width with a floor in pixels (so that zoomed-out lines stay visible), and an
/// optional dash pattern in metres.
struct LineStyle {
    colour: Rgb,
    width_m: f64,
    min_px: f32,
    dash_m: Option<(f64, f64)>,
}

fn stroke_styled(pixmap: &mut Pixmap, view: &View, path: &Path, style: &LineStyle) {
    let width = view.len(style.width_m).max(style.min_px);
    // Dashes shorter than a couple of pixels would read as a faint solid line; draw them solid instead.
    let dash = style.dash_m.and_then(|(on, off)| {
        let (on, off) = (view.len(on), view.len(off));
        if on >= 2.0 { StrokeDash::new(vec![on, off], 0.0) } else { None }
    });
    stroke(pixmap, path, style.colour, width, dash);
}

// ---- Map -----------------------------------------------------------------------------------------

/// Current colour of each traffic-light link, by (tls, link index).
fn signal_states(frame: &SceneFrame) -> HashMap<(&str, u32), SignalColor> {
    frame.signals.iter().map(|s| ((s.tls.as_str(), s.link), s.state)).collect()
}

fn draw_map(pixmap: &mut Pixmap, view: &View, map: &MapElements, signals: &HashMap<(&str, u32), SignalColor>) {
    for junction in &map.junctions {
        if let Some(path) = polygon(view, &junction.polygon) {
            fill(pixmap, &path, JUNCTION);
        }
    }
    draw_lanes(pixmap, view, &map.lanes);
    draw_crossings(pixmap, view, &map.crossings);
    for boundary in &map.boundaries {
        if let Some(path) = polyline(view, &boundary.points) {
            stroke_styled(pixmap, view, &path, &boundary_style(boundary.kind));
        }
    }
    for stop_line in &map.stop_lines {
        draw_stop_line(pixmap, view, stop_line, signals);
    }
}

/// Walkways first, then roads, then junction connectors on top, so that overlaps favour the carriageway.
fn lane_layer(kind: LaneKind) -> u8 {
    match kind {
        LaneKind::Sidewalk => 0,
        LaneKind::Bike => 1,
        LaneKind::Driving => 2,
        LaneKind::Connector => 3,
    }
}

fn draw_lanes(pixmap: &mut Pixmap, view: &View, lanes: &[Lane]) {
    let mut ordered: Vec<&Lane> = lanes.iter().collect();
    ordered.sort_by_key(|lane| lane_layer(lane.kind));
    for lane in ordered {
        let c = lane_colour(lane.kind);
        if let Some(path) = polygon(view, &lane.polygon) {
            fill(pixmap, &path, c);
        } else if let Some(path) = polyline(view, &lane.centerline) {
            // No usable outline: the centreline swept by the lane's width is the next best shape.
            let style = LineStyle { colour: c, width_m: lane.width, min_px: 1.0, dash_m: None };
            stroke_styled(pixmap, view, &path, &style);
        }
    }
}

fn boundary_style(kind: BoundaryKind) -> LineStyle {
    match kind {
        BoundaryKind::SameDirection => {
            LineStyle { colour: LINE_SAME_DIRECTION, width_m: 0.15, min_px: 1.2, dash_m: Some((3.0, 4.5)) }
        }
        BoundaryKind::Opposing => LineStyle { colour: LINE_OPPOSING, width_m: 0.25, min_px: 1.6, dash_m: None },
        BoundaryKind::RoadEdge => LineStyle { colour: LINE_ROAD_EDGE, width_m: 0.15, min_px: 1.2, dash_m: None },
    }
}

/// Zebra stripes repeat every this many metres, half white, half grey.
const ZEBRA_PERIOD_M: f64 = 1.0;

fn draw_crossings(pixmap: &mut Pixmap, view: &View, crossings: &[Crossing]) {
    // One clip mask serves every crossing: it is cleared and refilled for each.
    let mut mask = None;
    for crossing in crossings {
        let Some(outline) = polygon(view, &crossing.polygon) else { continue };
        fill(pixmap, &outline, CROSSING_BASE);
        if !on_screen(pixmap, outline.bounds()) {
            continue;
        }
        if mask.is_none() {
            mask = Mask::new(pixmap.width(), pixmap.height());
        }
        if let Some(mask) = mask.as_mut() {
            mask.clear();
            mask.fill_path(&outline, FillRule::Winding, true, Transform::identity());
            draw_zebra(pixmap, view, &crossing.polygon, mask);
        }
    }
}

fn on_screen(pixmap: &Pixmap, r: Rect) -> bool {
    r.right() >= 0.0 && r.bottom() >= 0.0 && r.left() <= pixmap.width() as f32 && r.top() <= pixmap.height() as f32
}

/// Stripes across the crossing's longest edge (the walking direction for a usual crossing), clipped to
/// its outline by `mask`. Drawn as one wide dashed stroke along that edge: each dash is one stripe.
fn draw_zebra(pixmap: &mut Pixmap, view: &View, outline: &[Point2], mask: &Mask) {
    let period = view.len(ZEBRA_PERIOD_M);
    // Below a few pixels the stripes would blur into grey anyway.
    if period < 4.0 {
        return;
    }
    let pts: Vec<(f32, f32)> = outline.iter().filter_map(|p| view.px(*p)).collect();
    let Some((along, across)) = longest_edge_axes(&pts) else { return };
    let project = |axis: (f32, f32)| {
        let dots = pts.iter().map(|p| p.0 * axis.0 + p.1 * axis.1);
        dots.fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), d| (lo.min(d), hi.max(d)))
    };
    let ((s0, s1), (t0, t1)) = (project(along), project(across));
    let t_mid = (t0 + t1) / 2.0;
    let at = |s: f32| (along.0 * s + across.0 * t_mid, along.1 * s + across.1 * t_mid);
    let Some(line) = segment(at(s0), at(s1)) else { return };
    let Some(dash) = StrokeDash::new(vec![period / 2.0, period / 2.0], 0.0) else { return };
    let s = Stroke { width: t1 - t0, line_cap: LineCap::Butt, dash: Some(dash), ..Stroke::default() };
    pixmap.stroke_path(&line, &paint(CROSSING_STRIPE, 255), &s, Transform::identity(), Some(mask));
}

/// Unit vectors along and across the longest edge of a closed outline.
fn longest_edge_axes(pts: &[(f32, f32)]) -> Option<((f32, f32), (f32, f32))> {
    let edges = pts.iter().zip(pts.iter().cycle().skip(1)).map(|(a, b)| (b.0 - a.0, b.1 - a.1));
    let (dx, dy) = edges.max_by(|a, b| a.0.hypot(a.1).total_cmp(&b.0.hypot(b.1)))?;
    let len = dx.hypot(dy);
    (len > 0.0).then(|| ((dx / len, dy / len), (-dy / len, dx / len)))
}

/// Stop lines are thick, 0.5 m with a 3 px floor.
const STOP_WIDTH_M: f64 = 0.5;

fn draw_stop_line(pixmap: &mut Pixmap, view: &View, line: &StopLine, signals: &HashMap<(&str, u32), SignalColor>) {
    let (Some(left), Some(right)) = (view.px(line.points[0]), view.px(line.points[1])) else { return };
    let thick = view.len(STOP_WIDTH_M).max(3.0);
    let colour = match &line.control {
        StopControl::AllWayStop | StopControl::MinorStop => STOP_SIGN,
        StopControl::Yield => STOP_YIELD,
        StopControl::TrafficLight { tls, links } => {
            draw_signal_line(pixmap, (left, right), thick, tls, links, signals);
            return;
        }
    };
    if let Some(path) = segment(left, right) {
        stroke(pixmap, &path, colour, thick, None);
    }
}

/// A traffic-light stop line split into one piece per link, in link order from its left end, each in
/// that link's current colour (grey where the frame has no state for it), so that a red left turn next to
/// a green straight-on shows as such.
fn draw_signal_line(
    pixmap: &mut Pixmap,
    (left, right): ((f32, f32), (f32, f32)),
    width: f32,
    tls: &str,
    links: &[u32],
    signals: &HashMap<(&str, u32), SignalColor>,
) {
    let pieces = links.len().max(1);
    let lerp = |f: f32| (left.0 + (right.0 - left.0) * f, left.1 + (right.1 - left.1) * f);
    for i in 0..pieces {
        let state = links.get(i).and_then(|link| signals.get(&(tls, *link)));
        let c = state.map_or(SIGNAL_OFF, |s| signal_colour(*s));
        let (f0, f1) = (i as f32 / pieces as f32, (i + 1) as f32 / pieces as f32);
        if let Some(path) = segment(lerp(f0), lerp(f1)) {
            stroke(pixmap, &path, c, width, None);
        }
    }
}

// ---- Road users ----------------------------------------------------------------------------------

/// Boxes keep at least this size in pixels, so that zoomed-out views still show every road user.
const MIN_BOX_PX: f32 = 4.0;
/// Pedestrians are discs at least this radius in pixels.
const MIN_DISC_PX: f32 = 4.0;

/// An oriented box in image space: centre, unit heading and half extents, all in pixels.
struct ScreenBox {
    c: (f32, f32),
    dir: (f32, f32),
    half_len: f32,
    half_wid: f32,
}

impl ScreenBox {
    fn new(view: &View, b: &OrientedBox) -> Option<Self> {
        if !(b.heading.is_finite() && b.length.is_finite() && b.width.is_finite()) {
            return None;
        }
        let c = view.px([b.x, b.y])?;
        let (sin, cos) = b.heading.sin_cos();
        // Image y points south, so the heading's y component flips.
        let dir = (cos as f32, -sin as f32);
        let half_len = view.len(b.length.abs()).max(MIN_BOX_PX) / 2.0;
        let half_wid = view.len(b.width.abs()).max(MIN_BOX_PX) / 2.0;
        Some(Self { c, dir, half_len, half_wid })
    }

    /// The image point `u` pixels ahead of the centre and `v` pixels to its left.
    fn at(&self, u: f32, v: f32) -> (f32, f32) {
        // Left of heading (x, y) in image space, where y points down, is (y, -x).
        (self.c.0 + self.dir.0 * u + self.dir.1 * v, self.c.1 + self.dir.1 * u - self.dir.0 * v)
    }

    fn corners(&self) -> [(f32, f32); 4] {
        let (l, w) = (self.half_len, self.half_wid);
        [self.at(l, w), self.at(-l, w), self.at(-l, -w), self.at(l, -w)]
    }

    fn outline(&self) -> Option<Path> {
        closed(&self.corners())
    }

    /// A triangle pointing forward in the front part of the box; the centre stays in the body colour.
    fn arrow(&self) -> Option<Path> {
        let (l, w) = (self.half_len, self.half_wid);
        closed(&[self.at(l * 0.9, 0.0), self.at(l * 0.3, w * 0.6), self.at(l * 0.3, -w * 0.6)])
    }

    fn centre_inside(&self, pixmap: &Pixmap) -> bool {
        let (x, y) = self.c;
        (0.0..pixmap.width() as f32).contains(&x) && (0.0..pixmap.height() as f32).contains(&y)
    }

    /// Top-right corner of the box's image-space bounding box, where its label goes.
    fn label_anchor(&self) -> (f32, f32) {
        let cs = self.corners();
        let right = cs.iter().map(|p| p.0).fold(f32::NEG_INFINITY, f32::max);
        let top = cs.iter().map(|p| p.1).fold(f32::INFINITY, f32::min);
        (right, top)
    }
}

fn closed(pts: &[(f32, f32)]) -> Option<Path> {
    let (first, rest) = pts.split_first()?;
    let mut b = PathBuilder::new();
    b.move_to(first.0, first.1);
    for p in rest {
        b.line_to(p.0, p.1);
    }
    b.close();
    b.finish()
}

fn draw_road_users(pixmap: &mut Pixmap, view: &View, frame: &SceneFrame, show_ids: bool) {
    let mut labels = Vec::new();
    for actor in &frame.actors {
        let disc = actor.class == ActorClass::Pedestrian;
        let drawn = draw_road_user(pixmap, view, &actor.bbox, actor_colour(actor.class), disc);
        // A road user whose centre is off the picture gets no label: it would float beside nothing.
        if let Some(sb) = drawn.filter(|sb| sb.centre_inside(pixmap)) {
            labels.push((sb.label_anchor(), actor.id.as_str()));
        }
    }
    // Labels after every box, so that no box covers a label.
    if show_ids {
        for (anchor, text) in labels {
            draw_label(pixmap, anchor, text);
        }
    }
    // The ego last, with a thicker outline, so that neither boxes nor labels hide it.
    if let Some(sb) = draw_road_user(pixmap, view, &frame.ego.bbox(), EGO, false) {
        if let Some(path) = sb.outline() {
            stroke(pixmap, &path, darker(EGO, 0.45), 2.0, None);
        }
        if show_ids {
            draw_label(pixmap, sb.label_anchor(), "ego");
        }
    }
}

/// Draws one road user as a filled box (or disc) with a darker outline and a forward arrow.
fn draw_road_user(pixmap: &mut Pixmap, view: &View, b: &OrientedBox, c: Rgb, disc: bool) -> Option<ScreenBox> {
    let mut sb = ScreenBox::new(view, b)?;
    let body = if disc {
        let r = sb.half_len.max(sb.half_wid).max(MIN_DISC_PX);
        (sb.half_len, sb.half_wid) = (r, r);
        PathBuilder::from_circle(sb.c.0, sb.c.1, r)?
    } else {
        sb.outline()?
    };
    fill(pixmap, &body, c);
    stroke(pixmap, &body, darker(c, 0.4), 1.0, None);
    if let Some(arrow) = sb.arrow() {
        pixmap.fill_path(&arrow, &paint(PANEL, 210), FillRule::Winding, Transform::identity(), None);
    }
    Some(sb)
}

/// Scale of id labels: one font pixel per image pixel keeps them out of the way of neighbouring boxes.
const LABEL_SCALE: f32 = 1.0;

/// Text just above and right of `anchor`, on a translucent white patch so that it reads on any colour.
fn draw_label(pixmap: &mut Pixmap, anchor: (f32, f32), text: &str) {
    let (w, h) = (text_width(text, LABEL_SCALE), GLYPH_H * LABEL_SCALE);
    if w == 0.0 {
        return;
    }
    // Kept inside the image, so that a road user at the border still shows its whole id.
    let x = (anchor.0 + 2.0).min(pixmap.width() as f32 - w - 2.0).max(1.0);
    let y = (anchor.1 - h - 1.0).min(pixmap.height() as f32 - h - 2.0).max(1.0);
    fill_rect(pixmap, x - 1.0, y - 1.0, w + 2.0, h + 2.0, PANEL, 200);
    draw_text(pixmap, x, y, text, LABEL_SCALE, colour(TEXT));
}

// ---- Title, legend, north arrow, scale bar -------------------------------------------------------

const MARGIN: f32 = 10.0;
const TITLE_SCALE: f32 = 2.0;
const LEGEND_SCALE: f32 = 1.0;
const LEGEND_ROW: f32 = 12.0;

/// How a legend entry shows its colour.
#[derive(Clone, Copy)]
enum Swatch {
    /// A road user: a small box with a darker outline.
    Actor(Rgb),
    /// A map area: a filled square.
    Area(Rgb),
    /// A line marking: a thick horizontal bar.
    Line(Rgb),
}

/// Two columns of nine: road users and line markings, then areas and stop-line colours.
const LEGEND: [(Swatch, &str); 18] = [
    (Swatch::Actor(EGO), "ego"),
    (Swatch::Actor(CAR), "car"),
    (Swatch::Actor(HEAVY), "truck / bus"),
    (Swatch::Actor(MOTORCYCLE), "motorcycle"),
    (Swatch::Actor(BICYCLE), "bicycle"),
    (Swatch::Actor(PEDESTRIAN), "pedestrian"),
    (Swatch::Line(LINE_OPPOSING), "opposing"),
    (Swatch::Line(LINE_ROAD_EDGE), "road edge"),
    (Swatch::Area(CROSSING_BASE), "crossing"),
    (Swatch::Area(LANE_DRIVING), "driving lane"),
    (Swatch::Area(LANE_CONNECTOR), "connector"),
    (Swatch::Area(LANE_SIDEWALK), "sidewalk"),
    (Swatch::Area(LANE_BIKE), "bike lane"),
    (Swatch::Area(JUNCTION), "junction"),
    (Swatch::Line(STOP_SIGN), "stop / red"),
    (Swatch::Line(STOP_YIELD), "yield"),
    (Swatch::Line(SIGNAL_YELLOW), "yellow"),
    (Swatch::Line(SIGNAL_GREEN), "green"),
];

fn draw_overlay(pixmap: &mut Pixmap, view: &View, frame: &SceneFrame) {
    let title = format!("t={:.1} s  frame {}", frame.t, frame.frame);
    let h = GLYPH_H * TITLE_SCALE;
    fill_rect(pixmap, MARGIN - 4.0, MARGIN - 4.0, text_width(&title, TITLE_SCALE) + 8.0, h + 8.0, PANEL, 220);
    draw_text(pixmap, MARGIN, MARGIN, &title, TITLE_SCALE, colour(TEXT));
    // In a thumbnail the legend would hide most of the scene.
    if pixmap.width() >= 480 && pixmap.height() >= 360 {
        draw_legend(pixmap, MARGIN + h + 8.0);
    }
    draw_north_arrow(pixmap);
    draw_scale_bar(pixmap, view);
}

fn draw_legend(pixmap: &mut Pixmap, top: f32) {
    let rows = LEGEND.len().div_ceil(2);
    let widest = LEGEND.iter().map(|(_, label)| text_width(label, LEGEND_SCALE)).fold(0.0, f32::max);
    let col_w = 22.0 + widest + 12.0;
    let (w, h) = (2.0 * col_w, rows as f32 * LEGEND_ROW + 8.0);
    fill_rect(pixmap, MARGIN - 4.0, top, w, h, PANEL, 220);
    for (i, (swatch, label)) in LEGEND.iter().enumerate() {
        let x = MARGIN + (i / rows) as f32 * col_w;
        let y = top + 5.0 + (i % rows) as f32 * LEGEND_ROW;
        draw_swatch(pixmap, x, y, *swatch);
        draw_text(pixmap, x + 22.0, y + 1.0, label, LEGEND_SCALE, colour(TEXT));
    }
}

/// A legend swatch in the 16 x 9 px cell whose top-left corner is (`x`, `y`).
fn draw_swatch(pixmap: &mut Pixmap, x: f32, y: f32, swatch: Swatch) {
    match swatch {
        Swatch::Actor(c) => {
            fill_rect(pixmap, x, y, 16.0, 9.0, darker(c, 0.4), 255);
            fill_rect(pixmap, x + 1.0, y + 1.0, 14.0, 7.0, c, 255);
        }
        Swatch::Area(c) => {
            fill_rect(pixmap, x, y, 16.0, 9.0, darker(c, 0.15), 255);
            fill_rect(pixmap, x + 1.0, y + 1.0, 14.0, 7.0, c, 255);
        }
        Swatch::Line(c) => fill_rect(pixmap, x, y + 3.0, 16.0, 3.0, c, 255),
    }
}

/// An arrow and "N" at the top-right corner: north is always up, and the arrow says so.
fn draw_north_arrow(pixmap: &mut Pixmap) {
    let x = pixmap.width() as f32 - MARGIN - 8.0;
    let y = MARGIN;
    if let Some(path) = closed(&[(x, y), (x + 6.0, y + 16.0), (x, y + 12.0), (x - 6.0, y + 16.0)]) {
        fill(pixmap, &path, TEXT);
    }
    draw_text(pixmap, x - 5.0, y + 20.0, "N", TITLE_SCALE, colour(TEXT));
}

/// A bar of a round length (1, 2 or 5 times a power of ten metres) near 100 px long, at the bottom-left.
fn draw_scale_bar(pixmap: &mut Pixmap, view: &View) {
    let metres = round_length(view.metres_per_px * 100.0);
    let len = view.len(metres);
    if !(len.is_finite() && len > 0.0) {
        return;
    }
    let label = format_length(metres);
    let (x, y) = (MARGIN, pixmap.height() as f32 - MARGIN - 4.0);
    let label_w = text_width(&label, TITLE_SCALE);
    let top = y - GLYPH_H * TITLE_SCALE - 6.0;
    fill_rect(pixmap, x - 4.0, top - 4.0, len.max(label_w) + 8.0, y + 8.0 - top, PANEL, 220);
    draw_text(pixmap, x, top, &label, TITLE_SCALE, colour(TEXT));
    fill_rect(pixmap, x, y, len, 3.0, TEXT, 255);
    // End ticks make the bar's extent unambiguous.
    fill_rect(pixmap, x, y - 4.0, 2.0, 7.0, TEXT, 255);
    fill_rect(pixmap, x + len - 2.0, y - 4.0, 2.0, 7.0, TEXT, 255);
}

/// The length of the form 1, 2 or 5 times a power of ten nearest to `target` metres.
fn round_length(target: f64) -> f64 {
    let base = 10f64.powi(target.log10().floor() as i32);
    let candidates = [1.0, 2.0, 5.0, 10.0].map(|m| m * base);
    let off = |l: &f64| (l - target).abs();
    candidates.into_iter().min_by(|a, b| off(a).total_cmp(&off(b))).unwrap_or(base)
}

fn format_length(metres: f64) -> String {
    if metres >= 1000.0 { format!("{} km", metres / 1000.0) } else { format!("{metres} m") }
}

#[cfg(test)]
mod tests {
    use super::*;
    use scene::{ActorState, EgoState, Junction, JunctionKind, SignalState};

    fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<Point2> {
        vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
    }

    /// One straight east-west lane through a 20 m junction square centred at x = 30.
    fn hand_map() -> MapElements {
        let lane = Lane {
            id: "e0_0".into(),
            kind: LaneKind::Driving,
            centerline: vec![[-50.0, 0.0], [50.0, 0.0]],
            polygon: rect(-50.0, -1.6, 50.0, 1.6),
            width: 3.2,
            speed_limit_mps: 13.9,
        };
        let junction =
            Junction { id: "j0".into(), kind: JunctionKind::Priority, polygon: rect(20.0, -10.0, 40.0, 10.0) };
        MapElements { lanes: vec![lane], junctions: vec![junction], ..MapElements::default() }
    }

    fn car(id: &str, x: f64, y: f64) -> ActorState {
        let bbox = OrientedBox { x, y, heading: 0.0, length: 4.5, width: 1.8, height: 1.5 };
        ActorState { id: id.into(), class: ActorClass::Car, bbox, speed: 5.0 }
    }

    fn hand_frame(actors: Vec<ActorState>) -> SceneFrame {
        let ego = EgoState {
            id: "ego".into(),
            x: 0.0,
            y: 0.0,
            heading: 0.0,
            speed: 5.0,
            length: 4.5,
            width: 1.8,
            height: 1.5,
        };
        SceneFrame { frame: 0, t: 20.0, ego, actors, signals: Vec::new() }
    }

    fn decode(png: &[u8]) -> Pixmap {
        Pixmap::decode_png(png).unwrap_or_else(|e| panic!("PNG does not decode: {e}"))
    }

    fn rgb_at(pixmap: &Pixmap, x: u32, y: u32) -> Rgb {
        let p = pixmap.pixel(x, y).unwrap_or_else(|| panic!("({x}, {y}) is outside the image")).demultiply();
        [p.red(), p.green(), p.blue()]
    }

    /// Image pixel of world point `p` under `opts` centred on `center`.
    fn pixel_of(opts: &RenderOptions, center: Point2, p: Point2) -> (u32, u32) {
        let x = f64::from(opts.width_px) / 2.0 + (p[0] - center[0]) / opts.metres_per_px;
        let y = f64::from(opts.height_px) / 2.0 - (p[1] - center[1]) / opts.metres_per_px;
        (x.floor() as u32, y.floor() as u32)
    }

    #[test]
    fn actor_ego_map_and_background_land_where_they_belong() -> Result<(), RenderError> {
        let opts = RenderOptions::default();
        let img = decode(&render_scene(&hand_map(), &hand_frame(vec![car("veh1", 10.0, 0.0)]), &opts)?);
        let at = |p: Point2| {
            let (x, y) = pixel_of(&opts, [0.0, 0.0], p);
            rgb_at(&img, x, y)
        };
        assert_eq!(rgb_at(&img, 500, 500), EGO, "ego at the image centre by default");
        assert_eq!(at([10.0, 0.0]), CAR, "actor centre");
        assert_eq!(at([-20.0, 0.0]), LANE_DRIVING, "open lane");
        assert_eq!(at([30.0, 6.0]), JUNCTION, "junction off the lane");
        assert_eq!(rgb_at(&img, 980, 980), BACKGROUND, "far from everything");
        Ok(())
    }

    #[test]
    fn north_is_up_and_east_is_right() -> Result<(), RenderError> {
        let opts = RenderOptions::default();
        let img = decode(&render_scene(&MapElements::default(), &hand_frame(vec![car("n", 0.0, 20.0)]), &opts)?);
        // 20 m north of the ego is 20 / 0.12 = 167 px above the centre.
        assert_eq!(rgb_at(&img, 500, 333), CAR);
        assert_eq!(rgb_at(&img, 500, 667), BACKGROUND);
        Ok(())
    }

    #[test]
    fn explicit_center_moves_the_view() -> Result<(), RenderError> {
        let opts = RenderOptions { center: Some([10.0, 0.0]), ..RenderOptions::default() };
        let img = decode(&render_scene(&hand_map(), &hand_frame(vec![car("veh1", 10.0, 0.0)]), &opts)?);
        assert_eq!(rgb_at(&img, 500, 500), CAR);
        let (x, y) = pixel_of(&opts, [10.0, 0.0], [0.0, 0.0]);
        assert_eq!(rgb_at(&img, x, y), EGO);
        Ok(())
    }

    #[test]
    fn png_has_the_requested_size() -> Result<(), RenderError> {
        let opts = RenderOptions { width_px: 640, height_px: 360, ..RenderOptions::default() };
        let img = decode(&render_scene(&hand_map(), &hand_frame(Vec::new()), &opts)?);
        assert_eq!((img.width(), img.height()), (640, 360));
        assert_eq!(rgb_at(&img, 320, 180), EGO);
        Ok(())
    }

    #[test]
    fn empty_map_and_frame_render() -> Result<(), RenderError> {
        let img = decode(&render_scene(&MapElements::default(), &hand_frame(Vec::new()), &RenderOptions::default())?);
        assert_eq!(rgb_at(&img, 900, 900), BACKGROUND);
        let tiny = RenderOptions { width_px: 1, height_px: 1, ..RenderOptions::default() };
        render_scene(&MapElements::default(), &hand_frame(Vec::new()), &tiny)?;
        Ok(())
    }

    #[test]
    fn non_finite_geometry_is_skipped_not_fatal() -> Result<(), RenderError> {
        let mut map = hand_map();
        map.lanes[0].polygon[2] = [f64::NAN, 1.6];
        map.junctions[0].polygon[0] = [f64::INFINITY, 0.0];
        map.boundaries.push(scene::Boundary {
            kind: BoundaryKind::RoadEdge,
            points: vec![[0.0, 5.0], [f64::NAN, 5.0], [9.0, 5.0]],
        });
        let mut frame = hand_frame(vec![car("nan", f64::NAN, 0.0), car("ok", 10.0, 0.0)]);
        frame.ego.x = f64::NAN;
        frame.t = f64::NAN;
        let img = decode(&render_scene(&map, &frame, &RenderOptions::default())?);
        // The ego is non-finite, so the view falls back to the middle of the (finite part of the) map.
        let center = map_bounds(&map).map_or([0.0, 0.0], |b| b.center());
        let (x, y) = pixel_of(&RenderOptions::default(), center, [10.0, 0.0]);
        assert_eq!(rgb_at(&img, x, y), CAR);
        Ok(())
    }

    #[test]
    fn bad_options_are_errors() {
        let (map, frame) = (MapElements::default(), hand_frame(Vec::new()));
        let bad = [
            RenderOptions { width_px: 0, ..RenderOptions::default() },
            RenderOptions { height_px: MAX_SIDE_PX + 1, ..RenderOptions::default() },
            RenderOptions { metres_per_px: 0.0, ..RenderOptions::default() },
            RenderOptions { metres_per_px: f64::NAN, ..RenderOptions::default() },
            RenderOptions { center: Some([f64::NAN, 0.0]), ..RenderOptions::default() },
        ];
        for opts in bad {
            assert!(render_scene(&map, &frame, &opts).is_err(), "{opts:?} should be refused");
        }
    }

    #[test]
    fn traffic_light_stop_line_shows_its_signal() -> Result<(), RenderError> {
        let mut map = hand_map();
        let control = StopControl::TrafficLight { tls: "J".into(), links: vec![4] };
        map.stop_lines.push(StopLine {
            lane: "e0_0".into(),
            junction: "j0".into(),
            points: [[20.0, 1.6], [20.0, -1.6]],
            control,
        });
        let mut frame = hand_frame(Vec::new());
        let state = SignalState {
            tls: "J".into(),
            link: 4,
            from_lane: "e0_0".into(),
            to_lane: "x".into(),
            state: SignalColor::Red,
        };
        frame.signals.push(state);
        let opts = RenderOptions::default();
        let (x, y) = pixel_of(&opts, [0.0, 0.0], [20.0, 0.0]);
        let img = decode(&render_scene(&map, &frame, &opts)?);
        assert_eq!(rgb_at(&img, x, y), SIGNAL_RED);
        frame.signals[0].state = SignalColor::Green;
        let img = decode(&render_scene(&map, &frame, &opts)?);
        assert_eq!(rgb_at(&img, x, y), SIGNAL_GREEN);
        Ok(())
    }

    #[test]
    fn fit_map_frames_the_whole_map() {
        let opts = fit_map(&hand_map(), 1000, 500);
        // 100 m of lane across 1000 px, plus 5 % each side.
        assert!((opts.metres_per_px - 0.11).abs() < 1e-9, "{}", opts.metres_per_px);
        assert_eq!(opts.center, Some([0.0, 0.0]));
        assert_eq!(fit_map(&MapElements::default(), 10, 10).center, None);
    }

    #[test]
    fn scale_bar_lengths_are_round() {
        assert_eq!(round_length(12.0), 10.0);
        assert_eq!(round_length(17.0), 20.0);
        assert_eq!(round_length(0.4), 0.5);
        assert_eq!(format_length(2000.0), "2 km");
        assert_eq!(format_length(10.0), "10 m");
    }
}

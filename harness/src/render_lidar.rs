//! The sensor's view of a frame as a PNG: the ego-centric map raster (one colour per channel, drawn in a fixed
//! priority order) with the LiDAR sweep's points on top, coloured by height above the ground. Image up is the
//! LiDAR's forward (+x), image left is its left (+y), so the picture reads like a driver's map.

use sensor_sim::{BevGrid, MAP_CHANNELS, Sweep};
use tiny_skia::{Color, Paint, Pixmap, Rect, Transform};

use crate::font::draw_text;

/// Background, then channels painted in this order (later wins): name, RGB.
const CHANNEL_COLOURS: [(&str, [u8; 3]); 16] = [
    ("drivable", [222, 226, 234]),
    ("lane_connector", [232, 235, 241]),
    ("sidewalk_bike", [236, 228, 212]),
    ("junction", [210, 214, 224]),
    ("approach_stop", [244, 214, 214]),
    ("signal_green", [196, 232, 200]),
    ("signal_yellow", [246, 232, 176]),
    ("signal_red", [246, 200, 200]),
    ("crossing", [190, 190, 190]),
    ("centerline", [200, 206, 222]),
    ("boundary_same_direction", [250, 250, 250]),
    ("boundary_opposing", [236, 170, 40]),
    ("boundary_road_edge", [110, 114, 124]),
    ("yield_line", [240, 140, 30]),
    ("stop_line_minor", [210, 40, 40]),
    ("stop_line_all_way", [210, 40, 40]),
];
const BACKGROUND: [u8; 3] = [250, 250, 248];

/// Pixels per grid cell so the image is about 1000 px on its long side.
fn scale(grid: &BevGrid) -> u32 {
    (1000 / grid.nx().max(grid.ny()).max(1)).clamp(1, 8) as u32
}

/// Height above the ground to a blue (low) -> red (high) ramp, 0 to 3 m.
fn height_colour(h: f32) -> [u8; 3] {
    let u = (h / 3.0).clamp(0.0, 1.0);
    [(40.0 + 215.0 * u) as u8, (90.0 + 60.0 * (1.0 - (2.0 * u - 1.0).abs())) as u8, (220.0 * (1.0 - u) + 20.0) as u8]
}

/// What the shading of cells the sensor did not see through blends toward, and how much.
const SHADOW: ([u8; 3], f32) = ([120, 124, 140], 0.45);

/// Renders `raster` (`[MAP_CHANNELS.len(), ny, nx]`) and `sweep`'s points; `sensor_height_m` turns LiDAR z into
/// height above the ground; `title` goes top-left. With `free` (`[ny, nx]`, the model's free-space channel),
/// the cells it marks 0 (occupied or in a shadow) are shaded.
pub fn render_sensor_view(grid: &BevGrid, raster: &[u8], sweep: &Sweep, sensor_height_m: f64, free: Option<&[f32]>, title: &str) -> Result<Vec<u8>, String> {
    let (nx, ny) = (grid.nx(), grid.ny());
    if raster.len() != MAP_CHANNELS.len() * nx * ny {
        return Err(format!("map raster has {} values, the grid needs {}", raster.len(), MAP_CHANNELS.len() * nx * ny));
    }
    if let Some(f) = free
        && f.len() != nx * ny
    {
        return Err(format!("free-space map has {} values, the grid needs {}", f.len(), nx * ny));
    }
    let s = scale(grid);
    // Image columns run along -y (left of the sensor on the left), rows along -x (forward at the top).
    let (w, h) = (ny as u32 * s, nx as u32 * s);
    let mut pm = Pixmap::new(w, h).ok_or("cannot allocate the image")?;
    let fill = |pm: &mut Pixmap, px: f32, py: f32, size: f32, c: [u8; 3]| {
        if let Some(r) = Rect::from_xywh(px, py, size, size) {
            let mut paint = Paint::default();
            paint.set_color(Color::from_rgba8(c[0], c[1], c[2], 255));
            pm.fill_rect(r, &paint, Transform::identity(), None);
        }
    };
    let cell_px = |ix: usize, iy: usize| (((ny - 1 - iy) as u32 * s) as f32, ((nx - 1 - ix) as u32 * s) as f32);
    let plane = nx * ny;
    for iy in 0..ny {
        for ix in 0..nx {
            let mut colour = BACKGROUND;
            for (name, c) in CHANNEL_COLOURS {
                let Some(ch) = MAP_CHANNELS.iter().position(|n| *n == name) else { continue };
                if raster[ch * plane + iy * nx + ix] != 0 {
                    colour = c;
                }
            }
            if free.is_some_and(|f| f[iy * nx + ix] < 0.5) {
                let (c, a) = SHADOW;
                colour = [0, 1, 2].map(|k| (f32::from(colour[k]) * (1.0 - a) + f32::from(c[k]) * a) as u8);
            }
            let (px, py) = cell_px(ix, iy);
            fill(&mut pm, px, py, s as f32, colour);
        }
    }
    let dot = (s as f32 / 2.0).max(1.0);
    for p in &sweep.points {
        if grid.cell_of(f64::from(p[0]), f64::from(p[1])).is_none() {
            continue;
        }
        let height = (f64::from(p[2]) + sensor_height_m) as f32;
        if height < 0.15 {
            continue; // ground returns would cover the map; the map shows the ground
        }
        let fx = ((f64::from(p[0]) - grid.x_min_m) / grid.voxel_xy_m) as f32;
        let fy = ((f64::from(p[1]) - grid.y_min_m) / grid.voxel_xy_m) as f32;
        fill(&mut pm, (ny as f32 - fy) * s as f32 - dot / 2.0, (nx as f32 - fx) * s as f32 - dot / 2.0, dot, height_colour(height));
    }
    // The ego: a small triangle-ish marker at the sensor.
    if let Some((ix, iy)) = grid.cell_of(0.0, 0.0) {
        let (px, py) = cell_px(ix, iy);
        fill(&mut pm, px - s as f32, py - s as f32, 3.0 * s as f32, [0, 150, 136]);
    }
    draw_text(&mut pm, 4.0, 4.0, title, 1.0, Color::from_rgba8(30, 30, 30, 255));
    pm.encode_png().map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_and_a_raster_cell_land_where_the_grid_says() {
        let grid = BevGrid::cpu();
        let (nx, ny) = (grid.nx(), grid.ny());
        let mut raster = vec![0u8; MAP_CHANNELS.len() * nx * ny];
        let drivable = MAP_CHANNELS.iter().position(|n| *n == "drivable").expect("channel");
        // Cell of the point 10 m ahead, on the sensor's axis.
        let (ix, iy) = grid.cell_of(10.0, 0.0).expect("in grid");
        raster[drivable * nx * ny + iy * nx + ix] = 1;
        let sweep = Sweep { points: vec![[-10.0, 0.0, -0.3, 0.5]], ..Sweep::default() };
        let png = render_sensor_view(&grid, &raster, &sweep, 1.8, None, "").expect("renders");
        let pm = Pixmap::decode_png(&png).expect("decodes");
        let s = scale(&grid);
        assert_eq!((pm.width(), pm.height()), (ny as u32 * s, nx as u32 * s));
        let (px, py) = (((ny - 1 - iy) as u32 * s) + s / 2, ((nx - 1 - ix) as u32 * s) + s / 2);
        let p = pm.pixel(px, py).expect("inside");
        assert_eq!((p.red(), p.green(), p.blue()), (222, 226, 234), "the drivable cell ahead of the ego is drawn above it");
        // The point 10 m behind (1.5 m above the ground) is drawn below the ego, in the height ramp's colour.
        let fx = (-10.0 - grid.x_min_m) / grid.voxel_xy_m;
        let fy = (0.0 - grid.y_min_m) / grid.voxel_xy_m;
        let (qx, qy) = (((ny as f64 - fy) * f64::from(s)) as u32, ((nx as f64 - fx) * f64::from(s)) as u32);
        let q = pm.pixel(qx, qy).expect("inside");
        assert_ne!((q.red(), q.green(), q.blue()), (BACKGROUND[0], BACKGROUND[1], BACKGROUND[2]), "the point is drawn");
        // With a free-space map that marks only that drivable cell unseen, it alone is shaded.
        let mut free = vec![1.0f32; nx * ny];
        free[iy * nx + ix] = 0.0;
        let shaded = Pixmap::decode_png(&render_sensor_view(&grid, &raster, &sweep, 1.8, Some(&free), "").expect("renders")).expect("decodes");
        let p = shaded.pixel(px, py).expect("inside");
        let want = [222u8, 226, 234].map(|v| v as f32 * 0.55);
        let want = [0, 1, 2].map(|k| (want[k] + [120.0f32, 124.0, 140.0][k] * 0.45) as u8);
        assert_eq!((p.red(), p.green(), p.blue()), (want[0], want[1], want[2]), "the unseen cell is shaded");
        let (ox, oy) = (px + 3 * s, py);
        let o = shaded.pixel(ox, oy).expect("inside");
        let o0 = pm.pixel(ox, oy).expect("inside");
        assert_eq!(o, o0, "a seen cell is drawn as without the map");
        assert!(render_sensor_view(&grid, &raster, &sweep, 1.8, Some(&free[1..]), "").is_err());
    }
}

//! Rotated RoI Align: per box, a heading-aligned region of the BEV feature map resampled bilinearly.
//!
//! The region of each box lives in its actor frame (x along the heading, y to the left): from `behind_m` behind
//! to `ahead_m` ahead of the box centre and `half_width_m` to each side. It is cut into `out_h` x `out_w`
//! pixels of `pixel_m` metres (the paper: 41 x 25 m, 31 m ahead, 10 m behind, 12.5 m each side, 1 m per pixel,
//! so 41 x 25 pixels) and sampled at the pixel centres: output row `r` lies `-behind_m + (r + 0.5) * dl` ahead
//! of the centre (`dl = (ahead_m + behind_m) / out_h`), column `q` lies `-half_width_m + (q + 0.5) * dw` to the
//! left (`dw = 2 half_width_m / out_w`). Row 0 is the rearmost row, column 0 the rightmost column.
//!
//! The feature map follows sensor_sim's BEV layout: `[b, c, h, w]`, rows are y cells (row 0 at `y_min_m`),
//! columns x cells (column 0 at `x_min_m`), cells of `cell_m` metres, cell `(iy, ix)` centred at
//! `(x_min_m + (ix + 0.5) cell_m, y_min_m + (iy + 0.5) cell_m)`. Samples are taken with
//! [`Tensor::grid_sample_2d`] (bilinear, zero padding, `align_corners = false`, PyTorch's `F.grid_sample`), so
//! the output is differentiable with respect to the features (and the box centres and headings).

use burn::config::Config;
use burn::module::Module;
use burn::tensor::{Device, Tensor, TensorData};

/// Configuration of [`Rroi`]: the region around each box and the feature map's geometry.
#[derive(Config, Debug)]
pub struct RroiConfig {
    /// Metres sampled ahead of the box centre, along the heading.
    #[config(default = 31.0)]
    pub ahead_m: f32,
    /// Metres sampled behind the box centre.
    #[config(default = 10.0)]
    pub behind_m: f32,
    /// Metres sampled to each side of the box centre.
    #[config(default = 12.5)]
    pub half_width_m: f32,
    /// Output resolution, metres per output pixel.
    #[config(default = 1.0)]
    pub pixel_m: f32,
    /// x of the feature map's rear edge (column 0's outer edge), metres.
    #[config(default = -70.0)]
    pub x_min_m: f32,
    /// y of the feature map's right edge (row 0's outer edge), metres.
    #[config(default = -40.0)]
    pub y_min_m: f32,
    /// Size of one feature-map cell, metres (the paper: 0.2 m voxels, 4x downsampled).
    #[config(default = 0.8)]
    pub cell_m: f32,
}

impl RroiConfig {
    /// Output pixels along the heading: `round((ahead_m + behind_m) / pixel_m)`, at least 1 (41 for the paper).
    pub fn out_h(&self) -> usize {
        (((self.ahead_m + self.behind_m) / self.pixel_m).round() as usize).max(1)
    }

    /// Output pixels across the heading: `round(2 half_width_m / pixel_m)`, at least 1 (25 for the paper).
    pub fn out_w(&self) -> usize {
        (((2.0 * self.half_width_m) / self.pixel_m).round() as usize).max(1)
    }

    /// Initialize a new [`Rroi`] operator (it has no parameters).
    pub fn init(&self) -> Rroi {
        Rroi {
            ahead_m: self.ahead_m,
            behind_m: self.behind_m,
            half_width_m: self.half_width_m,
            out_h: self.out_h(),
            out_w: self.out_w(),
            x_min_m: self.x_min_m,
            y_min_m: self.y_min_m,
            cell_m: self.cell_m,
        }
    }
}

/// Rotated RoI Align over a BEV feature map. Create it with [`RroiConfig::init`].
#[derive(Module, Debug)]
pub struct Rroi {
    ahead_m: f32,
    behind_m: f32,
    half_width_m: f32,
    out_h: usize,
    out_w: usize,
    x_min_m: f32,
    y_min_m: f32,
    cell_m: f32,
}

impl Rroi {
    /// Output size `(out_h, out_w)`: rows along the heading, columns across it.
    pub fn output_size(&self) -> (usize, usize) {
        (self.out_h, self.out_w)
    }

    /// The sample points of every box in the feature map's metric frame.
    ///
    /// # Shapes
    /// - `boxes`: `[b, n, 3]`, per box `(x_m, y_m, heading_rad)`.
    /// - returns `(x, y)`, each `[b, n, out_h, out_w]`, metres.
    pub fn sample_points(&self, boxes: Tensor<3>) -> (Tensor<4>, Tensor<4>) {
        let device = boxes.device();
        let (lon, lat) = self.offsets(&device);
        let cx = boxes.clone().narrow(2, 0, 1).unsqueeze_dim::<4>(3); // [b, n, 1, 1]
        let cy = boxes.clone().narrow(2, 1, 1).unsqueeze_dim::<4>(3); // [b, n, 1, 1]
        let heading = boxes.narrow(2, 2, 1).unsqueeze_dim::<4>(3); // [b, n, 1, 1]
        let cos = heading.clone().cos(); // [b, n, 1, 1]
        let sin = heading.sin(); // [b, n, 1, 1]
        let x = cx + cos.clone() * lon.clone() - sin.clone() * lat.clone(); // [b, n, out_h, out_w]
        let y = cy + sin * lon + cos * lat; // [b, n, out_h, out_w]
        (x, y)
    }

    /// Samples the region of every box.
    ///
    /// # Shapes
    /// - `features`: `[b, c, h, w]` (sensor_sim's BEV layout, see the module doc).
    /// - `boxes`: `[b, n, 3]`, per box `(x_m, y_m, heading_rad)` in the feature map's metric frame; pad scenes
    ///   with fewer boxes and drop the padded outputs.
    /// - returns `[b * n, c, out_h, out_w]`, box `i` of scene `s` at index `s * n + i`.
    pub fn forward(&self, features: Tensor<4>, boxes: Tensor<3>) -> Tensor<4> {
        let [b, _, h, w] = features.dims();
        let [_, n, _] = boxes.dims();
        let (x, y) = self.sample_points(boxes); // [b, n, out_h, out_w] each
        let u = (x - self.x_min_m) * (2.0 / (w as f32 * self.cell_m)) - 1.0; // [b, n, out_h, out_w]
        let v = (y - self.y_min_m) * (2.0 / (h as f32 * self.cell_m)) - 1.0; // [b, n, out_h, out_w]
        let grid = Tensor::stack::<5>(vec![u, v], 4); // [b, n, out_h, out_w, 2]
        let grid = grid.reshape([b, n * self.out_h, self.out_w, 2]); // [b, n * out_h, out_w, 2]
        // `grid_sample_2d`, bilinear, zero padding, align_corners false, region after region (on flex one kernel
        // that writes this layout directly, with its own backward).
        crate::kernels::roi_sample(features, grid, n) // [b * n, c, out_h, out_w]
    }

    /// The actor-frame offsets of the output pixel centres: `lon` `[1, 1, out_h, 1]` (ahead), `lat`
    /// `[1, 1, 1, out_w]` (left).
    fn offsets(&self, device: &Device) -> (Tensor<4>, Tensor<4>) {
        let dl = (self.ahead_m + self.behind_m) / self.out_h as f32;
        let dw = 2.0 * self.half_width_m / self.out_w as f32;
        let lon: Vec<f32> = (0..self.out_h)
            .map(|r| -self.behind_m + (r as f32 + 0.5) * dl)
            .collect();
        let lat: Vec<f32> = (0..self.out_w)
            .map(|q| -self.half_width_m + (q as f32 + 0.5) * dw)
            .collect();
        let lon = Tensor::<4>::from_data(TensorData::new(lon, [1, 1, self.out_h, 1]), device);
        let lat = Tensor::<4>::from_data(TensorData::new(lat, [1, 1, 1, self.out_w]), device);
        (lon, lat)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn values(t: Tensor<4>) -> Vec<f32> {
        t.into_data().try_to_vec::<f32>().expect("f32 tensor")
    }

    /// A feature map whose single channel holds each cell centre's x (channel 0) and y (channel 1), metres.
    fn coordinate_map(cfg: &RroiConfig, h: usize, w: usize, device: &Device) -> Tensor<4> {
        let mut data = vec![0.0f32; 2 * h * w];
        for iy in 0..h {
            for ix in 0..w {
                data[iy * w + ix] = cfg.x_min_m + (ix as f32 + 0.5) * cfg.cell_m;
                data[h * w + iy * w + ix] = cfg.y_min_m + (iy as f32 + 0.5) * cfg.cell_m;
            }
        }
        Tensor::<4>::from_data(TensorData::new(data, [1, 2, h, w]), device)
    }

    #[test]
    fn paper_output_is_41_by_25() {
        let device = Device::flex();
        let cfg = RroiConfig::new();
        let rroi = cfg.init();
        assert_eq!(rroi.output_size(), (41, 25));
        let features = Tensor::<4>::zeros([2, 3, 100, 175], &device);
        let boxes = Tensor::<3>::zeros([2, 4, 3], &device);
        assert_eq!(rroi.forward(features, boxes).dims(), [8, 3, 41, 25]);
    }

    /// On a map whose value is its own x (and y) coordinate, the output is the rotated grid's coordinates.
    #[test]
    fn coordinate_map_returns_rotated_grid() {
        let device = Device::flex();
        // A small map: 60 x 80 cells of 0.5 m, x in [-20, 20), y in [-15, 15); the regions stay inside.
        let cfg = RroiConfig::new()
            .with_ahead_m(6.0)
            .with_behind_m(2.0)
            .with_half_width_m(2.5)
            .with_pixel_m(1.0)
            .with_x_min_m(-20.0)
            .with_y_min_m(-15.0)
            .with_cell_m(0.5);
        let rroi = cfg.init();
        let (oh, ow) = rroi.output_size();
        assert_eq!((oh, ow), (8, 5));
        let boxes_list = [
            (1.3f32, -2.1f32, 0.7f32),
            (-4.0, 3.25, -2.4),
            (0.0, 0.0, 0.0),
            (2.0, 1.0, 3.1),
        ];
        let flat: Vec<f32> = boxes_list.iter().flat_map(|&(x, y, t)| [x, y, t]).collect();
        let boxes =
            Tensor::<3>::from_data(TensorData::new(flat, [1, boxes_list.len(), 3]), &device);
        let features = coordinate_map(&cfg, 60, 80, &device);
        let out = values(rroi.forward(features, boxes)); // [4, 2, oh, ow]
        for (i, &(cx, cy, t)) in boxes_list.iter().enumerate() {
            for r in 0..oh {
                for q in 0..ow {
                    let lon = -2.0 + r as f32 + 0.5;
                    let lat = -2.5 + q as f32 + 0.5;
                    let ex = cx + t.cos() * lon - t.sin() * lat;
                    let ey = cy + t.sin() * lon + t.cos() * lat;
                    let gx = out[((i * 2) * oh + r) * ow + q];
                    let gy = out[((i * 2 + 1) * oh + r) * ow + q];
                    assert!((gx - ex).abs() < 1e-4, "box {i} ({r}, {q}): x {gx} vs {ex}");
                    assert!((gy - ey).abs() < 1e-4, "box {i} ({r}, {q}): y {gy} vs {ey}");
                }
            }
        }
    }

    /// Bilinear interpolation of a `[h, w]` map at continuous pixel coordinates (zero outside), by hand.
    fn bilinear(map: &[f32], h: usize, w: usize, px: f32, py: f32) -> f32 {
        let x0 = px.floor();
        let y0 = py.floor();
        let fx = px - x0;
        let fy = py - y0;
        let at = |ix: f32, iy: f32| -> f32 {
            if ix < 0.0 || iy < 0.0 || ix >= w as f32 || iy >= h as f32 {
                0.0
            } else {
                map[iy as usize * w + ix as usize]
            }
        };
        at(x0, y0) * (1.0 - fx) * (1.0 - fy)
            + at(x0 + 1.0, y0) * fx * (1.0 - fy)
            + at(x0, y0 + 1.0) * (1.0 - fx) * fy
            + at(x0 + 1.0, y0 + 1.0) * fx * fy
    }

    /// At heading 0 the output is plain axis-aligned bilinear RoI align: row r samples x = cx + lon_r,
    /// column q samples y = cy + lat_q.
    #[test]
    fn heading_zero_is_axis_aligned_roi_align() {
        let device = Device::flex();
        let (h, w) = (7usize, 9usize);
        let cfg = RroiConfig::new()
            .with_ahead_m(2.0)
            .with_behind_m(1.0)
            .with_half_width_m(1.0)
            .with_pixel_m(0.5)
            .with_x_min_m(0.0)
            .with_y_min_m(0.0)
            .with_cell_m(1.0);
        let rroi = cfg.init();
        let (oh, ow) = rroi.output_size();
        assert_eq!((oh, ow), (6, 4));
        let map: Vec<f32> = (0..h * w)
            .map(|k| ((k * 37) % 11) as f32 - 3.0 + 0.1 * k as f32)
            .collect();
        let features = Tensor::<4>::from_data(TensorData::new(map.clone(), [1, 1, h, w]), &device);
        // Two boxes: one inside, one reaching over the map's edge (zero padding).
        let boxes_list = [(4.3f32, 3.6f32), (1.2, 0.7)];
        let flat: Vec<f32> = boxes_list.iter().flat_map(|&(x, y)| [x, y, 0.0]).collect();
        let boxes = Tensor::<3>::from_data(TensorData::new(flat, [1, 2, 3]), &device);
        let out = values(rroi.forward(features, boxes)); // [2, 1, oh, ow]
        for (i, &(cx, cy)) in boxes_list.iter().enumerate() {
            for r in 0..oh {
                for q in 0..ow {
                    let x = cx - 1.0 + (r as f32 + 0.5) * 0.5;
                    let y = cy - 1.0 + (q as f32 + 0.5) * 0.5;
                    // Cell (iy, ix) is centred at (ix + 0.5, iy + 0.5) m: pixel coordinate = metres - 0.5.
                    let expected = bilinear(&map, h, w, x - 0.5, y - 0.5);
                    let got = out[(i * oh + r) * ow + q];
                    assert!(
                        (got - expected).abs() < 1e-4,
                        "box {i} ({r}, {q}): {got} vs {expected}"
                    );
                }
            }
        }
    }

    /// Gradients reach the features: with every sample inside the map, each output pixel's bilinear weights sum to
    /// one, so the gradient of the output's sum with respect to the features sums to the number of outputs.
    #[test]
    fn gradient_reaches_features() {
        let device = Device::flex().autodiff();
        let cfg = RroiConfig::new()
            .with_ahead_m(3.0)
            .with_behind_m(1.0)
            .with_half_width_m(1.5)
            .with_x_min_m(-10.0)
            .with_y_min_m(-10.0)
            .with_cell_m(1.0);
        let rroi = cfg.init();
        let (oh, ow) = rroi.output_size();
        let features = Tensor::<4>::ones([1, 2, 20, 20], &device).require_grad();
        let boxes = Tensor::<3>::from_data(
            TensorData::new(vec![0.3f32, -1.2, 0.8, 2.0, 1.0, -2.0], [1, 2, 3]),
            &device,
        );
        let out = rroi.forward(features.clone(), boxes);
        let grads = out.sum().backward();
        let grad = values(features.grad(&grads).expect("gradient of the features"));
        let total: f32 = grad.iter().sum();
        assert!(grad.iter().all(|g| g.is_finite()));
        let expected = (2 * 2 * oh * ow) as f32;
        assert!((total - expected).abs() < 1e-3, "{total} vs {expected}");
    }
}

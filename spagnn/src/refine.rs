//! Box refinement (not in the paper): a second look at each detection, in its own frame.
//!
//! The header regresses every box from the one anchor cell it decodes at, 4x downsampled (1.6 m cells on the
//! `cpu` preset's 0.4 m voxels). The boxes it finds are placed along the car to a median 0.14 m and a p90 0.41 m
//! (models/README, "Where AP 0.7 is lost"), which is what separates AP 0.5 from AP 0.7. The refiner crops, for
//! each detection, a heading-aligned window of the *input* LiDAR occupancy at the voxel size (every sweep and
//! height slice) and of the header's features, with the crop operator of the second stage ([`Rroi`]), and
//! regresses a correction `(dx, dy, dheading, dln l, dln w)` in the box's frame, as the second stages of
//! two-stage detectors do (Faster R-CNN, PointRCNN). Scores, and so what is detected, do not change.
//!
//! The crop is turned into the box's frame, so by itself it would not say where the sensor is, and a car seen by
//! its near face alone is a line of points whose body could lie on either side. The MLP therefore also reads
//! the box's size and where the LiDAR (the BEV origin) lies seen from the box: its unit direction in the box
//! frame, its range, and the box centre's azimuth about the LiDAR (which fixes when in the 0.1 s spin the box
//! was scanned: the rolling shutter, models/README "Where AP 0.7 is lost").
//!
//! Its last layer starts at zero, so a refiner added to a trained checkpoint ([`Spagnn::with_refiner`]) leaves
//! every box where it was until it is trained (`harness add-refiner`, then `train --resume`, which trains the
//! refiner alone: the backbone and second stage are frozen).
//!
//! [`Spagnn::with_refiner`]: crate::Spagnn::with_refiner

use burn::module::Module;
use burn::nn::{Linear, LinearConfig};
use burn::tensor::activation::{relu, tanh};
use burn::tensor::{Device, Tensor, TensorData};

use crate::backbone::ConvGn;
use crate::config::{RefineConfig, SpagnnConfig};
use crate::detect::{BevBox, boxes_tensor};
use crate::rroi::{Rroi, RroiConfig};

/// Values of a correction: `dx, dy` (metres, along and across the box), `dheading` (radians), `dln length`,
/// `dln width`.
pub const CORRECTION_DIM: usize = 5;

/// Box features the MLP reads beside the crops: ln(length / 4.5 m), ln(width / 2 m), the LiDAR's unit direction
/// in the box frame (2), its range / 50 m, the cosine and sine of the box centre's azimuth about the LiDAR.
pub const BOX_INPUTS: usize = 7;

/// Corrections are bounded: at most this many metres along or across, radians of turn, or natural-log units of
/// size (the raw outputs pass through `tanh`). A detection matched at IoU 0.3 is rarely further off.
const MAX_SHIFT_M: f32 = 2.0;
const MAX_TURN_RAD: f32 = 0.5;
const MAX_LN_SIZE: f32 = 0.5;

/// The refiner of a configuration with `refine` set.
#[derive(Module, Debug)]
pub struct Refiner {
    /// Crops of the input occupancy, voxel resolution.
    lidar_crop: Rroi,
    /// Crops of the header's features.
    feature_crop: Rroi,
    lidar_convs: Vec<ConvGn>,
    feature_conv: ConvGn,
    joint: ConvGn,
    fc: Linear,
    out: Linear,
    /// The grid both crops meet on after the LiDAR crop's two stride-2 convolutions.
    grid_h: usize,
    grid_w: usize,
}

impl Refiner {
    /// The refiner of `cfg` (`cfg.refine` must be set).
    pub fn new(cfg: &SpagnnConfig, r: &RefineConfig, device: &Device) -> Self {
        let crop = |cell: f32, pixel: f32| {
            RroiConfig::new()
                .with_x_min_m(cfg.input.x_min_m)
                .with_y_min_m(cfg.input.y_min_m)
                .with_cell_m(cell)
                .with_ahead_m(r.half_length_m)
                .with_behind_m(r.half_length_m)
                .with_half_width_m(r.half_width_m)
                .with_pixel_m(pixel)
                .init()
        };
        let lidar_crop = crop(cfg.input.voxel_m, cfg.input.voxel_m);
        // The feature crop is sampled on the grid the LiDAR crop's two stride-2 convolutions reach.
        let (lh, lw) = lidar_crop.output_size();
        let (fh, fw) = (lh.div_ceil(4), lw.div_ceil(4));
        let feature_crop = crop(cfg.feature_cell_m(), 2.0 * r.half_length_m / fh as f32);
        let w = r.width;
        let lidar_convs = vec![
            ConvGn::new(cfg.input.lidar_channels, w, 3, 1, device),
            ConvGn::new(w, w, 3, 2, device),
            ConvGn::new(w, w, 3, 2, device),
        ];
        let feature_conv = ConvGn::new(cfg.header_width, w, 1, 1, device);
        let joint = ConvGn::new(2 * w, 2 * w, 3, 1, device);
        let (ch, cw) = feature_crop.output_size();
        let (grid_h, grid_w) = (fh.min(ch), fw.min(cw));
        let fc = LinearConfig::new(2 * w * grid_h * grid_w + BOX_INPUTS, r.hidden).init(device);
        let mut out = LinearConfig::new(r.hidden, CORRECTION_DIM).init(device);
        // Zero at the start: an added refiner changes nothing until it learns.
        out.weight = out.weight.map(|t| t.zeros_like());
        out.bias = out.bias.map(|p| p.map(|t| t.zeros_like()));
        Self { lidar_crop, feature_crop, lidar_convs, feature_conv, joint, fc, out, grid_h, grid_w }
    }

    /// The corrections `[n, 5]` of `boxes` (n >= 1) from one sample's LiDAR input `[1, lidar_channels, ny, nx]`
    /// and header features `[1, header_width, h4, w4]`; bounded (see the constants).
    pub fn corrections(&self, lidar: Tensor<4>, features: Tensor<4>, boxes: &[BevBox]) -> Tensor<2> {
        let device = features.device();
        let b = boxes_tensor(boxes, &device).unsqueeze_dim::<3>(0);
        let mut x = self.lidar_crop.forward(lidar, b.clone()); // [n, lidar_channels, lh, lw]
        for c in &self.lidar_convs {
            x = c.forward(x);
        }
        let f = self.feature_conv.forward(self.feature_crop.forward(features, b)); // [n, w, fh, fw]
        let (gh, gw) = (self.grid_h, self.grid_w);
        let x = x.narrow(2, 0, gh).narrow(3, 0, gw);
        let f = f.narrow(2, 0, gh).narrow(3, 0, gw);
        let x = self.joint.forward(Tensor::cat(vec![x, f], 1)); // [n, 2w, gh, gw]
        let n = boxes.len();
        let [_, c, _, _] = x.dims();
        let flat = x.reshape([n, c * gh * gw]);
        let inputs: Vec<f32> = boxes.iter().flat_map(box_inputs).collect();
        let inputs = Tensor::<2>::from_data(TensorData::new(inputs, [n, BOX_INPUTS]), &device);
        let raw = self.out.forward(relu(self.fc.forward(Tensor::cat(vec![flat, inputs], 1))));
        let scale = Tensor::<2>::from_data(TensorData::new(vec![MAX_SHIFT_M, MAX_SHIFT_M, MAX_TURN_RAD, MAX_LN_SIZE, MAX_LN_SIZE], [1, CORRECTION_DIM]), &device);
        tanh(raw) * scale
    }
}

/// The [`BOX_INPUTS`] features of a box (BEV frame, LiDAR at the origin).
pub fn box_inputs(b: &BevBox) -> [f32; BOX_INPUTS] {
    let (cos, sin) = (b.heading.cos(), b.heading.sin());
    let r = b.x.hypot(b.y);
    // The LiDAR, seen from the box centre, in the box frame.
    let (sx, sy) = (-(cos * b.x + sin * b.y), -(-sin * b.x + cos * b.y));
    let (ux, uy) = if r > 1e-3 { (sx / r, sy / r) } else { (0.0, 0.0) };
    let (ax, ay) = if r > 1e-3 { (b.x / r, b.y / r) } else { (1.0, 0.0) };
    [(b.length / 4.5).max(1e-3).ln(), (b.width / 2.0).max(1e-3).ln(), ux, uy, r / 50.0, ax, ay]
}

/// `b` moved by the correction `c` (`dx, dy` in its frame, `dheading`, `dln length`, `dln width`).
pub fn apply(b: &BevBox, c: &[f32]) -> BevBox {
    let (cos, sin) = (b.heading.cos(), b.heading.sin());
    let heading = b.heading + c[2];
    BevBox {
        x: b.x + cos * c[0] - sin * c[1],
        y: b.y + sin * c[0] + cos * c[1],
        // A zero correction is the identity, bit for bit (an untrained refiner scores as its checkpoint did).
        heading: if c[2] == 0.0 { b.heading } else { heading.sin().atan2(heading.cos()) },
        length: b.length * c[3].exp(),
        width: b.width * c[4].exp(),
    }
}

/// The correction that takes `b` onto the true box `t` (the inverse of [`apply`]), with the heading change
/// taken modulo a half turn into (-90, 90] deg: a box's outline does not tell front from back, and the refiner
/// only moves outlines.
pub fn target(b: &BevBox, t: &BevBox) -> [f32; CORRECTION_DIM] {
    let (cos, sin) = (b.heading.cos(), b.heading.sin());
    let (dx, dy) = (t.x - b.x, t.y - b.y);
    let mut dh = (t.heading - b.heading).sin().atan2((t.heading - b.heading).cos());
    if dh > std::f32::consts::FRAC_PI_2 {
        dh -= std::f32::consts::PI;
    } else if dh <= -std::f32::consts::FRAC_PI_2 {
        dh += std::f32::consts::PI;
    }
    [cos * dx + sin * dy, -sin * dx + cos * dy, dh, (t.length / b.length).ln(), (t.width / b.width).ln()]
}

/// Smooth L1 (Huber) of `pred - target`, summed over the correction values and averaged over rows; `beta` per
/// value (the squared zone's half-width).
pub fn smooth_l1(pred: Tensor<2>, target: Tensor<2>, beta: f32) -> Tensor<1> {
    let [n, _] = pred.dims();
    let d = (pred - target).abs();
    let m = d.clone().clamp_max(beta);
    let per = m.clone() * m.clone() * (0.5 / beta) + (d - m);
    per.sum() / (n.max(1) as f32)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::InputConfig;

    fn input() -> InputConfig {
        InputConfig { lidar_channels: 4, map_channels: 2, nx: 40, ny: 24, x_min_m: -8.0, y_min_m: -4.8, voxel_m: 0.4 }
    }

    #[test]
    fn a_target_is_the_correction_that_apply_undoes() {
        let b = BevBox { x: 3.0, y: -1.0, heading: 2.8, length: 4.2, width: 1.9 };
        for t in [
            BevBox { x: 3.3, y: -0.8, heading: 2.9, length: 4.6, width: 1.8 },
            // Across the +-180 deg seam.
            BevBox { x: 2.9, y: -1.1, heading: -3.1, length: 4.0, width: 2.0 },
        ] {
            let r = apply(&b, &target(&b, &t));
            assert!((r.x - t.x).abs() < 1e-5 && (r.y - t.y).abs() < 1e-5, "{r:?} {t:?}");
            assert!((r.length - t.length).abs() < 1e-5 && (r.width - t.width).abs() < 1e-5, "{r:?} {t:?}");
            let dh = (r.heading - t.heading).sin().abs();
            assert!(dh < 1e-5, "{r:?} {t:?}");
        }
        // A true box facing the other way: the outline turns by the small angle, not by a half turn.
        let back = BevBox { heading: b.heading + std::f32::consts::PI + 0.1, ..b };
        let c = target(&b, &back);
        assert!((c[2] - 0.1).abs() < 1e-5, "{c:?}");
        // Along the box: a true box 0.5 m ahead of a box facing +y is dx 0.5, dy 0.
        let up = BevBox { x: 0.0, y: 0.0, heading: std::f32::consts::FRAC_PI_2, length: 4.5, width: 2.0 };
        let c = target(&up, &BevBox { y: 0.5, ..up });
        assert!((c[0] - 0.5).abs() < 1e-6 && c[1].abs() < 1e-6, "{c:?}");
    }

    #[test]
    fn a_new_refiner_moves_no_box_and_its_corrections_are_bounded() {
        let device = Device::flex();
        let cfg = SpagnnConfig { refine: Some(RefineConfig { half_length_m: 3.0, half_width_m: 1.6, width: 8, hidden: 16, match_iou: 0.3, min_score: 0.1 }), ..SpagnnConfig::tiny(input()) };
        cfg.validate().unwrap();
        let r = Refiner::new(&cfg, cfg.refine.as_ref().unwrap(), &device);
        let (fh, fw) = cfg.feature_size();
        let lidar = Tensor::<4>::ones([1, 4, 24, 40], &device);
        let features = Tensor::<4>::ones([1, cfg.header_width, fh, fw], &device);
        let boxes = [BevBox { x: 1.0, y: 0.5, heading: 0.3, length: 4.5, width: 1.8 }, BevBox { x: -3.0, y: -1.0, heading: -2.0, length: 4.0, width: 2.0 }];
        let c = r.corrections(lidar.clone(), features.clone(), &boxes);
        assert_eq!(c.dims(), [2, CORRECTION_DIM]);
        assert!(c.into_data().convert::<f32>().try_to_vec::<f32>().unwrap().iter().all(|v| *v == 0.0), "the last layer starts at zero");
        // With its last layer set to large weights the corrections saturate at their bounds.
        let mut r = r;
        r.out.bias = r.out.bias.map(|p| p.map(|t| t.ones_like() * 100.0));
        let c = r.corrections(lidar, features, &boxes).into_data().convert::<f32>().try_to_vec::<f32>().unwrap();
        assert!((c[0] - MAX_SHIFT_M).abs() < 1e-4 && (c[2] - MAX_TURN_RAD).abs() < 1e-4 && (c[4] - MAX_LN_SIZE).abs() < 1e-4, "{c:?}");
    }

    #[test]
    fn the_lidar_crop_is_centred_on_the_box_and_turned_with_it() {
        let device = Device::flex();
        let cfg = SpagnnConfig { refine: Some(RefineConfig { half_length_m: 3.0, half_width_m: 1.6, width: 8, hidden: 16, match_iou: 0.3, min_score: 0.1 }), ..SpagnnConfig::tiny(input()) };
        let r = Refiner::new(&cfg, cfg.refine.as_ref().unwrap(), &device);
        let i = input();
        // One occupied voxel column in channel 2 at x in [2.0, 2.4), y in [0.8, 1.2): cell (ix 25, iy 14).
        let mut v = vec![0.0f32; 4 * i.ny * i.nx];
        v[2 * i.ny * i.nx + 14 * i.nx + 25] = 1.0;
        let lidar = Tensor::<4>::from_data(TensorData::new(v, [1, 4, i.ny, i.nx]), &device);
        // A box facing +y centred 1 m behind the voxel (along +y): the voxel is 1 m ahead of the centre.
        let b = BevBox { x: 2.2, y: 0.0, heading: std::f32::consts::FRAC_PI_2, length: 4.5, width: 2.0 };
        let crop = r.lidar_crop.forward(lidar, boxes_tensor(&[b], &device).unsqueeze_dim::<3>(0));
        let [n, c, h, w] = crop.dims();
        assert_eq!((n, c, h, w), (1, 4, 15, 8));
        let vals = crop.into_data().convert::<f32>().try_to_vec::<f32>().unwrap();
        let plane = &vals[2 * h * w..3 * h * w];
        let (best, _) = plane.iter().enumerate().fold((0, f32::MIN), |acc, (k, &x)| if x > acc.1 { (k, x) } else { acc });
        // Row r lies -3 + (r + 0.5) 0.4 m ahead: 1 m ahead is row 9 (centre 0.8 m) or 10 (1.2 m); column q lies
        // -1.6 + (q + 0.5) 0.4 m to the left: the voxel is straight ahead, columns 3 or 4.
        let (row, col) = (best / w, best % w);
        assert!((9..=10).contains(&row) && (3..=4).contains(&col), "peak at row {row} col {col}: {plane:?}");
        assert!(vals[..2 * h * w].iter().all(|x| *x == 0.0), "other channels stay empty");
    }

    #[test]
    fn the_box_inputs_say_where_the_lidar_is() {
        // A car 20 m ahead facing the LiDAR (heading 180 deg): the LiDAR is straight ahead of it, 20 m away, at
        // azimuth 0.
        let b = BevBox { x: 20.0, y: 0.0, heading: std::f32::consts::PI, length: 4.5, width: 2.0 };
        let v = box_inputs(&b);
        assert!(v[0].abs() < 1e-6 && v[1].abs() < 1e-6, "{v:?}");
        assert!((v[2] - 1.0).abs() < 1e-5 && v[3].abs() < 1e-5 && (v[4] - 0.4).abs() < 1e-6, "{v:?}");
        assert!((v[5] - 1.0).abs() < 1e-6 && v[6].abs() < 1e-6, "{v:?}");
        // To the left of the LiDAR, facing +x: the LiDAR is to its right (-y in its frame).
        let v = box_inputs(&BevBox { x: 0.0, y: 10.0, heading: 0.0, length: 4.5, width: 2.0 });
        assert!(v[2].abs() < 1e-6 && (v[3] + 1.0).abs() < 1e-6 && v[5].abs() < 1e-6 && (v[6] - 1.0).abs() < 1e-6, "{v:?}");
    }

    #[test]
    fn smooth_l1_is_quadratic_near_zero_and_linear_beyond() {
        let device = Device::flex();
        let p = Tensor::<2>::from_data(TensorData::new(vec![0.02f32, 1.0, 0.0, 0.0, 0.0], [1, 5]), &device);
        let z = Tensor::<2>::zeros([1, 5], &device);
        let v = smooth_l1(p, z, 0.05).into_data().convert::<f32>().try_to_vec::<f32>().unwrap()[0];
        // 0.5 * 0.02^2 / 0.05 + (1 - 0.025)
        assert!((v - (0.004 + 0.975)).abs() < 1e-6, "{v}");
    }
}

//! Anchors, box encoding, decoding (top-k by score, then NMS by BEV rotated IoU), detection targets and the
//! detection losses (binary cross-entropy with hard negative mining, smooth L1 on the positives' boxes).
//!
//! One anchor per cell of the 4x-downsampled feature map, centred at `(x_min + (j + 0.5) c, y_min + (i + 0.5) c)`
//! for row `i`, column `j`, cell `c` metres (the BEV layout of sensor_sim: rows are y). A box is encoded
//! against the anchor as `((x - ax) / c, (y - ay) / c, ln(w / w0), ln(l / l0), sin heading, cos heading)` with
//! `(l0, w0)` the configured mean box.

use burn::tensor::activation::relu;
use burn::tensor::{Device, Tensor, TensorData};
use scene::{OrientedBox, rotated_iou};

use crate::config::SpagnnConfig;

/// A box in the BEV (LiDAR) frame, metres and radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BevBox {
    /// Centre x.
    pub x: f32,
    /// Centre y.
    pub y: f32,
    /// Heading of the length axis.
    pub heading: f32,
    /// Extent along the heading.
    pub length: f32,
    /// Extent across it.
    pub width: f32,
}

impl BevBox {
    /// As a scene box (height 0: detections are BEV boxes).
    pub fn to_oriented(&self) -> OrientedBox {
        OrientedBox {
            x: f64::from(self.x),
            y: f64::from(self.y),
            heading: f64::from(self.heading),
            length: f64::from(self.length),
            width: f64::from(self.width),
            height: 0.0,
        }
    }
}

/// A decoded detection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detection {
    /// Confidence in (0, 1).
    pub score: f32,
    /// The box.
    pub bbox: BevBox,
}

/// The anchor grid of a configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Anchors {
    /// Rows.
    pub h: usize,
    /// Columns.
    pub w: usize,
    /// Cell size, metres.
    pub cell: f32,
    /// x of column 0's outer edge.
    pub x_min: f32,
    /// y of row 0's outer edge.
    pub y_min: f32,
    /// Mean box length.
    pub l0: f32,
    /// Mean box width.
    pub w0: f32,
}

impl Anchors {
    /// The anchors of `cfg`'s feature map.
    pub fn new(cfg: &SpagnnConfig) -> Self {
        let (h, w) = cfg.feature_size();
        Self {
            h,
            w,
            cell: cfg.feature_cell_m(),
            x_min: cfg.input.x_min_m,
            y_min: cfg.input.y_min_m,
            l0: cfg.detect.anchor_length_m,
            w0: cfg.detect.anchor_width_m,
        }
    }

    /// Anchor cells.
    pub fn len(&self) -> usize {
        self.h * self.w
    }

    /// Whether the grid is empty.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Centre of anchor `(i, j)`.
    pub fn center(&self, i: usize, j: usize) -> (f32, f32) {
        (self.x_min + (j as f32 + 0.5) * self.cell, self.y_min + (i as f32 + 0.5) * self.cell)
    }

    /// Encodes `b` against anchor `(i, j)`.
    pub fn encode(&self, i: usize, j: usize, b: &BevBox) -> [f32; 6] {
        let (ax, ay) = self.center(i, j);
        [
            (b.x - ax) / self.cell,
            (b.y - ay) / self.cell,
            (b.width.max(0.1) / self.w0).ln(),
            (b.length.max(0.1) / self.l0).ln(),
            b.heading.sin(),
            b.heading.cos(),
        ]
    }

    /// Decodes 6 regressed values at anchor `(i, j)`; log sizes are clamped to +-4 so a wild output stays finite.
    pub fn decode(&self, i: usize, j: usize, v: [f32; 6]) -> BevBox {
        let (ax, ay) = self.center(i, j);
        BevBox {
            x: ax + v[0] * self.cell,
            y: ay + v[1] * self.cell,
            width: self.w0 * v[2].clamp(-4.0, 4.0).exp(),
            length: self.l0 * v[3].clamp(-4.0, 4.0).exp(),
            heading: v[4].atan2(v[5]),
        }
    }
}

fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x).exp())
}

/// Decodes one sample: the `top_k` anchors by score, their boxes, greedy NMS at `nms_iou` (a box is dropped when
/// its IoU with a kept, higher-scored box exceeds the threshold), box voting at `vote_iou` if given (see
/// [`vote`]), then those with score >= `score_threshold`.
/// Ties in score keep the anchor order, so the result is deterministic.
///
/// # Shapes
/// `logits`: `h * w` values (row-major); `boxes`: `6 * h * w` (channel-major, `[6, h, w]`).
pub fn decode(anchors: &Anchors, logits: &[f32], boxes: &[f32], top_k: usize, nms_iou: f64, vote_iou: Option<f64>, score_threshold: f32) -> Vec<Detection> {
    let candidates = candidates(anchors, logits, boxes, top_k);
    let kept = match vote_iou {
        Some(t) => vote(nms(candidates.clone(), nms_iou), &candidates, t),
        None => nms(candidates, nms_iou),
    };
    kept.into_iter().filter(|d| d.score >= score_threshold).collect()
}

/// The `top_k` anchors of one sample by score (ties in anchor order), decoded, by descending score; anchors with
/// a non-finite logit or box are left out. Shapes as [`decode`].
pub fn candidates(anchors: &Anchors, logits: &[f32], boxes: &[f32], top_k: usize) -> Vec<Detection> {
    let n = anchors.len();
    let mut order: Vec<usize> = (0..n.min(logits.len())).collect();
    let key = |i: usize| if logits[i].is_nan() { f32::NEG_INFINITY } else { logits[i] };
    order.sort_by(|&a, &b| key(b).total_cmp(&key(a)).then(a.cmp(&b)));
    order.truncate(top_k);
    order
        .into_iter()
        .filter(|&k| logits[k].is_finite())
        .map(|k| {
            let (i, j) = (k / anchors.w, k % anchors.w);
            let v = std::array::from_fn(|c| boxes[c * n + k]);
            Detection { score: sigmoid(logits[k]), bbox: anchors.decode(i, j, v) }
        })
        .filter(|d| [d.bbox.x, d.bbox.y, d.bbox.heading, d.bbox.length, d.bbox.width].iter().all(|v| v.is_finite()))
        .collect()
}

/// A box seen in a view of the scene turned by `theta` (radians, counter-clockwise about the origin), turned back
/// into the plain view; the heading stays in (-pi, pi].
pub fn turn_back(b: BevBox, theta: f32) -> BevBox {
    use std::f32::consts::PI;
    let (s, c) = (-theta).sin_cos();
    let heading = (b.heading - theta + PI).rem_euclid(2.0 * PI) - PI;
    BevBox { x: c * b.x - s * b.y, y: s * b.x + c * b.y, heading, ..b }
}

/// Fuses the candidates of several views of one sample, each already in the plain view's frame (`views[0]` the
/// plain view's, by descending score). The plain view decides what is detected and how surely, as [`decode`]
/// does: greedy NMS of its candidates at `nms_iou`. Each kept box is then voted ([`vote`]) at `vote_iou` over the
/// candidates of every view, by descending score, so the turned views only help place it; scores are the plain
/// view's, and those >= `score_threshold` are returned. With the plain view alone this is [`decode`]'s result.
pub fn fuse(views: &[Vec<Detection>], nms_iou: f64, vote_iou: f64, score_threshold: f32) -> Vec<Detection> {
    let Some(plain) = views.first() else { return Vec::new() };
    let kept = nms(plain.clone(), nms_iou);
    let mut union: Vec<Detection> = views.concat();
    union.sort_by(|a, b| b.score.total_cmp(&a.score));
    vote(kept, &union, vote_iou).into_iter().filter(|d| d.score >= score_threshold).collect()
}

/// Box voting: each kept detection's box is replaced by the score-weighted mean of the `candidates` whose rotated
/// IoU with it is at least `vote_iou` and whose heading lies within 90 deg of its own (the kept box is one of them);
/// centre and log sizes are averaged, the heading through its unit vector. Scores are unchanged. With `vote_iou`
/// above the NMS threshold no candidate votes for two kept boxes.
pub fn vote(kept: Vec<Detection>, candidates: &[Detection], vote_iou: f64) -> Vec<Detection> {
    let shapes: Vec<OrientedBox> = candidates.iter().map(|c| c.bbox.to_oriented()).collect();
    kept.into_iter()
        .map(|d| {
            let k = d.bbox.to_oriented();
            let (mut sw, mut x, mut y, mut lw, mut ll, mut s, mut c) = (0.0f64, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
            for (cand, shape) in candidates.iter().zip(&shapes) {
                let aligned = (cand.bbox.heading - d.bbox.heading).cos() > 0.0;
                if aligned && rotated_iou(&k, shape) >= vote_iou {
                    let w = cand.score as f64;
                    sw += w;
                    x += w * cand.bbox.x as f64;
                    y += w * cand.bbox.y as f64;
                    lw += w * (cand.bbox.width as f64).ln();
                    ll += w * (cand.bbox.length as f64).ln();
                    s += w * (cand.bbox.heading as f64).sin();
                    c += w * (cand.bbox.heading as f64).cos();
                }
            }
            if !(sw > 0.0) || !(s.hypot(c) > 0.0) {
                return d;
            }
            let bbox = BevBox {
                x: (x / sw) as f32,
                y: (y / sw) as f32,
                width: (lw / sw).exp() as f32,
                length: (ll / sw).exp() as f32,
                heading: s.atan2(c) as f32,
            };
            Detection { score: d.score, bbox }
        })
        .collect()
}

/// Greedy NMS over detections sorted by descending score.
pub fn nms(sorted: Vec<Detection>, iou_threshold: f64) -> Vec<Detection> {
    let mut kept: Vec<(Detection, OrientedBox)> = Vec::new();
    for d in sorted {
        let b = d.bbox.to_oriented();
        if kept.iter().all(|(_, k)| rotated_iou(k, &b) <= iou_threshold) {
            kept.push((d, b));
        }
    }
    kept.into_iter().map(|(d, _)| d).collect()
}

/// Detection targets of one sample.
#[derive(Debug, Clone, PartialEq)]
pub struct DetectionTargets {
    /// 1 for positive anchors, `h * w`.
    pub cls: Vec<f32>,
    /// Encoded box of the positive anchors, `[6, h, w]` channel-major (0 elsewhere).
    pub reg: Vec<f32>,
    /// Positive anchors.
    pub positives: usize,
}

/// Positive anchors: those whose centre lies inside a ground-truth box, and the anchor under each box's centre
/// (so every box inside the grid has one); an anchor inside several boxes takes the one whose centre is nearest.
pub fn detection_targets(anchors: &Anchors, gt: &[BevBox]) -> DetectionTargets {
    let n = anchors.len();
    let mut owner: Vec<Option<(usize, f32)>> = vec![None; n];
    let mut claim = |k: usize, g: usize, d2: f32| {
        if owner[k].is_none_or(|(_, best)| d2 < best) {
            owner[k] = Some((g, d2));
        }
    };
    for (g, b) in gt.iter().enumerate() {
        let r = 0.5 * b.length.hypot(b.width);
        let (c, s) = (b.heading.cos(), b.heading.sin());
        let col = |x: f32| ((x - anchors.x_min) / anchors.cell).floor();
        let row = |y: f32| ((y - anchors.y_min) / anchors.cell).floor();
        let (j0, j1) = (col(b.x - r).max(0.0) as usize, col(b.x + r).min(anchors.w as f32 - 1.0));
        let (i0, i1) = (row(b.y - r).max(0.0) as usize, row(b.y + r).min(anchors.h as f32 - 1.0));
        if j1 >= 0.0 && i1 >= 0.0 {
            for i in i0..=i1 as usize {
                for j in j0..=j1 as usize {
                    let (ax, ay) = anchors.center(i, j);
                    let (dx, dy) = (ax - b.x, ay - b.y);
                    let (lon, lat) = (c * dx + s * dy, -s * dx + c * dy);
                    if lon.abs() <= 0.5 * b.length && lat.abs() <= 0.5 * b.width {
                        claim(i * anchors.w + j, g, dx * dx + dy * dy);
                    }
                }
            }
        }
        let (cj, ci) = (col(b.x), row(b.y));
        if cj >= 0.0 && ci >= 0.0 && (cj as usize) < anchors.w && (ci as usize) < anchors.h {
            let (i, j) = (ci as usize, cj as usize);
            let (ax, ay) = anchors.center(i, j);
            claim(i * anchors.w + j, g, -1.0 / (1.0 + (ax - b.x).powi(2) + (ay - b.y).powi(2)));
        }
    }
    let mut cls = vec![0.0; n];
    let mut reg = vec![0.0; 6 * n];
    let mut positives = 0;
    for (k, o) in owner.iter().enumerate() {
        if let Some((g, _)) = o {
            cls[k] = 1.0;
            positives += 1;
            let v = anchors.encode(k / anchors.w, k % anchors.w, &gt[*g]);
            for (c, value) in v.into_iter().enumerate() {
                reg[c * n + k] = value;
            }
        }
    }
    DetectionTargets { cls, reg, positives }
}

/// Per-anchor binary cross-entropy with logits, `max(x, 0) - x y + ln(1 + e^-|x|)`.
pub fn bce_with_logits<const D: usize>(logits: Tensor<D>, targets: Tensor<D>) -> Tensor<D> {
    relu(logits.clone()) - logits.clone() * targets + (logits.abs().neg().exp() + 1.0).log()
}

/// Smooth L1 (Huber with beta 1), element-wise.
pub fn smooth_l1<const D: usize>(diff: Tensor<D>) -> Tensor<D> {
    let a = diff.abs();
    let quadratic = a.clone().clamp_max(1.0);
    // 0.5 q^2 + (a - q): equals 0.5 a^2 below 1 and a - 0.5 above.
    quadratic.clone().square() * 0.5 + (a - quadratic)
}

/// The hard-negative mask: every positive, plus the `ratio x positives` (at least `min_negatives`)
/// negatives of highest loss. Ties keep the lower index.
pub fn mining_mask(cls_targets: &[f32], losses: &[f32], ratio: usize, min_negatives: usize) -> Vec<f32> {
    let positives = cls_targets.iter().filter(|&&t| t > 0.5).count();
    let mut negatives: Vec<usize> = (0..cls_targets.len()).filter(|&k| cls_targets[k] <= 0.5).collect();
    let want = (ratio * positives).max(min_negatives).min(negatives.len());
    let key = |k: usize| if losses[k].is_nan() { f32::INFINITY } else { losses[k] };
    negatives.sort_by(|&a, &b| key(b).total_cmp(&key(a)).then(a.cmp(&b)));
    let mut mask: Vec<f32> = cls_targets.iter().map(|&t| if t > 0.5 { 1.0 } else { 0.0 }).collect();
    for &k in &negatives[..want] {
        mask[k] = 1.0;
    }
    mask
}

/// The two detection loss terms of a batch.
pub struct DetectionLoss {
    /// Mean BCE over the mined anchors.
    pub cls: Tensor<1>,
    /// Smooth L1 summed over the 6 box values, mean over positive anchors (0 without positives).
    pub reg: Tensor<1>,
}

/// Detection losses of a batch.
///
/// # Shapes
/// `logits`: `[b, 1, h, w]`; `boxes`: `[b, 6, h, w]`; `targets`: one per sample.
pub fn detection_loss(logits: Tensor<4>, boxes: Tensor<4>, targets: &[DetectionTargets], ratio: usize, min_negatives: usize) -> DetectionLoss {
    let device = logits.device();
    let [b, _, h, w] = logits.dims();
    let n = h * w;
    let cls_t: Vec<f32> = targets.iter().flat_map(|t| t.cls.iter().copied()).collect();
    let reg_t: Vec<f32> = targets.iter().flat_map(|t| t.reg.iter().copied()).collect();
    let cls_t = Tensor::<4>::from_data(TensorData::new(cls_t, [b, 1, h, w]), &device);
    let reg_t = Tensor::<4>::from_data(TensorData::new(reg_t, [b, 6, h, w]), &device);
    let bce = bce_with_logits(logits, cls_t.clone()); // [b, 1, h, w]
    let values: Vec<f32> = bce.clone().into_data().convert::<f32>().try_to_vec::<f32>().unwrap_or_default();
    let mut mask = Vec::with_capacity(b * n);
    for (s, t) in targets.iter().enumerate() {
        mask.extend(mining_mask(&t.cls, &values[s * n..(s + 1) * n], ratio, min_negatives));
    }
    let selected = mask.iter().sum::<f32>().max(1.0);
    let mask = Tensor::<4>::from_data(TensorData::new(mask, [b, 1, h, w]), &device);
    let cls = (bce * mask).sum() / selected;
    let positives = targets.iter().map(|t| t.positives).sum::<usize>();
    let reg = (smooth_l1(boxes - reg_t) * cls_t).sum() / (positives.max(1) as f32);
    DetectionLoss { cls, reg }
}

/// Boxes as the `[n, 3]` `(x, y, heading)` tensor RRoI and T_uv take.
pub fn boxes_tensor(boxes: &[BevBox], device: &Device) -> Tensor<2> {
    let data: Vec<f32> = boxes.iter().flat_map(|b| [b.x, b.y, b.heading]).collect();
    Tensor::<2>::from_data(TensorData::new(data, [boxes.len(), 3]), device)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{InputConfig, SpagnnConfig};

    fn anchors() -> Anchors {
        let input = InputConfig { lidar_channels: 5, map_channels: 17, nx: 100, ny: 50, x_min_m: -20.0, y_min_m: -10.0, voxel_m: 0.4 };
        Anchors::new(&SpagnnConfig::cpu(input))
    }

    #[test]
    fn turned_boxes_turn_back_corner_for_corner() {
        let b = BevBox { x: 7.3, y: 4.1, heading: 2.9, length: 4.6, width: 1.9 };
        for deg in [-20.0f32, -10.0, 10.0, 45.0, 180.0] {
            let theta = deg.to_radians();
            // The box as the turned view sees it: every point turned by theta.
            let (s, c) = (f64::from(theta).sin(), f64::from(theta).cos());
            let turn = |[x, y]: [f64; 2]| [c * x - s * y, s * x + c * y];
            let [tx, ty] = turn([f64::from(b.x), f64::from(b.y)]);
            let seen = BevBox { x: tx as f32, y: ty as f32, heading: b.heading + theta, ..b };
            let back = turn_back(seen, theta);
            let (o, r) = (b.to_oriented(), back.to_oriented());
            // The front stays the front, and the corners come back where they were.
            for (p, q) in o.corners().iter().chain([&o.front_center()]).zip(r.corners().iter().chain([&r.front_center()])) {
                assert!((p[0] - q[0]).abs() < 1e-4 && (p[1] - q[1]).abs() < 1e-4, "{deg} deg: {p:?} vs {q:?}");
            }
            assert!(back.heading.abs() <= std::f32::consts::PI, "{deg} deg: heading {}", back.heading);
        }
    }

    #[test]
    fn fusion_keeps_the_plain_views_detections_and_votes_over_every_view() {
        let car = BevBox { x: 0.0, y: 0.0, heading: 0.0, length: 4.5, width: 1.8 };
        let far = BevBox { x: 20.0, y: 5.0, heading: 1.0, ..car };
        let det = |score, bbox| Detection { score, bbox };
        let plain = vec![det(0.9, car), det(0.6, far)];
        // The turned view sees the car 0.2 m further along x, facing the same way, and a box the plain view has not.
        let turned = vec![det(0.95, BevBox { x: 0.2, ..car }), det(0.8, BevBox { x: -15.0, ..car }), det(0.9, BevBox { x: -0.2, heading: std::f32::consts::PI, ..car })];
        let out = fuse(&[plain.clone(), turned], 0.1, 0.5, 0.0);
        // What is detected, and how surely, is the plain view's.
        assert_eq!(out.iter().map(|d| d.score).collect::<Vec<_>>(), vec![0.9, 0.6]);
        // The car's box is the score-weighted mean of its aligned candidates (the reversed one does not vote).
        let want = (0.95 * 0.2) / (0.9 + 0.95);
        assert!((out[0].bbox.x - want).abs() < 1e-6 && out[0].bbox.heading == 0.0, "{:?}", out[0].bbox);
        // The far box had no turned candidate: unchanged.
        assert_eq!(out[1].bbox, far);
        // The threshold applies to the plain scores.
        assert_eq!(fuse(&[plain.clone(), Vec::new()], 0.1, 0.5, 0.7).len(), 1);
        // The plain view alone is decode's voting.
        assert_eq!(fuse(&[plain.clone()], 0.1, 0.5, 0.0), vote(nms(plain.clone(), 0.1), &plain, 0.5));
        assert!(fuse(&[], 0.1, 0.5, 0.0).is_empty());
    }

    #[test]
    fn encode_decode_round_trip() {
        let a = anchors();
        assert_eq!((a.h, a.w, a.cell), (13, 25, 1.6));
        let b = BevBox { x: 3.3, y: -1.2, heading: 2.5, length: 4.8, width: 1.9 };
        let d = a.decode(5, 14, a.encode(5, 14, &b));
        for (x, y) in [(d.x, b.x), (d.y, b.y), (d.heading, b.heading), (d.length, b.length), (d.width, b.width)] {
            assert!((x - y).abs() < 1e-5, "{x} vs {y}");
        }
    }

    #[test]
    fn every_box_gets_a_positive_and_targets_decode_back() {
        let a = anchors();
        let gt = [
            BevBox { x: 0.0, y: 0.0, heading: 0.3, length: 4.5, width: 1.8 },
            BevBox { x: 10.1, y: 5.0, heading: -1.6, length: 4.0, width: 1.7 },
        ];
        let t = detection_targets(&a, &gt);
        assert!(t.positives >= 2);
        let n = a.len();
        for k in (0..n).filter(|&k| t.cls[k] > 0.5) {
            let v = std::array::from_fn(|c| t.reg[c * n + k]);
            let d = a.decode(k / a.w, k % a.w, v);
            assert!(gt.iter().any(|g| (g.x - d.x).abs() < 1e-4 && (g.y - d.y).abs() < 1e-4), "{d:?}");
        }
    }

    #[test]
    fn nms_keeps_the_best_of_overlapping_boxes() {
        let b = |x: f32, score: f32| Detection { score, bbox: BevBox { x, y: 0.0, heading: 0.0, length: 4.0, width: 2.0 } };
        let kept = nms(vec![b(0.0, 0.9), b(0.5, 0.8), b(10.0, 0.7), b(3.9, 0.6)], 0.1);
        // 0.5 overlaps the first by IoU 0.78; 3.9 overlaps it by 0.1 / 7.9 = 0.013 (< 0.1): kept.
        assert_eq!(kept.iter().map(|d| d.bbox.x).collect::<Vec<_>>(), vec![0.0, 10.0, 3.9]);
    }

    #[test]
    fn voting_averages_the_overlapping_candidates() {
        let b = |x: f32, heading: f32, length: f32, score: f32| Detection { score, bbox: BevBox { x, y: 0.0, heading, length, width: 2.0 } };
        // Two aligned voters at IoU >= 0.5 with the kept box, one flipped (heading pi) and one far away.
        let cands = vec![b(0.0, 0.1, 4.0, 0.6), b(0.6, -0.1, 4.0 * 1.21, 0.3), b(0.2, std::f32::consts::PI, 4.0, 0.3), b(10.0, 0.0, 4.0, 0.3)];
        let kept = nms(cands.clone(), 0.1);
        assert_eq!(kept.len(), 2);
        let v = vote(kept, &cands, 0.5);
        let d = &v[0];
        assert_eq!(d.score, 0.6);
        // x: (0.6 * 0 + 0.3 * 0.6) / 0.9; length: exp((0.6 ln 4 + 0.3 ln 4.84) / 0.9) = 4 * 1.1^(2/3) (= 4.3...)
        assert!((d.bbox.x - 0.2).abs() < 1e-5, "{d:?}");
        assert!((d.bbox.length - 4.0 * 1.1f32.powf(2.0 / 3.0)).abs() < 1e-4, "{d:?}");
        // heading: atan2(0.6 sin 0.1 - 0.3 sin 0.1, (0.6 + 0.3) cos 0.1) = atan(tan(0.1) / 3)
        assert!((d.bbox.heading - (0.1f32.tan() / 3.0).atan()).abs() < 1e-5, "{d:?}");
        assert_eq!(v[1], cands[3], "a box without other voters stays as it was");
    }

    #[test]
    fn decode_takes_top_k_then_threshold() {
        let a = anchors();
        let n = a.len();
        let mut logits = vec![-10.0; n];
        logits[3] = 3.0;
        logits[200] = 2.0;
        logits[100] = 1.0;
        let boxes = vec![0.0; 6 * n];
        let dets = decode(&a, &logits, &boxes, 2, 0.1, None, 0.0);
        assert_eq!(dets.len(), 2);
        assert!((dets[0].score - sigmoid(3.0)).abs() < 1e-6);
        let (x, y) = a.center(200 / a.w, 200 % a.w);
        assert_eq!((dets[1].bbox.x, dets[1].bbox.y), (x, y));
        assert_eq!(decode(&a, &logits, &boxes, 200, 0.1, None, 0.8).len(), 2);
    }

    #[test]
    fn mining_takes_three_hardest_negatives_per_positive() {
        let cls = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let loss = [0.1, 0.5, 0.9, 0.2, 0.8, 0.7, 0.05, 0.3];
        let m = mining_mask(&cls, &loss, 3, 0);
        assert_eq!(m, vec![1.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 0.0]);
        let none = mining_mask(&[0.0; 8], &loss, 3, 2);
        assert_eq!(none.iter().sum::<f32>(), 2.0);
    }

    #[test]
    fn bce_and_smooth_l1_closed_form() {
        let device = Device::flex();
        let x = Tensor::<1>::from_data(TensorData::new(vec![0.0f32, 2.0, -3.0], [3]), &device);
        let y = Tensor::<1>::from_data(TensorData::new(vec![1.0f32, 0.0, 0.0], [3]), &device);
        let v: Vec<f32> = bce_with_logits(x.clone(), y).into_data().try_to_vec::<f32>().unwrap();
        let want = [std::f32::consts::LN_2, (1.0f32 + 2.0f32.exp()).ln(), (1.0f32 + (-3.0f32).exp()).ln()];
        for (a, b) in v.iter().zip(want) {
            assert!((a - b).abs() < 1e-5, "{a} vs {b}");
        }
        let s: Vec<f32> = smooth_l1(x).into_data().try_to_vec::<f32>().unwrap();
        assert_eq!(s, vec![0.0, 1.5, 2.5]);
    }
}

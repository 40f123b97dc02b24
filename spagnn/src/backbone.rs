//! The two-stream backbone (PIXOR-style, GroupNorm throughout) and the header CNN_F with its two output
//! convolutions.
//!
//! Each stream: a 3x3 stem convolution of stride `stem_stride`, then four residual blocks. A block of `n`
//! layers is `n` 3x3 convolutions (GroupNorm + ReLU after each but the last; the first carries the block's
//! stride) whose sum with a 1x1 projection of the block's input (strided like it) goes through a final ReLU.
//! With the paper's strides (1, 2, 2, 2) after a stride-2 stem the blocks output at 2x, 4x, 8x and 16x
//! downsampling; the stream's output is their concatenation at 4x (bilinear resampling of the other three,
//! PIXOR's multi-resolution features). The header concatenates both streams and runs `header_layers` 3x3
//! convolutions of `header_width` filters; its last feature map is what Rotated RoI Align reads, and two 1x1
//! output convolutions give per anchor cell a confidence logit and 6 box values
//! `(dx, dy, log w, log l, sin, cos)`.

use burn::module::Module;
use burn::nn::conv::{Conv2d, Conv2dConfig};
use burn::nn::{GroupNorm, GroupNormConfig, PaddingConfig2d};
use burn::tensor::activation::relu;
use burn::tensor::{Device, Tensor, TensorData};

use crate::config::{SENSOR_RAY_CHANNELS, SpagnnConfig, StreamConfig, sensor_ray_channels};
use crate::free_space::{FREE_SPACE_CHANNELS, FreeSpace};

/// GroupNorm groups for `channels`: 32 (Wu and He's default) or fewer so that each group has >= 4 channels.
pub fn groups_for(channels: usize) -> usize {
    let mut g = 32;
    while g > 1 && (channels % g != 0 || channels / g < 4) {
        g /= 2;
    }
    g
}

/// 3x3 (or 1x1) convolution with "same" padding.
fn conv(cin: usize, cout: usize, k: usize, stride: usize, bias: bool, device: &Device) -> Conv2d {
    let p = k / 2;
    Conv2dConfig::new([cin, cout], [k, k])
        .with_stride([stride, stride])
        .with_padding(PaddingConfig2d::Explicit(p, p, p, p))
        .with_bias(bias)
        .init(device)
}

fn norm(channels: usize, device: &Device) -> GroupNorm {
    GroupNormConfig::new(groups_for(channels), channels).init(device)
}

/// Convolution + GroupNorm + ReLU.
#[derive(Module, Debug)]
pub struct ConvGn {
    conv: Conv2d,
    norm: GroupNorm,
}

impl ConvGn {
    /// The convolution's kernel, `[cout, cin, k, k]`.
    pub fn kernel(&self) -> Tensor<4> {
        self.conv.weight.val()
    }

    /// A `k x k` convolution of stride `stride`.
    pub fn new(cin: usize, cout: usize, k: usize, stride: usize, device: &Device) -> Self {
        Self { conv: conv(cin, cout, k, stride, false, device), norm: norm(cout, device) }
    }

    /// `[b, cin, h, w]` -> `[b, cout, h / stride, w / stride]` (rounded up).
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        crate::norm_kernels::group_norm(&self.norm, crate::kernels::conv2d(&self.conv, x), true)
    }

    /// Without the ReLU.
    fn forward_linear(&self, x: Tensor<4>) -> Tensor<4> {
        crate::norm_kernels::group_norm(&self.norm, crate::kernels::conv2d(&self.conv, x), false)
    }
}

/// A residual block of `layers` convolutions.
#[derive(Module, Debug)]
pub struct ResBlock {
    convs: Vec<ConvGn>,
    skip: ConvGn,
}

impl ResBlock {
    fn new(cin: usize, cout: usize, layers: usize, stride: usize, device: &Device) -> Self {
        let convs = (0..layers).map(|i| ConvGn::new(if i == 0 { cin } else { cout }, cout, 3, if i == 0 { stride } else { 1 }, device)).collect();
        Self { convs, skip: ConvGn::new(cin, cout, 1, stride, device) }
    }

    fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let skip = self.skip.forward_linear(x.clone());
        let last = self.convs.len() - 1;
        let mut y = x;
        for (i, c) in self.convs.iter().enumerate() {
            y = if i == last { c.forward_linear(y) } else { c.forward(y) };
        }
        relu(y + skip)
    }
}

/// One stream: stem + four residual blocks, multi-resolution output at the second block's resolution.
#[derive(Module, Debug)]
pub struct Stream {
    stem: ConvGn,
    blocks: Vec<ResBlock>,
}

impl Stream {
    /// A stream over `cin` input channels.
    pub fn new(cin: usize, cfg: &StreamConfig, stem_stride: usize, device: &Device) -> Self {
        let stem = ConvGn::new(cin, cfg.widths[0], 3, stem_stride, device);
        let mut blocks = Vec::new();
        let mut c = cfg.widths[0];
        for i in 0..4 {
            blocks.push(ResBlock::new(c, cfg.widths[i], cfg.layers[i], cfg.strides[i], device));
            c = cfg.widths[i];
        }
        Self { stem, blocks }
    }

    /// The stem's kernel, `[widths[0], cin, 3, 3]`.
    pub fn stem_kernel(&self) -> Tensor<4> {
        self.stem.kernel()
    }

    /// Output channels: the sum of the blocks' widths.
    pub fn out_channels(cfg: &StreamConfig) -> usize {
        cfg.widths.iter().sum()
    }

    /// `[b, cin, h, w]` -> `[b, sum(widths), h4, w4]` with `(h4, w4)` the second block's output size.
    pub fn forward(&self, x: Tensor<4>) -> Tensor<4> {
        let mut y = self.stem.forward(x);
        let mut outs = Vec::with_capacity(4);
        for b in &self.blocks {
            y = b.forward(y);
            outs.push(y.clone());
        }
        let [_, _, h, w] = outs[1].dims();
        let outs = outs
            .into_iter()
            .map(|o| {
                let [_, _, oh, ow] = o.dims();
                if (oh, ow) == (h, w) {
                    o
                } else {
                    crate::kernels::resize_bilinear(o, [h, w])
                }
            })
            .collect();
        Tensor::cat(outs, 1)
    }
}

/// What the backbone and header give per anchor cell.
#[derive(Debug, Clone)]
pub struct HeaderOutput {
    /// The header's last feature map, `[b, header_width, h4, w4]` (what RRoI reads).
    pub features: Tensor<4>,
    /// Confidence logits, `[b, 1, h4, w4]`.
    pub logits: Tensor<4>,
    /// Box values `(dx, dy, log w, log l, sin, cos)`, `[b, 6, h4, w4]`.
    pub boxes: Tensor<4>,
}

/// Both streams and the header.
#[derive(Module, Debug)]
pub struct Backbone {
    lidar: Stream,
    map: Stream,
    header: Vec<ConvGn>,
    cls: Conv2d,
    reg: Conv2d,
    /// The sensor-ray channels that join the LiDAR input (`SpagnnConfig::sensor_rays`), computed once, else `None`.
    #[module(skip)]
    rays: Option<Vec<f32>>,
    /// The free-space test (`SpagnnConfig::free_space`), else `None`.
    #[module(skip)]
    free: Option<FreeSpace>,
}

impl Backbone {
    /// The LiDAR stream's stem kernel, `[width, SpagnnConfig::lidar_stem_channels, 3, 3]`: how the first layer
    /// weighs each input channel (occupancy, then free space, then sensor rays).
    pub fn lidar_stem_kernel(&self) -> Tensor<4> {
        self.lidar.stem_kernel()
    }

    /// The backbone of `cfg`.
    pub fn new(cfg: &SpagnnConfig, device: &Device) -> Self {
        let lidar = Stream::new(cfg.lidar_stem_channels(), &cfg.lidar_stream, cfg.stem_stride, device);
        let map = Stream::new(cfg.input.map_channels.max(1), &cfg.map_stream, cfg.stem_stride, device);
        let mut c = Stream::out_channels(&cfg.lidar_stream) + Stream::out_channels(&cfg.map_stream);
        let mut header = Vec::new();
        for _ in 0..cfg.header_layers {
            header.push(ConvGn::new(c, cfg.header_width, 3, 1, device));
            c = cfg.header_width;
        }
        let cls = conv(c, 1, 1, 1, true, device);
        let reg = conv(c, 6, 1, 1, true, device);
        Self { lidar, map, header, cls, reg, rays: cfg.sensor_rays.then(|| sensor_ray_channels(&cfg.input, cfg.sensor_ray_gain)),
            free: cfg.free_space.as_ref().map(|f| FreeSpace::new(&cfg.input, f)),
        }
    }

    /// - `lidar`: `[b, lidar_channels, ny, nx]`; `map`: `[b, map_channels, ny, nx]` (values 0..1). With
    ///   free space on, its map of the newest sweep is appended to `lidar` here (computed on the host), then with
    ///   sensor rays on, their three channels.
    pub fn forward(&self, lidar: Tensor<4>, map: Tensor<4>) -> HeaderOutput {
        let lidar = match &self.free {
            None => lidar,
            Some(fs) => {
                let [b, _, h, w] = lidar.dims();
                let current = lidar.clone().narrow(1, 0, fs.slices()).into_data().convert::<f32>().try_to_vec::<f32>().unwrap_or_default();
                let free = Tensor::<4>::from_data(TensorData::new(fs.batch(&current, b), [b, FREE_SPACE_CHANNELS, h, w]), &lidar.device());
                Tensor::cat(vec![lidar, free], 1)
            }
        };
        let lidar = match &self.rays {
            None => lidar,
            Some(one) => {
                let [b, _, h, w] = lidar.dims();
                let all = one.repeat(b);
                let rays = Tensor::<4>::from_data(TensorData::new(all, [b, SENSOR_RAY_CHANNELS, h, w]), &lidar.device());
                Tensor::cat(vec![lidar, rays], 1)
            }
        };
        let mut x = Tensor::cat(vec![self.lidar.forward(lidar), self.map.forward(map)], 1);
        for c in &self.header {
            x = c.forward(x);
        }
        HeaderOutput { logits: crate::kernels::conv2d(&self.cls, x.clone()), boxes: crate::kernels::conv2d(&self.reg, x.clone()), features: x }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::InputConfig;

    #[test]
    fn group_counts() {
        assert_eq!(groups_for(16), 4);
        assert_eq!(groups_for(32), 8);
        assert_eq!(groups_for(128), 32);
        assert_eq!(groups_for(256), 32);
        assert_eq!(groups_for(6), 1);
    }

    #[test]
    fn backbone_shapes_at_4x() {
        let device = Device::flex();
        let input = InputConfig { lidar_channels: 6, map_channels: 3, nx: 50, ny: 30, x_min_m: -10.0, y_min_m: -6.0, voxel_m: 0.4 };
        let cfg = SpagnnConfig::tiny(input);
        let bb = Backbone::new(&cfg, &device);
        let out = bb.forward(Tensor::zeros([2, 6, 30, 50], &device), Tensor::zeros([2, 3, 30, 50], &device));
        let (h4, w4) = cfg.feature_size();
        assert_eq!((h4, w4), (8, 13));
        assert_eq!(out.features.dims(), [2, cfg.header_width, h4, w4]);
        assert_eq!(out.logits.dims(), [2, 1, h4, w4]);
        assert_eq!(out.boxes.dims(), [2, 6, h4, w4]);
    }
}

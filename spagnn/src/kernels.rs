//! Faster CPU kernels for the `flex` backend, through a burn backend extension: the model's convolutions
//! (forward and both gradients) as large GEMMs, and the backward pass of Rotated RoI Align's sampling.
//!
//! burn-flex 0.22.1 runs a convolution's forward pass as a tiled im2col + GEMM with many small GEMM calls,
//! and takes the two gradients from burn's generic decompositions: the input gradient as a transposed
//! convolution, and the weight gradient as a convolution of the input by the output gradient, whose
//! "kernel" is the whole output map (one narrow, single-threaded GEMM per input channel, and near-scalar
//! loops where there are few channels). Its `grid_sample_2d` has no backward of its own, so under autodiff
//! burn records its generic decomposition (about 40 gathers, scatters and index computations).
//!
//! Here, per sample, with `cols` the im2col matrix of the input (`[c_in k_h k_w, h_out w_out]`):
//! - forward: `Y = W cols`, one GEMM of `[c_out, K] x [K, P]`;
//! - weight gradient: `dW += dY cols^T`, one GEMM of `[c_out, P] x [P, K]` accumulated over the batch in
//!   order;
//! - input gradient: `dcols = W^T dY`, one GEMM of `[K, c_out] x [c_out, P]`, then col2im, each input
//!   channel's plane summed by one thread in a fixed order;
//! - the samples' im2col matrices side by side, so that one GEMM serves every sample (the second stage's
//!   twenty small regions as much as the backbone's two samples), within a 16 MB budget; a larger sample
//!   (the paper grid's stem) is cut into bands of output rows.
//!
//! The GEMMs are gemm's (burn-flex's own), split over the output rows and columns only, so every sum runs
//! in the same order whatever the thread count: results stay bit-reproducible, and equal across thread
//! counts (tested). They differ from burn-flex's own convolution by float rounding (a few 1e-6).
//!
//! The sampling computes each sample point's four bilinear taps once; forward, each (sample, channel) plane
//! is one task, with burn-flex's own arithmetic (the same bits, where burn-flex runs one thread); backward,
//! the features' gradient is scattered per plane, one task a plane.
//!
//! [`conv2d`] takes this path for ungrouped, explicitly and symmetrically padded convolutions on `flex`
//! (every convolution of the model; a bias is added after, by burn), and [`Conv2d::forward`] otherwise; [`grid_sample`] for every sampling on `flex`. `INTERPLAY_FLEX_KERNELS=burn` turns both off,
//! for side-by-side timing (`harness bench model`).

use burn::backend::autodiff::NodeId;
use burn::backend::autodiff::checkpoint::base::Checkpointer;
use burn::backend::autodiff::checkpoint::strategy::CheckpointStrategy;
use burn::backend::autodiff::grads::Gradients;
use burn::backend::autodiff::ops::{Backward, Ops, OpsKind};
use burn::backend::flex::FlexTensor;
use burn::backend::ops::{ConvOptions, FloatTensorOps, ModuleOps};
use burn::backend::tensor::FloatTensor;
use burn::backend::{Autodiff, Backend, DispatchDevice, Flex, backend_extension};
use burn::nn::PaddingConfig2d;
use burn::nn::conv::Conv2d;
use burn::tensor::ops::{GridSampleOptions, GridSamplePaddingMode, InterpolateMode, InterpolateOptions};
use burn::tensor::{DType, Tensor, TensorData};
use rayon::prelude::*;

/// The extension: a bias-free 2-D convolution whose gradients are this module's GEMMs on `flex`.
#[backend_extension(Flex, Autodiff)]
pub trait ConvKernels: Backend {
    /// `x` `[b, c_in, h, w]` convolved with `weight` `[c_out, c_in, k_h, k_w]`, no bias.
    fn conv2d_gemm_grads(x: FloatTensor<Self>, weight: FloatTensor<Self>, options: ConvOptions<2>) -> FloatTensor<Self>;

    /// `grid_sample_2d` of `features` `[b, c, h, w]` at `grid` `[b, h_out, w_out, 2]`: bilinear, zero padding,
    /// `align_corners = false` (Rotated RoI Align's sampling).
    ///
    /// With `regions` > 1 the grid's rows are `regions` blocks of `h_out / regions` (one region each) and the
    /// output is region-major, `[b regions, c, h_out / regions, w_out]` (Rotated RoI Align's layout), written
    /// so directly instead of transposed afterwards.
    fn grid_sample_bilinear(features: FloatTensor<Self>, grid: FloatTensor<Self>, regions: usize) -> FloatTensor<Self>;

    /// Bilinear resampling of `x` `[b, c, h, w]` to `[b, c, size[0], size[1]]`, `align_corners = false` (the
    /// streams' multi-resolution concatenation).
    fn resize_bilinear(x: FloatTensor<Self>, size: [usize; 2]) -> FloatTensor<Self>;
}

impl ConvKernels for Flex {
    fn resize_bilinear(x: FloatTensor<Self>, size: [usize; 2]) -> FloatTensor<Self> {
        resize_forward(&x, size)
    }

    fn conv2d_gemm_grads(x: FloatTensor<Self>, weight: FloatTensor<Self>, options: ConvOptions<2>) -> FloatTensor<Self> {
        conv_forward(x, weight, options)
    }

    fn grid_sample_bilinear(features: FloatTensor<Self>, grid: FloatTensor<Self>, regions: usize) -> FloatTensor<Self> {
        grid_sample_forward(features, grid, regions)
    }
}

impl<C: CheckpointStrategy> ConvKernels for Autodiff<Flex, C> {
    fn conv2d_gemm_grads(x: FloatTensor<Self>, weight: FloatTensor<Self>, options: ConvOptions<2>) -> FloatTensor<Self> {
        #[derive(Debug)]
        struct GemmConvBackward;

        impl Backward<Flex, 2> for GemmConvBackward {
            type State = (NodeId, NodeId, ConvOptions<2>);

            fn backward(self, ops: Ops<Self::State, 2>, grads: &mut Gradients, checkpointer: &mut Checkpointer) {
                let [node_x, node_w] = ops.parents;
                let grad = grads.consume::<Flex>(&ops.node);
                let (x_state, w_state, options) = ops.state;
                let x: FlexTensor = checkpointer.retrieve_node_output(x_state);
                let w: FlexTensor = checkpointer.retrieve_node_output(w_state);
                if let Some(node) = node_x {
                    grads.register::<Flex>(node.id, input_grad(&x, &w, &grad, &options));
                }
                if let Some(node) = node_w {
                    grads.register::<Flex>(node.id, weight_grad(&x, &w, &grad, &options));
                }
            }
        }

        match GemmConvBackward.prepare::<C>([x.node(), weight.node()]).compute_bound().stateful() {
            OpsKind::Tracked(mut prep) => {
                let x_state = prep.checkpoint(&x);
                let w_state = prep.checkpoint(&weight);
                let out = conv_forward(x.into_primitive(), weight.into_primitive(), options.clone());
                prep.finish((x_state, w_state, options), out)
            }
            OpsKind::UnTracked(prep) => prep.finish(conv_forward(x.into_primitive(), weight.into_primitive(), options)),
        }
    }

    fn resize_bilinear(x: FloatTensor<Self>, size: [usize; 2]) -> FloatTensor<Self> {
        #[derive(Debug)]
        struct ResizeBackward;

        impl Backward<Flex, 1> for ResizeBackward {
            type State = [usize; 4];

            fn backward(self, ops: Ops<Self::State, 1>, grads: &mut Gradients, _checkpointer: &mut Checkpointer) {
                let [node_x] = ops.parents;
                let grad = grads.consume::<Flex>(&ops.node);
                if let Some(node) = node_x {
                    grads.register::<Flex>(node.id, resize_backward(&grad, ops.state));
                }
            }
        }

        let shape = {
            use burn::backend::TensorMetadata;
            let d = x.primitive().shape();
            [d[0], d[1], d[2], d[3]]
        };
        match ResizeBackward.prepare::<C>([x.node()]).compute_bound().stateful() {
            OpsKind::Tracked(prep) => prep.finish(shape, resize_forward(&x.into_primitive(), size)),
            OpsKind::UnTracked(prep) => prep.finish(resize_forward(&x.into_primitive(), size)),
        }
    }

    fn grid_sample_bilinear(features: FloatTensor<Self>, grid: FloatTensor<Self>, regions: usize) -> FloatTensor<Self> {
        #[derive(Debug)]
        struct GridSampleBackward;

        impl Backward<Flex, 2> for GridSampleBackward {
            type State = (NodeId, NodeId, usize);

            fn backward(self, ops: Ops<Self::State, 2>, grads: &mut Gradients, checkpointer: &mut Checkpointer) {
                let [node_features, node_grid] = ops.parents;
                let grad = grads.consume::<Flex>(&ops.node);
                let (features_state, grid_state, regions) = ops.state;
                let features: FlexTensor = checkpointer.retrieve_node_output(features_state);
                let grid: FlexTensor = checkpointer.retrieve_node_output(grid_state);
                let (d_features, d_grid) = grid_sample_backward(&features, &grid, &grad, regions, node_features.is_some(), node_grid.is_some());
                if let (Some(node), Some(d)) = (node_features, d_features) {
                    grads.register::<Flex>(node.id, d);
                }
                if let (Some(node), Some(d)) = (node_grid, d_grid) {
                    grads.register::<Flex>(node.id, d);
                }
            }
        }

        match GridSampleBackward.prepare::<C>([features.node(), grid.node()]).compute_bound().stateful() {
            OpsKind::Tracked(mut prep) => {
                let features_state = prep.checkpoint(&features);
                let grid_state = prep.checkpoint(&grid);
                let out = grid_sample_forward(features.into_primitive(), grid.into_primitive(), regions);
                prep.finish((features_state, grid_state, regions), out)
            }
            OpsKind::UnTracked(prep) => prep.finish(grid_sample_forward(features.into_primitive(), grid.into_primitive(), regions)),
        }
    }
}

/// A contiguous f32 tensor's elements (from its layout's offset).
pub(crate) fn values(t: &FlexTensor) -> &[f32] {
    let n = t.layout().num_elements();
    let (start, _) = t.layout().contiguous_offsets().expect("a contiguous tensor");
    &t.storage::<f32>()[start..start + n]
}

/// `t` as a uniquely owned, contiguous f32 tensor whose storage is exactly its elements (a copy only when it is
/// shared, strided or offset), so that it can be written in place.
pub(crate) fn writable(t: FlexTensor) -> FlexTensor {
    let n = t.layout().num_elements();
    if t.is_unique() && t.layout().contiguous_offsets() == Some((0, n)) && t.storage::<f32>().len() == n {
        return t;
    }
    let shape = t.layout().shape().clone();
    FlexTensor::from_data(TensorData::new(values(&t.to_contiguous()).to_vec(), shape))
}

/// `n` zeros, written by every thread for a large buffer: a serial memset of a feature map or an im2col matrix
/// leaves the other cores idle (memory the allocator hands out again has to be zeroed by writing).
pub(crate) fn zeroed(n: usize) -> Vec<f32> {
    let mut v = Vec::new();
    grow_zeroed(&mut v, n);
    v
}

/// `v.resize(n, 0.0)`, the new zeros written in parallel when there are many.
pub(crate) fn grow_zeroed(v: &mut Vec<f32>, n: usize) {
    const SERIAL: usize = 1 << 16;
    if n <= v.len() || n - v.len() <= SERIAL {
        v.resize(n, 0.0);
    } else {
        let more = n - v.len();
        v.par_extend(rayon::iter::repeat_n(0.0f32, more));
    }
}

/// Whether tensors on `device` compute on `flex` (with or without autodiff).
pub fn is_flex(device: &burn::tensor::Device) -> bool {
    matches!(device.as_dispatch().clone().inner(), DispatchDevice::Flex(_))
}

/// `INTERPLAY_FLEX_KERNELS=burn` turns this module off (burn's own gradients of convolutions and samples),
/// for side-by-side timing.
pub(crate) fn burn_grads() -> bool {
    static OFF: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *OFF.get_or_init(|| std::env::var("INTERPLAY_FLEX_KERNELS").is_ok_and(|v| v == "burn"))
}

/// `conv.forward(x)`, with this module's gradients where they apply (see the module's documentation).
pub fn conv2d(conv: &Conv2d, x: Tensor<4>) -> Tensor<4> {
    // Explicit symmetric padding only (the model's); `Same` and `Valid` go to burn's own path.
    let padding = match conv.padding {
        PaddingConfig2d::Explicit(top, left, bottom, right) if top == bottom && left == right => [top, left],
        _ => return conv.forward(x),
    };
    if conv.groups != 1 || !is_flex(&x.device()) || burn_grads() {
        return conv.forward(x);
    }
    let options = ConvOptions::new(conv.stride, padding, conv.dilation, 1);
    let out = <burn::backend::Dispatch as ConvKernels>::conv2d_gemm_grads(x.into_dispatch(), conv.weight.val().into_dispatch(), options);
    let y = Tensor::from_dispatch(out);
    // A bias (the header's two output convolutions) is added after, by burn, which also takes its gradient.
    match &conv.bias {
        Some(bias) => {
            let c = bias.dims()[0];
            y + bias.val().reshape([1, c, 1, 1])
        }
        None => y,
    }
}

/// `interpolate(x, bilinear, align_corners = false, size)`, with this module's kernels on `flex` for f32 maps.
pub fn resize_bilinear(x: Tensor<4>, size: [usize; 2]) -> Tensor<4> {
    if !is_flex(&x.device()) || burn_grads() || x.dtype() != DType::F32 || x.dims().contains(&0) {
        let options = InterpolateOptions::new(InterpolateMode::Bilinear).with_align_corners(false).with_output_size(size);
        return burn::tensor::module::interpolate(x, options);
    }
    let out = <burn::backend::Dispatch as ConvKernels>::resize_bilinear(x.into_dispatch(), size);
    Tensor::from_dispatch(out)
}

/// Per output index of one axis: the lower and upper input index and the upper one's weight, as burn-flex's
/// bilinear `interpolate` computes them (`align_corners = false`, in f64).
fn axis_taps(input: usize, output: usize) -> Vec<(usize, usize, f32)> {
    let ratio = input as f64 / output as f64;
    (0..output)
        .map(|o| {
            let at = (o as f64 + 0.5) * ratio - 0.5;
            let low = at.floor().max(0.0) as usize;
            (low.min(input - 1), (low + 1).min(input - 1), (at - low as f64).max(0.0) as f32)
        })
        .collect()
}

/// The resampling, one task per `(sample, channel)` plane, its taps computed once per row and column: burn-flex's
/// arithmetic, so burn-flex's bits.
fn resize_forward(x: &FlexTensor, size: [usize; 2]) -> FlexTensor {
    let d = dims(x);
    let (planes, h, w) = (d[0] * d[1], d[2], d[3]);
    let (ys, xs) = (axis_taps(h, size[0]), axis_taps(w, size[1]));
    let x = f32_data(x);
    let src = x.storage::<f32>();
    let mut out = zeroed(planes * size[0] * size[1]);
    if size[0] * size[1] > 0 {
        out.par_chunks_mut(size[0] * size[1]).enumerate().for_each(|(i, plane)| {
            let input = &src[i * h * w..(i + 1) * h * w];
            for (row, &(yl, yh, yw)) in plane.chunks_exact_mut(size[1]).zip(&ys) {
                let (low, high) = (&input[yl * w..(yl + 1) * w], &input[yh * w..(yh + 1) * w]);
                for (v, &(xl, xh, xw)) in row.iter_mut().zip(&xs) {
                    *v = low[xl] * (1.0 - xw) * (1.0 - yw) + low[xh] * xw * (1.0 - yw) + high[xl] * (1.0 - xw) * yw + high[xh] * xw * yw;
                }
            }
        });
    }
    FlexTensor::from_data(TensorData::new(out, [d[0], d[1], size[0], size[1]]))
}

/// The input's gradient `[b, c, h, w]` (`shape`) from the output's: each output's four taps scattered in
/// burn-flex's order, one task per plane.
fn resize_backward(grad: &FlexTensor, shape: [usize; 4]) -> FlexTensor {
    let [b, c, h, w] = shape;
    let g = dims(grad);
    let (oh, ow) = (g[2], g[3]);
    let (ys, xs) = (axis_taps(h, oh), axis_taps(w, ow));
    let grad = f32_data(grad);
    let src = grad.storage::<f32>();
    let mut out = zeroed(b * c * h * w);
    if oh * ow > 0 && h * w > 0 {
        out.par_chunks_mut(h * w).enumerate().for_each(|(i, plane)| {
            let gp = &src[i * oh * ow..(i + 1) * oh * ow];
            for (row, &(yl, yh, yw)) in gp.chunks_exact(ow).zip(&ys) {
                for (&gv, &(xl, xh, xw)) in row.iter().zip(&xs) {
                    plane[yl * w + xl] += gv * (1.0 - xw) * (1.0 - yw);
                    plane[yl * w + xh] += gv * xw * (1.0 - yw);
                    plane[yh * w + xl] += gv * (1.0 - xw) * yw;
                    plane[yh * w + xh] += gv * xw * yw;
                }
            }
        });
    }
    FlexTensor::from_data(TensorData::new(out, shape))
}

/// Rotated RoI Align's sampling: bilinear, zero padding, `align_corners = false`.
fn sample_options() -> GridSampleOptions {
    GridSampleOptions::new(InterpolateMode::Bilinear).with_padding_mode(GridSamplePaddingMode::Zeros).with_align_corners(false)
}

/// `features.grid_sample_2d(grid, ...)` with [`sample_options`], with this module's backward on `flex`:
/// the four taps of every sample point computed once and scattered per channel plane by one thread each, in
/// place of burn's generic decomposition (about 40 recorded gathers, scatters and index computations).
pub fn grid_sample(features: Tensor<4>, grid: Tensor<4>) -> Tensor<4> {
    if !is_flex(&features.device()) || burn_grads() || features.dtype() != DType::F32 || grid.dtype() != DType::F32 {
        return features.grid_sample_2d(grid, sample_options());
    }
    let out = <burn::backend::Dispatch as ConvKernels>::grid_sample_bilinear(features.into_dispatch(), grid.into_dispatch(), 1);
    Tensor::from_dispatch(out)
}

/// Rotated RoI Align's sampling of `regions` regions per sample: `grid` `[b, regions h_r, w_r, 2]` (region after
/// region along the rows) -> `[b regions, c, h_r, w_r]`. On `flex` the kernel writes this layout directly (the
/// paper preset's 20 regions of 256 channels made the transpose after `grid_sample_2d` a 21 MB copy each way).
pub fn roi_sample(features: Tensor<4>, grid: Tensor<4>, regions: usize) -> Tensor<4> {
    let [b, c, _, _] = features.dims();
    let [_, gh, gw, _] = grid.dims();
    let direct = is_flex(&features.device()) && !burn_grads() && features.dtype() == DType::F32 && grid.dtype() == DType::F32;
    if !direct || regions == 0 || gh % regions != 0 {
        let rows = if regions == 0 { 0 } else { gh / regions };
        let sampled = grid_sample(features, grid).reshape([b, c, regions, rows, gw]);
        return sampled.swap_dims(1, 2).reshape([b * regions, c, rows, gw]);
    }
    let out = <burn::backend::Dispatch as ConvKernels>::grid_sample_bilinear(features.into_dispatch(), grid.into_dispatch(), regions);
    Tensor::from_dispatch(out)
}

/// Element `(bi, ci, j)` of a sampling over `p` points per sample, `c` channels, in the region-major layout
/// of `regions` regions of `p / regions` points (the plain `[b, c, p]` layout for one region).
#[inline]
fn sample_index(bi: usize, ci: usize, j: usize, c: usize, p: usize, regions: usize) -> usize {
    let q = p / regions;
    ((bi * regions + j / q) * c + ci) * q + j % q
}

/// A plain `[b, c, regions h_r, w]` sampling in the region-major layout `[b regions, c, h_r, w]`
/// (`to_regions`), or back: burn-flex's reshape and transpose, for the extension's fallbacks (any dtype).
fn reorder_regions(t: FlexTensor, regions: usize, to_regions: bool) -> FlexTensor {
    use burn::tensor::Shape;
    let d = dims(&t);
    let (b, c, rows, w) = if to_regions { (d[0], d[1], d[2] / regions, d[3]) } else { (d[0] / regions, d[1], d[2], d[3]) };
    let split = if to_regions { [b, c, regions, rows, w] } else { [b, regions, c, rows, w] };
    let swapped = Flex::float_swap_dims(Flex::float_reshape(t, Shape::from(split.to_vec())), 1, 2);
    let out = if to_regions { vec![b * regions, c, rows, w] } else { vec![b, c, regions * rows, w] };
    Flex::float_reshape(swapped, Shape::from(out)).to_contiguous()
}

/// One bilinear tap: the flat index into a channel plane (or `None` outside the map) and its weight.
type Tap = (Option<usize>, f64);

/// The four taps of sample `(u, v)` (normalized coordinates) on an `h x w` plane, as burn-flex's forward
/// computes them (in f64), with the derivatives of the sample's position in pixels by `u` and `v`.
fn taps(u: f32, v: f32, h: usize, w: usize) -> ([Tap; 4], f64, f64) {
    let px = (u as f64 + 1.0) * (w as f64) / 2.0 - 0.5;
    let py = (v as f64 + 1.0) * (h as f64) / 2.0 - 0.5;
    let (x0, y0) = (px.floor(), py.floor());
    let (fx, fy) = (px - x0, py - y0);
    let at = |x: f64, y: f64| -> Option<usize> {
        (px.is_finite() && py.is_finite() && x >= 0.0 && y >= 0.0 && (x as usize) < w && (y as usize) < h).then(|| y as usize * w + x as usize)
    };
    (
        [
            (at(x0, y0), (1.0 - fx) * (1.0 - fy)),
            (at(x0, y0 + 1.0), (1.0 - fx) * fy),
            (at(x0 + 1.0, y0), fx * (1.0 - fy)),
            (at(x0 + 1.0, y0 + 1.0), fx * fy),
        ],
        fx,
        fy,
    )
}

/// The taps of each of the `points` sample points of `grid` (`[.., 2]`, normalized `(u, v)`) on `h x w` planes.
fn point_taps(grid: &[f32], points: usize, h: usize, w: usize) -> Vec<([Tap; 4], f64, f64)> {
    (0..points).into_par_iter().map(|i| taps(grid[2 * i], grid[2 * i + 1], h, w)).collect()
}

/// The value at tap `t` of `plane`, 0 outside the map.
fn tap_value(plane: &[f32], t: &Tap) -> f64 {
    t.0.map_or(0.0, |idx| plane[idx] as f64)
}

/// The sampling, one task per (sample, channel) plane, from taps computed once per point: the same
/// arithmetic as burn-flex's (single-threaded) `grid_sample_2d`, so the same bits.
fn grid_sample_forward(features: FlexTensor, grid: FlexTensor, regions: usize) -> FlexTensor {
    let (fshape, gshape) = (dims(&features), dims(&grid));
    let empty = fshape.iter().chain(&gshape).any(|&d| d == 0);
    let regions = regions.max(1);
    if empty || features.dtype() != DType::F32 || grid.dtype() != DType::F32 || fshape.len() != 4 || gshape.len() != 4 || gshape[3] != 2 || fshape[0] != gshape[0] || gshape[1] % regions != 0 {
        let plain = Flex::float_grid_sample_2d(features, grid, sample_options());
        if regions == 1 || empty {
            return plain;
        }
        // A direct call of the extension only (`roi_sample` keeps such inputs on burn's path).
        return reorder_regions(plain, regions, true);
    }
    let (b, c, h, w) = (fshape[0], fshape[1], fshape[2], fshape[3]);
    let p = gshape[1] * gshape[2];
    let q = p / regions;
    let (features, grid) = (f32_data(&features), f32_data(&grid));
    let (fs, gs) = (features.storage::<f32>(), grid.storage::<f32>());
    let all_taps = point_taps(gs, b * p, h, w);
    let mut out = zeroed(b * c * p);
    // One task per (sample, region, channel) run of q outputs.
    out.par_chunks_mut(q).enumerate().for_each(|(i, o)| {
        let (bi, r, ci) = (i / (regions * c), (i / c) % regions, i % c);
        let plane = &fs[(bi * c + ci) * h * w..(bi * c + ci + 1) * h * w];
        for (v, (t, _, _)) in o.iter_mut().zip(&all_taps[bi * p + r * q..bi * p + (r + 1) * q]) {
            let read = |k: usize| tap_value(plane, &t[k]);
            *v = (read(0) * t[0].1 + read(1) * t[1].1 + read(2) * t[2].1 + read(3) * t[3].1) as f32;
        }
    });
    FlexTensor::from_data(TensorData::new(out, [b * regions, c, gshape[1] / regions, gshape[2]]))
}

/// The gradients of the features and of the grid (each where asked for).
fn grid_sample_backward(features: &FlexTensor, grid: &FlexTensor, grad: &FlexTensor, regions: usize, want_features: bool, want_grid: bool) -> (Option<FlexTensor>, Option<FlexTensor>) {
    let (fshape, gshape) = (dims(features), dims(grid));
    let regions = regions.max(1);
    if fshape.iter().chain(&gshape).any(|&d| d == 0) {
        let zeros = |shape: &Vec<usize>| FlexTensor::from_data(TensorData::new(zeroed(shape.iter().product()), shape.clone()));
        return (want_features.then(|| zeros(&fshape)), want_grid.then(|| zeros(&gshape)));
    }
    if features.dtype() != DType::F32 || grid.dtype() != DType::F32 || grad.dtype() != DType::F32 {
        // Not reached through [`grid_sample`], which keeps other dtypes on burn's path; for a direct call of
        // the extension: burn's generic backward, through its own autodiff.
        let grad = if regions == 1 { grad.clone() } else { reorder_regions(grad.clone(), regions, false) };
        return fallback_grid_sample_backward(features, grid, &grad, want_features, want_grid);
    }
    let (b, c, h, w) = (fshape[0], fshape[1], fshape[2], fshape[3]);
    let p = gshape[1] * gshape[2];
    let (features, grid, grad) = (f32_data(features), f32_data(grid), f32_data(grad));
    let (fs, gs, ds) = (features.storage::<f32>(), grid.storage::<f32>(), grad.storage::<f32>());
    let all_taps = point_taps(gs, b * p, h, w);
    let d_features = want_features.then(|| {
        let mut d = zeroed(b * c * h * w);
        d.par_chunks_mut(h * w).enumerate().for_each(|(bc, plane)| {
            let bi = bc / c;
            let ci = bc % c;
            for (j, (t, _, _)) in all_taps[bi * p..(bi + 1) * p].iter().enumerate() {
                let g = ds[sample_index(bi, ci, j, c, p, regions)];
                for &(idx, wt) in t {
                    if let Some(idx) = idx {
                        plane[idx] += (wt * g as f64) as f32;
                    }
                }
            }
        });
        FlexTensor::from_data(TensorData::new(d, fshape.clone()))
    });
    let d_grid = want_grid.then(|| {
        let mut d = zeroed(b * p * 2);
        d.par_chunks_mut(2).enumerate().for_each(|(i, out)| {
            let (bi, j) = (i / p, i % p);
            let (t, fx, fy) = &all_taps[i];
            let (mut du, mut dv) = (0.0f64, 0.0f64);
            for ci in 0..c {
                let plane = &fs[(bi * c + ci) * h * w..(bi * c + ci + 1) * h * w];
                let val = |k: usize| tap_value(plane, &t[k]);
                let (v00, v01, v10, v11) = (val(0), val(1), val(2), val(3));
                let g = ds[sample_index(bi, ci, j, c, p, regions)] as f64;
                du += g * ((v10 - v00) * (1.0 - fy) + (v11 - v01) * fy);
                dv += g * ((v01 - v00) * (1.0 - fx) + (v11 - v10) * fx);
            }
            out[0] = (du * w as f64 / 2.0) as f32;
            out[1] = (dv * h as f64 / 2.0) as f32;
        });
        FlexTensor::from_data(TensorData::new(d, gshape.clone()))
    });
    (d_features, d_grid)
}

/// burn's own gradients of `grid_sample_2d` (its generic decomposition differentiated by its autodiff).
fn fallback_grid_sample_backward(features: &FlexTensor, grid: &FlexTensor, grad: &FlexTensor, want_features: bool, want_grid: bool) -> (Option<FlexTensor>, Option<FlexTensor>) {
    let device = burn::tensor::Device::flex().autodiff();
    let lift = |t: &FlexTensor| Tensor::<4>::from_data(t.clone().into_data(), &device);
    let (f, g) = (lift(features).require_grad(), lift(grid).require_grad());
    let out = f.clone().grid_sample_2d(g.clone(), sample_options());
    let grads = (out * lift(grad)).sum().backward();
    let back = |t: Option<Tensor<4>>| t.map(|t| FlexTensor::from_data(t.into_data()));
    (if want_features { back(f.grad(&grads)) } else { None }, if want_grid { back(g.grad(&grads)) } else { None })
}

/// The geometry of one convolution, from its tensors' shapes.
#[derive(Debug, Clone, Copy)]
struct Geometry {
    batch: usize,
    c_in: usize,
    h: usize,
    w: usize,
    c_out: usize,
    kh: usize,
    kw: usize,
    oh: usize,
    ow: usize,
    stride: [usize; 2],
    pad: [usize; 2],
    dil: [usize; 2],
}

impl Geometry {
    fn new(x: &[usize], w: &[usize], dy: &[usize], options: &ConvOptions<2>) -> Self {
        Self {
            batch: x[0],
            c_in: x[1],
            h: x[2],
            w: x[3],
            c_out: w[0],
            kh: w[2],
            kw: w[3],
            oh: dy[2],
            ow: dy[3],
            stride: options.stride,
            pad: options.padding_begin(),
            dil: options.dilation,
        }
    }

    /// Rows of the im2col matrix.
    fn k(&self) -> usize {
        self.c_in * self.kh * self.kw
    }

    /// Columns of the im2col matrix: output positions.
    fn p(&self) -> usize {
        self.oh * self.ow
    }
}

/// Whether this module's kernels take the convolution: f32, ungrouped, symmetric padding.
fn supported(x: &FlexTensor, w: &FlexTensor, dy: &FlexTensor, options: &ConvOptions<2>) -> bool {
    use burn::backend::TensorMetadata;
    x.dtype() == DType::F32
        && w.dtype() == DType::F32
        && dy.dtype() == DType::F32
        && options.groups == 1
        && !options.is_asymmetric()
        && x.shape().num_dims() == 4
        && w.shape()[1] == x.shape()[1]
        && x.shape().iter().chain(w.shape().iter()).chain(dy.shape().iter()).all(|&d| d > 0)
}

fn dims(t: &FlexTensor) -> Vec<usize> {
    use burn::backend::TensorMetadata;
    t.shape().to_vec()
}

fn f32_data(t: &FlexTensor) -> FlexTensor {
    t.to_contiguous()
}
/// Samples are taken together (their im2col matrices side by side, one GEMM for all) while their columns
/// hold at most this many floats (16 MB, half this machine's L3: measured best of 8, 16 and 64 MB on the cpu
/// and paper grids); a sample larger than that is cut into bands of output rows.
const COLS_BUDGET: usize = 1 << 22;

#[cfg(test)]
thread_local! {
    /// The budget in this thread's kernels (tests set small ones to take the other paths).
    static BUDGET: std::cell::Cell<usize> = const { std::cell::Cell::new(COLS_BUDGET) };
}

fn cols_budget() -> usize {
    #[cfg(test)]
    return BUDGET.with(|b| b.get());
    #[cfg(not(test))]
    COLS_BUDGET
}

/// What one GEMM covers: samples `b0..b1`, output rows `oy0..oy1` of each.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Chunk {
    b0: usize,
    b1: usize,
    oy0: usize,
    oy1: usize,
}

impl Chunk {
    /// Columns of one sample in this chunk.
    fn pc(&self, g: &Geometry) -> usize {
        (self.oy1 - self.oy0) * g.ow
    }

    /// Columns of the chunk.
    fn n(&self, g: &Geometry) -> usize {
        (self.b1 - self.b0) * self.pc(g)
    }
}

/// The chunks, in order: whole samples while they fit the budget, else bands of rows of one sample.
fn chunks(g: &Geometry) -> Vec<Chunk> {
    let (k, p, budget) = (g.k().max(1), g.p().max(1), cols_budget());
    if k * p <= budget || g.oh <= 1 {
        let per = (budget / (k * p)).clamp(1, g.batch.max(1));
        return (0..g.batch.div_ceil(per)).map(|i| Chunk { b0: i * per, b1: ((i + 1) * per).min(g.batch), oy0: 0, oy1: g.oh }).collect();
    }
    let rows = (budget / (k * g.ow.max(1))).clamp(1, g.oh);
    (0..g.batch)
        .flat_map(|b| (0..g.oh.div_ceil(rows)).map(move |i| Chunk { b0: b, b1: b + 1, oy0: i * rows, oy1: ((i + 1) * rows).min(g.oh) }))
        .collect()
}

/// The im2col matrix `[K, n]` of a chunk of `x` into `cols`: row `(ci, ky, kx)`, column
/// `(b - b0) pc + (oy - oy0) w_out + ox`. Each input channel's rows are one task.
fn im2col(g: &Geometry, x: &[f32], c: Chunk, cols: &mut [f32]) {
    let (plane, pc, n) = (g.h * g.w, c.pc(g), c.n(g));
    cols.par_chunks_mut(g.kh * g.kw * n).enumerate().for_each_init(Vec::new, |padded, (ci, rows)| {
        for b in c.b0..c.b1 {
            im2col_channel(g, &x[(b * g.c_in + ci) * plane..][..plane], rows, n, (b - c.b0) * pc, c, padded);
        }
    });
}

/// The length of one phase of a padded row ([`pack`]): the taps reach padded columns up to
/// `(o - 1) s + (k - 1) d`, and the input's up to `w + pad - 1`.
fn phase_len(g: &Geometry) -> usize {
    let pw = ((g.ow.max(1) - 1) * g.stride[1] + (g.kw - 1) * g.dil[1] + 1).max(g.w + g.pad[1]);
    pw.div_ceil(g.stride[1])
}

/// For phase `p` of a padded row: the first input column it holds and that column's element in the phase
/// (phase `p` holds the input columns `x` with `(x + pad_x) mod s_x = p`, at element `(x + pad_x) / s_x`).
fn phase_start(g: &Geometry, p: usize) -> (usize, usize) {
    let (sx, pad_x) = (g.stride[1], g.pad[1]);
    let x0 = (p + sx - pad_x % sx) % sx;
    (x0, (x0 + pad_x) / sx)
}

/// The padded rows `py0..py1` that a chunk's output rows `oy0..oy1` read: `oy s_y + ky d_y` over its taps.
fn padded_rows(g: &Geometry, c: Chunk) -> (usize, usize) {
    (c.oy0 * g.stride[0], (c.oy1.max(c.oy0 + 1) - 1) * g.stride[0] + (g.kh - 1) * g.dil[0] + 1)
}

/// Rows `py0..py1` (of a chunk, [`padded_rows`]) of `plane` (`h x w`) with its zero border, into `padded`,
/// each padded row split by column phase (`q mod s_x` for padded column `q` and horizontal stride `s_x`; one
/// phase at stride 1). Tap `kx` of output column `ox` reads padded column `ox s_x + kx d_x`, which is element
/// `ox + (kx d_x) / s_x` of phase `(kx d_x) mod s_x`: each output row of a tap is one contiguous run of a
/// phase, at any stride ([`tap_row`]).
fn pack(g: &Geometry, plane: &[f32], padded: &mut Vec<f32>, (py0, py1): (usize, usize)) {
    padded.clear();
    padded.resize((py1 - py0) * g.stride[1] * phase_len(g), 0.0);
    pack_rows(g, plane, padded, (py0, py1));
}

/// [`pack`] into `padded`, already zero and of its length.
fn pack_rows(g: &Geometry, plane: &[f32], padded: &mut [f32], (py0, py1): (usize, usize)) {
    let seg = phase_len(g);
    let sx = g.stride[1];
    for y in py0.max(g.pad[0])..py1.min(g.h + g.pad[0]) {
        let line = &plane[(y - g.pad[0]) * g.w..][..g.w];
        let dst = &mut padded[(y - py0) * sx * seg..][..sx * seg];
        if sx == 1 {
            dst[g.pad[1]..g.pad[1] + g.w].copy_from_slice(line);
            continue;
        }
        for p in 0..sx {
            let (x0, e0) = phase_start(g, p);
            if x0 < g.w {
                for (d, v) in dst[p * seg + e0..(p + 1) * seg].iter_mut().zip(line[x0..].iter().step_by(sx)) {
                    *d = *v;
                }
            }
        }
    }
}

/// The inverse of [`pack`] on the interior: `padded`'s input positions back into `plane`.
fn unpack(g: &Geometry, padded: &[f32], plane: &mut [f32], (py0, py1): (usize, usize)) {
    let seg = phase_len(g);
    let sx = g.stride[1];
    for y in py0.max(g.pad[0])..py1.min(g.h + g.pad[0]) {
        let line = &mut plane[(y - g.pad[0]) * g.w..][..g.w];
        let src = &padded[(y - py0) * sx * seg..][..sx * seg];
        if sx == 1 {
            line.copy_from_slice(&src[g.pad[1]..g.pad[1] + g.w]);
            continue;
        }
        for p in 0..sx {
            let (x0, e0) = phase_start(g, p);
            if x0 < g.w {
                for (v, d) in line[x0..].iter_mut().step_by(sx).zip(&src[p * seg + e0..(p + 1) * seg]) {
                    *v = *d;
                }
            }
        }
    }
}

/// Where output row `oy` of tap `(ky, kx)` starts in a plane packed from padded row `py0` on.
#[inline]
fn tap_row(g: &Geometry, seg: usize, py0: usize, ky: usize, kx: usize, oy: usize) -> usize {
    let sx = g.stride[1];
    let y = oy * g.stride[0] + ky * g.dil[0] - py0;
    (y * sx + (kx * g.dil[1]) % sx) * seg + (kx * g.dil[1]) / sx
}

/// One input channel's `k_h k_w` rows of one sample's rows `oy0..oy1`: row `r` at `rows[r * n + offset..]`.
/// The plane is [`pack`]ed first, so every output row is one contiguous copy.
fn im2col_channel(g: &Geometry, src: &[f32], rows: &mut [f32], n: usize, offset: usize, c: Chunk, padded: &mut Vec<f32>) {
    let (pc, seg, band) = (c.pc(g), phase_len(g), padded_rows(g, c));
    pack(g, src, padded, band);
    for ky in 0..g.kh {
        for kx in 0..g.kw {
            let row = &mut rows[(ky * g.kw + kx) * n + offset..][..pc];
            for (out, oy) in row.chunks_exact_mut(g.ow).zip(c.oy0..c.oy1) {
                out.copy_from_slice(&padded[tap_row(g, seg, band.0, ky, kx, oy)..][..g.ow]);
            }
        }
    }
}

/// col2im of one input channel of one sample's rows `oy0..oy1`: its `k_h k_w` rows (at
/// `rows[r * n + offset..]`) added into its plane. The plane is [`pack`]ed, each row of each tap added to
/// its contiguous run, and the interior unpacked: every input element gets its taps' terms in the same
/// order, (ky, kx), onto its value (the previous bands' sum), as an unpadded scatter would add them.
fn col2im_channel(g: &Geometry, rows: &[f32], n: usize, offset: usize, c: Chunk, out: &mut [f32], padded: &mut Vec<f32>) {
    let (pc, seg, band) = (c.pc(g), phase_len(g), padded_rows(g, c));
    pack(g, out, padded, band);
    for ky in 0..g.kh {
        for kx in 0..g.kw {
            let row = &rows[(ky * g.kw + kx) * n + offset..][..pc];
            for (src, oy) in row.chunks_exact(g.ow).zip(c.oy0..c.oy1) {
                for (d, v) in padded[tap_row(g, seg, band.0, ky, kx, oy)..][..g.ow].iter_mut().zip(src) {
                    *d += v;
                }
            }
        }
    }
    unpack(g, padded, out, band);
}

/// A chunk of `[b, c, h_out w_out]` as `[c, n]` (sample after sample along the columns).
fn to_columns(g: &Geometry, t: &[f32], channels: usize, c: Chunk) -> Vec<f32> {
    let (p, pc, n) = (g.p(), c.pc(g), c.n(g));
    let mut out = zeroed(channels * n);
    out.par_chunks_mut(n).enumerate().for_each(|(ci, row)| {
        for b in c.b0..c.b1 {
            row[(b - c.b0) * pc..(b - c.b0 + 1) * pc].copy_from_slice(&t[(b * channels + ci) * p + c.oy0 * g.ow..][..pc]);
        }
    });
    out
}

/// `dst (m x n, row-major) (= or +=) lhs (m x k) * rhs (k x n)`, with explicit element strides.
#[allow(clippy::too_many_arguments)]
fn gemm_into(m: usize, n: usize, k: usize, dst: &mut [f32], dst_rs: usize, accumulate: bool, lhs: &[f32], lhs_rs: usize, lhs_cs: usize, rhs: &[f32], rhs_rs: usize, rhs_cs: usize) {
    gemm_strided(m, n, k, dst, [dst_rs, 1], accumulate, lhs, [lhs_rs, lhs_cs], rhs, [rhs_rs, rhs_cs]);
}

/// [`gemm_into`] with the destination's column stride too: `dst[i rs + j cs]`. Distinct `(i, j)` must be
/// distinct elements (`rs >= n cs` or `cs >= m rs`).
#[allow(clippy::too_many_arguments)]
fn gemm_strided(m: usize, n: usize, k: usize, dst: &mut [f32], [dst_rs, dst_cs]: [usize; 2], accumulate: bool, lhs: &[f32], [lhs_rs, lhs_cs]: [usize; 2], rhs: &[f32], [rhs_rs, rhs_cs]: [usize; 2]) {
    assert!(dst_cs >= 1 && (dst_rs >= n * dst_cs || dst_cs >= m * dst_rs));
    assert!(m == 0 || n == 0 || (m - 1) * dst_rs + (n - 1) * dst_cs < dst.len());
    assert!(m == 0 || k == 0 || (m - 1) * lhs_rs + (k - 1) * lhs_cs < lhs.len());
    assert!(n == 0 || k == 0 || (k - 1) * rhs_rs + (n - 1) * rhs_cs < rhs.len());
    // SAFETY: the asserts above keep every element gemm reads or writes inside the three slices, and `dst`
    // does not alias the inputs (it is a separate `&mut`).
    unsafe {
        gemm::gemm(
            m,
            n,
            k,
            dst.as_mut_ptr(),
            dst_cs as isize,
            dst_rs as isize,
            accumulate,
            lhs.as_ptr(),
            lhs_cs as isize,
            lhs_rs as isize,
            rhs.as_ptr(),
            rhs_cs as isize,
            rhs_rs as isize,
            1.0,
            1.0,
            false,
            false,
            false,
            gemm::Parallelism::Rayon(0),
        );
    }
}

/// Stride-1 convolutions as shifted GEMMs, without im2col. Each sample's input is copied once into zero-padded
/// planes `[c_in, ph pw]` (`ph = h + 2 pad_y`, `pw = w + 2 pad_x`: [`pack`]'s planes at stride 1). The output is computed on "wide" rows of `pw`
/// columns (the last `(k_w - 1) d_x` of each row are junk): wide output column `j = oy pw + ox` of tap
/// `(ky, kx)` reads padded element `j + ky d_y pw + kx d_x` of every channel, so the tap's input is the padded
/// planes themselves at an offset, a matrix of row stride `ph pw` and column stride 1. The convolution is then
/// `k_h k_w` GEMMs of depth `c_in` accumulated in tap order, reading the input from cache instead of a 9x larger
/// im2col matrix written and read back from memory. Wide columns `n_wide = (oh - 1) pw + ow` cover every output.
///
/// It pays only when each tap's GEMM is deep: measured on the cpu and paper backbones (2 threads), the header's
/// first convolution (360 and 720 input channels) got 4 % and 3 % faster as a whole backbone, while taking the
/// 128- and 256-channel convolutions this way made it slower (nine passes over the output instead of one).
/// So the forward pass and the weight gradient take it from [`SHIFTED_DEPTH`] input channels, the input
/// gradient (whose depth per tap is `c_out`) from as many output channels; the rest stay on im2col.
struct Shifted {
    /// [`padded_rows`] of the whole output.
    rows: (usize, usize),
    pw: usize,
    n_wide: usize,
}

impl Shifted {
    fn new(g: &Geometry) -> Self {
        let pw = phase_len(g);
        Self { rows: padded_rows(g, Chunk { b0: 0, b1: 1, oy0: 0, oy1: g.oh }), pw, n_wide: (g.oh.max(1) - 1) * pw + g.ow }
    }

    fn plane(&self) -> usize {
        self.rows.1 * self.pw
    }

    /// The offset of tap `t` (`ky k_w + kx`) in a padded plane.
    fn offset(&self, g: &Geometry, t: usize) -> usize {
        (t / g.kw) * g.dil[0] * self.pw + (t % g.kw) * g.dil[1]
    }

    /// Sample `b` of `x` into zero-padded planes, `[c_in, ph pw]`.
    fn pad(&self, g: &Geometry, x: &[f32], b: usize) -> Vec<f32> {
        let mut padded = zeroed(g.c_in * self.plane());
        padded.par_chunks_mut(self.plane()).enumerate().for_each(|(ci, dst)| {
            pack_rows(g, &x[(b * g.c_in + ci) * g.h * g.w..][..g.h * g.w], dst, self.rows);
        });
        padded
    }

    /// Sample `b` of `dy` (`[c_out, oh ow]`) on wide rows, `[c_out, n_wide]`, the junk columns zero.
    fn widen(&self, g: &Geometry, dy: &[f32], b: usize) -> Vec<f32> {
        let mut wide = zeroed(g.c_out * self.n_wide);
        wide.par_chunks_mut(self.n_wide).enumerate().for_each(|(co, dst)| {
            let src = &dy[(b * g.c_out + co) * g.p()..][..g.p()];
            for (oy, line) in src.chunks_exact(g.ow).enumerate() {
                dst[oy * self.pw..][..g.ow].copy_from_slice(line);
            }
        });
        wide
    }
}

/// The depth per tap from which a stride-1 convolution takes [`Shifted`] GEMMs.
const SHIFTED_DEPTH: usize = 320;

/// A stride-1 convolution's forward pass ([`Shifted`]).
fn forward_shifted(g: &Geometry, xs: &[f32], ws: &[f32]) -> Vec<f32> {
    let sh = Shifted::new(g);
    let (k, p, taps) = (g.k(), g.p(), g.kh * g.kw);
    let mut y = zeroed(g.batch * g.c_out * p);
    let mut wide = zeroed(g.c_out * sh.n_wide);
    for b in 0..g.batch {
        let padded = sh.pad(g, xs, b);
        for t in 0..taps {
            // wide (c_out x n_wide) (+)= W_t (c_out x c_in, W[co K + ci taps + t]) * X_t (c_in x n_wide).
            gemm_into(g.c_out, sh.n_wide, g.c_in, &mut wide, sh.n_wide, t > 0, &ws[t..], k, taps, &padded[sh.offset(g, t)..], sh.plane(), 1);
        }
        y[b * g.c_out * p..(b + 1) * g.c_out * p].par_chunks_mut(p).zip(wide.par_chunks(sh.n_wide)).for_each(|(dst, src)| {
            for (oy, line) in dst.chunks_exact_mut(g.ow).enumerate() {
                line.copy_from_slice(&src[oy * sh.pw..][..g.ow]);
            }
        });
    }
    y
}

/// A stride-1 convolution's weight gradient ([`Shifted`]): per tap, `dW_t (c_out x c_in) += dY_wide X_t^T`,
/// over the samples in order.
fn weight_grad_shifted(g: &Geometry, xs: &[f32], dys: &[f32]) -> Vec<f32> {
    let sh = Shifted::new(g);
    let (k, taps) = (g.k(), g.kh * g.kw);
    let mut dw = zeroed(g.c_out * k);
    for b in 0..g.batch {
        let (padded, wide) = (sh.pad(g, xs, b), sh.widen(g, dys, b));
        for t in 0..taps {
            // X_t^T's (j, ci) is padded[ci plane + offset + j]; dW_t's (co, ci) is dw[co K + ci taps + t].
            gemm_strided(g.c_out, g.c_in, sh.n_wide, &mut dw[t..], [k, taps], b > 0, &wide, [sh.n_wide, 1], &padded[sh.offset(g, t)..], [1, sh.plane()]);
        }
    }
    dw
}

/// A stride-1 convolution's input gradient ([`Shifted`]): per tap in order, the padded planes at the tap's
/// offset `+= W_t^T dY_wide` (the junk columns of `dY_wide` are zero), then the interior.
fn input_grad_shifted(g: &Geometry, ws: &[f32], dys: &[f32]) -> Vec<f32> {
    let sh = Shifted::new(g);
    let (k, taps, plane) = (g.k(), g.kh * g.kw, g.h * g.w);
    let mut dx = zeroed(g.batch * g.c_in * plane);
    let mut padded = zeroed(g.c_in * sh.plane());
    for b in 0..g.batch {
        let wide = sh.widen(g, dys, b);
        padded.fill(0.0);
        for t in 0..taps {
            // W_t^T's (ci, co) is W[co K + ci taps + t].
            let off = sh.offset(g, t);
            gemm_into(g.c_in, sh.n_wide, g.c_out, &mut padded[off..], sh.plane(), true, &ws[t..], taps, k, &wide, sh.n_wide, 1);
        }
        dx[b * g.c_in * plane..(b + 1) * g.c_in * plane].par_chunks_mut(plane).zip(padded.par_chunks(sh.plane())).for_each(|(dst, src)| {
            unpack(g, src, dst, sh.rows);
        });
    }
    dx
}

/// The forward pass: [`forward_gemm`] where it applies, else burn-flex's own convolution.
fn conv_forward(x: FlexTensor, w: FlexTensor, options: ConvOptions<2>) -> FlexTensor {
    let nonempty = dims(&x).iter().chain(&dims(&w)).all(|&d| d > 0);
    if nonempty && x.dtype() == DType::F32 && w.dtype() == DType::F32 && options.groups == 1 && !options.is_asymmetric() && dims(&w)[1] == dims(&x)[1] {
        forward_gemm(&x, &w, &options)
    } else {
        Flex::conv2d(x, w, None, options)
    }
}

/// The convolution itself, `Y = W cols` (no bias), `[b, c_out, h_out, w_out]`.
pub fn forward_gemm(x: &FlexTensor, w: &FlexTensor, options: &ConvOptions<2>) -> FlexTensor {
    let (xd, wd) = (dims(x), dims(w));
    let out = |size: usize, k: usize, dim: usize| (size + 2 * options.padding_begin()[dim] - options.dilation[dim] * (k - 1) - 1) / options.stride[dim] + 1;
    let (oh, ow) = (out(xd[2], wd[2], 0), out(xd[3], wd[3], 1));
    let g = Geometry::new(&xd, &wd, &[xd[0], wd[0], oh, ow], options);
    let (x, w) = (f32_data(x), f32_data(w));
    let (xs, ws) = (x.storage::<f32>(), w.storage::<f32>());
    if g.stride == [1, 1] && g.c_in >= SHIFTED_DEPTH {
        return FlexTensor::from_data(TensorData::new(forward_shifted(&g, xs, ws), [g.batch, g.c_out, oh, ow]));
    }
    let (k, p) = (g.k(), g.p());
    let mut y = zeroed(g.batch * g.c_out * p);
    let (mut cols, mut yc) = (Vec::new(), Vec::new());
    for c in chunks(&g) {
        let (n, pc) = (c.n(&g), c.pc(&g));
        grow_zeroed(&mut cols, k * n);
        im2col(&g, xs, c, &mut cols);
        if c.b1 - c.b0 == 1 {
            // One sample: the GEMM writes its rows oy0..oy1 of each output channel in place.
            gemm_into(g.c_out, n, k, &mut y[c.b0 * g.c_out * p + c.oy0 * g.ow..], p, false, ws, k, 1, &cols, n, 1);
            continue;
        }
        grow_zeroed(&mut yc, g.c_out * n);
        gemm_into(g.c_out, n, k, &mut yc, n, false, ws, k, 1, &cols, n, 1);
        // [c_out, n] -> each sample's rows oy0..oy1 of its [c_out, P] block.
        let yc = &yc;
        y[c.b0 * g.c_out * p..c.b1 * g.c_out * p].par_chunks_mut(p).enumerate().for_each(|(i, dst)| {
            let (b, co) = (i / g.c_out, i % g.c_out);
            dst[c.oy0 * g.ow..][..pc].copy_from_slice(&yc[co * n + b * pc..][..pc]);
        });
    }
    FlexTensor::from_data(TensorData::new(y, [g.batch, g.c_out, oh, ow]))
}

/// The weight gradient `[c_out, c_in, k_h, k_w]`: `dY cols^T` over every sample's columns.
fn weight_grad(x: &FlexTensor, w: &FlexTensor, dy: &FlexTensor, options: &ConvOptions<2>) -> FlexTensor {
    if !supported(x, w, dy, options) {
        return Flex::conv2d_weight_backward(x.clone(), w.clone(), dy.clone(), options.clone());
    }
    let g = Geometry::new(&dims(x), &dims(w), &dims(dy), options);
    let (x, dy) = (f32_data(x), f32_data(dy));
    let (xs, dys) = (x.storage::<f32>(), dy.storage::<f32>());
    if g.stride == [1, 1] && g.c_in >= SHIFTED_DEPTH {
        return FlexTensor::from_data(TensorData::new(weight_grad_shifted(&g, xs, dys), [g.c_out, g.c_in, g.kh, g.kw]));
    }
    let k = g.k();
    let mut dw = zeroed(g.c_out * k);
    let mut cols = Vec::new();
    for (i, c) in chunks(&g).into_iter().enumerate() {
        let n = c.n(&g);
        grow_zeroed(&mut cols, k * n);
        im2col(&g, xs, c, &mut cols);
        // dY's columns of the chunk, `[c_out, n]`: in place for one sample (row stride P), else gathered.
        let gathered = (c.b1 - c.b0 > 1).then(|| to_columns(&g, dys, g.c_out, c));
        let (dyc, dyc_rs) = gathered.as_deref().map_or((&dys[c.b0 * g.c_out * g.p() + c.oy0 * g.ow..], g.p()), |d| (d, n));
        // dW (c_out x K) (+)= dY (c_out x n) * cols^T (n x K); cols^T's (j, k) is cols[k * n + j].
        gemm_into(g.c_out, k, n, &mut dw, k, i > 0, dyc, dyc_rs, 1, &cols, 1, n);
    }
    FlexTensor::from_data(TensorData::new(dw, [g.c_out, g.c_in, g.kh, g.kw]))
}

/// The input gradient `[b, c_in, h, w]`: col2im of `W^T dY`.
fn input_grad(x: &FlexTensor, w: &FlexTensor, dy: &FlexTensor, options: &ConvOptions<2>) -> FlexTensor {
    if !supported(x, w, dy, options) {
        return Flex::conv2d_x_backward(x.clone(), w.clone(), dy.clone(), options.clone());
    }
    let g = Geometry::new(&dims(x), &dims(w), &dims(dy), options);
    let (w, dy) = (f32_data(w), f32_data(dy));
    let (ws, dys) = (w.storage::<f32>(), dy.storage::<f32>());
    if g.stride == [1, 1] && g.c_out >= SHIFTED_DEPTH {
        return FlexTensor::from_data(TensorData::new(input_grad_shifted(&g, ws, dys), [g.batch, g.c_in, g.h, g.w]));
    }
    let (k, plane) = (g.k(), g.h * g.w);
    let rows = g.kh * g.kw;
    let mut dx = zeroed(g.batch * g.c_in * plane);
    let mut dcols = Vec::new();
    for c in chunks(&g) {
        let (n, pc) = (c.n(&g), c.pc(&g));
        let gathered = (c.b1 - c.b0 > 1).then(|| to_columns(&g, dys, g.c_out, c));
        let (dyc, dyc_rs) = gathered.as_deref().map_or((&dys[c.b0 * g.c_out * g.p() + c.oy0 * g.ow..], g.p()), |d| (d, n));
        // dcols (K x n) = W^T (K x c_out) * dY (c_out x n); W^T's (k, co) is W[co * K + k].
        grow_zeroed(&mut dcols, k * n);
        gemm_into(k, n, g.c_out, &mut dcols, n, false, ws, 1, k, dyc, dyc_rs, 1);
        let dcols = &dcols[..];
        // col2im: each (sample, input channel) plane by one task, its taps and rows in a fixed order.
        dx[c.b0 * g.c_in * plane..c.b1 * g.c_in * plane].par_chunks_mut(plane).enumerate().for_each_init(Vec::new, |padded, (i, out)| {
            let (b, ci) = (i / g.c_in, i % g.c_in);
            col2im_channel(&g, &dcols[ci * rows * n..(ci + 1) * rows * n], n, b * pc, c, out, padded);
        });
    }
    FlexTensor::from_data(TensorData::new(dx, [g.batch, g.c_in, g.h, g.w]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::backend::TensorMetadata;
    use burn::nn::conv::Conv2dConfig;
    use burn::tensor::{Device, Distribution};

    fn random(shape: [usize; 4], seed: u64) -> FlexTensor {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let n = shape.iter().product();
        let v: Vec<f32> = (0..n).map(|_| rng.random_range(-1.0f32..1.0)).collect();
        FlexTensor::from_data(TensorData::new(v, shape))
    }

    fn max_diff(a: &FlexTensor, b: &FlexTensor) -> f32 {
        assert_eq!(a.shape(), b.shape());
        let (a, b) = (a.to_contiguous(), b.to_contiguous());
        a.storage::<f32>().iter().zip(b.storage::<f32>()).map(|(x, y)| (x - y).abs()).fold(0.0, f32::max)
    }

    /// Both gradients equal burn-flex's own (generic) ones, for the kernel sizes, strides, paddings and
    /// odd map sizes the model uses, and a dilated case.
    #[test]
    fn gradients_match_burn_flex() {
        // (input, weight, stride, padding, dilation)
        type Case = ([usize; 4], [usize; 4], [usize; 2], [usize; 2], [usize; 2]);
        let cases: [Case; 8] = [
            ([9, 3, 7, 6], [5, 3, 3, 3], [2, 2], [1, 1], [1, 1]),
            ([9, 4, 5, 6], [3, 4, 1, 1], [1, 1], [0, 0], [1, 1]),
            ([2, 3, 9, 11], [5, 3, 3, 3], [1, 1], [1, 1], [1, 1]),
            ([2, 4, 9, 11], [6, 4, 3, 3], [2, 2], [1, 1], [1, 1]),
            ([1, 4, 8, 7], [3, 4, 1, 1], [1, 1], [0, 0], [1, 1]),
            ([2, 4, 9, 7], [3, 4, 1, 1], [2, 2], [0, 0], [1, 1]),
            ([1, 2, 10, 9], [3, 2, 3, 3], [1, 2], [2, 1], [2, 1]),
            ([3, 5, 6, 6], [4, 5, 3, 3], [2, 1], [0, 1], [1, 1]),
        ];
        for (i, (xs, wsh, stride, pad, dil)) in cases.into_iter().enumerate() {
            let options = ConvOptions::new(stride, pad, dil, 1);
            let x = random(xs, 1 + i as u64);
            let w = random(wsh, 100 + i as u64);
            let y = Flex::conv2d(x.clone(), w.clone(), None, options.clone());
            let dy = random(y.shape().dims(), 200 + i as u64);
            assert!(supported(&x, &w, &dy, &options), "case {i} takes this module's path");
            let y_ours = forward_gemm(&x, &w, &options);
            assert!(max_diff(&y_ours, &y) < 1e-4, "case {i}: forward off by {}", max_diff(&y_ours, &y));
            let dx_ref = Flex::conv2d_x_backward(x.clone(), w.clone(), dy.clone(), options.clone());
            let dw_ref = Flex::conv2d_weight_backward(x.clone(), w.clone(), dy.clone(), options.clone());
            let dx = input_grad(&x, &w, &dy, &options);
            let dw = weight_grad(&x, &w, &dy, &options);
            assert!(max_diff(&dx, &dx_ref) < 1e-4, "case {i}: input gradient off by {}", max_diff(&dx, &dx_ref));
            assert!(max_diff(&dw, &dw_ref) < 1e-4, "case {i}: weight gradient off by {}", max_diff(&dw, &dw_ref));
        }
    }

    /// With smaller budgets the samples are taken one at a time, then in bands of rows: the same values.
    #[test]
    fn chunked_columns_give_the_same_values() {
        let options = ConvOptions::new([2, 1], [1, 1], [1, 1], 1);
        let (x, w) = (random([3, 5, 9, 9], 21), random([4, 5, 3, 3], 22));
        let dy = random([3, 4, 5, 9], 23);
        let all = || [forward_gemm(&x, &w, &options), weight_grad(&x, &w, &dy, &options), input_grad(&x, &w, &dy, &options)];
        let together = all();
        let g = Geometry::new(&dims(&x), &dims(&w), &dims(&dy), &options);
        let chunk = |b0, b1, oy0, oy1| Chunk { b0, b1, oy0, oy1 };
        assert_eq!(chunks(&g), [chunk(0, 3, 0, 5)]);
        for (budget, expected) in [
            (g.k() * g.p(), vec![chunk(0, 1, 0, 5), chunk(1, 2, 0, 5), chunk(2, 3, 0, 5)]),
            (g.k() * g.ow * 2, (0..3).flat_map(|b| [chunk(b, b + 1, 0, 2), chunk(b, b + 1, 2, 4), chunk(b, b + 1, 4, 5)]).collect()),
        ] {
            BUDGET.with(|b| b.set(budget));
            assert_eq!(chunks(&g), expected);
            let apart = all();
            BUDGET.with(|b| b.set(COLS_BUDGET));
            for (a, b) in together.iter().zip(&apart) {
                assert!(max_diff(a, b) < 1e-5, "budget {budget}: {}", max_diff(a, b));
            }
        }
    }

    /// The three convolution kernels give the same bits on 1, 2 and 3 threads.
    #[test]
    fn convolutions_are_bit_identical_across_thread_counts() {
        // im2col at stride 2 and 1, shifted GEMMs at stride 1 from SHIFTED_DEPTH channels; two samples (the
        // backbone's batch) and twelve (the second stage's regions).
        for (stride, batch, c, size) in [(2, 2, 24, [33, 41]), (2, 12, 24, [33, 41]), (1, 2, 24, [33, 41]), (1, 2, SHIFTED_DEPTH, [9, 13])] {
            let options = ConvOptions::new([stride, stride], [1, 1], [1, 1], 1);
            let (x, w) = (random([batch, c, size[0], size[1]], 7), random([c + 16, c, 3, 3], 8));
            let dy = random([batch, c + 16, (size[0] - 1) / stride + 1, (size[1] - 1) / stride + 1], 9);
            let run = |threads: usize| {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("a pool");
                pool.install(|| {
                    [forward_gemm(&x, &w, &options), weight_grad(&x, &w, &dy, &options), input_grad(&x, &w, &dy, &options)]
                        .map(|t| t.into_data().try_to_vec::<f32>().expect("f32").iter().map(|v| v.to_bits()).collect::<Vec<u32>>())
                })
            };
            let one = run(1);
            assert_eq!(one, run(2));
            assert_eq!(one, run(3));
        }
    }

    /// The sampling's gradients (of the features and of the grid) equal burn's own, with points inside,
    /// on the border and outside the map; its forward is burn-flex's, bit for bit.
    #[test]
    fn grid_sample_matches_burn() {
        let device = Device::flex().autodiff();
        let features = Tensor::<4>::random([2, 3, 6, 9], Distribution::Uniform(-1.0, 1.0), &device).require_grad();
        // Normalized coordinates from -1.3 to 1.3: some samples fall partly or wholly outside the map.
        let grid = Tensor::<4>::random([2, 4, 5, 2], Distribution::Uniform(-1.3, 1.3), &device).require_grad();
        let ours = grid_sample(features.clone(), grid.clone());
        let theirs = features.clone().grid_sample_2d(grid.clone(), sample_options());
        let inference = features.clone().inner().grid_sample_2d(grid.clone().inner(), sample_options());
        assert_eq!(ours.clone().inner().into_data(), inference.into_data(), "the forward pass is burn-flex's own");
        let weights = Tensor::<4>::random(ours.dims(), Distribution::Uniform(-1.0, 1.0), &device);
        let g_ours = (ours * weights.clone()).sum().backward();
        let g_theirs = (theirs * weights).sum().backward();
        let close = |a: Tensor<4>, b: Tensor<4>| (a - b).abs().max().into_scalar::<f32>();
        let df = close(features.grad(&g_ours).expect("features"), features.grad(&g_theirs).expect("features"));
        let dg = close(grid.grad(&g_ours).expect("grid"), grid.grad(&g_theirs).expect("grid"));
        assert!(df < 1e-5 && dg < 1e-4, "features {df}, grid {dg}");
    }

    /// The resampling equals burn-flex's `interpolate` bit for bit, forward and backward, up and down, on the
    /// streams' sizes and odd ones.
    #[test]
    fn resize_matches_burn_flex_bit_for_bit() {
        let device = Device::flex().autodiff();
        for (input, size) in [([2, 3, 7, 11], [25, 44]), ([1, 4, 50, 88], [25, 44]), ([2, 2, 13, 22], [25, 44]), ([1, 3, 5, 4], [5, 4]), ([1, 2, 6, 9], [2, 3])] {
            let x = Tensor::<4>::random(input, Distribution::Uniform(-1.0, 1.0), &device).require_grad();
            let ours = resize_bilinear(x.clone(), size);
            let options = InterpolateOptions::new(InterpolateMode::Bilinear).with_align_corners(false).with_output_size(size);
            let theirs = burn::tensor::module::interpolate(x.clone(), options);
            assert_eq!(ours.clone().inner().into_data(), theirs.clone().inner().into_data(), "{input:?} -> {size:?}");
            let weights = Tensor::<4>::random(ours.dims(), Distribution::Uniform(-1.0, 1.0), &device);
            let g_ours = x.grad(&(ours * weights.clone()).sum().backward()).expect("grad");
            let g_theirs = x.grad(&(theirs * weights).sum().backward()).expect("grad");
            assert_eq!(g_ours.into_data(), g_theirs.into_data(), "{input:?} -> {size:?}: gradient");
        }
    }

    /// The shifted GEMMs (stride 1, from SHIFTED_DEPTH channels) give burn-flex's convolution and gradients, with
    /// and without dilation, on uneven padding, and for a 1 x 1 kernel.
    #[test]
    fn shifted_gemms_match_burn_flex() {
        let d = SHIFTED_DEPTH;
        type Case = ([usize; 4], [usize; 4], [usize; 2], [usize; 2]);
        let cases: [Case; 3] = [([2, d, 6, 7], [d, d, 3, 3], [1, 1], [1, 1]), ([1, d + 10, 9, 8], [d + 1, d + 10, 3, 3], [2, 1], [2, 1]), ([1, d, 5, 4], [d, d, 1, 1], [0, 0], [1, 1])];
        for (i, (xs, wsh, pad, dil)) in cases.into_iter().enumerate() {
            let options = ConvOptions::new([1, 1], pad, dil, 1);
            let (x, w) = (random(xs, 30 + i as u64), random(wsh, 40 + i as u64));
            let y = Flex::conv2d(x.clone(), w.clone(), None, options.clone());
            let dy = random(y.shape().dims(), 50 + i as u64);
            let y_ours = forward_gemm(&x, &w, &options);
            assert!(max_diff(&y_ours, &y) < 1e-3, "case {i}: forward off by {}", max_diff(&y_ours, &y));
            let dx_ref = Flex::conv2d_x_backward(x.clone(), w.clone(), dy.clone(), options.clone());
            let dw_ref = Flex::conv2d_weight_backward(x.clone(), w.clone(), dy.clone(), options.clone());
            let (dx, dw) = (input_grad(&x, &w, &dy, &options), weight_grad(&x, &w, &dy, &options));
            assert!(max_diff(&dx, &dx_ref) < 1e-3, "case {i}: input gradient off by {}", max_diff(&dx, &dx_ref));
            assert!(max_diff(&dw, &dw_ref) < 1e-3, "case {i}: weight gradient off by {}", max_diff(&dw, &dw_ref));
        }
    }

    /// The region-major sampling equals `grid_sample` followed by the transpose, bit for bit, forward and in
    /// both gradients, with points outside the map.
    #[test]
    fn roi_sample_equals_sample_then_transpose() {
        let device = Device::flex().autodiff();
        let (regions, rows, cols) = (3, 4, 5);
        let features = Tensor::<4>::random([2, 3, 6, 9], Distribution::Uniform(-1.0, 1.0), &device).require_grad();
        let grid = Tensor::<4>::random([2, regions * rows, cols, 2], Distribution::Uniform(-1.3, 1.3), &device).require_grad();
        let ours = roi_sample(features.clone(), grid.clone(), regions);
        let theirs = grid_sample(features.clone(), grid.clone()).reshape([2, 3, regions, rows, cols]).swap_dims(1, 2).reshape([2 * regions, 3, rows, cols]);
        assert_eq!(ours.dims(), [2 * regions, 3, rows, cols]);
        assert_eq!(ours.clone().inner().into_data(), theirs.clone().inner().into_data());
        let weights = Tensor::<4>::random(ours.dims(), Distribution::Uniform(-1.0, 1.0), &device);
        let g_ours = (ours * weights.clone()).sum().backward();
        let g_theirs = (theirs * weights).sum().backward();
        assert_eq!(features.grad(&g_ours).expect("features").into_data(), features.grad(&g_theirs).expect("features").into_data());
        assert_eq!(grid.grad(&g_ours).expect("grid").into_data(), grid.grad(&g_theirs).expect("grid").into_data());
        // A direct call of the extension on a layout its kernel does not take (f64) goes through burn and is
        // reordered the same way.
        let inference = Device::flex();
        let (f, g) = (features.clone().inner().to_device(&inference), grid.clone().inner().to_device(&inference));
        let plain: Vec<f32> = roi_sample(f.clone(), g.clone(), regions).into_data().try_to_vec().unwrap();
        let (f64s, g64s) = (f.cast(DType::F64), g.cast(DType::F64));
        let out = <burn::backend::Dispatch as ConvKernels>::grid_sample_bilinear(f64s.into_dispatch(), g64s.into_dispatch(), regions);
        let reordered: Vec<f32> = Tensor::<4>::from_dispatch(out).cast(DType::F32).into_data().try_to_vec().unwrap();
        assert!(plain.iter().zip(&reordered).all(|(a, b)| (a - b).abs() < 1e-5), "the f64 fallback's layout");
    }

    /// Empty inputs (no sample points, no samples) give empty outputs and zero gradients, as burn's do.
    #[test]
    fn empty_inputs_are_handled() {
        let device = Device::flex().autodiff();
        let features = Tensor::<4>::random([1, 3, 6, 9], Distribution::Uniform(-1.0, 1.0), &device).require_grad();
        let grid = Tensor::<4>::zeros([1, 0, 5, 2], &device).require_grad();
        let out = grid_sample(features.clone(), grid.clone());
        assert_eq!(out.dims(), [1, 3, 0, 5]);
        let grads = out.sum().backward();
        assert_eq!(features.grad(&grads).map(|g| g.abs().sum().into_scalar::<f32>()), Some(0.0));
        let conv = Conv2dConfig::new([3, 4], [3, 3]).with_padding(PaddingConfig2d::Explicit(1, 1, 1, 1)).with_bias(false).init(&device);
        let none = Tensor::<4>::zeros([0, 3, 6, 9], &device).require_grad();
        assert_eq!(conv2d(&conv, none).dims(), [0, 4, 6, 9]);
    }

    /// Through the whole autodiff path, with and without a bias: the forward is burn's up to float rounding,
    /// and the gradients of a loss reach the input, the weight and the bias as burn's own convolution gives
    /// them.
    #[test]
    fn autodiff_path_matches_conv2d_forward() {
        let device = Device::flex().autodiff();
        for (bias, stride, k) in [(false, 2, 3), (true, 1, 1), (true, 2, 3)] {
            let p = k / 2;
            let conv = Conv2dConfig::new([3, 4], [k, k]).with_stride([stride, stride]).with_padding(PaddingConfig2d::Explicit(p, p, p, p)).with_bias(bias).init(&device);
            let x = Tensor::<4>::random([2, 3, 9, 10], Distribution::Uniform(-1.0, 1.0), &device).require_grad();
            let ours = conv2d(&conv, x.clone());
            let theirs = conv.forward(x.clone());
            let close = |a: Tensor<4>, b: Tensor<4>| (a - b).abs().max().into_scalar::<f32>();
            assert!(close(ours.clone(), theirs.clone()) < 1e-5, "forward");
            let weights = Tensor::<4>::random(ours.dims(), Distribution::Uniform(-1.0, 1.0), &device);
            let g_ours = (ours * weights.clone()).sum().backward();
            let g_theirs = (theirs * weights).sum().backward();
            let dx = close(x.grad(&g_ours).expect("x grad"), x.grad(&g_theirs).expect("x grad"));
            let dw = close(conv.weight.grad(&g_ours).expect("w grad"), conv.weight.grad(&g_theirs).expect("w grad"));
            assert!(dx < 1e-5 && dw < 1e-4, "input {dx}, weight {dw}");
            if let Some(b) = &conv.bias {
                let (ours, theirs) = (b.grad(&g_ours).expect("bias grad"), b.grad(&g_theirs).expect("bias grad"));
                let db = (ours - theirs).abs().max().into_scalar::<f32>();
                assert!(db < 1e-4, "bias {db}");
            }
        }
        assert!(is_flex(&device) && is_flex(&Device::flex()));
    }
}

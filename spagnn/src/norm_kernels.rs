//! GroupNorm (and the ReLU after it) on `flex` as one fused kernel with a hand-written backward, through a
//! burn backend extension.
//!
//! burn's `GroupNorm` is a chain of tensor operations (mean, subtraction, square, mean, square root, division,
//! the affine product and sum, then the ReLU), and under autodiff each of them records its own backward:
//! about thirty passes over the feature map per layer, most of them allocating. On the cpu preset that was
//! about 14 ms of a 140 ms train step. Here, for `x` `[b, c, h, w]` in `G` groups of `c / G` channels, with
//! `n = (c / G) h w` elements a group:
//! - forward: per `(sample, group)` the mean `mu` and `rstd = 1 / sqrt(var + eps)` (two passes, sums in
//!   f32 lanes, added in f64), then `y = max(0, xhat gamma + beta)` with `xhat = (x - mu) rstd` (the `max` when the ReLU is
//!   fused);
//! - backward, with `g` the output gradient (masked where the ReLU's output was 0):
//!   `dbeta_c = sum g`, `dgamma_c = sum g xhat` over the samples' planes, and
//!   `dx = rstd (gamma_c g - mean(gamma g) - xhat mean(gamma g xhat))`, the means over the group.
//!
//! Every plane's sums run in one fixed order on one thread, so results are the same whatever the thread
//! count (tested). They differ from burn's operation-by-operation arithmetic by float rounding (the sums
//! are lane-wise here). Other backends, dtypes and `INTERPLAY_FLEX_KERNELS=burn` take burn's `GroupNorm`.

use burn::backend::autodiff::NodeId;
use burn::backend::autodiff::checkpoint::base::Checkpointer;
use burn::backend::autodiff::checkpoint::strategy::CheckpointStrategy;
use burn::backend::autodiff::grads::Gradients;
use burn::backend::autodiff::ops::{Backward, Ops, OpsKind};
use burn::backend::flex::FlexTensor;
use burn::backend::tensor::FloatTensor;
use burn::backend::{Autodiff, Backend, Flex, TensorMetadata, backend_extension};
use burn::nn::GroupNorm;
use burn::tensor::activation::relu;
use burn::tensor::{DType, Tensor, TensorData};
use rayon::prelude::*;

use crate::kernels::{values, writable};

/// The extension: GroupNorm of `x` `[b, c, h, w]` with per-channel `gamma`, `beta` `[c]`, then a ReLU when
/// `relu`.
#[backend_extension(Flex, Autodiff)]
pub trait NormKernels: Backend {
    /// The normalised, scaled and shifted map (rectified when `relu`).
    fn group_norm_fused(x: FloatTensor<Self>, gamma: FloatTensor<Self>, beta: FloatTensor<Self>, groups: usize, epsilon: f64, relu: bool) -> FloatTensor<Self>;
}

impl NormKernels for Flex {
    fn group_norm_fused(x: FloatTensor<Self>, gamma: FloatTensor<Self>, beta: FloatTensor<Self>, groups: usize, epsilon: f64, relu: bool) -> FloatTensor<Self> {
        let (gamma, beta) = (gamma.to_contiguous(), beta.to_contiguous());
        let geometry = Geometry::of(&x, groups);
        // Inference: the convolution's output is this op's alone, so it is normalised in place.
        let mut x = writable(x);
        let stats = statistics(&geometry, values(&x), epsilon);
        let v = x.try_storage_mut::<f32>().expect("writable gives a unique tensor");
        normalise(&geometry, v, values(&gamma), values(&beta), &stats, relu);
        x
    }
}

impl<C: CheckpointStrategy> NormKernels for Autodiff<Flex, C> {
    fn group_norm_fused(x: FloatTensor<Self>, gamma: FloatTensor<Self>, beta: FloatTensor<Self>, groups: usize, epsilon: f64, relu: bool) -> FloatTensor<Self> {
        #[derive(Debug)]
        struct GroupNormBackward;

        impl Backward<Flex, 3> for GroupNormBackward {
            type State = (NodeId, NodeId, NodeId, Vec<Stat>, usize, bool);

            fn backward(self, ops: Ops<Self::State, 3>, grads: &mut Gradients, checkpointer: &mut Checkpointer) {
                let [node_x, node_gamma, node_beta] = ops.parents;
                let grad = grads.consume::<Flex>(&ops.node);
                let (x_state, gamma_state, beta_state, stats, groups, relu) = ops.state;
                let x: FlexTensor = checkpointer.retrieve_node_output(x_state);
                let gamma: FlexTensor = checkpointer.retrieve_node_output(gamma_state);
                let beta: FlexTensor = checkpointer.retrieve_node_output(beta_state);
                let (x, gamma, beta, grad) = (x.to_contiguous(), gamma.to_contiguous(), beta.to_contiguous(), grad.to_contiguous());
                let geometry = Geometry::of(&x, groups);
                let g = backward(&geometry, &x, values(&grad), values(&gamma), values(&beta), &stats, relu, node_x.is_some());
                if let (Some(node), Some(dx)) = (node_x, g.dx) {
                    grads.register::<Flex>(node.id, dx);
                }
                if let Some(node) = node_gamma {
                    grads.register::<Flex>(node.id, g.dgamma);
                }
                if let Some(node) = node_beta {
                    grads.register::<Flex>(node.id, g.dbeta);
                }
            }
        }

        match GroupNormBackward.prepare::<C>([x.node(), gamma.node(), beta.node()]).compute_bound().stateful() {
            OpsKind::Tracked(mut prep) => {
                let x_state = prep.checkpoint(&x);
                let gamma_state = prep.checkpoint(&gamma);
                let beta_state = prep.checkpoint(&beta);
                let (x, gamma, beta) = (x.into_primitive().to_contiguous(), gamma.into_primitive().to_contiguous(), beta.into_primitive().to_contiguous());
                let geometry = Geometry::of(&x, groups);
                let stats = statistics(&geometry, values(&x), epsilon);
                let out = forward(&geometry, &x, values(&gamma), values(&beta), &stats, relu);
                prep.finish((x_state, gamma_state, beta_state, stats, groups, relu), out)
            }
            OpsKind::UnTracked(prep) => prep.finish(<Flex as NormKernels>::group_norm_fused(x.into_primitive(), gamma.into_primitive(), beta.into_primitive(), groups, epsilon, relu)),
        }
    }
}

/// `norm` of `x` `[b, c, h, w]`, then a ReLU when `with_relu`: this module's kernel on `flex` for f32 maps of an
/// affine GroupNorm, burn's `GroupNorm` otherwise.
pub fn group_norm(norm: &GroupNorm, x: Tensor<4>, with_relu: bool) -> Tensor<4> {
    let applies = crate::kernels::is_flex(&x.device())
        && !crate::kernels::burn_grads()
        && x.dtype() == DType::F32
        && norm.affine
        && x.dims()[1] == norm.num_channels
        && norm.num_groups > 0
        && norm.num_channels % norm.num_groups == 0
        && !x.dims().contains(&0);
    let (Some(gamma), Some(beta), true) = (&norm.gamma, &norm.beta, applies) else {
        let y = norm.forward(x);
        return if with_relu { relu(y) } else { y };
    };
    let out = <burn::backend::Dispatch as NormKernels>::group_norm_fused(
        x.into_dispatch(),
        gamma.val().into_dispatch(),
        beta.val().into_dispatch(),
        norm.num_groups,
        norm.epsilon,
        with_relu,
    );
    Tensor::from_dispatch(out)
}

/// A group's mean and reciprocal standard deviation.
#[derive(Debug, Clone, Copy)]
struct Stat {
    mean: f32,
    rstd: f32,
}

#[derive(Debug, Clone, Copy)]
struct Geometry {
    channels: usize,
    groups: usize,
    /// Elements per channel plane.
    plane: usize,
}

impl Geometry {
    fn of(x: &FlexTensor, groups: usize) -> Self {
        let d = x.shape().to_vec();
        Self { channels: d[1], groups, plane: d[2..].iter().product() }
    }

    fn per_group(&self) -> usize {
        self.channels / self.groups
    }

    /// The group (within all samples' groups) of plane `p` (`sample c + channel`).
    fn group_of(&self, p: usize) -> usize {
        let (b, c) = (p / self.channels, p % self.channels);
        b * self.groups + c / self.per_group()
    }

    fn group_len(&self) -> f64 {
        (self.per_group() * self.plane) as f64
    }
}

/// Lanes of the sums: independent f32 accumulators (four AVX registers), so that a plane's sum vectorises
/// instead of waiting on one chain of additions; the lanes are then added in f64. The order is fixed (lane by
/// lane, then the lanes in order), whatever the thread count.
const LANES: usize = 32;

/// `sum f(v[i])` over `LANES` accumulators.
#[inline(always)]
fn lane_sum(v: &[f32], f: impl Fn(f32) -> f32) -> f64 {
    let mut acc = [0.0f32; LANES];
    let chunks = v.chunks_exact(LANES);
    let tail = chunks.remainder();
    for c in chunks {
        for (a, &x) in acc.iter_mut().zip(c) {
            *a += f(x);
        }
    }
    for (a, &x) in acc.iter_mut().zip(tail) {
        *a += f(x);
    }
    acc.iter().map(|&a| f64::from(a)).sum()
}

/// Every `(sample, group)`'s statistics, `sample G + group`: the mean, then the centred sum of squares (sums per
/// plane in f64, planes summed in channel order).
fn statistics(geo: &Geometry, x: &[f32], epsilon: f64) -> Vec<Stat> {
    let per_plane = |f: &(dyn Fn(usize, &[f32]) -> f64 + Sync)| -> Vec<f64> { x.par_chunks(geo.plane).enumerate().map(|(p, v)| f(p, v)).collect() };
    let per_group = |sums: &[f64]| -> Vec<f64> { sums.chunks(geo.per_group()).map(|s| s.iter().sum::<f64>()).collect() };
    let n = geo.group_len();
    let means: Vec<f64> = per_group(&per_plane(&|_, v| lane_sum(v, |a| a))).into_iter().map(|s| s / n).collect();
    let squares = per_group(&per_plane(&|p, v| {
        let m = means[geo.group_of(p)] as f32;
        lane_sum(v, |a| (a - m) * (a - m))
    }));
    means.iter().zip(squares).map(|(&m, s)| Stat { mean: m as f32, rstd: (1.0 / (s / n + epsilon).sqrt()) as f32 }).collect()
}

/// `xhat gamma + beta`, rectified when `relu`: the forward's value, recomputed bit for bit by the backward.
#[inline(always)]
fn normalised(a: f32, s: Stat, gamma: f32, beta: f32, relu: bool) -> (f32, f32) {
    let xhat = (a - s.mean) * s.rstd;
    let y = xhat * gamma + beta;
    (xhat, if relu { y.max(0.0) } else { y })
}

/// The output in a new tensor (`x` contiguous).
fn forward(geo: &Geometry, x: &FlexTensor, gamma: &[f32], beta: &[f32], stats: &[Stat], relu: bool) -> FlexTensor {
    let xs = values(x);
    let mut out = crate::kernels::zeroed(xs.len());
    out.par_chunks_mut(geo.plane).zip(xs.par_chunks(geo.plane)).enumerate().for_each(|(p, (dst, src))| {
        let c = p % geo.channels;
        let s = stats[geo.group_of(p)];
        for (d, &a) in dst.iter_mut().zip(src) {
            *d = normalised(a, s, gamma[c], beta[c], relu).1;
        }
    });
    FlexTensor::from_data(TensorData::new(out, x.shape()))
}

/// The output written over the input.
fn normalise(geo: &Geometry, x: &mut [f32], gamma: &[f32], beta: &[f32], stats: &[Stat], relu: bool) {
    x.par_chunks_mut(geo.plane).enumerate().for_each(|(p, v)| {
        let c = p % geo.channels;
        let s = stats[geo.group_of(p)];
        for a in v.iter_mut() {
            *a = normalised(*a, s, gamma[c], beta[c], relu).1;
        }
    });
}

struct Grads {
    dx: Option<FlexTensor>,
    dgamma: FlexTensor,
    dbeta: FlexTensor,
}

/// The output gradient where it passes the ReLU.
#[inline(always)]
fn passed(g: f32, y: f32, relu: bool) -> f32 {
    if relu && y <= 0.0 { 0.0 } else { g }
}

#[allow(clippy::too_many_arguments)]
fn backward(geo: &Geometry, x_tensor: &FlexTensor, dy: &[f32], gamma: &[f32], beta: &[f32], stats: &[Stat], relu: bool, want_dx: bool) -> Grads {
    let x = values(x_tensor);
    // Per plane: sum g and sum g xhat.
    let sums: Vec<(f64, f64)> = x
        .par_chunks(geo.plane)
        .zip(dy.par_chunks(geo.plane))
        .enumerate()
        .map(|(p, (xv, gv))| {
            let c = p % geo.channels;
            let s = stats[geo.group_of(p)];
            let (mut s1, mut s2) = ([0.0f32; LANES], [0.0f32; LANES]);
            let mut add = |lane: usize, a: f32, g: f32| {
                let (xhat, y) = normalised(a, s, gamma[c], beta[c], relu);
                let g = passed(g, y, relu);
                s1[lane] += g;
                s2[lane] += g * xhat;
            };
            let (xc, gc) = (xv.chunks_exact(LANES), gv.chunks_exact(LANES));
            let (xt, gt) = (xc.remainder(), gc.remainder());
            for (xs, gs) in xc.zip(gc) {
                for lane in 0..LANES {
                    add(lane, xs[lane], gs[lane]);
                }
            }
            for (lane, (&a, &g)) in xt.iter().zip(gt).enumerate() {
                add(lane, a, g);
            }
            let wide = |l: [f32; LANES]| l.iter().map(|&a| f64::from(a)).sum::<f64>();
            (wide(s1), wide(s2))
        })
        .collect();
    let mut dgamma = vec![0.0f64; geo.channels];
    let mut dbeta = vec![0.0f64; geo.channels];
    for (p, &(s1, s2)) in sums.iter().enumerate() {
        dbeta[p % geo.channels] += s1;
        dgamma[p % geo.channels] += s2;
    }
    let to_tensor = |v: Vec<f64>| FlexTensor::from_data(TensorData::new(v.into_iter().map(|a| a as f32).collect::<Vec<f32>>(), [geo.channels]));
    let dx = want_dx.then(|| {
        // Per group: mean(gamma g) and mean(gamma g xhat).
        let n = geo.group_len();
        let means: Vec<(f32, f32)> = sums
            .chunks(geo.per_group())
            .enumerate()
            .map(|(i, planes)| {
                let c0 = (i % geo.groups) * geo.per_group();
                let (a, b) = planes.iter().enumerate().fold((0.0f64, 0.0f64), |(a, b), (j, &(s1, s2))| {
                    let gm = f64::from(gamma[c0 + j]);
                    (a + gm * s1, b + gm * s2)
                });
                ((a / n) as f32, (b / n) as f32)
            })
            .collect();
        let mut dx = crate::kernels::zeroed(x.len());
        dx.par_chunks_mut(geo.plane).zip(x.par_chunks(geo.plane)).zip(dy.par_chunks(geo.plane)).enumerate().for_each(|(p, ((dst, xv), gv))| {
            let c = p % geo.channels;
            let group = geo.group_of(p);
            let (s, (mg, mgx)) = (stats[group], means[group]);
            for ((d, &a), &g) in dst.iter_mut().zip(xv).zip(gv) {
                let (xhat, y) = normalised(a, s, gamma[c], beta[c], relu);
                let g = passed(g, y, relu);
                *d = s.rstd * (gamma[c] * g - mg - xhat * mgx);
            }
        });
        FlexTensor::from_data(TensorData::new(dx, x_tensor.shape()))
    });
    Grads { dx, dgamma: to_tensor(dgamma), dbeta: to_tensor(dbeta) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::module::Param;
    use burn::nn::GroupNormConfig;
    use burn::tensor::Device;

    fn close(a: &[f32], b: &[f32], tol: f32) {
        assert_eq!(a.len(), b.len());
        for (i, (x, y)) in a.iter().zip(b).enumerate() {
            assert!((x - y).abs() <= tol * (1.0 + y.abs()), "{i}: {x} vs {y}");
        }
    }

    fn values_of<const D: usize>(t: Tensor<D>) -> Vec<f32> {
        t.into_data().try_to_vec::<f32>().unwrap()
    }

    /// A fixed, irregular sequence.
    fn wave(n: usize, a: f32, b: f32) -> Vec<f32> {
        (0..n).map(|i| a * ((i as f32 * 0.731 + b).sin() + 0.4 * (i as f32 * 0.117).cos())).collect()
    }

    /// A norm with non-trivial gamma and beta (leaves of the graph).
    fn norm(device: &Device, channels: usize, groups: usize) -> GroupNorm {
        let mut n = GroupNormConfig::new(groups, channels).init(device);
        let leaf = |v: Vec<f32>| Some(Param::from_tensor(Tensor::<1>::from_data(TensorData::new(v, [channels]), device)));
        n.gamma = leaf(wave(channels, 0.6, 1.0).into_iter().map(|g| 1.0 + g).collect());
        n.beta = leaf(wave(channels, 0.5, 2.0));
        n
    }

    /// The output, then the gradients of `sum(y w)` with respect to x, gamma and beta.
    fn run(dims: [usize; 4], groups: usize, relu_after: bool, fused: bool) -> [Vec<f32>; 4] {
        let device = Device::flex().autodiff();
        let n = norm(&device, dims[1], groups);
        let len = dims.iter().product();
        let x = Tensor::<4>::from_data(TensorData::new(wave(len, 2.0, 0.3), dims), &device).require_grad();
        let w = Tensor::<4>::from_data(TensorData::new(wave(len, 1.0, 0.9), dims), &device);
        let y = if fused {
            group_norm(&n, x.clone(), relu_after)
        } else if relu_after {
            relu(n.forward(x.clone()))
        } else {
            n.forward(x.clone())
        };
        let g = (y.clone() * w).sum().backward();
        let param = |p: &Option<Param<Tensor<1>>>| values_of(p.as_ref().unwrap().val().grad(&g).unwrap());
        [values_of(y), values_of(x.grad(&g).unwrap()), param(&n.gamma), param(&n.beta)]
    }

    #[test]
    fn matches_burns_group_norm_and_its_gradients() {
        for (dims, groups, relu_after) in [([2, 16, 7, 5], 4, true), ([3, 8, 6, 6], 2, false), ([1, 12, 9, 1], 12, true)] {
            let ours = run(dims, groups, relu_after, true);
            let theirs = run(dims, groups, relu_after, false);
            let zeros = ours[0].iter().filter(|&&v| v == 0.0).count() as f32 / ours[0].len() as f32;
            assert!(if relu_after { (0.1..0.9).contains(&zeros) } else { zeros == 0.0 }, "the ReLU cuts some: {zeros}");
            close(&ours[0], &theirs[0], 1e-5);
            for (a, b) in ours[1..].iter().zip(&theirs[1..]) {
                close(a, b, 1e-4);
            }
        }
    }

    #[test]
    fn bit_identical_across_thread_counts() {
        let run = || run([2, 32, 30, 20], 8, true, true);
        let many = run();
        let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap().install(run);
        assert_eq!(many, one);
    }

    #[test]
    fn a_slice_of_a_batch_normalises_as_burns_and_leaves_the_batch_alone() {
        // The second sample of a batch, a view that shares the batch's storage.
        let device = Device::flex();
        let n = norm(&device, 8, 2);
        let batch = Tensor::<4>::from_data(TensorData::new(wave(2 * 8 * 5 * 4, 2.0, 0.3), [2, 8, 5, 4]), &device);
        let second = batch.clone().narrow(0, 1, 1);
        let ours = values_of(group_norm(&n, second.clone(), true));
        let theirs = values_of(relu(n.forward(second)));
        close(&ours, &theirs, 1e-5);
        assert_eq!(values_of(batch.clone()), wave(2 * 8 * 5 * 4, 2.0, 0.3), "the batch is not written");
    }

    #[test]
    fn a_constant_map_normalises_to_beta() {
        // Variance 0: xhat is 0 everywhere, so the output is beta (rectified).
        let device = Device::flex();
        let n = norm(&device, 4, 2);
        let y = values_of(group_norm(&n, Tensor::<4>::ones([1, 4, 3, 3], &device).mul_scalar(2.5), true));
        let beta = values_of(n.beta.as_ref().unwrap().val());
        for (c, plane) in y.chunks(9).enumerate() {
            assert!(plane.iter().all(|&v| v == beta[c].max(0.0)), "{c}: {plane:?} vs {}", beta[c]);
        }
    }
}

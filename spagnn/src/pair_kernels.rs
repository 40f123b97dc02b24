//! The GNN's per-pair input on `flex` as one fused kernel, through a burn backend extension: every actor's
//! output state moved into every actor's frame (T_uv, [`crate::transform`]) and turned into features
//! ([`crate::relational::state_features`]), forward and backward.
//!
//! In burn's ops this is about 60 element-wise operations over `[n n, steps, 1]` slices, each a pass over
//! memory and an allocation, run at each of the K propagation steps, and as many recorded ops under autodiff.
//! For 20 actors that was 8 ms of the cpu preset's 28 ms second stage, for a few hundred thousand flops.
//! Here one pass per pair computes the 8 features of each step from the 7 state values, and the backward pass
//! recomputes them and applies the chain rule by hand (the formulas are in [`pair_backward`]); each actor's
//! gradient is summed over its receivers in a fixed order, so results are bit-reproducible at any thread
//! count.
//!
//! The forward pass repeats burn's arithmetic operation by operation (f32, the same order), except that the
//! heading features are the sine and cosine of `eta + d` itself rather than of its `atan2`-wrapped copy; the
//! test checks the values against burn's ops to 1e-6 relative, and the gradient against burn's autodiff. Only the states are differentiated: the boxes are constants of the graph
//! (the detections or ground-truth boxes); [`moved_state_features`] keeps tracked boxes, and everything off
//! `flex`, on the burn path.

use burn::backend::autodiff::NodeId;
use burn::backend::autodiff::checkpoint::base::Checkpointer;
use burn::backend::autodiff::checkpoint::strategy::CheckpointStrategy;
use burn::backend::autodiff::grads::Gradients;
use burn::backend::autodiff::ops::{Backward, Ops, OpsKind};
use burn::backend::flex::FlexTensor;
use burn::backend::tensor::FloatTensor;
use burn::backend::{Autodiff, Backend, Flex, TensorMetadata, backend_extension};
use burn::tensor::{DType, Tensor, TensorData};
use rayon::prelude::*;

use crate::relational::STATE_FEATURES;
use crate::transform::STATE_DIM;

/// The extension: T_uv over all pairs, as features.
#[backend_extension(Flex, Autodiff)]
pub trait PairKernels: Backend {
    /// `states` `[n, steps, 7]`, `boxes` `[n, 3]` (constants) -> `[n n, steps * 8]`, row `v n + u` the features
    /// of u's state in v's frame.
    fn pair_state_features(states: FloatTensor<Self>, boxes: FloatTensor<Self>) -> FloatTensor<Self>;
}

impl PairKernels for Flex {
    fn pair_state_features(states: FloatTensor<Self>, boxes: FloatTensor<Self>) -> FloatTensor<Self> {
        pair_forward(&states, &boxes)
    }
}

impl<C: CheckpointStrategy> PairKernels for Autodiff<Flex, C> {
    fn pair_state_features(states: FloatTensor<Self>, boxes: FloatTensor<Self>) -> FloatTensor<Self> {
        #[derive(Debug)]
        struct PairBackward;

        impl Backward<Flex, 1> for PairBackward {
            type State = (NodeId, FlexTensor);

            fn backward(self, ops: Ops<Self::State, 1>, grads: &mut Gradients, checkpointer: &mut Checkpointer) {
                let [node_states] = ops.parents;
                let grad = grads.consume::<Flex>(&ops.node);
                let (states_state, boxes) = ops.state;
                let states: FlexTensor = checkpointer.retrieve_node_output(states_state);
                if let Some(node) = node_states {
                    grads.register::<Flex>(node.id, pair_backward(&states, &boxes, &grad));
                }
            }
        }

        let boxes = boxes.into_primitive();
        match PairBackward.prepare::<C>([states.node()]).compute_bound().stateful() {
            OpsKind::Tracked(mut prep) => {
                let states_state = prep.checkpoint(&states);
                let out = pair_forward(&states.into_primitive(), &boxes);
                prep.finish((states_state, boxes), out)
            }
            OpsKind::UnTracked(prep) => prep.finish(pair_forward(&states.into_primitive(), &boxes)),
        }
    }
}

/// Row `v n + u`: `state_features(T_uv(states[u]))`, `[n n, steps * 8]`, with this module's kernel on `flex`
/// for f32 tensors whose boxes are constants; `None` otherwise (the caller takes burn's ops).
pub fn moved_state_features(states: &Tensor<3>, boxes: &Tensor<2>) -> Option<Tensor<2>> {
    let [n, _, k] = states.dims();
    let applies = crate::kernels::is_flex(&states.device())
        && !crate::kernels::burn_grads()
        && states.dtype() == DType::F32
        && boxes.dtype() == DType::F32
        && !boxes.is_require_grad()
        && k == STATE_DIM
        && boxes.dims() == [n, 3]
        && n > 0;
    if !applies {
        return None;
    }
    let out = <burn::backend::Dispatch as PairKernels>::pair_state_features(states.clone().into_dispatch(), boxes.clone().into_dispatch());
    Some(Tensor::from_dispatch(out))
}

/// A pair's geometry: u's box seen from v's.
#[derive(Debug, Clone, Copy)]
struct Pair {
    /// u's centre in v's frame.
    ox: f32,
    oy: f32,
    /// The relative heading `d = theta_u - theta_v`.
    d: f32,
    c: f32,
    s: f32,
}

impl Pair {
    /// As `transform_states` computes them, operation by operation.
    fn new(from: &[f32], to: &[f32]) -> Self {
        let (dx, dy) = (from[0] - to[0], from[1] - to[1]);
        let (ct, st) = (to[2].cos(), to[2].sin());
        let d = from[2] - to[2];
        Self { ox: ct * dx + st * dy, oy: ct * dy - st * dx, d, c: d.cos(), s: d.sin() }
    }
}

/// One step's moved state and the intermediate values the gradient needs.
struct Moved {
    features: [f32; STATE_FEATURES],
    var_x: f32,
    var_y: f32,
    sigma_x: f32,
    sigma_y: f32,
    rho: f32,
}

/// One step `x` (`mu_x, mu_y, sigma_x, sigma_y, rho, eta, kappa`) of u's state moved by `p`, as features.
#[inline]
fn moved(p: &Pair, x: &[f32]) -> Moved {
    let (mu_x, mu_y, sigma_x, sigma_y, rho, eta, kappa) = (x[0], x[1], x[2], x[3], x[4], x[5], x[6]);
    let (c, s) = (p.c, p.s);
    let new_mu_x = c * mu_x - s * mu_y + p.ox;
    let new_mu_y = s * mu_x + c * mu_y + p.oy;
    let a = sigma_x * sigma_x;
    let b = rho * sigma_x * sigma_y;
    let e = sigma_y * sigma_y;
    let (cc, ss, cs) = (c * c, s * s, c * s);
    let var_x = cc * a + ss * e - cs * b * 2.0;
    let var_y = ss * a + cc * e + cs * b * 2.0;
    let cov_xy = cs * (a - e) + (cc - ss) * b;
    let new_sigma_x = var_x.max(MIN_VARIANCE).sqrt();
    let new_sigma_y = var_y.max(MIN_VARIANCE).sqrt();
    let new_rho = cov_xy / (new_sigma_x * new_sigma_y);
    // The features hold the shifted mean's sine and cosine: those of the wrapped angle that `transform`
    // computes (`atan2(sin, cos)`), without the round trip through atan2 (equal to float rounding).
    let (sin_eta, cos_eta) = (eta + p.d).sin_cos();
    Moved {
        features: [new_mu_x / 10.0, new_mu_y / 10.0, new_sigma_x.ln(), new_sigma_y.ln(), new_rho, sin_eta, cos_eta, kappa.ln()],
        var_x,
        var_y,
        sigma_x: new_sigma_x,
        sigma_y: new_sigma_y,
        rho: new_rho,
    }
}

/// `transform`'s floor under a variance before its square root.
const MIN_VARIANCE: f32 = 1e-12;

fn shape(t: &FlexTensor) -> Vec<usize> {
    t.shape().to_vec()
}

fn pair_forward(states: &FlexTensor, boxes: &FlexTensor) -> FlexTensor {
    let [n, steps] = [shape(states)[0], shape(states)[1]];
    let (states, boxes) = (states.to_contiguous(), boxes.to_contiguous());
    let (xs, bs) = (states.storage::<f32>(), boxes.storage::<f32>());
    let row = steps * STATE_FEATURES;
    let mut out = crate::kernels::zeroed(n * n * row);
    out.par_chunks_mut(row).enumerate().for_each(|(i, dst)| {
        let (v, u) = (i / n, i % n);
        let p = Pair::new(&bs[3 * u..3 * u + 3], &bs[3 * v..3 * v + 3]);
        for (t, f) in dst.chunks_exact_mut(STATE_FEATURES).enumerate() {
            f.copy_from_slice(&moved(&p, &xs[(u * steps + t) * STATE_DIM..][..STATE_DIM]).features);
        }
    });
    FlexTensor::from_data(TensorData::new(out, [n * n, row]))
}

/// The gradient of the states, `[n, steps, 7]`, from the features' `grad` `[n n, steps * 8]`. Per pair and
/// step, with `g_0 .. g_7` the features' gradients and primes for the moved values:
/// - means: `d mu_x = (c g_0 + s g_1) / 10`, `d mu_y = (-s g_0 + c g_1) / 10`;
/// - `ln sigma'` and `rho' = cov' / (sigma_x' sigma_y')`: `g_sx' = (g_2 - g_4 rho') / sigma_x'` (likewise y),
///   `g_cov' = g_4 / (sigma_x' sigma_y')`, and `g_var' = g_sigma' / (2 sigma')` where the variance is above
///   the floor (else 0, as `clamp_min`'s gradient);
/// - back through `var_x' = cc a + ss e - 2 cs b`, `var_y' = ss a + cc e + 2 cs b`, `cov' = cs (a - e) +
///   (cc - ss) b` to `a = sigma_x^2`, `e = sigma_y^2`, `b = rho sigma_x sigma_y`;
/// - heading: `eta' = eta + d`, `d eta = g_5 cos eta' - g_6 sin eta'`;
/// - `d kappa = g_7 / kappa`.
fn pair_backward(states: &FlexTensor, boxes: &FlexTensor, grad: &FlexTensor) -> FlexTensor {
    let [n, steps] = [shape(states)[0], shape(states)[1]];
    let (states, boxes, grad) = (states.to_contiguous(), boxes.to_contiguous(), grad.to_contiguous());
    let (xs, bs, gs) = (states.storage::<f32>(), boxes.storage::<f32>(), grad.storage::<f32>());
    let row = steps * STATE_FEATURES;
    let mut out = crate::kernels::zeroed(n * steps * STATE_DIM);
    // One task per sender u, its receivers v summed in order.
    out.par_chunks_mut(steps * STATE_DIM).enumerate().for_each(|(u, du)| {
        let from = &bs[3 * u..3 * u + 3];
        for v in 0..n {
            let p = Pair::new(from, &bs[3 * v..3 * v + 3]);
            let g_row = &gs[(v * n + u) * row..][..row];
            for t in 0..steps {
                let x = &xs[(u * steps + t) * STATE_DIM..][..STATE_DIM];
                let g = &g_row[t * STATE_FEATURES..][..STATE_FEATURES];
                let d = &mut du[t * STATE_DIM..][..STATE_DIM];
                let m = moved(&p, x);
                let (c, s) = (p.c, p.s);
                let (sigma_x, sigma_y, rho) = (x[2], x[3], x[4]);
                d[0] += (c * g[0] + s * g[1]) / 10.0;
                d[1] += (-s * g[0] + c * g[1]) / 10.0;
                let g_sx = (g[2] - g[4] * m.rho) / m.sigma_x;
                let g_sy = (g[3] - g[4] * m.rho) / m.sigma_y;
                let g_cov = g[4] / (m.sigma_x * m.sigma_y);
                let g_vx = if m.var_x > MIN_VARIANCE { g_sx * 0.5 / m.sigma_x } else { 0.0 };
                let g_vy = if m.var_y > MIN_VARIANCE { g_sy * 0.5 / m.sigma_y } else { 0.0 };
                let (cc, ss, cs) = (c * c, s * s, c * s);
                let g_a = cc * g_vx + ss * g_vy + cs * g_cov;
                let g_e = ss * g_vx + cc * g_vy - cs * g_cov;
                let g_b = 2.0 * cs * (g_vy - g_vx) + (cc - ss) * g_cov;
                d[2] += 2.0 * sigma_x * g_a + rho * sigma_y * g_b;
                d[3] += 2.0 * sigma_y * g_e + rho * sigma_x * g_b;
                d[4] += sigma_x * sigma_y * g_b;
                d[5] += g[5] * m.features[6] - g[6] * m.features[5];
                d[6] += g[7] / x[6];
            }
        }
    });
    FlexTensor::from_data(TensorData::new(out, [n, steps, STATE_DIM]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::detect::{BevBox, boxes_tensor};
    use crate::relational::{parametrize, state_features};
    use crate::transform::transform_all_pairs;
    use burn::tensor::{Device, Distribution};

    /// burn's ops: what [`moved_state_features`] replaces.
    fn burn_path(states: Tensor<3>, boxes: Tensor<2>) -> Tensor<2> {
        let [n, steps, _] = states.dims();
        let moved = transform_all_pairs(states, boxes).swap_dims(0, 1);
        state_features(moved.reshape([n * n, steps, STATE_DIM]))
    }

    fn boxes(device: &Device) -> Tensor<2> {
        let b = [(0.0, 0.0, 0.0), (6.0, 2.0, 1.2), (-5.0, -3.0, -2.0), (12.0, -7.5, 3.1), (1.0, 9.0, -0.7)];
        boxes_tensor(&b.map(|(x, y, heading)| BevBox { x, y, heading, length: 4.5, width: 2.0 }), device)
    }

    /// The forward pass equals burn's ops, and the states' gradient equals burn's autodiff of them, on valid
    /// random states (the model's parametrization of random raw values).
    #[test]
    fn matches_burn_ops_and_their_gradient() {
        let device = Device::flex().autodiff();
        device.seed(7);
        let (n, steps) = (5, 4);
        let raw = Tensor::<2>::random([n, steps * STATE_DIM], Distribution::Normal(0.0, 1.0), &device).require_grad();
        let b = boxes(&device);
        // Two graphs from the same leaf: burn consumes a graph at its backward pass.
        let ours = moved_state_features(&parametrize(raw.clone(), steps), &b).expect("the flex kernel applies");
        let theirs = burn_path(parametrize(raw.clone(), steps), b.clone());
        assert_eq!(ours.dims(), [n * n, steps * STATE_FEATURES]);
        let (o, t): (Vec<f32>, Vec<f32>) = (ours.clone().into_data().try_to_vec().unwrap(), theirs.clone().into_data().try_to_vec().unwrap());
        for (i, (a, b)) in o.iter().zip(&t).enumerate() {
            assert!((a - b).abs() <= 1e-6 * (1.0 + b.abs()), "feature {i}: {a} vs {b}");
        }
        let weights = Tensor::<2>::random(ours.dims(), Distribution::Uniform(-1.0, 1.0), &device);
        let g_ours = raw.grad(&(ours * weights.clone()).sum().backward()).expect("grad");
        let g_theirs = raw.grad(&(theirs * weights).sum().backward()).expect("grad");
        let (go, gt): (Vec<f32>, Vec<f32>) = (g_ours.into_data().try_to_vec().unwrap(), g_theirs.into_data().try_to_vec().unwrap());
        for (i, (a, b)) in go.iter().zip(&gt).enumerate() {
            assert!((a - b).abs() <= 1e-4 * (1.0 + b.abs()), "gradient {i}: {a} vs {b}");
        }
    }

    /// Without autodiff the kernel gives the same values, and the same bits on 1 and 3 threads.
    #[test]
    fn inference_is_bit_identical_across_thread_counts() {
        let device = Device::flex();
        device.seed(11);
        let states = parametrize(Tensor::<2>::random([5, 3 * STATE_DIM], Distribution::Normal(0.0, 1.0), &device), 3);
        let b = boxes(&device);
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| moved_state_features(&states, &b).expect("applies").into_data())
        };
        let one = run(1);
        assert_eq!(one, run(3));
        let theirs: Vec<f32> = burn_path(states.clone(), b.clone()).into_data().try_to_vec().unwrap();
        let ours: Vec<f32> = one.try_to_vec().unwrap();
        assert!(ours.iter().zip(&theirs).all(|(a, b)| (a - b).abs() <= 1e-6 * (1.0 + b.abs())));
    }

    /// Tracked boxes stay on burn's path (the kernel has no box gradient).
    #[test]
    fn tracked_boxes_are_left_to_burn() {
        let device = Device::flex().autodiff();
        let states = parametrize(Tensor::<2>::zeros([5, 2 * STATE_DIM], &device), 2);
        assert!(moved_state_features(&states, &boxes(&device).require_grad()).is_none());
        assert!(moved_state_features(&states, &boxes(&device)).is_some());
    }
}

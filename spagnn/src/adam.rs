//! Adam as the trainer runs it: burn's `Adam` (no weight decay, no AMSGrad), with the update of an f32
//! parameter on `flex` fused into one pass over its four arrays.
//!
//! burn's update is about a dozen element-wise tensor operations per parameter (`m1 b1 + g (1 - b1)`,
//! `m2 b2 + g g (1 - b2)`, then `p - lr (m1 c) / (sqrt(m2) + eps b)`), each a pass over memory and most an
//! allocation; on the cpu preset they were about 10 ms of a 150 ms train step. Here each element is updated
//! once, in place where the tensor is not shared, with the same float operations in the same order, so the
//! parameters and moments are bit-identical to burn's (tested). The state is burn's own `AdamState`, so
//! `optimizer.bpk` files are burn's record layout: one written by either optimizer resumes in the other.
//! Other backends, dtypes and layouts take burn's `Adam`.

use burn::backend::flex::FlexTensor;
use burn::backend::{BackendTensor, DispatchAutodiffContext, DispatchTensor, DispatchTensorKind};
use burn::optim::{Adam, AdamConfig, AdamState, AdaptiveMomentumState, LearningRate, Optimizer};
use burn::tensor::{DType, Device, Tensor, TensorData};
use rayon::prelude::*;

use crate::kernels::{values, writable};

/// burn's `AdamConfig` defaults, which the trainer uses.
const BETA_1: f32 = 0.9;
const BETA_2: f32 = 0.999;
const EPSILON: f32 = 1e-5;

/// Elements per parallel task; smaller tensors are updated on the calling thread.
const CHUNK: usize = 1 << 15;

/// Adam with burn's defaults, fused on `flex`.
#[derive(Clone)]
pub struct FusedAdam {
    fallback: Adam,
}

impl Default for FusedAdam {
    fn default() -> Self {
        Self { fallback: AdamConfig::new().with_beta_1(BETA_1).with_beta_2(BETA_2).with_epsilon(EPSILON).build() }
    }
}

/// A tensor's `flex` f32 primitive, or the tensor back when it is anything else.
fn flex_f32<const D: usize>(t: Tensor<D>) -> Result<FlexTensor, Tensor<D>> {
    let d = t.into_dispatch();
    match d {
        DispatchTensor { kind: DispatchTensorKind::Flex(BackendTensor::Float(f)), autodiff: DispatchAutodiffContext::Disabled } if f.dtype() == DType::F32 => Ok(f),
        other => Err(Tensor::from_dispatch(other)),
    }
}

fn to_tensor<const D: usize>(f: FlexTensor) -> Tensor<D> {
    Tensor::from_dispatch(DispatchTensor { kind: DispatchTensorKind::Flex(BackendTensor::Float(f)), autodiff: DispatchAutodiffContext::Disabled })
}

/// The scalars of step `time` (1-based), as burn computes them.
#[derive(Clone, Copy)]
struct Factors {
    lr: f32,
    combined: f32,
    epsilon: f32,
}

impl Factors {
    fn new(lr: LearningRate, time: usize) -> Self {
        let time = time as i32;
        let bias_correction2_sqrt = (1.0 - BETA_2.powi(time)).sqrt();
        let combined = bias_correction2_sqrt / (1.0 - BETA_1.powi(time));
        Self { lr: lr as f32, combined, epsilon: EPSILON * bias_correction2_sqrt }
    }
}

/// One element: burn's operations in burn's order (a product and a sum, never fused into an FMA).
#[inline(always)]
fn update(p: &mut f32, g: f32, m1: &mut f32, m2: &mut f32, first: bool, f: Factors) {
    let (b1, b2) = (BETA_1, BETA_2);
    if first {
        *m1 = g * (1.0 - b1);
        *m2 = (g * g) * (1.0 - b2);
    } else {
        *m1 = *m1 * b1 + g * (1.0 - b1);
        *m2 = *m2 * b2 + (g * g) * (1.0 - b2);
    }
    let step = (*m1 * f.combined) / (m2.sqrt() + f.epsilon);
    *p -= step * f.lr;
}

fn update_slices(p: &mut [f32], g: &[f32], m1: &mut [f32], m2: &mut [f32], first: bool, f: Factors) {
    for (((p, &g), m1), m2) in p.iter_mut().zip(g).zip(m1.iter_mut()).zip(m2.iter_mut()) {
        update(p, g, m1, m2, first, f);
    }
}

impl FusedAdam {
    /// The fused step, or the inputs handed back (`Err`) when a tensor is not a `flex` f32 one of the same shape,
    /// or the state is not plain Adam's (AMSGrad).
    #[allow(clippy::type_complexity)]
    fn fused<const D: usize>(
        &self,
        lr: LearningRate,
        tensor: Tensor<D>,
        grad: Tensor<D>,
        state: Option<AdamState<D>>,
    ) -> Result<(Tensor<D>, AdamState<D>), (Tensor<D>, Tensor<D>, Option<AdamState<D>>)> {
        let moments = state.map(|s| s.momentum);
        let p = match flex_f32(tensor) {
            Ok(p) => p,
            Err(t) => return Err((t, grad, moments.map(AdamState::new))),
        };
        let g = match flex_f32(grad) {
            Ok(g) => g,
            Err(g) => return Err((to_tensor(p), g, moments.map(AdamState::new))),
        };
        let shape = p.layout().shape().clone();
        if g.layout().shape() != &shape {
            return Err((to_tensor(p), to_tensor(g), moments.map(AdamState::new)));
        }
        let n = shape.num_elements();
        let (time, m1, m2) = match moments {
            Some(AdaptiveMomentumState { time, moment_1, moment_2, max_moment_2: None }) => {
                let (m1, m2) = match (flex_f32(moment_1), flex_f32(moment_2)) {
                    (Ok(m1), Ok(m2)) if m1.layout().shape() == &shape && m2.layout().shape() == &shape => (m1, m2),
                    (m1, m2) => {
                        let m1 = m1.map_or_else(|t| t, to_tensor);
                        let m2 = m2.map_or_else(|t| t, to_tensor);
                        let s = AdaptiveMomentumState { time, moment_1: m1, moment_2: m2, max_moment_2: None };
                        return Err((to_tensor(p), to_tensor(g), Some(AdamState::new(s))));
                    }
                };
                (time + 1, writable(m1), writable(m2))
            }
            Some(other) => return Err((to_tensor(p), to_tensor(g), Some(AdamState::new(other)))),
            None => {
                let zeros = || FlexTensor::from_data(TensorData::new(vec![0.0f32; n], shape.clone()));
                (1, zeros(), zeros())
            }
        };
        let first = time == 1;
        let factors = Factors::new(lr, time);
        let g = g.to_contiguous();
        let (mut p, mut m1, mut m2) = (writable(p), m1, m2);
        {
            let gv = values(&g);
            let pv = p.try_storage_mut::<f32>().expect("writable gives a unique tensor");
            let m1v = m1.try_storage_mut::<f32>().expect("writable gives a unique tensor");
            let m2v = m2.try_storage_mut::<f32>().expect("writable gives a unique tensor");
            if n <= CHUNK {
                update_slices(pv, gv, m1v, m2v, first, factors);
            } else {
                pv.par_chunks_mut(CHUNK)
                    .zip(gv.par_chunks(CHUNK))
                    .zip(m1v.par_chunks_mut(CHUNK))
                    .zip(m2v.par_chunks_mut(CHUNK))
                    .for_each(|(((p, g), m1), m2)| update_slices(p, g, m1, m2, first, factors));
            }
        }
        let momentum = AdaptiveMomentumState::new(time, to_tensor(m1), to_tensor(m2));
        Ok((to_tensor(p), AdamState::new(momentum)))
    }
}

impl Optimizer for FusedAdam {
    type State<const D: usize> = AdamState<D>;

    fn step<const D: usize>(
        &self,
        lr: LearningRate,
        tensor: Tensor<D>,
        grad: Tensor<D>,
        state: Option<Self::State<D>>,
    ) -> (Tensor<D>, Option<Self::State<D>>) {
        match self.fused(lr, tensor, grad, state) {
            Ok((t, s)) => (t, Some(s)),
            Err((t, g, s)) => self.fallback.step(lr, t, g, s),
        }
    }

    fn to_device<const D: usize>(state: Self::State<D>, device: &Device) -> Self::State<D> {
        <Adam as Optimizer>::to_device(state, device)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::module::Param;
    use burn::nn::{Linear, LinearConfig};
    use burn::optim::{GradientsParams, ModuleOptimizer};

    /// A fixed model (no generator: tests running beside this one share the device's seed).
    fn model(device: &Device) -> Linear {
        let mut m = LinearConfig::new(300, 250).init(device);
        let wave = |n: usize, a: f32| -> Vec<f32> { (0..n).map(|i| a * (i as f32 * 0.377 + 0.2).sin()).collect() };
        m.weight = Param::from_tensor(Tensor::from_data(TensorData::new(wave(300 * 250, 0.05), [300, 250]), device));
        m.bias = Some(Param::from_tensor(Tensor::from_data(TensorData::new(wave(250, 0.1), [250]), device)));
        m
    }

    /// Steps `start..start + steps` of a fixed sequence of inputs.
    fn run(mut optim: ModuleOptimizer, mut m: Linear, start: usize, steps: usize, device: &Device) -> (Linear, ModuleOptimizer) {
        for i in start..start + steps {
            let x = Tensor::<2>::ones([4, 300], device).mul_scalar(0.1 + i as f32 * 0.37).sin();
            let loss = m.forward(x).powi_scalar(2).sum();
            let grads = GradientsParams::from_grads(loss.backward(), &m);
            m = optim.step(2.5e-4, m, grads);
        }
        (m, optim)
    }

    fn values(m: &Linear) -> Vec<f32> {
        let mut v = m.weight.val().into_data().try_to_vec::<f32>().unwrap();
        v.extend(m.bias.as_ref().unwrap().val().into_data().try_to_vec::<f32>().unwrap());
        v
    }

    fn burn_adam() -> ModuleOptimizer {
        AdamConfig::new().with_beta_1(BETA_1).with_beta_2(BETA_2).with_epsilon(EPSILON).init()
    }

    #[test]
    fn matches_burn_adam_bit_for_bit() {
        let device = Device::flex().autodiff();
        // 75000 weights: the parallel path; 250 biases: the sequential one.
        let (ours, _) = run(ModuleOptimizer::from(FusedAdam::default()), model(&device), 0, 5, &device);
        let (theirs, _) = run(burn_adam(), model(&device), 0, 5, &device);
        let (a, b) = (values(&ours), values(&theirs));
        assert_ne!(values(&model(&device)), a, "the steps moved the weights");
        assert_eq!(a, b);
    }

    #[test]
    fn its_state_resumes_in_burn_adam_and_back() {
        let device = Device::flex().autodiff();
        // Three fused steps, saved, resumed in burn's Adam for two more: the same as five of burn's.
        let (m, optim) = run(ModuleOptimizer::from(FusedAdam::default()), model(&device), 0, 3, &device);
        let resumed = burn_adam().from_bytes(optim.into_bytes().unwrap()).unwrap();
        let (a, _) = run(resumed, m, 3, 2, &device);
        let (b, optim) = run(burn_adam(), model(&device), 0, 5, &device);
        assert_eq!(values(&a), values(&b));
        // And burn's state resumes in the fused optimizer, as it does in burn's.
        let resumed = ModuleOptimizer::from(FusedAdam::default()).from_bytes(optim.into_bytes().unwrap()).unwrap();
        let (c, _) = run(resumed, b.clone(), 5, 1, &device);
        let (d, _) = run(optim, b, 5, 1, &device);
        assert_eq!(values(&c), values(&d));
    }

    #[test]
    fn an_f64_tensor_takes_burns_adam() {
        let device = Device::flex();
        let t = |v: Vec<f64>| Tensor::<1>::from_data(TensorData::new(v, [3]), &device).cast(DType::F64);
        let (p, g) = (t(vec![1.0, -2.0, 0.5]), t(vec![0.3, 0.1, -4.0]));
        let ours = FusedAdam::default();
        let theirs = AdamConfig::new().with_beta_1(BETA_1).with_beta_2(BETA_2).with_epsilon(EPSILON).build();
        let (a, sa) = ours.step(1e-2, p.clone(), g.clone(), None);
        let (b, sb) = theirs.step(1e-2, p.clone(), g.clone(), None);
        let (a, _) = ours.step(1e-2, a, g.clone(), sa);
        let (b, _) = theirs.step(1e-2, b, g, sb);
        assert_eq!(a.dtype(), DType::F64);
        assert_ne!(a.clone().into_data().try_to_vec::<f64>().unwrap(), p.into_data().try_to_vec::<f64>().unwrap());
        assert_eq!(a.into_data().try_to_vec::<f64>().unwrap(), b.into_data().try_to_vec::<f64>().unwrap());
    }
}

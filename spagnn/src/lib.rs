//! SpAGNN (Casas et al., ICRA 2020): joint detection and relational probabilistic forecasting, in burn 0.22.
//!
//! - [`config`]: [`SpagnnConfig`] with the `paper`, `cpu` and `tiny` presets and the ablation [`Variant`]s.
//! - [`backbone`]: the two-stream PIXOR-style backbone with GroupNorm and the header CNN_F.
//! - [`free_space`]: the optional free-space input channel (what the newest sweep saw through).
//! - [`detect`]: anchors, box coding, top-k + NMS decoding, detection targets, BCE with hard negative mining,
//!   smooth L1.
//! - [`rroi`]: Rotated RoI Align (heading-aligned 41 x 25 m regions), built on `grid_sample_2d`.
//! - [`transform`]: T_uv, moving an actor's output state into another actor's frame, over all pairs.
//! - [`refine`]: the optional box refiner (not in the paper): a heading-aligned second look at each detection.
//! - [`relational`]: CNN_R, the initial output state and the spatially-aware GNN (K shared steps, GRU, max).
//! - [`loss`]: the trajectory negative log-likelihood (bivariate Gaussian + Von Mises) with a stable log I0.
//! - [`model`]: the whole model, its multi-task loss with scheduled sampling, inference.
//! - [`train`], [`checkpoint`]: one Adam iteration at a time; checkpoint folders.
//! - [`adam`]: burn's Adam, its update fused into one pass on `flex` (burn's state and record layout).
//! - [`kernels`]: the convolutions (forward and gradients) and the RRoI sampling on `flex` as large GEMMs and
//!   fused loops (a burn backend extension); [`pair_kernels`]: the GNN's per-pair T_uv features, fused;
//!   [`norm_kernels`]: GroupNorm with its ReLU, fused.
//! - [`weights`]: read-outs of a model's weights (how its first layer weighs each input channel).
//! - [`compute`]: the burn backend the model runs on (`flex`; `libtorch`, `cuda`, `wgpu` behind features).

pub mod adam;
pub mod backbone;
pub mod checkpoint;
pub mod compute;
pub mod config;
pub mod detect;
pub mod e2e;
pub mod free_space;
pub mod kernels;
pub mod loss;
pub mod model;
pub mod norm_kernels;
pub mod refine;
pub mod pair_kernels;
pub mod relational;
pub mod rroi;
pub mod train;
pub mod transform;
pub mod weights;

pub use config::{InputConfig, SpagnnConfig, Variant};
pub use detect::{BevBox, Detection};
pub use model::{ActorTarget, DetectionForecast, ForecastStep, SampleInput, Spagnn, TrainSample};
pub use burn::tensor::Device;
pub use compute::Compute;

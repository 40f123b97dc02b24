//! SpAGNN (Casas et al., ICRA 2020): joint detection and relational probabilistic forecasting, in burn 0.22.
//!
//! What exists:
//! - [`rroi`]: Rotated RoI Align (heading-aligned 41 x 25 m regions at 1 m per pixel for the paper), built on
//!   `grid_sample_2d`, differentiable with respect to the features.
//! - [`transform`]: T_uv, moving an actor's output state (Gaussian + Von Mises per step) into another actor's
//!   frame, over all pairs.
//! - [`loss`]: the trajectory negative log-likelihood (bivariate Gaussian + Von Mises) with a stable log I0.
//!
//! Not yet: the two-stream backbone, the detection header and its losses, CNN_R, the GNN (edge, aggregate,
//! GRU update, output), presets, training, inference.

pub mod loss;
pub mod rroi;
pub mod transform;

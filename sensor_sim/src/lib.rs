//! Synthetic LiDAR for interplay: beam profiles, ray casting against parry shapes with motion distortion,
//! multi-sweep bird's-eye-view occupancy, map rasters, labels by the paper's visibility rule.
//!
//! Frames: the LiDAR frame is the ego frame (x forward, y left, z up) moved to the sensor's mount point; the
//! BEV grid is ego-centric with heights measured from the ground, not the sensor.

mod sweep;

pub use sweep::{Hit, Sweep};
pub mod npy;
pub use npy::{NpyElement, NpyError};
mod lidar;
mod profile;
mod world;

pub use lidar::{bench_scene, cast_rays, cast_sweep, scene_boxes, sweep_rays, BoxSpec, SweepRays};
pub use profile::{IntensityModel, LidarProfile, MountPose, ProfileError, Realism, BUILTIN_PROFILES};
pub use world::{Body, RayHit, World};
mod bev;
mod frames;
mod grid;
mod labels;
mod raster;

pub use bev::{
    SweepHistory, VoxelStats, compensated_points_into, current_lidar_from_past_lidar, time_slot, voxelize,
    voxelize_into,
};
pub use frames::{EgoFromLidar, FlatGround, GroundHeight, Rigid2};
pub use grid::{BevGrid, GridError, MAX_CELLS};
pub use labels::{
    ActorLabel, FUTURE_STEPS, FrameLabels, LabelError, LidarBox, PAST_STEPS, frame_labels, is_visible,
    openpcdet_class, points_per_actor,
};
pub use raster::{MAP_CHANNELS, MapRasterizer, map_channel, signal_channel};
pub mod dataset;
mod tensor;
pub use tensor::Tensor3;

//! One LiDAR sweep: its returns and what each hit.

use scene::Pose2;

/// What a ray hit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Hit {
    /// The ground.
    Ground,
    /// An actor: its index in the frame's `actors`.
    Actor(u32),
    /// A static obstacle or building: its index in the world's statics.
    Static(u32),
}

/// The returns of one 0.1 s spin, in the LiDAR frame at the sweep's reference time `t` (the end of the spin).
///
/// # Shapes
/// `points`, `ranges`, `hits`, `fire_dt` have one entry per return (`n`).
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    /// Reference time, seconds (the frame's time; the spin covers `(t - 0.1, t]`).
    pub t: f64,
    /// The ego box's world pose at `t` (`world_from_ego`).
    pub ego: Pose2,
    /// `[x, y, z, intensity]` per return, metres in the LiDAR frame at `t`; intensity in [0, 1].
    pub points: Vec<[f32; 4]>,
    /// Measured range per return, metres (noise included).
    pub ranges: Vec<f32>,
    /// What each return hit.
    pub hits: Vec<Hit>,
    /// Firing time of each return relative to `t`, seconds (in (-0.1, 0]).
    pub fire_dt: Vec<f32>,
}

impl Default for Sweep {
    /// An empty sweep at time 0 with the ego at the world origin.
    fn default() -> Self {
        Self { t: 0.0, ego: Pose2::new(0.0, 0.0, 0.0), points: Vec::new(), ranges: Vec::new(), hits: Vec::new(), fire_dt: Vec::new() }
    }
}

//! Per-frame labels: every actor's box in the current LiDAR frame, its LiDAR point counts, the paper's
//! visibility rule, and its past (1 s) and future (3 s) poses, ready for the dataset writer.

use scene::{ActorClass, ActorState, FRAME_DT_S, Pose2, SceneFrame, wrap_angle};
use serde::Serialize;
use thiserror::Error;

use crate::bev::{SweepHistory, time_slot};
use crate::frames::{EgoFromLidar, GroundHeight};
use crate::grid::BevGrid;
use crate::sweep::{Hit, Sweep};

/// Past poses per actor: t - 1.0 s ... t - 0.1 s.
pub const PAST_STEPS: usize = 10;
/// Future poses per actor: t + 0.1 s ... t + 3.0 s.
pub const FUTURE_STEPS: usize = 30;

/// Why a frame cannot be labelled.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LabelError {
    /// `current` is not an index into the frame buffer.
    #[error("frame index {current} is outside the buffer of {len} frames")]
    NoFrame {
        /// The index asked for.
        current: usize,
        /// Frames in the buffer.
        len: usize,
    },
    /// The history's newest sweep is not the labelled frame's.
    #[error("the newest sweep is at t = {sweep_t} s but frame {frame} is at t = {frame_t} s")]
    SweepMismatch {
        /// The frame's index.
        frame: u64,
        /// The frame's time, seconds.
        frame_t: f64,
        /// The newest sweep's time, seconds (NaN for an empty history).
        sweep_t: f64,
    },
    /// A past sweep without its frame: its actor indices cannot be resolved to ids.
    #[error("no frame in the buffer at t = {t} s, the time of a past sweep in the history")]
    MissingFrame {
        /// The sweep's time, seconds.
        t: f64,
    },
}

/// A box in the current LiDAR frame, OpenPCDet's convention: centre, sizes, heading about z.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LidarBox {
    /// Centre x, metres (forward).
    pub x: f64,
    /// Centre y, metres (left).
    pub y: f64,
    /// Centre z, metres relative to the sensor (ground + height / 2 - sensor height).
    pub z: f64,
    /// Length, metres.
    pub dx: f64,
    /// Width, metres.
    pub dy: f64,
    /// Height, metres.
    pub dz: f64,
    /// Heading relative to the LiDAR x axis, radians in (-pi, pi].
    pub heading: f64,
}

impl LidarBox {
    /// The OpenPCDet custom-dataset label line `"x y z dx dy dz heading Class"` (millimetre and
    /// 1e-4 rad precision).
    pub fn label_line(&self, class: &str) -> String {
        format!(
            "{:.3} {:.3} {:.3} {:.3} {:.3} {:.3} {:.4} {class}",
            self.x, self.y, self.z, self.dx, self.dy, self.dz, self.heading
        )
    }
}

/// The OpenPCDet class name of an actor class: motor vehicles (and `Other`) are `Vehicle` as the paper
/// detects them; bicycles `Cyclist`, pedestrians `Pedestrian`.
pub fn openpcdet_class(class: ActorClass) -> &'static str {
    match class {
        ActorClass::Bicycle => "Cyclist",
        ActorClass::Pedestrian => "Pedestrian",
        ActorClass::Car | ActorClass::Truck | ActorClass::Bus | ActorClass::Motorcycle | ActorClass::Other => "Vehicle",
    }
}

/// One actor's labels at one frame.
///
/// # Shapes
/// `past_points`: one count per past slot, index 0 = 0.1 s ago, `T - 1` entries. `past`: [`PAST_STEPS`],
/// oldest first (t - 1.0 s first). `future`: [`FUTURE_STEPS`], t + 0.1 s first. `None` where the actor is
/// absent at that time (the validity mask).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ActorLabel {
    /// Track id (stable within a run).
    pub id: String,
    /// Road-user class.
    pub class: ActorClass,
    /// The box now, current LiDAR frame.
    #[serde(rename = "box")]
    pub bbox: LidarBox,
    /// Returns on the actor in the current sweep.
    pub points: u32,
    /// Returns on the actor in each past sweep of the history.
    pub past_points: Vec<u32>,
    /// The paper's rule; see [`is_visible`].
    pub visible: bool,
    /// Whether the box centre lies inside the BEV grid's x/y region.
    pub in_grid: bool,
    /// Past box poses (centre, heading) in the current LiDAR frame.
    pub past: Vec<Option<Pose2>>,
    /// Future box poses in the current LiDAR frame.
    pub future: Vec<Option<Pose2>>,
}

/// All actors' labels of one frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrameLabels {
    /// The simulator's frame index.
    pub frame: u64,
    /// Time, seconds.
    pub t: f64,
    /// The ego box's world pose.
    pub ego: Pose2,
    /// Every actor of the frame, in the frame's order.
    pub actors: Vec<ActorLabel>,
}

/// The paper's visibility rule: "1 LiDAR point in the current LiDAR sweep or 2 points in 2 different
/// previous LiDAR sweeps", read as: at least 1 return now, or at least 1 return in each of at least 2
/// different past sweeps (hence at least 2 returns in all). Two returns in a single past sweep are not
/// enough: one sweep alone gives no motion to infer the current position from. The past sweeps are those
/// the model sees (the BEV's T - 1), so a visible actor always has evidence in the input tensor.
pub fn is_visible(points_now: u32, past_points: &[u32]) -> bool {
    points_now >= 1 || past_points.iter().filter(|&&n| n >= 1).count() >= 2
}

/// Returns per actor index of the sweep's frame (`Hit::Actor(i)`); indices past `n_actors` are ignored.
pub fn points_per_actor(sweep: &Sweep, n_actors: usize) -> Vec<u32> {
    let mut counts = vec![0u32; n_actors];
    for hit in &sweep.hits {
        if let Hit::Actor(i) = *hit
            && let Some(n) = counts.get_mut(i as usize)
        {
            *n += 1;
        }
    }
    counts
}

/// Labels `frames[current]`, whose sweep is the history's newest, with `grid.sweeps - 1` past sweeps for
/// visibility. `frames` is the generator's buffer in time order: it must hold the frames of the past
/// sweeps; it should hold 1 s before and 3 s after `current` (poses it lacks are `None`).
///
/// # Errors
/// A bad index, a history whose newest sweep is not this frame's, or a past sweep without its frame.
pub fn frame_labels(
    frames: &[SceneFrame],
    current: usize,
    history: &SweepHistory,
    grid: &BevGrid,
    mount: &EgoFromLidar,
    ground: &impl GroundHeight,
) -> Result<FrameLabels, LabelError> {
    let frame = frames.get(current).ok_or(LabelError::NoFrame { current, len: frames.len() })?;
    let sweep_t = history.current().map_or(f64::NAN, |s| s.t);
    // Slot 0 means within half a frame either side.
    if time_slot(frame.t, sweep_t) != Some(0) {
        return Err(LabelError::SweepMismatch { frame: frame.frame, frame_t: frame.t, sweep_t });
    }
    let ego = frame.ego.pose();
    let lidar_from_world = mount.world_from_lidar(ego).inverse();
    let sensor_z = ground.ground_height_m(ego.x, ego.y) + mount.z_m;

    let past_slots = grid.sweeps.saturating_sub(1);
    // past_counts[k][i]: returns on actor i of that sweep's frame, k = slot - 1.
    let mut past_counts: Vec<Option<(&SceneFrame, Vec<u32>)>> = vec![None; past_slots];
    for sweep in history.iter().skip(1) {
        let Some(slot) = time_slot(frame.t, sweep.t).filter(|&s| s >= 1 && s <= past_slots) else { continue };
        let past = frame_at(frames, current, sweep.t).ok_or(LabelError::MissingFrame { t: sweep.t })?;
        past_counts[slot - 1] = Some((past, points_per_actor(sweep, past.actors.len())));
    }
    let now_counts = history.current().map(|s| points_per_actor(s, frame.actors.len())).unwrap_or_default();

    let to_lidar = |pose: Pose2| lidar_from_world.apply_pose(pose);
    let track = |id: &str, dt_s: f64| {
        frame_at(frames, current, frame.t + dt_s).and_then(|f| actor(f, id)).map(|a| to_lidar(a.bbox.pose()))
    };
    let actors = frame
        .actors
        .iter()
        .enumerate()
        .map(|(i, a)| {
            let b = &a.bbox;
            let centre = to_lidar(b.pose());
            // The ray caster gives a box without height its class's default: label what it cast.
            let height = if b.height > 0.0 { b.height } else { crate::world::default_height_m(a.class) };
            let bbox = LidarBox {
                x: centre.x,
                y: centre.y,
                z: ground.ground_height_m(b.x, b.y) + height / 2.0 - sensor_z,
                dx: b.length,
                dy: b.width,
                dz: height,
                heading: wrap_angle(centre.heading),
            };
            let points = now_counts.get(i).copied().unwrap_or(0);
            let past_points: Vec<u32> = past_counts
                .iter()
                .map(|slot| {
                    slot.as_ref()
                        .and_then(|(f, counts)| f.actors.iter().position(|p| p.id == a.id).map(|j| counts[j]))
                        .unwrap_or(0)
                })
                .collect();
            ActorLabel {
                id: a.id.clone(),
                class: a.class,
                bbox,
                points,
                visible: is_visible(points, &past_points),
                past_points,
                in_grid: grid.cell_of(centre.x, centre.y).is_some(),
                past: (0..PAST_STEPS).map(|k| track(&a.id, -((PAST_STEPS - k) as f64) * FRAME_DT_S)).collect(),
                future: (1..=FUTURE_STEPS).map(|k| track(&a.id, k as f64 * FRAME_DT_S)).collect(),
            }
        })
        .collect();
    Ok(FrameLabels { frame: frame.frame, t: frame.t, ego, actors })
}

/// The frame at time `t` (within half a frame), trying the index `t`'s offset predicts first.
fn frame_at(frames: &[SceneFrame], current: usize, t: f64) -> Option<&SceneFrame> {
    let near = |f: &&SceneFrame| (f.t - t).abs() < 0.5 * FRAME_DT_S;
    let offset = ((t - frames.get(current)?.t) / FRAME_DT_S).round();
    let guess = current as f64 + offset;
    let guessed = (guess >= 0.0).then(|| frames.get(guess as usize)).flatten().filter(near);
    guessed.or_else(|| frames.iter().find(near))
}

fn actor<'a>(frame: &'a SceneFrame, id: &str) -> Option<&'a ActorState> {
    frame.actors.iter().find(|a| a.id == id)
}

#[cfg(test)]
mod tests;

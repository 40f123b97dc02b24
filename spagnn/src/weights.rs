//! Read-outs of a model's weights: how much its first layer reads each input channel.
//!
//! The LiDAR stem is a 3x3 convolution over the stacked input: `sweeps x slices` occupancy channels (newest
//! sweep first, each sweep's height slices lowest first, as `sensor_sim::bev` stacks them), then the free-space
//! channel and the three sensor-ray channels when the config has them. The mean absolute weight of each input
//! channel, over the stem's output channels and its 3x3 taps, says how strongly the trained network reads it:
//! whether an added channel was picked up (a fine-tune leaves a zero-initialised channel at the size of a
//! random walk of Adam steps; models/README, "Free space"), and how the weight falls off with a sweep's age.
//! The occupancy channels are 0 or 1, the free-space channel too, and the rays lie in [-1, 1], so their
//! weights are on one scale.

use crate::config::{SENSOR_RAY_CHANNELS, SpagnnConfig};
use crate::free_space::FREE_SPACE_CHANNELS;
use crate::model::Spagnn;

/// A run of consecutive stem input channels read as one.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct InputGroup {
    /// What the channels hold: `sweep 0` (the newest) ... `sweep T-1`, `free space`, `sensor rays`.
    pub name: String,
    /// Which sweep of the history an occupancy group is (0 the newest); `None` for free space and the rays.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sweep: Option<usize>,
    /// The first stem input channel.
    pub first: usize,
    /// The mean absolute weight of each channel of the group, in channel order.
    pub mean_abs: Vec<f64>,
}

impl InputGroup {
    /// The mean absolute weight over the group's channels.
    pub fn mean(&self) -> f64 {
        self.mean_abs.iter().sum::<f64>() / self.mean_abs.len().max(1) as f64
    }
}

/// The LiDAR stem's mean absolute weight per input channel, grouped as the input is stacked. `slices` is the
/// grid's height slices per sweep (`grid.json`'s `nz`); the occupancy channels must be a whole number of sweeps.
pub fn lidar_stem_inputs(cfg: &SpagnnConfig, model: &Spagnn, slices: usize) -> Result<Vec<InputGroup>, String> {
    let occupancy = cfg.input.lidar_channels;
    if slices == 0 || occupancy % slices != 0 {
        return Err(format!("{occupancy} occupancy channels are not a whole number of sweeps of {slices} slices"));
    }
    let kernel = model.lidar_stem_kernel();
    let [cout, cin, kh, kw] = kernel.dims();
    if cin != cfg.lidar_stem_channels() {
        return Err(format!("the LiDAR stem reads {cin} channels, the config says {}", cfg.lidar_stem_channels()));
    }
    let values = kernel.into_data().convert::<f32>().try_to_vec::<f32>().map_err(|e| format!("reading the stem kernel: {e:?}"))?;
    let taps = kh * kw;
    let per_channel: Vec<f64> = (0..cin)
        .map(|c| {
            let sum: f64 = (0..cout).flat_map(|o| &values[(o * cin + c) * taps..(o * cin + c + 1) * taps]).map(|w| f64::from(w.abs())).sum();
            sum / (cout * taps) as f64
        })
        .collect();
    let mut groups: Vec<InputGroup> =
        (0..occupancy / slices).map(|t| InputGroup { name: format!("sweep {t}"), sweep: Some(t), first: t * slices, mean_abs: per_channel[t * slices..(t + 1) * slices].to_vec() }).collect();
    let mut next = occupancy;
    let mut push = |name: &str, n: usize| {
        groups.push(InputGroup { name: name.into(), sweep: None, first: next, mean_abs: per_channel[next..next + n].to_vec() });
        next += n;
    };
    if cfg.free_space.is_some() {
        push("free space", FREE_SPACE_CHANNELS);
    }
    if cfg.sensor_rays {
        push("sensor rays", SENSOR_RAY_CHANNELS);
    }
    debug_assert_eq!(next, cin);
    Ok(groups)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::checkpoint::{with_free_space, with_sensor_rays};
    use crate::config::{FreeSpaceConfig, InputConfig};
    use burn::tensor::Device;

    #[test]
    fn a_widened_stem_reads_its_new_channels_with_zero_weight_and_the_old_ones_as_before() {
        let device = Device::flex();
        // Three sweeps of two slices.
        let cfg = SpagnnConfig::tiny(InputConfig { lidar_channels: 6, map_channels: 2, nx: 40, ny: 24, x_min_m: -8.0, y_min_m: -4.8, voxel_m: 0.4 });
        device.seed(3);
        let model = Spagnn::new(&cfg, &device);
        let slices = 2;
        let plain = lidar_stem_inputs(&cfg, &model, slices).unwrap();
        assert_eq!(plain.len(), 3);
        assert!(plain.iter().all(|g| g.mean_abs.len() == slices && g.mean() > 0.0), "{plain:?}");
        assert_eq!((plain[1].name.as_str(), plain[1].sweep), ("sweep 1", Some(1)));
        assert_eq!(plain[1].first, slices);

        let (fs_cfg, fs_model) = with_free_space(&cfg, &model, FreeSpaceConfig::for_slices(slices), &device).unwrap();
        let (both_cfg, both_model) = with_sensor_rays(&fs_cfg, &fs_model, 1.0, &device).unwrap();
        let wide = lidar_stem_inputs(&both_cfg, &both_model, slices).unwrap();
        assert_eq!(wide.len(), plain.len() + 2);
        assert_eq!(&wide[..plain.len()], &plain[..], "the occupancy channels' weights moved");
        let (free, rays) = (&wide[plain.len()], &wide[plain.len() + 1]);
        assert_eq!((free.name.as_str(), free.first, free.mean_abs.len()), ("free space", cfg.input.lidar_channels, 1));
        assert_eq!((rays.name.as_str(), rays.first, rays.mean_abs.len()), ("sensor rays", cfg.input.lidar_channels + 1, 3));
        assert!(free.sweep.is_none() && rays.sweep.is_none());
        assert!(free.mean() == 0.0 && rays.mean() == 0.0, "{free:?} {rays:?}");

        // A trained-from-scratch model of the wide config reads every channel.
        device.seed(4);
        let fresh = Spagnn::new(&both_cfg, &device);
        assert!(lidar_stem_inputs(&both_cfg, &fresh, slices).unwrap().iter().all(|g| g.mean() > 0.0));
        assert!(lidar_stem_inputs(&cfg, &model, 4).unwrap_err().contains("whole number"));
        assert!(lidar_stem_inputs(&cfg, &model, 0).is_err());
        assert!(lidar_stem_inputs(&both_cfg, &model, slices).is_err(), "a config that does not match the model is refused");
    }
}

//! LiDAR profiles as data: beam elevations, azimuth columns, spin, ranges, mount pose and realism switches,
//! read from TOML (two built in, or a user's file), validated once at the edge.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// Names of the built-in profiles, in the order they are listed in errors.
pub const BUILTIN_PROFILES: [&str; 2] = ["hdl64", "hdl32"];

const HDL64_TOML: &str = include_str!("../profiles/hdl64.toml");
const HDL32_TOML: &str = include_str!("../profiles/hdl32.toml");

/// A spinning multi-beam LiDAR: what it fires, when, how far it sees, where it sits, how it errs.
///
/// Column `c` of `columns` fires at `t - spin_period_s + (c + 1) * spin_period_s / columns` (relative to the
/// sweep's reference time `t`), at azimuth `azimuth_start_deg - 360 * (c + 1) / columns` (clockwise seen from
/// above); all beams of a column fire together.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LidarProfile {
    /// Short name (`hdl64`), recorded in run configurations.
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Elevation of each beam, degrees above the sensor's horizontal plane, top beam first.
    pub elevations_deg: Vec<f64>,
    /// Azimuth columns per spin.
    pub columns: u32,
    /// Seconds per spin (0.1 at 10 Hz).
    pub spin_period_s: f64,
    /// Azimuth of the spin's start and end, degrees counter-clockwise from the sensor's x axis (180: behind).
    #[serde(default = "default_azimuth_start_deg")]
    pub azimuth_start_deg: f64,
    /// Returns closer than this are discarded, metres.
    pub min_range_m: f64,
    /// Nothing farther than this returns, metres.
    pub max_range_m: f64,
    /// Where the sensor sits on the ego.
    pub mount: MountPose,
    /// Noise, dropout, intensity, motion distortion.
    pub realism: Realism,
}

fn default_azimuth_start_deg() -> f64 {
    180.0
}

/// The sensor's pose on the ego (`ego_from_lidar`): offsets from the ego box's centre on the ground.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MountPose {
    /// Forward of the box centre, metres.
    pub x_m: f64,
    /// Left of the box centre, metres.
    pub y_m: f64,
    /// Above the ground, metres.
    pub z_m: f64,
    /// Yaw of the sensor's x axis from the ego's, degrees counter-clockwise.
    #[serde(default)]
    pub yaw_deg: f64,
}

/// Realism switches and their parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Realism {
    /// Whether the ego and the actors move during the spin (else the world is frozen at the frame).
    pub motion_distortion: bool,
    /// Standard deviation of the Gaussian noise added to each range, metres (0: none).
    pub range_noise_sigma_m: f64,
    /// Probability that a return is lost (0: none).
    pub dropout_probability: f64,
    /// How bright a return is.
    pub intensity: IntensityModel,
}

/// `intensity = reflectivity * cos(incidence) / (1 + (r / r0_m)^2)`, clamped to [0, 1].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IntensityModel {
    /// Range at which the intensity has halved, metres.
    pub r0_m: f64,
    /// Reflectivity of the ground, in [0, 1].
    pub reflectivity_ground: f64,
    /// Reflectivity of road users, in [0, 1].
    pub reflectivity_actor: f64,
    /// Reflectivity of static boxes (buildings), in [0, 1].
    pub reflectivity_static: f64,
}

/// Why a profile could not be had.
#[derive(Debug, thiserror::Error)]
pub enum ProfileError {
    /// The file could not be read.
    // The causes are said in the messages and not also exposed as sources: a chained report (`{:#}`) says
    // each once.
    #[error("cannot read LiDAR profile {}: {error}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        error: std::io::Error,
    },
    /// The file is not TOML of the profile's schema (a missing, unknown or mistyped field).
    #[error("LiDAR profile {origin}: {error}")]
    Parse {
        /// The file, or `builtin:<name>`.
        origin: String,
        /// The TOML error (it names the field and line).
        error: toml::de::Error,
    },
    /// A field holds a value the ray caster cannot use.
    #[error("LiDAR profile {origin}: field `{field}`: {problem}")]
    Invalid {
        /// The file, or `builtin:<name>`.
        origin: String,
        /// The field, dotted (`realism.dropout_probability`, `elevations_deg[3]`).
        field: String,
        /// What is wrong and what was expected.
        problem: String,
    },
    /// A name that is neither a built-in profile nor a file.
    #[error("unknown LiDAR profile `{name}`: the built-in profiles are {} (or give the path of a .toml file)", BUILTIN_PROFILES.join(", "))]
    Unknown {
        /// The name asked for.
        name: String,
    },
}

impl LidarProfile {
    /// A built-in profile by name (`hdl64`, `hdl32`).
    pub fn builtin(name: &str) -> Result<Self, ProfileError> {
        let text = match name {
            "hdl64" => HDL64_TOML,
            "hdl32" => HDL32_TOML,
            _ => return Err(ProfileError::Unknown { name: name.to_owned() }),
        };
        Self::from_toml_str(text, &format!("builtin:{name}"))
    }

    /// A profile from a TOML file.
    pub fn from_path(path: &Path) -> Result<Self, ProfileError> {
        let text =
            std::fs::read_to_string(path).map_err(|source| ProfileError::Read { path: path.to_owned(), error: source })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// A built-in profile's name, or else the path of a TOML file.
    pub fn resolve(name_or_path: &str) -> Result<Self, ProfileError> {
        if BUILTIN_PROFILES.contains(&name_or_path) {
            return Self::builtin(name_or_path);
        }
        let path = Path::new(name_or_path);
        if path.extension().is_some_and(|e| e == "toml") || path.exists() {
            return Self::from_path(path);
        }
        Err(ProfileError::Unknown { name: name_or_path.to_owned() })
    }

    /// Parses and validates TOML text; `origin` names it in errors (a path, `builtin:hdl64`).
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, ProfileError> {
        let profile: Self =
            toml::from_str(text).map_err(|source| ProfileError::Parse { origin: origin.to_owned(), error: source })?;
        profile.validate(origin)?;
        Ok(profile)
    }

    /// Checks every field the ray caster relies on; `origin` names the profile in errors.
    pub fn validate(&self, origin: &str) -> Result<(), ProfileError> {
        let bad = |field: &str, problem: String| {
            Err(ProfileError::Invalid { origin: origin.to_owned(), field: field.to_owned(), problem })
        };
        if self.elevations_deg.is_empty() {
            return bad("elevations_deg", "no beams: expected at least one elevation".into());
        }
        if self.elevations_deg.len() > usize::from(u16::MAX) {
            return bad(
                "elevations_deg",
                format!("{} beams: at most {} supported", self.elevations_deg.len(), u16::MAX),
            );
        }
        for (i, &e) in self.elevations_deg.iter().enumerate() {
            if !(e.is_finite() && e > -90.0 && e < 90.0) {
                return bad(
                    &format!("elevations_deg[{i}]"),
                    format!("{e}: expected a finite angle in (-90, 90) degrees"),
                );
            }
        }
        if self.columns == 0 {
            return bad("columns", "0: expected at least one azimuth column".into());
        }
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if !positive(self.spin_period_s) {
            return bad("spin_period_s", format!("{}: expected a finite period > 0 s", self.spin_period_s));
        }
        if !self.azimuth_start_deg.is_finite() {
            return bad("azimuth_start_deg", format!("{}: expected a finite angle", self.azimuth_start_deg));
        }
        if !(self.min_range_m.is_finite() && self.min_range_m >= 0.0) {
            return bad("min_range_m", format!("{}: expected a finite range >= 0 m", self.min_range_m));
        }
        if !(self.max_range_m.is_finite() && self.max_range_m > self.min_range_m) {
            let problem = format!("{}: expected a finite range > min_range_m ({})", self.max_range_m, self.min_range_m);
            return bad("max_range_m", problem);
        }
        let m = &self.mount;
        for (field, v) in [("mount.x_m", m.x_m), ("mount.y_m", m.y_m), ("mount.yaw_deg", m.yaw_deg)] {
            if !v.is_finite() {
                return bad(field, format!("{v}: expected a finite number"));
            }
        }
        if !(m.z_m.is_finite() && m.z_m > 0.0) {
            return bad("mount.z_m", format!("{}: expected a finite height above the ground > 0 m", m.z_m));
        }
        let r = &self.realism;
        if !(r.range_noise_sigma_m.is_finite() && r.range_noise_sigma_m >= 0.0) {
            return bad(
                "realism.range_noise_sigma_m",
                format!("{}: expected a finite sigma >= 0 m", r.range_noise_sigma_m),
            );
        }
        let unit = |v: f64| (0.0..=1.0).contains(&v);
        if !unit(r.dropout_probability) {
            return bad(
                "realism.dropout_probability",
                format!("{}: expected a probability in [0, 1]", r.dropout_probability),
            );
        }
        let i = &r.intensity;
        if !positive(i.r0_m) {
            return bad("realism.intensity.r0_m", format!("{}: expected a finite range > 0 m", i.r0_m));
        }
        for (field, v) in [
            ("realism.intensity.reflectivity_ground", i.reflectivity_ground),
            ("realism.intensity.reflectivity_actor", i.reflectivity_actor),
            ("realism.intensity.reflectivity_static", i.reflectivity_static),
        ] {
            if !unit(v) {
                return bad(field, format!("{v}: expected a reflectivity in [0, 1]"));
            }
        }
        Ok(())
    }

    /// Rays per spin: beams x columns.
    pub fn rays_per_sweep(&self) -> usize {
        self.elevations_deg.len() * self.columns as usize
    }

    /// The same sensor without range noise and dropout (exact returns, for checks and benchmarks).
    pub fn without_noise(mut self) -> Self {
        self.realism.range_noise_sigma_m = 0.0;
        self.realism.dropout_probability = 0.0;
        self
    }

    /// Firing time of column `c` relative to the reference time, seconds, in `(-spin_period_s, 0]`.
    pub fn column_dt_s(&self, c: u32) -> f64 {
        let n = f64::from(self.columns);
        -self.spin_period_s + self.spin_period_s * (f64::from(c) + 1.0) / n
    }

    /// Azimuth of column `c` in the sensor frame, radians counter-clockwise from its x axis.
    pub fn column_azimuth_rad(&self, c: u32) -> f64 {
        let n = f64::from(self.columns);
        (self.azimuth_start_deg - 360.0 * (f64::from(c) + 1.0) / n).to_radians()
    }
}

#[cfg(test)]
mod tests;

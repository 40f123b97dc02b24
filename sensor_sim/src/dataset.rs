//! The synthetic training set on disk, exactly the layout of DESIGN.md, and its reader (the model's training
//! reads through it):
//!
//! ```text
//! DIR/manifest.json             format version, scenarios, sequences, lidar profile, grid, map channels, counts
//! DIR/ImageSets/{train,val}.txt sample ids `<seq>_<frame>`
//! DIR/points/<id>.npy           float32 N x 4 (x, y, z, intensity), current LiDAR frame; float16 in a sequence
//!                               made with `points: f16` (half the disk; the reader widens it to f32)
//! DIR/labels/<id>.txt           "x y z dx dy dz heading Class" per visible actor in the grid (OpenPCDet custom)
//! DIR/tracks/<id>.json          every actor: id, visibility, point counts, past 1 s and future 3 s poses
//! DIR/maps/<id>.npy             uint8 C x H x W map raster, ego-centric
//! DIR/poses/<seq>.txt           world_from_ego per frame (ego box centre on the ground), 3 x 4 row-major
//!                               (KITTI odometry style); the LiDAR's mount on the ego is in manifest.lidar.mount
//! DIR/done/<seq>.json           written last: the sequence is complete (resume skips it)
//! ```
//! Every file is written to a temporary name and renamed, so a file that exists is whole; a sequence without
//! its `done` marker is incomplete and is generated again.

use std::fs;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::grid::BevGrid;
use crate::npy;

/// Version of this layout, in every manifest.
pub const FORMAT_VERSION: u32 = 1;

/// Why a dataset could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    /// A file could not be written or read.
    #[error("{path}: {message}")]
    File {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}

fn file_err(path: &Path, e: impl std::fmt::Display) -> DatasetError {
    DatasetError::File { path: path.to_path_buf(), message: e.to_string() }
}

/// Writes `bytes` to `path` through `path.tmp` and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), DatasetError> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    fs::write(&tmp, bytes).and_then(|()| fs::rename(&tmp, path)).map_err(|e| {
        let _ = fs::remove_file(&tmp);
        file_err(path, e)
    })
}

/// How a sequence stores its points: float32 (the default, what OpenPCDet reads as is) or float16.
///
/// Half precision keeps 11 significant bits: a point at 16-32 m is within 8 mm of where it was cast, at 32-64 m
/// within 16 mm, against the grid's 0.4 m voxels. It halves the points, 80 % of a set's bytes.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PointPrecision {
    /// `<f4`.
    #[default]
    F32,
    /// `<f2`.
    F16,
}

impl PointPrecision {
    /// Whether this is the default (not written into markers and manifests, so older sets keep their bytes).
    pub fn is_f32(&self) -> bool {
        *self == Self::F32
    }

    /// `f32` / `f16`.
    pub fn name(self) -> &'static str {
        match self {
            Self::F32 => "f32",
            Self::F16 => "f16",
        }
    }
}

/// One sequence (a scenario run with one seed) of the set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SequenceInfo {
    /// `<scenario>_s<seed>`.
    pub name: String,
    /// Scenario name.
    pub scenario: String,
    /// Simulation seed.
    pub seed: u64,
    /// Frames written.
    pub frames: u64,
    /// `train` or `val`.
    pub split: String,
    /// Name of the LiDAR profile it was made with.
    pub lidar: String,
    /// The grid it was made with.
    pub grid: BevGrid,
    /// How its points are stored (absent: f32).
    #[serde(default, skip_serializing_if = "PointPrecision::is_f32")]
    pub points: PointPrecision,
    /// Seconds past the scenario's warm-up at which its first frame was recorded (`harness generate
    /// --lead-s`; absent: 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub lead_s: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// `manifest.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// [`FORMAT_VERSION`].
    pub format_version: u32,
    /// Scenario names.
    pub scenarios: Vec<String>,
    /// Every complete sequence, sorted by name.
    pub sequences: Vec<SequenceInfo>,
    /// The LiDAR profile (its whole definition, so the set says how it was made).
    pub lidar: serde_json::Value,
    /// The BEV grid the labels' `in_grid` and the map rasters use.
    pub grid: BevGrid,
    /// Map raster channel names, in channel order.
    pub map_channels: Vec<String>,
    /// Samples per split.
    pub counts: Counts,
}

impl Manifest {
    /// Parses and checks the bytes of a `manifest.json` (`path` names it in messages): this build's format
    /// version, a valid grid.
    pub fn parse(bytes: &[u8], path: &Path) -> Result<Self, DatasetError> {
        let manifest: Manifest = serde_json::from_slice(bytes).map_err(|e| file_err(path, e))?;
        if manifest.format_version != FORMAT_VERSION {
            return Err(file_err(path, format!("format_version {}, this build reads {FORMAT_VERSION}", manifest.format_version)));
        }
        manifest.grid.validate().map_err(|e| file_err(path, format!("grid: {e}")))?;
        Ok(manifest)
    }
}

/// Sample counts of a set.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Counts {
    /// Training samples.
    pub train: u64,
    /// Validation samples.
    pub val: u64,
}

/// The id of a sample: `<seq>_<frame:06>`.
pub fn sample_id(seq: &str, frame: u64) -> String {
    format!("{seq}_{frame:06}")
}

/// The sequence name of a scenario and seed.
pub fn sequence_name(scenario: &str, seed: u64) -> String {
    format!("{scenario}_s{seed:04}")
}

/// The set's folders, created on demand.
#[derive(Debug, Clone)]
pub struct DatasetDir {
    root: PathBuf,
}

const SUBDIRS: [&str; 6] = ["points", "labels", "tracks", "maps", "poses", "done"];

impl DatasetDir {
    /// Creates (or opens for writing) a set at `root`: a new or empty folder, or a set made earlier. A folder
    /// that holds anything else (a scenario, a results folder, a home directory) is refused before anything is
    /// written into it.
    pub fn create(root: &Path) -> Result<Self, DatasetError> {
        if let Ok(entries) = fs::read_dir(root) {
            let ours = |n: &str| SUBDIRS.contains(&n) || n == "ImageSets" || n == "manifest.json" || n.ends_with(".tmp");
            let mut other: Vec<String> = entries.flatten().map(|e| e.file_name().to_string_lossy().into_owned()).filter(|n| !ours(n)).collect();
            if !other.is_empty() {
                other.sort();
                let shown = other.iter().take(3).map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", ");
                let more = if other.len() > 3 { format!(" and {} more", other.len() - 3) } else { String::new() };
                return Err(file_err(root, format!("holds {shown}{more}, so it is not a set made by `harness generate`: give a new or empty folder, or a set to extend")));
            }
        }
        for d in SUBDIRS.iter().chain(&["ImageSets"]) {
            let p = root.join(d);
            fs::create_dir_all(&p).map_err(|e| file_err(&p, e))?;
        }
        Ok(Self { root: root.to_path_buf() })
    }

    /// The root folder.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// Whether a sequence was completed earlier.
    pub fn is_done(&self, seq: &str) -> bool {
        self.root.join("done").join(format!("{seq}.json")).is_file()
    }

    /// Writes one frame's four files, the points at `precision`.
    pub fn write_frame(&self, id: &str, points: &[[f32; 4]], precision: PointPrecision, label_lines: &[String], tracks_json: &[u8], map: (&[usize; 3], &[u8])) -> Result<(), DatasetError> {
        let flat: Vec<f32> = points.iter().flatten().copied().collect();
        let p = self.root.join("points").join(format!("{id}.npy"));
        let bytes = match precision {
            PointPrecision::F32 => npy::encode(&[points.len(), 4], &flat),
            PointPrecision::F16 => {
                let half: Vec<half::f16> = flat.iter().map(|&v| half::f16::from_f32(v)).collect();
                if let Some(i) = half.iter().position(|v| !v.is_finite()) {
                    return Err(file_err(&p, format!("point {} value {} does not fit a float16 (|v| <= 65504)", i / 4, flat[i])));
                }
                npy::encode(&[points.len(), 4], &half)
            }
        };
        write_atomic(&p, &bytes.map_err(|e| file_err(&p, e))?)?;
        let mut text = label_lines.join("\n");
        if !text.is_empty() {
            text.push('\n');
        }
        write_atomic(&self.root.join("labels").join(format!("{id}.txt")), text.as_bytes())?;
        write_atomic(&self.root.join("tracks").join(format!("{id}.json")), tracks_json)?;
        let m = self.root.join("maps").join(format!("{id}.npy"));
        write_atomic(&m, &npy::encode(map.0, map.1).map_err(|e| file_err(&m, e))?)
    }

    /// The marker of a completed sequence, if any.
    pub fn done_info(&self, seq: &str) -> Result<Option<SequenceInfo>, DatasetError> {
        let p = self.root.join("done").join(format!("{seq}.json"));
        if !p.is_file() {
            return Ok(None);
        }
        let bytes = fs::read(&p).map_err(|e| file_err(&p, e))?;
        serde_json::from_slice(&bytes).map(Some).map_err(|e| file_err(&p, e))
    }

    /// Writes the poses of a sequence and then its `done` marker.
    pub fn finish_sequence(&self, info: &SequenceInfo, world_from_ego: &[[f64; 12]]) -> Result<(), DatasetError> {
        let poses: String = world_from_ego.iter().map(|m| m.iter().map(|v| format!("{v:.9e}")).collect::<Vec<_>>().join(" ") + "\n").collect();
        write_atomic(&self.root.join("poses").join(format!("{}.txt", info.name)), poses.as_bytes())?;
        let marker = self.root.join("done").join(format!("{}.json", info.name));
        write_atomic(&marker, &serde_json::to_vec_pretty(info).map_err(|e| file_err(&marker, e))?)
    }

    /// The completed sequences (from their markers), sorted by name.
    pub fn done_sequences(&self) -> Result<Vec<SequenceInfo>, DatasetError> {
        let dir = self.root.join("done");
        let mut out = Vec::new();
        for e in fs::read_dir(&dir).map_err(|e| file_err(&dir, e))?.flatten() {
            let p = e.path();
            if p.extension().is_some_and(|x| x == "json") {
                let bytes = fs::read(&p).map_err(|e| file_err(&p, e))?;
                out.push(serde_json::from_slice::<SequenceInfo>(&bytes).map_err(|e| file_err(&p, e))?);
            }
        }
        out.sort_by(|a, b| a.name.cmp(&b.name));
        Ok(out)
    }

    /// Writes `ImageSets/{train,val}.txt` and `manifest.json` for the completed sequences (the scenarios are
    /// those of the sequences).
    pub fn write_manifest(&self, lidar: serde_json::Value, grid: BevGrid, map_channels: &[&str]) -> Result<Manifest, DatasetError> {
        let sequences = self.done_sequences()?;
        let mut scenarios: Vec<String> = sequences.iter().map(|s| s.scenario.clone()).collect();
        scenarios.dedup();
        scenarios.sort();
        scenarios.dedup();
        let mut counts = Counts::default();
        for split in ["train", "val"] {
            let ids: Vec<String> = sequences.iter().filter(|s| s.split == split).flat_map(|s| (0..s.frames).map(|f| sample_id(&s.name, f))).collect();
            if split == "train" { counts.train = ids.len() as u64 } else { counts.val = ids.len() as u64 }
            let text: String = ids.iter().map(|i| format!("{i}\n")).collect();
            write_atomic(&self.root.join("ImageSets").join(format!("{split}.txt")), text.as_bytes())?;
        }
        let manifest = Manifest { format_version: FORMAT_VERSION, scenarios, sequences, lidar, grid, map_channels: map_channels.iter().map(|s| s.to_string()).collect(), counts };
        let path = self.root.join("manifest.json");
        write_atomic(&path, &serde_json::to_vec_pretty(&manifest).map_err(|e| file_err(&path, e))?)?;
        Ok(manifest)
    }
}

/// One label line, parsed.
#[derive(Debug, Clone, PartialEq)]
pub struct LabelLine {
    /// `[x, y, z, dx, dy, dz, heading]`, LiDAR frame.
    pub values: [f64; 7],
    /// Class name.
    pub class: String,
}

/// Parses a labels file ("x y z dx dy dz heading Class" per line).
pub fn parse_labels(text: &str, origin: &Path) -> Result<Vec<LabelLine>, DatasetError> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            let parts: Vec<&str> = l.split_whitespace().collect();
            let bad = |m: String| file_err(origin, format!("line {}: {m}", i + 1));
            if parts.len() != 8 {
                return Err(bad(format!("expected 8 fields (x y z dx dy dz heading Class), got {}", parts.len())));
            }
            let mut values = [0.0; 7];
            for (k, v) in values.iter_mut().enumerate() {
                *v = parts[k].parse::<f64>().ok().filter(|x| x.is_finite()).ok_or_else(|| bad(format!("field {}: '{}' is not a finite number", k + 1, parts[k])))?;
            }
            Ok(LabelLine { values, class: parts[7].to_string() })
        })
        .collect()
}

/// One sample as the training loader sees it.
#[derive(Debug, Clone)]
pub struct Sample {
    /// `<seq>_<frame>`.
    pub id: String,
    /// Current sweep, LiDAR frame.
    pub points: Vec<[f32; 4]>,
    /// Visible actors' boxes.
    pub labels: Vec<LabelLine>,
    /// Every actor's track (the tracks json as written).
    pub tracks: serde_json::Value,
    /// Map raster shape `[C, H, W]` and data.
    pub map_shape: Vec<usize>,
    /// Map raster, C order.
    pub map: Vec<u8>,
}

/// A set opened for reading.
#[derive(Debug, Clone)]
pub struct Dataset {
    root: PathBuf,
    /// Its manifest.
    pub manifest: Manifest,
}

impl Dataset {
    /// Opens the set at `root` (reads and checks its manifest).
    pub fn open(root: &Path) -> Result<Self, DatasetError> {
        let path = root.join("manifest.json");
        let bytes = fs::read(&path).map_err(|e| file_err(&path, e))?;
        Ok(Self { root: root.to_path_buf(), manifest: Manifest::parse(&bytes, &path)? })
    }

    /// The sample ids of a split (`train` / `val`), in file order.
    pub fn ids(&self, split: &str) -> Result<Vec<String>, DatasetError> {
        let path = self.root.join("ImageSets").join(format!("{split}.txt"));
        let text = fs::read_to_string(&path).map_err(|e| file_err(&path, e))?;
        Ok(text.lines().filter(|l| !l.trim().is_empty()).map(str::to_string).collect())
    }

    /// Loads one sample.
    pub fn sample(&self, id: &str) -> Result<Sample, DatasetError> {
        let read = |dir: &str, ext: &str| {
            let p = self.root.join(dir).join(format!("{id}.{ext}"));
            fs::read(&p).map(|b| (p.clone(), b)).map_err(|e| file_err(&p, e))
        };
        let (pp, pb) = read("points", "npy")?;
        let (shape, flat) = npy::decode_float(&pb).map_err(|e| file_err(&pp, e))?;
        if shape.len() != 2 || shape[1] != 4 {
            return Err(file_err(&pp, format!("shape {shape:?}, expected N x 4")));
        }
        if let Some(i) = flat.iter().position(|v| !v.is_finite()) {
            return Err(file_err(&pp, format!("point {} value {} is not finite ({})", i / 4, i % 4, flat[i])));
        }
        let points = flat.chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]]).collect();
        let (lp, lb) = read("labels", "txt")?;
        let labels = parse_labels(&String::from_utf8_lossy(&lb), &lp)?;
        let (tp, tb) = read("tracks", "json")?;
        let tracks = serde_json::from_slice(&tb).map_err(|e| file_err(&tp, e))?;
        let (mp, mb) = read("maps", "npy")?;
        let (map_shape, map) = npy::decode::<u8>(&mb).map_err(|e| file_err(&mp, e))?;
        if map_shape.len() != 3 || map_shape[0] != self.manifest.map_channels.len() {
            return Err(file_err(&mp, format!("shape {map_shape:?}, expected {} x H x W", self.manifest.map_channels.len())));
        }
        Ok(Sample { id: id.to_string(), points, labels, tracks, map_shape, map })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn label_lines_parse_and_bad_ones_name_their_line() {
        let ok = parse_labels("1.0 2.0 -1.0 4.5 1.8 1.5 0.1 Vehicle\n\n3 4 5 1 1 1 0 Cyclist\n", Path::new("l.txt")).expect("valid");
        assert_eq!(ok.len(), 2);
        assert_eq!(ok[1].class, "Cyclist");
        let err = parse_labels("1 2 3 4 5 6 7 Vehicle\n1 2 nan 4 5 6 7 Vehicle\n", Path::new("l.txt")).expect_err("nan").to_string();
        assert!(err.contains("l.txt") && err.contains("line 2") && err.contains("field 3"), "{err}");
        let err = parse_labels("1 2 3\n", Path::new("l.txt")).expect_err("short").to_string();
        assert!(err.contains("expected 8 fields"), "{err}");
    }

    #[test]
    fn a_written_frame_reads_back_and_incomplete_sequences_are_not_listed() {
        let root = std::env::temp_dir().join(format!("interplay-dataset-{}", std::process::id()));
        let _ = fs::remove_dir_all(&root);
        let dir = DatasetDir::create(&root).expect("create");
        let grid = BevGrid::cpu();
        let id = sample_id("x_s0001", 0);
        let map = vec![1u8; crate::raster::MAP_CHANNELS.len() * 2 * 3];
        dir.write_frame(&id, &[[1.0, 2.0, 3.0, 0.5]], PointPrecision::F32, &["1.000 2.000 -1.000 4.500 1.800 1.500 0.1000 Vehicle".into()], b"{\"actors\": []}", (&[crate::raster::MAP_CHANNELS.len(), 2, 3], &map)).expect("frame");
        // Not finished: no sequence listed.
        let m = dir.write_manifest(serde_json::json!({"name": "hdl64"}), grid, &crate::raster::MAP_CHANNELS).expect("manifest");
        assert!(m.sequences.is_empty() && m.counts.train == 0);
        let info = SequenceInfo { name: "x_s0001".into(), scenario: "x".into(), seed: 1, frames: 1, split: "train".into(), lidar: "hdl64".into(), grid, points: PointPrecision::F32, lead_s: 0.0 };
        dir.finish_sequence(&info, &[[1.0, 0.0, 0.0, 10.0, 0.0, 1.0, 0.0, 20.0, 0.0, 0.0, 1.0, 1.8]]).expect("finish");
        assert!(dir.is_done("x_s0001"));
        dir.write_manifest(serde_json::json!({"name": "hdl64"}), grid, &crate::raster::MAP_CHANNELS).expect("manifest");
        assert_eq!(dir.done_info("x_s0001").expect("marker").map(|i| i.grid), Some(grid));
        let set = Dataset::open(&root).expect("open");
        assert_eq!(set.ids("train").expect("ids"), vec![id.clone()]);
        let s = set.sample(&id).expect("sample");
        assert_eq!(s.points, vec![[1.0, 2.0, 3.0, 0.5]]);
        assert_eq!(s.labels[0].values[3], 4.5);
        assert_eq!(s.map_shape, vec![crate::raster::MAP_CHANNELS.len(), 2, 3]);
        // The default precision is not written: a marker reads as it did before the field existed.
        let marker = fs::read_to_string(root.join("done/x_s0001.json")).expect("marker");
        assert!(!marker.contains("points"), "{marker}");
        // Half precision: half the bytes, read back within 2^-11 relative, and a value beyond float16 refused.
        let id16 = sample_id("x_s0001", 1);
        let pts = [[33.337f32, -19.91, 1.234, 0.71], [0.05, 2.5, -0.3, 1.0]];
        dir.write_frame(&id16, &pts, PointPrecision::F16, &[], b"{\"actors\": []}", (&[crate::raster::MAP_CHANNELS.len(), 2, 3], &map)).expect("f16 frame");
        let s16 = set.sample(&id16).expect("f16 sample");
        for (a, b) in pts.iter().flatten().zip(s16.points.iter().flatten()) {
            assert!((a - b).abs() <= a.abs() / 2048.0, "{a} -> {b}");
        }
        assert_ne!(s16.points, pts.to_vec());
        let size = |i: &str| fs::metadata(root.join("points").join(format!("{i}.npy"))).expect("size").len();
        dir.write_frame(&id16, &pts, PointPrecision::F32, &[], b"{}", (&[crate::raster::MAP_CHANNELS.len(), 2, 3], &map)).expect("f32 frame");
        let f32_bytes = size(&id16);
        dir.write_frame(&id16, &pts, PointPrecision::F16, &[], b"{}", (&[crate::raster::MAP_CHANNELS.len(), 2, 3], &map)).expect("f16 frame");
        assert_eq!(f32_bytes - size(&id16), 16, "8 values, 2 bytes fewer each");
        let err = dir.write_frame(&id16, &[[70000.0, 0.0, 0.0, 0.0]], PointPrecision::F16, &[], b"{}", (&[crate::raster::MAP_CHANNELS.len(), 2, 3], &map)).expect_err("too far").to_string();
        assert!(err.contains("float16") && err.contains("70000"), "{err}");
        let _ = fs::remove_dir_all(&root);
    }

    #[test]
    fn a_folder_that_is_not_a_set_is_refused_untouched_and_a_set_reopens() {
        let root = std::env::temp_dir().join(format!("interplay-dataset-foreign-{}", std::process::id()));
        let _ = fs::remove_dir_all(&root);
        fs::create_dir_all(&root).expect("dir");
        fs::write(root.join("scenario.toml"), "name = \"x\"\n").expect("file");
        let err = DatasetDir::create(&root).expect_err("a scenario folder").to_string();
        assert!(err.contains("`scenario.toml`") && err.contains("not a set"), "{err}");
        let left: Vec<_> = fs::read_dir(&root).expect("dir").flatten().map(|e| e.file_name()).collect();
        assert_eq!(left, vec![std::ffi::OsString::from("scenario.toml")], "nothing written into it");
        fs::remove_file(root.join("scenario.toml")).expect("rm");
        // Empty: made a set; a set: opened again for writing.
        DatasetDir::create(&root).expect("empty folder");
        fs::write(root.join("manifest.json"), "{}").expect("manifest");
        DatasetDir::create(&root).expect("a set made earlier");
        let _ = fs::remove_dir_all(&root);
    }
}

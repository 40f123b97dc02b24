//! `harness bench lidar`: one sweep's rays cast by sensor_sim (parry3d BVH) and by Open3D's RaycastingScene
//! (Embree) on the same scene, 2 threads each, in one run; prints both speeds and the ratio, and fails if the
//! two disagree on any hit (hit/miss, what was hit, or distance by 1e-4 m or more).

use std::path::Path;
use std::process::Command;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use sensor_sim::{BoxSpec, Hit, LidarProfile, bench_scene, cast_rays, npy, scene_boxes, sweep_rays};

/// Distances may differ by less than this, metres.
const DT_TOLERANCE_M: f64 = 1e-4;
const THREADS: usize = 2;

/// `harness bench lidar`.
pub fn bench_lidar(profiles: &[String], repeat: u32, seed: u64) -> Result<()> {
    // Every profile named is checked before the peer's packages are installed.
    for name in profiles {
        LidarProfile::resolve(name)?;
    }
    let env = traffic::pyenv::ensure_bench_packages()?;
    let script = traffic::pyenv::project_root().join("python/bench_lidar_open3d.py");
    let (cur, statics) = bench_scene(seed);
    let boxes = scene_boxes(&cur, &statics);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(THREADS).build().context("a 2-thread pool")?;
    let tmp = std::env::temp_dir().join(format!("interplay-bench-lidar-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
    let mut failed = Vec::new();
    println!("bench lidar: scene seed {seed}: ground + {} actors + {} buildings, {THREADS} threads each, best of {repeat}", cur.actors.len(), statics.len());
    for name in profiles {
        let profile = LidarProfile::resolve(name)?;
        let rays = sweep_rays(&profile, &cur);
        let n = rays.origins.len();
        let mut ours_s = f64::INFINITY;
        let mut hits = Vec::new();
        for _ in 0..repeat.max(1) {
            let start = Instant::now();
            hits = pool.install(|| cast_rays(&cur, &statics, &rays));
            ours_s = ours_s.min(start.elapsed().as_secs_f64());
        }
        // The same caster without the per-column fan query (one BVH traversal per ray), for reference.
        let per_ray = sensor_sim::SweepRays { fan: 0, ..rays.clone() };
        let mut per_ray_s = f64::INFINITY;
        for _ in 0..repeat.max(1) {
            let start = Instant::now();
            let h = pool.install(|| cast_rays(&cur, &statics, &per_ray));
            per_ray_s = per_ray_s.min(start.elapsed().as_secs_f64());
            if h != hits {
                bail!("{name}: the per-ray cast differs from the per-fan cast");
            }
        }
        let (peer_s, t_hit, ids) = run_open3d(&env.python, &script, &tmp, &boxes, &rays, repeat)?;
        let cmp = compare(&hits, &t_hit, &ids, &boxes);
        let mrays = |s: f64| n as f64 / s / 1e6;
        println!("  {name}: {n} rays");
        println!("    sensor_sim (BVH per column){:>8.2} ms  {:>6.1} Mrays/s", ours_s * 1e3, mrays(ours_s));
        println!("    sensor_sim (BVH per ray)   {:>8.2} ms  {:>6.1} Mrays/s", per_ray_s * 1e3, mrays(per_ray_s));
        println!("    Open3D RaycastingScene     {:>8.2} ms  {:>6.1} Mrays/s", peer_s * 1e3, mrays(peer_s));
        println!("    speed ratio ours/Open3D    {:>8.2}x   (target >= 2.0x)", peer_s / ours_s);
        println!(
            "    agreement: {} hit/miss and {} object differences, max |dt| {:.2e} m over {} common hits",
            cmp.hit_miss, cmp.object, cmp.max_dt_m, cmp.common
        );
        if cmp.hit_miss > 0 || cmp.object > 0 || cmp.max_dt_m >= DT_TOLERANCE_M {
            failed.push(name.clone());
        }
    }
    let _ = std::fs::remove_dir_all(&tmp);
    if !failed.is_empty() {
        bail!("sensor_sim and Open3D disagree on {}", failed.join(", "));
    }
    Ok(())
}

struct Agreement {
    hit_miss: usize,
    object: usize,
    max_dt_m: f64,
    common: usize,
}

fn compare(ours: &[Option<(f32, Hit)>], t_hit: &[f32], ids: &[i32], boxes: &[BoxSpec]) -> Agreement {
    let id_of = |h: Hit| -> i32 {
        let (kind, index) = match h {
            Hit::Ground => return 0,
            Hit::Actor(i) => ("actor", i),
            Hit::Static(i) => ("static", i),
        };
        boxes.iter().position(|b| b.kind == kind && b.index == index).map_or(-2, |k| k as i32 + 1)
    };
    let mut a = Agreement { hit_miss: 0, object: 0, max_dt_m: 0.0, common: 0 };
    for ((o, &t), &id) in ours.iter().zip(t_hit).zip(ids) {
        match (o, t.is_finite() && id >= 0) {
            (Some((d, h)), true) => {
                a.common += 1;
                a.object += usize::from(id_of(*h) != id);
                a.max_dt_m = a.max_dt_m.max((f64::from(*d) - f64::from(t)).abs());
            }
            (None, false) => {}
            _ => a.hit_miss += 1,
        }
    }
    a
}

type Peer = (f64, Vec<f32>, Vec<i32>);

fn run_open3d(python: &Path, script: &Path, dir: &Path, boxes: &[BoxSpec], rays: &sensor_sim::SweepRays, repeat: u32) -> Result<Peer> {
    let flat = |v: &[[f32; 3]]| v.iter().flatten().copied().collect::<Vec<f32>>();
    let n = rays.origins.len();
    std::fs::write(dir.join("origins.npy"), npy::encode(&[n, 3], &flat(&rays.origins))?)?;
    std::fs::write(dir.join("directions.npy"), npy::encode(&[n, 3], &flat(&rays.directions))?)?;
    let scene = serde_json::json!({
        "threads": THREADS, "repeats": repeat.max(1), "max_range_m": rays.max_range_m, "boxes": boxes,
        "rays": {"origins": "origins.npy", "directions": "directions.npy"},
    });
    let scene_path = dir.join("scene.json");
    std::fs::write(&scene_path, serde_json::to_vec(&scene)?)?;
    let out = Command::new(python).arg(script).arg(&scene_path).arg("--out-dir").arg(dir).output().context("running the Open3D peer")?;
    if !out.status.success() {
        let stderr = String::from_utf8_lossy(&out.stderr);
        let hint = if stderr.contains("libusb") { " (Open3D needs Debian's libusb-1.0-0: apt-get install -y libusb-1.0-0)" } else { "" };
        bail!("the Open3D peer failed{hint}: {}", stderr.trim());
    }
    let read = |name: &str| std::fs::read(dir.join(name)).with_context(|| format!("reading the peer's {name}"));
    let (_, t_hit) = npy::decode::<f32>(&read("open3d_t_hit.npy")?)?;
    let (_, ids) = npy::decode::<i32>(&read("open3d_geometry_ids.npy")?)?;
    let timing: serde_json::Value = serde_json::from_slice(&read("open3d_timing.json")?)?;
    let best = timing["best_s"].as_f64().context("open3d_timing.json has no best_s")?;
    if t_hit.len() != n || ids.len() != n {
        bail!("the Open3D peer returned {} / {} results for {n} rays", t_hit.len(), ids.len());
    }
    Ok((best, t_hit, ids))
}

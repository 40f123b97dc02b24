//! Sweep realism and reproducibility: bit-identical output for any thread count, range-noise and dropout
//! statistics, and the exported rays reproducing the frozen sweep.

use super::tests::{ego_at, frame, frozen, ideal};
use super::*;

#[test]
fn same_inputs_give_the_same_sweep_on_any_thread_count() {
    let profile = LidarProfile::builtin("hdl64").expect("hdl64"); // noise and dropout on
    let (cur, statics) = bench_scene(3);
    let mut prev = cur.clone();
    prev.t -= 0.1;
    prev.ego.x -= 1.0;
    let run = |threads: usize, seed: u64| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("thread pool");
        pool.install(|| cast_sweep(&profile, Some(&prev), &cur, &statics, seed))
    };
    let bits = |s: &Sweep| {
        let p: Vec<u32> = s.points.iter().flatten().map(|v| v.to_bits()).collect();
        let r: Vec<u32> = s.ranges.iter().chain(&s.fire_dt).map(|v| v.to_bits()).collect();
        (p, r, s.hits.clone())
    };
    let one = run(1, 42);
    assert!(one.points.len() > 50_000, "only {} points", one.points.len());
    assert!(bits(&one) == bits(&run(2, 42)), "1 and 2 threads differ");
    assert!(bits(&one) == bits(&run(2, 42)), "two runs on 2 threads differ");
    assert!(bits(&one) == bits(&cast_sweep(&profile, Some(&prev), &cur, &statics, 42)), "global pool differs");
    assert!(bits(&one) != bits(&run(2, 43)), "seeds 42 and 43 give the same noise");
}

#[test]
fn range_noise_has_the_profile_sigma() {
    let mut profile = frozen(ideal("hdl64"));
    profile.realism.range_noise_sigma_m = 0.05;
    let cur = frame(1.0, ego_at(10.0, -3.0, 0.7, 0.0), Vec::new());
    let sweep = cast_sweep(&profile, None, &cur, &[], 9);
    let z = profile.mount.z_m;
    let residuals: Vec<f64> = sweep
        .points
        .iter()
        .zip(&sweep.ranges)
        .map(|(p, &r)| {
            let (x, y, pz) = (f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
            let norm = (x * x + y * y + pz * pz).sqrt();
            f64::from(r) - z * norm / -pz // the true ground range along this point's direction
        })
        .collect();
    let n = residuals.len() as f64;
    let mean = residuals.iter().sum::<f64>() / n;
    let std = (residuals.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let sigma = profile.realism.range_noise_sigma_m;
    assert!(n > 50_000.0, "only {n} returns");
    assert!(mean.abs() < 5.0 * sigma / n.sqrt(), "mean residual {mean} over {n} returns (sigma {sigma})");
    assert!((std / sigma - 1.0).abs() < 0.03, "sample std {std} over {n} returns, sigma {sigma}");
}

#[test]
fn dropout_removes_the_profile_fraction() {
    let mut profile = ideal("hdl64");
    let (cur, statics) = bench_scene(5);
    let all = cast_sweep(&profile, None, &cur, &statics, 1).points.len() as f64;
    let p = 0.2;
    profile.realism.dropout_probability = p;
    let kept = cast_sweep(&profile, None, &cur, &statics, 1).points.len() as f64;
    let tolerance = 5.0 * (all * p * (1.0 - p)).sqrt();
    assert!(
        (all * (1.0 - p) - kept).abs() < tolerance,
        "kept {kept} of {all} with dropout {p} (tolerance {tolerance:.0})"
    );
}

#[test]
fn rays_and_cast_rays_reproduce_the_frozen_sweep() {
    let profile = frozen(ideal("hdl32"));
    let (cur, statics) = bench_scene(2);
    let rays = sweep_rays(&profile, &cur);
    assert_eq!(rays.origins.len(), profile.rays_per_sweep());
    assert!(rays.directions.iter().all(|d| (d[0].hypot(d[1]).hypot(d[2]) - 1.0).abs() < 1e-6));
    let cast = cast_rays(&cur, &statics, &rays);
    let hits: Vec<(f32, Hit)> =
        cast.iter().flatten().copied().filter(|(t, _)| f64::from(*t) >= profile.min_range_m).collect();
    let sweep = cast_sweep(&profile, None, &cur, &statics, 0);
    assert_eq!(hits.len(), sweep.points.len(), "cast_rays and cast_sweep count different returns");
    for (k, ((t, h), (r, sh))) in hits.iter().zip(sweep.ranges.iter().zip(&sweep.hits)).enumerate() {
        assert!(h == sh && (t - r).abs() < 1e-3, "return {k}: cast_rays ({t}, {h:?}), cast_sweep ({r}, {sh:?})");
    }
    let boxes = scene_boxes(&cur, &statics);
    assert_eq!(boxes.len(), 56);
    assert_eq!((boxes[0].hit(), boxes[55].hit()), (Hit::Actor(0), Hit::Static(5)));
}

#[test]
fn the_per_fan_cast_equals_the_per_ray_cast() {
    let profile = frozen(ideal("hdl64"));
    let (cur, statics) = bench_scene(3);
    let fanned = sweep_rays(&profile, &cur);
    let single = SweepRays { fan: 0, ..fanned.clone() };
    let (a, b) = (cast_rays(&cur, &statics, &fanned), cast_rays(&cur, &statics, &single));
    assert_eq!(a.len(), b.len());
    let hits = a.iter().filter(|h| matches!(h, Some((_, Hit::Actor(_) | Hit::Static(_))))).count();
    assert!(hits > 1000, "the scene must be hit by many rays, got {hits}");
    for (k, (x, y)) in a.iter().zip(&b).enumerate() {
        assert_eq!(x, y, "ray {k}: per fan {x:?}, per ray {y:?} ({:?} + t {:?})", fanned.origins[k], fanned.directions[k]);
    }
}

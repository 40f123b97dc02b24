#!/usr/bin/env python3
"""Open3D peer of `harness bench lidar`: casts the same LiDAR rays at the same boxes with Open3D's
RaycastingScene (Embree) and times it, so the Rust caster (sensor_sim, parry3d BVH) has a reference.

Usage:
    python bench_lidar_open3d.py SCENE.json [--out-dir DIR] [--threads 2] [--repeats 10]

SCENE.json (written by the harness; paths are relative to the JSON file; unknown keys are ignored):
    {
      "threads": 2,                    # optional, default 2 (the command line wins)
      "repeats": 10,                   # optional, timed casts; the best is reported
      "max_range_m": 120.0,            # hits farther than this count as misses
      "ground": {"z": 0.0, "center": [x, y], "half_extent_m": 2000.0}
              | {"quad": [[x, y, z], [x, y, z], [x, y, z], [x, y, z]]},   # optional, default z = 0 around 0, 0
      "boxes": [ {"center": [x, y, z], "size": [length, width, height], "yaw": rad, ...}   # sensor_sim::BoxSpec
               | {"corners": [[x, y, z], ... 8 ...]} ],                                   # any convex 8 corners
      "rays": {"origins": "origins.npy", "directions": "directions.npy"}   # float32 [N, 3] .npy files
            | {"origins": [[x, y, z], ...], "directions": [[dx, dy, dz], ...]}
    }

Outputs, in --out-dir (default: beside SCENE.json):
    open3d_t_hit.npy         float32 [N]: distance to the nearest hit in units of the ray's direction, inf for a miss
                             (or a hit beyond max_range_m)
    open3d_geometry_ids.npy  int32 [N]: -1 miss, 0 ground, 1 + k for boxes[k] (scene order, not Open3D's ids)
    open3d_timing.json       {"open3d_version", "threads", "repeats", "rays", "build_s", "best_s", "median_s",
                              "all_s", "mrays_per_s", "hits"}

Open3D is installed for the benchmark only (`pip install open3d`; its CPU wheel needs Debian's libusb-1.0-0).
"""

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

# The 12 triangles of a box whose corners are indexed by bits (x: 1, y: 2, z: 4), wound outward.
BOX_TRIANGLES = np.array(
    [
        [0, 2, 3], [0, 3, 1],  # z-
        [4, 5, 7], [4, 7, 6],  # z+
        [0, 1, 5], [0, 5, 4],  # y-
        [2, 6, 7], [2, 7, 3],  # y+
        [0, 4, 6], [0, 6, 2],  # x-
        [1, 3, 7], [1, 7, 5],  # x+
    ],
    dtype=np.uint32,
)


def box_corners(center, size, yaw):
    """The 8 corners of a box (centre, [length, width, height], yaw about z), indexed by bits x: 1, y: 2, z: 4."""
    half = np.asarray(size, dtype=np.float64) / 2.0
    c, s = math.cos(yaw), math.sin(yaw)
    corners = []
    for k in range(8):
        u = half[0] * (1 if k & 1 else -1)
        v = half[1] * (1 if k & 2 else -1)
        w = half[2] * (1 if k & 4 else -1)
        corners.append([center[0] + c * u - s * v, center[1] + s * u + c * v, center[2] + w])
    return np.asarray(corners, dtype=np.float32)


def box_mesh(spec, o3d):
    """Vertices and triangles of one box spec; an 8-corner spec becomes its convex hull."""
    if "corners" in spec:
        points = np.asarray(spec["corners"], dtype=np.float64)
        if points.shape != (8, 3):
            raise ValueError(f"box corners must be 8 x 3, got {points.shape}")
        cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
        hull, _ = cloud.compute_convex_hull()
        return np.asarray(hull.vertices, dtype=np.float32), np.asarray(hull.triangles, dtype=np.uint32)
    return box_corners(spec["center"], spec["size"], float(spec.get("yaw", 0.0))), BOX_TRIANGLES


def ground_mesh(ground):
    """Two triangles: the given quad, or a square at height z around a centre."""
    if "quad" in ground:
        quad = np.asarray(ground["quad"], dtype=np.float32)
        if quad.shape != (4, 3):
            raise ValueError(f"ground quad must be 4 x 3, got {quad.shape}")
    else:
        z = float(ground.get("z", 0.0))
        cx, cy = ground.get("center", [0.0, 0.0])
        h = float(ground.get("half_extent_m", 2000.0))
        quad = np.asarray([[cx - h, cy - h, z], [cx + h, cy - h, z], [cx + h, cy + h, z], [cx - h, cy + h, z]],
                          dtype=np.float32)
    return quad, np.array([[0, 1, 2], [0, 2, 3]], dtype=np.uint32)


def load_rays(rays, base):
    """origins, directions: float32 [N, 3] each, from .npy paths or inline lists."""
    def array(value):
        if isinstance(value, str):
            return np.load(base / value)
        return np.asarray(value)
    origins = np.asarray(array(rays["origins"]), dtype=np.float32).reshape(-1, 3)
    directions = np.asarray(array(rays["directions"]), dtype=np.float32).reshape(-1, 3)
    if origins.shape != directions.shape:
        raise ValueError(f"{len(origins)} origins but {len(directions)} directions")
    return origins, directions


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scene", type=Path, help="the harness's scene JSON")
    parser.add_argument("--out-dir", type=Path, default=None)
    parser.add_argument("--threads", type=int, default=None)
    parser.add_argument("--repeats", type=int, default=None)
    args = parser.parse_args(argv)

    try:
        import open3d as o3d
    except ImportError as err:
        sys.exit(f"bench_lidar_open3d: cannot import open3d ({err}); pip install open3d "
                 f"(and apt-get install libusb-1.0-0 if libusb is what is missing)")

    spec = json.loads(args.scene.read_text())
    base = args.scene.parent
    out_dir = args.out_dir or base
    out_dir.mkdir(parents=True, exist_ok=True)
    threads = args.threads if args.threads is not None else int(spec.get("threads", 2))
    repeats = max(1, args.repeats if args.repeats is not None else int(spec.get("repeats", 10)))
    max_range = float(spec.get("max_range_m", math.inf))

    origins, directions = load_rays(spec["rays"], base)
    rays = o3d.core.Tensor(np.ascontiguousarray(np.hstack([origins, directions]), dtype=np.float32))

    start = time.perf_counter()
    scene = o3d.t.geometry.RaycastingScene(nthreads=threads)
    # scene index per Open3D geometry id: 0 ground, 1 + k for boxes[k]
    scene_index = {}
    vertices, triangles = ground_mesh(spec.get("ground", {}))
    scene_index[scene.add_triangles(o3d.core.Tensor(vertices), o3d.core.Tensor(triangles))] = 0
    for k, box in enumerate(spec.get("boxes", [])):
        vertices, triangles = box_mesh(box, o3d)
        scene_index[scene.add_triangles(o3d.core.Tensor(vertices), o3d.core.Tensor(triangles))] = 1 + k
    result = scene.cast_rays(rays, nthreads=threads)  # the first cast also commits (builds) the scene
    build_s = time.perf_counter() - start

    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        result = scene.cast_rays(rays, nthreads=threads)
        times.append(time.perf_counter() - start)

    t_hit = result["t_hit"].numpy().astype(np.float32)
    raw_ids = result["geometry_ids"].numpy().astype(np.int64)
    lookup = np.full(max(scene_index) + 1, -1, dtype=np.int32)
    for geometry_id, index in scene_index.items():
        lookup[geometry_id] = index
    valid = np.isfinite(t_hit) & (t_hit <= max_range) & (raw_ids >= 0) & (raw_ids < len(lookup))
    ids = np.where(valid, lookup[np.clip(raw_ids, 0, len(lookup) - 1)], -1).astype(np.int32)
    t_hit = np.where(valid, t_hit, np.inf).astype(np.float32)

    np.save(out_dir / "open3d_t_hit.npy", t_hit)
    np.save(out_dir / "open3d_geometry_ids.npy", ids)
    best = min(times)
    timing = {
        "open3d_version": o3d.__version__,
        "threads": threads,
        "repeats": repeats,
        "rays": int(len(origins)),
        "hits": int(valid.sum()),
        "build_s": build_s,
        "best_s": best,
        "median_s": float(np.median(times)),
        "all_s": times,
        "mrays_per_s": len(origins) / best / 1e6 if best > 0 else None,
    }
    (out_dir / "open3d_timing.json").write_text(json.dumps(timing, indent=2) + "\n")
    print(json.dumps({k: timing[k] for k in ("rays", "hits", "best_s", "mrays_per_s")}))


if __name__ == "__main__":
    main()

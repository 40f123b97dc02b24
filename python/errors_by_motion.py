#!/usr/bin/env python3
"""Box errors of a validation run split by how each actor moves relative to the ego.

Reads the `frames.jsonl` that `harness validate --out DIR` writes (ground-truth actors and detections per frame,
world frame, 600 frames per sequence in the set's order) and prints, for every actor in range with at least
`--min-points` LiDAR returns that a detection scoring at least `--score` overlaps (rotated IoU >= 0.1):

- its motion: `stat` (< 0.5 m/s between this frame and the last), `slow` (< 5 m/s) or `fast`;
- its heading against the line of sight: `toward` the ego, `away` from it, or `cross` (|cos| <= 0.5);
- the signed longitudinal error of the best detection (metres, + = ahead of the actor along its heading) and the
  fraction whose IoU reaches 0.7.

The spinning LiDAR fires each column at its own time within the 0.1 s spin (sensor_sim's `lidar/motion.rs`) and the
labels are at the frame time, so a moving actor's box lies up to 0.1 s x speed ahead of its returns: the detector has
to read the speed from the sweep history to place the box. This table shows where that goes wrong.

Standard library only: `python3 python/errors_by_motion.py data/v/frames.jsonl`.
"""

import argparse
import collections
import json
import math
import sys


def corners(b):
    c, s = math.cos(b["heading"]), math.sin(b["heading"])
    hl, hw = b["length"] / 2, b["width"] / 2
    return [(b["x"] + c * dx - s * dy, b["y"] + s * dx + c * dy) for dx, dy in ((hl, hw), (-hl, hw), (-hl, -hw), (hl, -hw))]


def area(p):
    n = len(p)
    return 0.5 * abs(sum(p[i][0] * p[(i + 1) % n][1] - p[(i + 1) % n][0] * p[i][1] for i in range(n)))


def clip(subject, clipper):
    """Sutherland-Hodgman: the part of convex polygon `subject` inside convex, counter-clockwise `clipper`."""
    out = subject
    for i in range(len(clipper)):
        a, b = clipper[i], clipper[(i + 1) % len(clipper)]
        inp, out = out, []
        if not inp:
            break

        def inside(p):
            return (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) >= 0

        def cross_point(p, q):
            den = (p[0] - q[0]) * (a[1] - b[1]) - (p[1] - q[1]) * (a[0] - b[0])
            t = ((p[0] - a[0]) * (a[1] - b[1]) - (p[1] - a[1]) * (a[0] - b[0])) / den
            return (p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1]))

        for j in range(len(inp)):
            p, q = inp[j], inp[(j + 1) % len(inp)]
            if inside(q):
                if not inside(p):
                    out.append(cross_point(p, q))
                out.append(q)
            elif inside(p):
                out.append(cross_point(p, q))
    return out


def iou(a, b):
    if math.hypot(a["x"] - b["x"], a["y"] - b["y"]) > 0.5 * (a["length"] + b["length"]) + 1.0:
        return 0.0
    pa, pb = corners(a), corners(b)
    inter = clip(pa, pb)
    ia = area(inter) if len(inter) >= 3 else 0.0
    return ia / (area(pa) + area(pb) - ia)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("frames", help="frames.jsonl from `harness validate --out DIR`")
    ap.add_argument("--frames-per-sequence", type=int, default=600)
    ap.add_argument("--min-points", type=int, default=100)
    ap.add_argument("--score", type=float, default=0.3)
    args = ap.parse_args()
    try:
        lines = open(args.frames)
    except OSError as e:
        sys.exit(f"errors_by_motion: {e}")
    prev, rows = {}, collections.defaultdict(list)
    for i, line in enumerate(lines):
        try:
            d = json.loads(line)
        except json.JSONDecodeError as e:
            sys.exit(f"errors_by_motion: {args.frames} line {i + 1}: {e}")
        seq, e = i // args.frames_per_sequence, d["ego"]
        dets = [x["box"] for x in d["detections"] if x["score"] >= args.score]
        for a in d["actors"]:
            g, last = a["box"], prev.get((seq, a["id"]))
            if last is None or not a.get("in_range", True) or a.get("points", 0) < args.min_points:
                continue
            best = max(((iou(g, x), x) for x in dets), key=lambda t: t[0], default=(0.0, None))
            if best[0] < 0.1:
                continue
            q = best[1]
            lon = math.cos(g["heading"]) * (q["x"] - g["x"]) + math.sin(g["heading"]) * (q["y"] - g["y"])
            speed = math.hypot(g["x"] - last["x"], g["y"] - last["y"]) / 0.1
            rx, ry = g["x"] - e["x"], g["y"] - e["y"]
            radial = (math.cos(g["heading"]) * rx + math.sin(g["heading"]) * ry) / max(math.hypot(rx, ry), 1e-6)
            motion = "stat" if speed < 0.5 else ("slow" if speed < 5.0 else "fast")
            sight = "away" if radial > 0.5 else ("toward" if radial < -0.5 else "cross")
            rows[(motion, sight)].append((lon, best[0]))
        for a in d["actors"]:
            prev[(seq, a["id"])] = a["box"]
    print("| motion | heading vs sight | actors | lon. error mean / median / p10 / p90 (m) | IoU >= 0.7 |")
    print("|---|---|---|---|---|")
    for k in sorted(rows):
        v = rows[k]
        n, lon = len(v), sorted(t[0] for t in v)
        print(f"| {k[0]} | {k[1]} | {n} | {sum(lon) / n:+.2f} / {lon[n // 2]:+.2f} / {lon[n // 10]:+.2f} / "
              f"{lon[9 * n // 10]:+.2f} | {sum(1 for t in v if t[1] >= 0.7) / n:.3f} |")


if __name__ == "__main__":
    main()

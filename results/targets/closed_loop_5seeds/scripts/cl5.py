# Session 40: the five-seed closed loop (data/suites40/cl5_*.toml), per-run means and a bootstrap over the 30
# (scenario, seed) runs of each LiDAR, matched by scenario and seed (the closed loop gives each predictor its own
# scene, so runs pair by scenario and seed, not by frame).
import json, random
def load(n):
    d = json.load(open(f"results/targets/closed_loop_5seeds/{n}/summary.json"))
    return {(r["scenario"], r["seed"], r["lidar"], r["predictor"]): r["metrics"] for r in d["runs"] if r["status"] == "ok"}
a = load("112000"); b = load("98000")
runs = {}
for (sc, se, li, pr), m in a.items():
    runs[("112000" if pr == "spagnn" else "const-velocity", sc, se, li)] = m
for (sc, se, li, pr), m in b.items():
    runs[("98000", sc, se, li)] = m
keys = sorted({(sc, se) for (_, sc, se, _) in runs})
rng = random.Random(20240601)
for li in ["hdl64", "hdl32"]:
    for met in ["collision_permille.0-3s", "collision_permille.0-1s", "forecast.l2_cm.3s", "detection.ap.0.7", "ego.progress_m"]:
        row = {p: sum(runs[(p, sc, se, li)][met] for sc, se in keys) / len(keys) for p in ["112000", "98000", "const-velocity"]}
        out = f"{li} {met}: " + ", ".join(f"{p} {v:.3f}" for p, v in row.items())
        for A, B in [("112000", "98000"), ("112000", "const-velocity"), ("98000", "const-velocity")]:
            if met.startswith("detection") and B == "const-velocity": continue
            d = [runs[(A, sc, se, li)][met] - runs[(B, sc, se, li)][met] for sc, se in keys]
            bs = sorted(sum(rng.choice(d) for _ in d) / len(d) for _ in range(2000))
            out += f" | {A}-{B} {sum(d)/len(d):+.2f} [{bs[49]:+.2f}, {bs[1949]:+.2f}]"
        print(out)

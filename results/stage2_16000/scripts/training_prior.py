# The training prior of a standing car: over the visible, in-grid actors whose centre moved < 1 cm over the last
# 0.1 s (past[-1] to the box), the mean displacement along the heading 1 s and 3 s ahead (future[9], future[29]),
# and the share that moves more than 0.5 m in 3 s, per scenario, for the sets given (every 5th frame).
import json, sys, math, pathlib, collections
acc = collections.defaultdict(lambda: [0, 0.0, 0.0, 0])
for root in sys.argv[1:]:
    root = pathlib.Path(root)
    for i, f in enumerate(sorted((root / "tracks").glob("*.json"))):
        if i % 5: continue
        scen = f.name.rsplit("_s", 1)[0]
        t = json.loads(f.read_text())
        for a in t["actors"]:
            if not (a["visible"] and a["in_grid"]) or not a["past"] or a["past"][-1] is None: continue
            b, p = a["box"], a["past"][-1]
            if math.hypot(b["x"] - p["x"], b["y"] - p["y"]) > 0.01: continue
            fu = a["future"]
            if len(fu) < 30 or fu[9] is None or fu[29] is None: continue
            c, s = math.cos(b["heading"]), math.sin(b["heading"])
            d1 = (fu[9]["x"] - b["x"]) * c + (fu[9]["y"] - b["y"]) * s
            d3 = (fu[29]["x"] - b["x"]) * c + (fu[29]["y"] - b["y"]) * s
            r = acc[scen]; r[0] += 1; r[1] += d1; r[2] += d3; r[3] += d3 > 0.5
tot = [0, 0.0, 0.0, 0]
for k, (n, d1, d3, m) in sorted(acc.items()):
    print(f"{k}: n {n} mean 1 s {d1/n:+.2f} m, 3 s {d3/n:+.2f} m, {100*m/n:.0f} % move > 0.5 m in 3 s")
    tot = [tot[0] + n, tot[1] + d1, tot[2] + d3, tot[3] + m]
n, d1, d3, m = tot
print(f"all: n {n} mean 1 s {d1/n:+.2f} m, 3 s {d3/n:+.2f} m, {100*m/n:.0f} % move > 0.5 m in 3 s")

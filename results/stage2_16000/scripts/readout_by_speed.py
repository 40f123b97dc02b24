# The forecast's 1-s displacement along the heading against the actor's current speed (its centre's distance over
# the last 0.1 s), in speed bins, for --oracle-boxes frames.jsonl files: where does the motion read-out bottom out?
import json, sys, math, collections
bins = [0, 0.01, 0.25, 0.5, 1, 1.5, 2, 3, 5, 8, 12, 40]
# An argument A+B pools the files' actors (several validation sets).
for path in sys.argv[1:]:
  acc = collections.defaultdict(lambda: [0, 0.0, 0.0])
  for part in path.split("+"):
    frames = [json.loads(l) for l in open(part)]
    by = {f["frame"]: f for f in frames}
    for f in frames:
        p, g = by.get(f["frame"] - 1), by.get(f["frame"] + 10)
        if p is None or g is None: continue
        past = {a["id"]: a for a in p["actors"]}; fut = {a["id"]: a for a in g["actors"]}
        for d in f["detections"]:
            b = d["box"]
            a = min(f["actors"], key=lambda a: (a["box"]["x"] - b["x"]) ** 2 + (a["box"]["y"] - b["y"]) ** 2)
            q, t = past.get(a["id"]), fut.get(a["id"])
            if q is None or t is None or len(d["forecast"]) < 10: continue
            v = math.hypot(a["box"]["x"] - q["box"]["x"], a["box"]["y"] - q["box"]["y"]) / 0.1
            k = next(i for i in range(len(bins) - 1) if v < bins[i + 1]) if v < bins[-1] else len(bins) - 2
            c, s = math.cos(b["heading"]), math.sin(b["heading"])
            fc = d["forecast"][9]
            r = acc[k]; r[0] += 1; r[1] += (fc["mu_x"] - b["x"]) * c + (fc["mu_y"] - b["y"]) * s; r[2] += (t["box"]["x"] - b["x"]) * c + (t["box"]["y"] - b["y"]) * s
  print(path)
  for k in sorted(acc):
        n, pr, tr = acc[k]
        print(f"  speed {bins[k]:5.2f}-{bins[k+1]:5.2f} m/s: n {n:5d} forecast 1 s {pr/n:+6.2f} m, truth {tr/n:+6.2f} m")

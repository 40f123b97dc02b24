# Standing actors (centre moved < 1 cm over the last 0.1 s) of an --oracle-boxes frames.jsonl, split by whether a
# leader stands in front (another actor or the ego whose centre is 0-12 m ahead along the heading, < 1.5 m aside):
# the forecast's mean displacement along the heading at 1 and 3 s against the truth. A queued car cannot go
# before its leader does; one at the head of a queue (at a stop line, waiting for a gap) may start.
import json, sys, math
def run(path):
    frames = [json.loads(l) for l in open(path)]
    by = {f["frame"]: f for f in frames}
    out = {}
    for f in frames:
        p = by.get(f["frame"] - 1)
        if p is None: continue
        past = {a["id"]: a for a in p["actors"]}
        others = [a["box"] for a in f["actors"]] + [dict(f["ego"], length=4.5, width=1.8)]
        for d in f["detections"]:
            b = d["box"]
            a = min(f["actors"], key=lambda a: (a["box"]["x"] - b["x"]) ** 2 + (a["box"]["y"] - b["y"]) ** 2)
            q = past.get(a["id"])
            if q is None or math.hypot(a["box"]["x"] - q["box"]["x"], a["box"]["y"] - q["box"]["y"]) > 0.01: continue
            h = a["box"]["heading"]; c, s = math.cos(h), math.sin(h)
            lead = None
            for o in others:
                dx, dy = o["x"] - b["x"], o["y"] - b["y"]
                lon, lat = dx * c + dy * s, -dx * s + dy * c
                if 0.5 < lon < 12 and abs(lat) < 1.5 and (lead is None or lon < lead): lead = lon
            key = "queued" if lead is not None else "head"
            for H in (10, 30):
                g = by.get(f["frame"] + H)
                if g is None or len(d["forecast"]) < H: continue
                t = {x["id"]: x for x in g["actors"]}.get(a["id"])
                if t is None: continue
                true = (t["box"]["x"] - b["x"]) * c + (t["box"]["y"] - b["y"]) * s
                fc = d["forecast"][H - 1]
                pred = (fc["mu_x"] - b["x"]) * c + (fc["mu_y"] - b["y"]) * s
                r = out.setdefault((key, H), [0, 0.0, 0.0])
                r[0] += 1; r[1] += pred; r[2] += true
    return out
# An argument A+B pools the files' actors (several validation sets).
for path in sys.argv[1:]:
    o = {}
    for part in path.split("+"):
        for k, (n, p, t) in run(part).items():
            r = o.setdefault(k, [0, 0.0, 0.0]); r[0] += n; r[1] += p; r[2] += t
    cells = []
    for key in ("queued", "head"):
        for H in (10, 30):
            n, p, t = o.get((key, H), [0, 0, 0])
            cells.append(f"{key} {H//10} s: n {n} forecast {p/max(n,1):+.2f} truth {t/max(n,1):+.2f}")
    print(path, "|", " | ".join(cells))

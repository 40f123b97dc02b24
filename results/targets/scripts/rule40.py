import json, sys
sets = ["sumo64_s2", "sumo64_s3", "sumo32_s2", "sumo32_s3"]
m = {s: json.load(open(f"data/val40/avg/{s}/metrics.json")) for s in sets}
ap = {s: m[s]["detection"]["ap"]["0.7"] for s in sets}
col = {s: m[s]["collision_permille"]["0-3s"] for s in sets}
a = sum(ap.values()) / 4; b = (ap["sumo64_s3"] + ap["sumo32_s3"]) / 2; c = sum(col.values()) / 4
for s in sets: print(f"{s}: AP 0.5 {m[s]['detection']['ap']['0.5']:.3f} AP 0.7 {ap[s]:.3f} coll 0-3 s {col[s]:.1f}")
ok = a >= 0.790 and b >= 0.7745 and c <= 24.3
print(f"(a) mean AP 0.7 {a:.4f} >= 0.790: {a >= 0.790}; (b) seed-3 {b:.4f} >= 0.7745: {b >= 0.7745}; (c) coll {c:.2f} <= 24.3: {c <= 24.3}; ship: {ok}")
sys.exit(0 if ok else 1)

import json, sys
sets = ["sumo64_s2", "sumo64_s3", "sumo32_s2", "sumo32_s3"]
# The validations judged: data/val41/avg (the forty-first session), or the folder given (ship42.sh: data/val42/avg).
root = sys.argv[1] if len(sys.argv) > 1 else "data/val41/avg"
m = {s: json.load(open(f"{root}/{s}/metrics.json")) for s in sets}
ap = {s: m[s]["detection"]["ap"]["0.7"] for s in sets}
col = {s: m[s]["collision_permille"]["0-3s"] for s in sets}
a = sum(ap.values()) / 4; b = (ap["sumo64_s3"] + ap["sumo32_s3"]) / 2; c = sum(col.values()) / 4
for s in sets: print(f"{s}: AP 0.5 {m[s]['detection']['ap']['0.5']:.3f} AP 0.7 {ap[s]:.3f} coll 0-3 s {col[s]:.1f}")
ok = a >= 0.8012 and b >= 0.7793 and c <= 23.7
print(f"(a) mean AP 0.7 {a:.4f} >= 0.8012: {a >= 0.8012}; (b) seed-3 {b:.4f} >= 0.7793: {b >= 0.7793}; (c) coll {c:.2f} <= 23.7: {c <= 23.7}; ship: {ok}")
sys.exit(0 if ok else 1)

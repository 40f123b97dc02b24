#!/usr/bin/env bash
# The soak: tests/soak/suite.toml (108 runs) swept in one go onto a small tmpfs, with two faults injected
# while it runs: one `harness scenario` process SIGKILLed in the middle of its run, and the disk filled up
# for a while (a filler file takes all the free space, then goes). Then `--resume` must redo exactly the
# runs that failed. Prints the failures injected and reported, what the resume did, and the peak RSS per run.
#
# Usage (as root, for the tmpfs): tests/soak/run.sh [HARNESS_BINARY]   (default: target/debug/harness)
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
harness=${1:-$repo/target/debug/harness}
suite=$repo/tests/soak/suite.toml
root=$(mktemp -d /tmp/interplay-soak.XXXX)
mount -t tmpfs -o size=256m tmpfs "$root"
trap 'umount "$root" 2>/dev/null || true; rmdir "$root" 2>/dev/null || true' EXIT
log=$root/../$(basename "$root").log
done_runs() { find "$root/soak/runs" -name metrics.json 2>/dev/null | wc -l; }

echo "soak: the 108 runs of tests/soak/suite.toml, results on a 256 MiB tmpfs at $root; log $log"
start=$(date +%s)
"$harness" sweep --suite "$suite" --results "$root" --jobs 2 >"$log.stdout" 2>"$log" &
sweep=$!

# Fault 1: once 20 runs are done, SIGKILL a `harness scenario` child in the middle of its run.
pattern="$(basename "$harness") scenario"
while [ "$(done_runs)" -lt 20 ]; do sleep 0.5; done
killed=""
while [ -z "$killed" ]; do
  victim=$(pgrep -n -f "$pattern" || true)
  [ -n "$victim" ] || { sleep 0.1; continue; }
  what=$(tr '\0' ' ' </proc/"$victim"/cmdline 2>/dev/null | grep -o 'scenario [^ ]* --seed [0-9]* --predictor [^ ]*' || true)
  sleep 0.3
  # A run that already ended may linger unreaped for a moment: only a live one counts as killed.
  state=$(awk '{print $3}' /proc/"$victim"/stat 2>/dev/null || echo gone)
  if [ "$state" != Z ] && [ "$state" != gone ] && kill -KILL "$victim" 2>/dev/null; then killed="pid $victim ($what)"; fi
done
echo "fault 1: SIGKILL of $killed at $(done_runs) complete runs"

# Fault 2: once 60 runs are done, fill the disk for 4 s.
while [ "$(done_runs)" -lt 60 ]; do sleep 0.5; done
free_kib=$(df --output=avail -k "$root" | tail -1)
dd if=/dev/zero of="$root/filler" bs=1K count="$free_kib" 2>/dev/null || true
echo "fault 2: disk full ($(df --output=avail -k "$root" | tail -1) KiB free) at $(done_runs) complete runs, for 4 s"
sleep 4
rm -f "$root/filler"

set +e
wait $sweep
rc=$?
set -e
echo "sweep: exit $rc after $(( $(date +%s) - start )) s; $(tail -2 "$log.stdout" | head -1)"
grep -a 'run failed' "$log" | sed 's/.*run failed/  reported: run failed/' | cut -c1-200 || true
failed=$(python3 -c "import json,sys; r=json.load(open(sys.argv[1]))['runs']; print(sum(x['status']!='ok' for x in r))" "$root/soak/summary.json")
cp "$root/soak/resources.json" "$root/../soak-resources-first.json"

"$harness" sweep --suite "$suite" --results "$root" --jobs 2 --resume >"$log.resume.stdout" 2>"$log.resume" || true
todo=$(grep -o '[0-9]* to do' "$log.resume" | head -1)
echo "resume: $todo (the summary listed $failed failed); $(tail -2 "$log.resume.stdout" | head -1)"
partials=$(find "$root/soak/runs" -name '*.partial' | wc -l)
echo "left-over partial run folders after the resume: $partials"
# The resumed sweep's summary must be the one a clean sweep writes.
"$harness" sweep --suite "$suite" --results "$root/clean" --jobs 2 >/dev/null 2>&1 || true
for f in summary.json summary.csv summary.md table.md; do
  if cmp -s "$root/soak/$f" "$root/clean/soak/$f"; then echo "resumed $f == clean sweep's: identical"; else echo "resumed $f DIFFERS from a clean sweep's"; fi
done
python3 - "$root/soak/resources.json" "$root/soak/summary.json" <<'PY'
import json, statistics, sys
res = json.load(open(sys.argv[1])); summ = json.load(open(sys.argv[2]))["runs"]
rss = [v["peak_rss_mib"] for v in res["runs"].values() if v.get("peak_rss_mib")]
ok = sum(r["status"] == "ok" for r in summ)
print(f"final: {ok}/{len(summ)} runs ok; peak RSS per run over {len(rss)} runs: min {min(rss):.0f}, median {statistics.median(rss):.0f}, max {max(rss):.0f} MiB; sweep process {res['sweep_peak_rss_mib']:.0f} MiB")
by = {}
for k, v in res["runs"].items():
    by.setdefault(k.split(" seed ")[0], []).append((int(k.split(" seed ")[1].split()[0]), v.get("peak_rss_mib") or 0))
for sc, xs in sorted(by.items()):
    xs.sort()
    print(f"  {sc:18s} peak RSS by seed: " + " ".join(f"{m:.0f}" for _, m in xs))
PY

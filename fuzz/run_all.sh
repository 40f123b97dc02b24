#!/usr/bin/env bash
# Runs every fuzz target for RUNS executions (default 1,000,000) one after another and prints each one's
# libFuzzer summary. Usage: fuzz/run_all.sh [RUNS] [TARGET...]   (needs `cargo install cargo-fuzz` and nightly)
set -uo pipefail
cd "$(dirname "$0")"
runs=${1:-1000000}
shift || true
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  mapfile -t targets < <(cargo +nightly fuzz list)
fi
mkdir -p logs
status=0
for t in "${targets[@]}"; do
  mkdir -p "corpus/$t"
  # -s none: our parsers are safe Rust, so AddressSanitizer adds cost and finds nothing that panics and
  # debug assertions (on in this profile, with overflow checks) would not.
  cargo +nightly fuzz run -s none "$t" "corpus/$t" "seeds/$t" -- -runs="$runs" -rss_limit_mb=2048 -timeout=10 \
    -print_final_stats=1 >"logs/$t.log" 2>&1
  rc=$?
  done_line=$(grep -E '^Done [0-9]+ runs' "logs/$t.log" | tail -1)
  execs=$(grep -E 'stat::number_of_executed_units' "logs/$t.log" | tail -1 | awk '{print $2}')
  echo "$t: exit $rc, ${execs:-?} executions; ${done_line:-no summary (see fuzz/logs/$t.log)}"
  [ $rc -eq 0 ] || status=1
done
exit $status

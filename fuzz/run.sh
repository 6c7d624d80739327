#!/usr/bin/env bash
# Runs fuzz targets for SECONDS each (default 600), PARALLEL at a time (default 2), in libFuzzer's
# fork mode so that a run goes on past a finding; then prints a Markdown row per target from its
# log (logs/<target>.log): executions, exec/s, coverage (edges, features), corpus size, findings.
# Findings land in artifacts/<target>/. Needs the targets built:
#   cargo +nightly fuzz build -s none -O
# Usage: fuzz/run.sh [SECONDS] [TARGET...]     (from anywhere; all eight targets by default;
#        LOGS_ONLY=1 fuzz/run.sh: the table of the last logs, without running)
set -euo pipefail
cd "$(dirname "$0")"
logs_only=${LOGS_ONLY:-}
secs=${1:-600}; shift || true
targets=("$@"); [ ${#targets[@]} -gt 0 ] || targets=(scene_json obj_mtl ply gltf mitsuba_xml image photometric merl)
parallel=${PARALLEL:-2}
bin=target/x86_64-unknown-linux-gnu/release
mkdir -p logs artifacts
run() {
  mkdir -p "artifacts/$1"
  "$bin/$1" -fork=1 -ignore_crashes=1 -ignore_ooms=1 -ignore_timeouts=1 -max_total_time="$secs" \
    -timeout=5 -rss_limit_mb=2048 -malloc_limit_mb=1024 -artifact_prefix="artifacts/$1/" "corpus/$1" > "logs/$1.log" 2>&1
}
# LOGS_ONLY=1 prints the table of the logs there are, without running.
for ((i = 0; i < ${#targets[@]} && ! ${#logs_only}; i += parallel)); do
  for t in "${targets[@]:i:parallel}"; do run "$t" & done
  wait
done
echo "| target | seconds | executions | exec/s (mean) | edges | features | corpus | oom / timeout / crash |"
echo "|---|---:|---:|---:|---:|---:|---:|---|"
for t in "${targets[@]}"; do
  grep "oom/timeout/crash" "logs/$t.log" | tail -n 1 | awk -v t="$t" '{
    for (i = 1; i <= NF; i++) { if ($i == "cov:") e = $(i+1); if ($i == "ft:") f = $(i+1); if ($i == "corp:") c = $(i+1);
      if ($i == "oom/timeout/crash:") k = $(i+1); if ($i == "time:") s = $(i+1) }
    n = substr($1, 2) + 0; sub("s", "", s);
    printf "| `%s` | %d | %d | %d | %s | %s | %s | %s |\n", t, s, n, n / s, e, f, c, k }'
done

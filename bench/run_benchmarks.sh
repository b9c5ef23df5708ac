#!/usr/bin/env bash
# Runs every Google Benchmark binary (build/bin/bench_*) and keeps their JSON results in
# bench_results/. Usage: bench/run_benchmarks.sh [BUILD_DIR] [extra benchmark flags]
set -euo pipefail
build=${1:-build}
shift || true
out=bench_results
mkdir -p "$out"
found=0
for b in "$build"/bin/bench_*; do
  [ -x "$b" ] || continue
  found=1
  name=$(basename "$b")
  echo "== $name"
  "$b" --benchmark_out="$out/$name.json" --benchmark_out_format=json "$@"
done
[ "$found" = 1 ] || { echo "no benchmarks built in $build/bin (is libbenchmark-dev installed?)"; exit 1; }

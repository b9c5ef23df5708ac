#!/usr/bin/env bash
# `make fuzz`: builds the libFuzzer targets (fuzz/, clang with ASan+UBSan, in build-fuzz/)
# and runs each for FUZZ_SECONDS (default 60) from its seed corpus. Inputs that crash, leak,
# trip a sanitizer, time out (> FUZZ_TIMEOUT s, default 10) or use more than FUZZ_RSS_MB
# (default 2048) are written to build-fuzz/crashes/<target>-*; copy each into
# fuzz/regressions/<target>/ once its bug is fixed, so `make test` replays it (fuzz/README.md).
# FUZZ_TARGETS="ply npy" runs only those. Exit 1 when any target found something.
set -uo pipefail
cd "$(dirname "$0")/.."
SECONDS_EACH=${FUZZ_SECONDS:-60}
B=${FUZZ_BUILD_DIR:-build-fuzz}
GVIO_WITH_FUZZ=1 bash scripts/setup.sh || exit 1
cmake -S . -B "$B" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang \
  -DCMAKE_CXX_COMPILER=clang++ -DGVIO_FUZZ=ON -DGVIO_BUILD_TESTS=OFF -DGVIO_BUILD_BENCH=OFF \
  -DGVIO_WITH_TORCH=OFF -DGVIO_NATIVE=OFF >"$B.configure.log" 2>&1 ||
  { cat "$B.configure.log"; exit 1; }
targets=${FUZZ_TARGETS:-$(cut -d' ' -f1 "$B/fuzz/targets.txt" | tr '\n' ' ')}
build=()
for t in $targets; do build+=(--target "fuzz_$t"); done
cmake --build "$B" -j "$(nproc)" "${build[@]}" || exit 1
mkdir -p "$B/crashes"
found=0
for t in $targets; do
  # libFuzzer takes folders: single seed files (fixtures) are copied into one.
  seeds=""
  files=$B/seed-files/$t
  rm -rf "$files"
  mkdir -p "$files"
  for s in $(grep "^$t " "$B/fuzz/targets.txt" | cut -d' ' -f2-); do
    if [ -d "$s" ]; then seeds="$seeds $s"; else cp "$s" "$files/"; fi
  done
  seeds="$seeds $files"
  corpus=$B/corpus/$t
  mkdir -p "$corpus"
  echo "fuzz: $t for ${SECONDS_EACH}s (seeds: $seeds)"
  # The first folder collects the inputs that add coverage; the seed folders are only read.
  # shellcheck disable=SC2086
  "$B/fuzz/fuzz_$t" "$corpus" $seeds -max_total_time="$SECONDS_EACH" \
    -timeout="${FUZZ_TIMEOUT:-10}" -rss_limit_mb="${FUZZ_RSS_MB:-2048}" -max_len="${FUZZ_MAX_LEN:-65536}" \
    -artifact_prefix="$B/crashes/$t-" -print_final_stats=1 >"$B/fuzz_$t.log" 2>&1
  rc=$?
  tail -n 3 "$B/fuzz_$t.log"
  if [ $rc -ne 0 ]; then
    found=1
    echo "fuzz: $t FOUND A BUG (exit $rc): $(ls "$B"/crashes/$t-* 2>/dev/null | tr '\n' ' ')"
    grep -m 5 -E "ERROR|SUMMARY|runtime error" "$B/fuzz_$t.log"
  fi
done
exit $found

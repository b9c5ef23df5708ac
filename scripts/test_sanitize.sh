#!/usr/bin/env bash
# `make test-sanitize` (all) and .ci/run (parsers): tests built with AddressSanitizer +
# UndefinedBehaviorSanitizer (any report fails the test: halt_on_error, leaks detected) in
# build-san/, RelWithDebInfo, no LibTorch, no benchmarks (docs/pipeline.md, "Sanitizers").
#   parsers: gvio_core_tests, gvio_io_tests (every reader and its bad-input tests) and the
#            replays of the fuzz targets that need only those libraries (fuzz/README.md);
#            the subset run in CI (its time there is not measured separately);
#   all:     + the pipeline's bounded queue, prefetch reader, stop flag, reader errors and
#            threaded run on a short simulated sequence, and the ply and config replays (the
#            whole library stack: 28 min from empty, measured once on the 2-core VM).
set -euo pipefail
cd "$(dirname "$0")/.."
B=${SAN_BUILD_DIR:-build-san}
SUBSET=${1:-all}
case "$SUBSET" in parsers|all) ;; *) echo "usage: $0 [parsers|all]"; exit 1 ;; esac
bash scripts/setup.sh
cmake -S . -B "$B" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DGVIO_SANITIZE=ON -DGVIO_WITH_TORCH=OFF \
  -DGVIO_BUILD_BENCH=OFF >"$B.configure.log" 2>&1 || { cat "$B.configure.log"; exit 1; }
targets=(gvio_core_tests gvio_io_tests)
fuzz_io="calibration trajectory asl image rosbag safetensors npy"
fuzz=$fuzz_io
if [ "$SUBSET" = all ]; then
  targets+=(gvio_pipeline_tests)
  fuzz=$(cut -d' ' -f1 "$B/fuzz/targets.txt" | tr '\n' ' ')
fi
for t in $fuzz; do targets+=("fuzz_${t}_replay"); done
build=()
for t in "${targets[@]}"; do build+=(--target "$t"); done
cmake --build "$B" -j "$(nproc)" "${build[@]}"
export ASAN_OPTIONS=detect_leaks=1:halt_on_error=1:abort_on_error=1
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
# Suites of the built test binaries only (ctest would list the others as not built).
suites=$(for t in gvio_core_tests gvio_io_tests; do "$B/tests/$t" --gtest_list_tests | grep -v '^ ' | tr -d '.'; done | sort -u | paste -sd'|')
fuzz_re=$(echo $fuzz | tr ' ' '|')
regex="^((${suites})\.|fuzz\.(${fuzz_re})\$"
if [ "$SUBSET" = all ]; then
  regex="$regex|(BoundedQueue|PrefetchReader)\.|Pipeline\.(ReaderErrorEndsTheRunPartialWithItsMessage|InterruptedRunWritesValidPartialOutputs|SequentialAndThreadedRunsAreBitIdentical)\$"
fi
ctest --test-dir "$B" --output-on-failure -j "$(nproc)" -R "$regex)"

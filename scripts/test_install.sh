#!/bin/bash
# ctest install.consumer: `cmake --install` into a temporary prefix, build
# examples/run_pipeline against the installed CMake package (find_package(gvio)), simulate a
# short sequence with the installed gvio and run the example on it.
#   scripts/test_install.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "test_install: $*" >&2; exit 1; }

cmake --install "$build" --prefix "$tmp/prefix" > "$tmp/install.log" || { cat "$tmp/install.log"; fail "cmake --install failed"; }
for f in bin/gvio share/gvio/configs/euroc.yaml share/gvio/models/searaft_xs_sim.safetensors \
         share/gvio/web/report/report.js include/gvio/pipeline/runner.hpp \
         lib/cmake/gvio/gvioConfig.cmake lib/cmake/gvio/gvioTargets.cmake; do
  [ -e "$tmp/prefix/$f" ] || fail "not installed: $f"
done
[ -e "$tmp/prefix/include/gvio/io/rosbag_decode.hpp" ] && fail "an internal header was installed"

cmake -S "$src/examples/run_pipeline" -B "$tmp/example" -DCMAKE_BUILD_TYPE=Release \
      -DCMAKE_PREFIX_PATH="$tmp/prefix" > "$tmp/configure.log" 2>&1 || { cat "$tmp/configure.log"; fail "the example does not configure against the package"; }
cmake --build "$tmp/example" -j 2 > "$tmp/build.log" 2>&1 || { cat "$tmp/build.log"; fail "the example does not build"; }

# The installed binary finds its presets under share/gvio even from another folder.
(cd "$tmp" && "$tmp/prefix/bin/gvio" sim --out "$tmp/seq" --seed 3 --duration 6 > "$tmp/sim.log" 2>&1) || { cat "$tmp/sim.log"; fail "installed gvio sim failed"; }
out=$(cd "$tmp" && "$tmp/example/run_pipeline" "$tmp/seq") || fail "run_pipeline exited $?: $out"
echo "$out"
# `gvio run` of the installed binary takes its preset from share/gvio/configs.
(cd "$tmp" && "$tmp/prefix/bin/gvio" run --dataset "$tmp/seq" --out "$tmp/run" --quiet > "$tmp/run.log" 2>&1) || { cat "$tmp/run.log"; fail "installed gvio run failed"; }
grep -q "preset: $tmp/prefix/share/gvio/configs/" "$tmp/run.log" || { cat "$tmp/run.log"; fail "the installed gvio did not use its installed presets"; }
echo "$out" | grep -Eq '^frames with a pose: [0-9]+ of [0-9]+$' || fail "no pose count"
ate=$(echo "$out" | sed -n 's/^ATE RMSE: \([0-9.]*\) m$/\1/p')
[ -n "$ate" ] || fail "no ATE"
python3 -c "import sys; sys.exit(0 if float('$ate') < 0.05 else 1)" || fail "ATE $ate m >= 0.05 m"
echo "test_install: OK (ATE $ate m)"

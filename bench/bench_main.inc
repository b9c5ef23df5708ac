// Shared main() of the bench binaries: the same heap policy as the gvio command
// (gvio/core/memory.hpp), so that benchmarks time what a run does.
#include <benchmark/benchmark.h>

#include "gvio/core/memory.hpp"

int main(int argc, char** argv) {
  gvio::keepFreedMemoryForReuse();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

// gvio as a library: run the pipeline on a dataset (an EuRoC/ASL folder, a ROS bag, ...) and
// print how many frames got a pose and, when the dataset has ground truth, the ATE.
//   run_pipeline DATASET [PRESET.yaml]
#include <cstdio>
#include <exception>

#include "gvio/eval/ate.hpp"
#include "gvio/io/dataset_open.hpp"
#include "gvio/io/trajectory_io.hpp"
#include "gvio/pipeline/runner.hpp"

int main(int argc, char** argv) try {
  if (argc < 2) return std::fprintf(stderr, "usage: run_pipeline DATASET [PRESET.yaml]\n"), 1;
  gvio::SystemConfig cfg;
  gvio::loadSystemConfig(&cfg, argc > 2 ? argv[2] : "", {"pipeline.progress=false"});
  auto reader = gvio::openDataset(argv[1], cfg.dataset, "");
  gvio::Runner runner(cfg, reader->calibration());
  const gvio::RunResult r = runner.run(*reader);
  std::printf("frames with a pose: %zu of %zu\n", r.frames_with_pose, r.frames_total);
  if (const auto gt = reader->groundTruthPath())
    std::printf("ATE RMSE: %.4f m\n",
                gvio::evaluateAte(gvio::readTrajectory(*gt), r.trajectory).trans_m.rmse);
  return r.success ? 0 : 2;
} catch (const std::exception& e) {
  std::fprintf(stderr, "run_pipeline: %s\n", e.what());
  return 1;
}

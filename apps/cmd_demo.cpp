// gvio demo: simulate a 30 s room sequence (cached), run the VIO on it, print ATE and timing.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "apps/commands.hpp"
#include "apps/run_common.hpp"
#include "gvio/sim/simulator.hpp"

namespace gvio::cli {
namespace fs = std::filesystem;

void addDemo(CLI::App& app, ExitCode* rc) {
  auto* cmd = app.add_subcommand(
      "demo", "simulate a room sequence if none is cached, run gvio on it, print ATE and timing");
  struct Args {
    std::string out = "demo_out";
    std::string cache;
    double duration = 30.0;
    uint64_t seed = 7;
    std::vector<std::string> overrides;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--out", a->out, "output folder")->capture_default_str();
  cmd->add_option("--cache", a->cache,
                  "where the simulated sequence is kept (default: <out>/sim_room_<duration>s)");
  cmd->add_option("--duration", a->duration, "seconds to simulate")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--seed", a->seed, "simulator seed")->capture_default_str();
  cmd->add_option("--set", a->overrides, "override a parameter: key=value (repeatable)");
  cmd->callback([a, rc] {
    const std::string cache =
        a->cache.empty()
            ? (fs::path(a->out) / ("sim_room_" + std::to_string(int(a->duration)) + "s")).string()
            : a->cache;
    // A complete simulation ends with its CSV indexes; their presence marks the cache valid.
    const bool cached = fs::exists(fs::path(cache) / "mav0/cam1/data.csv") &&
                        fs::exists(fs::path(cache) / "mav0/state_groundtruth_estimate0/data.csv");
    if (cached) {
      std::printf("demo: using the cached simulated sequence %s\n", cache.c_str());
    } else {
      std::printf("demo: simulating a %.0f s room sequence (seed %llu, medium motion) into %s ...\n",
                  a->duration, static_cast<unsigned long long>(a->seed), cache.c_str());
      std::fflush(stdout);
      sim::SimOptions o;
      o.out_dir = cache;
      o.seed = a->seed;
      o.duration_s = a->duration;
      const sim::SimSummary s = sim::simulate(o);
      std::printf("demo: %d stereo frames, %zu IMU samples rendered in %.1f s\n", s.frames,
                  s.imu_samples, s.setup_seconds + s.render_seconds);
    }
    RunRequest req;
    req.dataset = cache;
    req.out_dir = (fs::path(a->out) / "run").string();
    req.overrides = a->overrides;
    std::printf("demo: running gvio on it (ground truth from the simulator) ...\n");
    std::fflush(stdout);
    RunOutcome o = runDataset(req, installStopHandler());
    rc->value = reportOutcome(o, "demo: ");
  });
}

}  // namespace gvio::cli

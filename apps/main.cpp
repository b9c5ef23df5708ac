// gvio: stereo visual-inertial odometry. One subcommand per file (cmd_*.cpp).
#include <cstdio>
#include <exception>

#include "apps/commands.hpp"
#include "gvio/core/memory.hpp"

int main(int argc, char** argv) {
  // Frame-rate loops reuse their large buffers instead of page-faulting fresh ones.
  gvio::keepFreedMemoryForReuse();
  CLI::App app{"gvio: geometry-verified stereo visual-inertial odometry"};
  app.require_subcommand(1);
  gvio::cli::ExitCode rc;
  gvio::cli::addSim(app, &rc);
  gvio::cli::addRun(app, &rc);
  gvio::cli::addEval(app, &rc);
  gvio::cli::addFrontend(app, &rc);
  gvio::cli::addBench(app, &rc);
  gvio::cli::addDemo(app, &rc);
  gvio::cli::addRender(app, &rc);
  gvio::cli::addFlow(app, &rc);
  gvio::cli::addTrain(app, &rc);
  gvio::cli::addFlowEval(app, &rc);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gvio: error: %s\n", e.what());
    return 1;
  }
  return rc.value;
}

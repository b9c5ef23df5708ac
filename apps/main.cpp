// gvio: stereo visual-inertial odometry. One subcommand per file (cmd_*.cpp).
#include <csignal>
#include <cstdio>
#include <exception>

#include "apps/commands.hpp"
#include "gvio/core/memory.hpp"

int main(int argc, char** argv) {
  // Frame-rate loops reuse their large buffers instead of page-faulting fresh ones.
  gvio::keepFreedMemoryForReuse();
  // A file-size limit (ulimit -f) then fails the write with EFBIG, reported like a full disk,
  // instead of killing the process with half-written outputs.
  std::signal(SIGXFSZ, SIG_IGN);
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
  gvio::cli::addView(app, &rc);
  gvio::cli::addRos(app, &rc);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // CLI11 prints the message (or the help); its own codes (104, 106, 109, ...) become the
    // documented 1 for every usage error, 0 for --help.
    return app.exit(e) == 0 ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gvio: error: %s\n", e.what());
    return 1;
  }
  return rc.value;
}

// Stand-ins for run/demo/bench/view/ros in a tree built without gvio/pipeline.
#include <cstdio>

#include "apps/commands.hpp"

namespace gvio::cli {
namespace {
void missing(CLI::App& app, const char* name, ExitCode* rc) {
  auto* cmd = app.add_subcommand(name, "(needs the pipeline module, not built)");
  cmd->allow_extras();
  cmd->callback([rc, name] {
    std::fprintf(stderr, "gvio %s: this build has no pipeline module\n", name);
    rc->value = 2;
  });
}
}  // namespace
void addRun(CLI::App& app, ExitCode* rc) { missing(app, "run", rc); }
void addDemo(CLI::App& app, ExitCode* rc) { missing(app, "demo", rc); }
void addBench(CLI::App& app, ExitCode* rc) { missing(app, "bench", rc); }
void addView(CLI::App& app, ExitCode* rc) { missing(app, "view", rc); }
void addRos(CLI::App& app, ExitCode* rc) { missing(app, "ros", rc); }
}  // namespace gvio::cli

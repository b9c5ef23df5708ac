// Stand-ins for `gvio flow`, `gvio train` and `gvio flow-eval` in a tree built without LibTorch (gvio/learned not built).
#include <cstdio>

#include "apps/commands.hpp"
#include "apps/learned_hooks.hpp"

namespace gvio::cli {
LearnedHooks learnedHooks(const SearaftConfig&) { return {}; }

namespace {
void missing(CLI::App& app, ExitCode* rc, const char* name) {
  auto* cmd = app.add_subcommand(name, "(needs gvio/learned: LibTorch was not found at build time)");
  cmd->allow_extras();
  cmd->callback([rc, name] {
    std::fprintf(stderr,
                 "gvio %s: this build has no gvio/learned (install libtorch-dev with "
                 "scripts/setup.sh and rebuild)\n", name);
    rc->value = 2;
  });
}
}  // namespace

void addFlow(CLI::App& app, ExitCode* rc) { missing(app, rc, "flow"); }
void addTrain(CLI::App& app, ExitCode* rc) { missing(app, rc, "train"); }
void addFlowEval(CLI::App& app, ExitCode* rc) { missing(app, rc, "flow-eval"); }
}  // namespace gvio::cli

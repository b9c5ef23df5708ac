// Stand-in for `gvio flow` in a tree built without LibTorch (gvio/learned not built).
#include <cstdio>

#include "apps/commands.hpp"
#include "apps/learned_hooks.hpp"

namespace gvio::cli {
LearnedHooks learnedHooks(const SearaftConfig&) { return {}; }

void addFlow(CLI::App& app, ExitCode* rc) {
  auto* cmd = app.add_subcommand("flow", "(needs gvio/learned: LibTorch was not found at build time)");
  cmd->allow_extras();
  cmd->callback([rc] {
    std::fprintf(stderr,
                 "gvio flow: this build has no gvio/learned (install libtorch-dev with "
                 "scripts/setup.sh and rebuild)\n");
    rc->value = 2;
  });
}
}  // namespace gvio::cli

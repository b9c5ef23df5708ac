#include <cstdio>

#include "apps/commands.hpp"

namespace gvio::cli {

// Placeholder until the module behind it lands.
void addRun(CLI::App& app, ExitCode* rc) {
  auto* cmd = app.add_subcommand("run", "(not yet available)");
  cmd->allow_extras();
  cmd->callback([rc] {
    std::fprintf(stderr, "gvio run: not implemented yet\n");
    rc->value = 2;
  });
}

}  // namespace gvio::cli

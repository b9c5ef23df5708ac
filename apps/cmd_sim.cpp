#include <cstdio>

#include "apps/commands.hpp"

namespace gvio::cli {

// Placeholder until the module behind it lands.
void addSim(CLI::App& app, ExitCode* rc) {
  auto* cmd = app.add_subcommand("sim", "(not yet available)");
  cmd->allow_extras();
  cmd->callback([rc] {
    std::fprintf(stderr, "gvio sim: not implemented yet\n");
    rc->value = 2;
  });
}

}  // namespace gvio::cli

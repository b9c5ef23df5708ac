#pragma once
// Each `gvio` subcommand lives in its own cmd_<name>.cpp and registers itself on the CLI11
// app; the callback it installs sets the exit code.
#include <CLI/CLI.hpp>

namespace gvio::cli {

struct ExitCode {
  int value = 0;
};

void addSim(CLI::App& app, ExitCode* rc);
void addRun(CLI::App& app, ExitCode* rc);
void addEval(CLI::App& app, ExitCode* rc);
void addFrontend(CLI::App& app, ExitCode* rc);
void addBench(CLI::App& app, ExitCode* rc);
void addDemo(CLI::App& app, ExitCode* rc);
void addRender(CLI::App& app, ExitCode* rc);
void addFlow(CLI::App& app, ExitCode* rc);
void addTrain(CLI::App& app, ExitCode* rc);
void addFlowEval(CLI::App& app, ExitCode* rc);
void addView(CLI::App& app, ExitCode* rc);
void addRos(CLI::App& app, ExitCode* rc);

}  // namespace gvio::cli

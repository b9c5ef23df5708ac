// gvio run --dataset DIR [--config FILE] --out DIR [--set k=v ...] [--gt FILE]
#include <cstdio>

#include "apps/commands.hpp"
#include "apps/run_common.hpp"

namespace gvio::cli {

void addRun(CLI::App& app, ExitCode* rc) {
  auto* cmd = app.add_subcommand("run", "run the VIO on a dataset (EuRoC/ASL layout)");
  auto req = std::make_shared<RunRequest>();
  auto print_config = std::make_shared<bool>(false);
  cmd->add_option("--dataset", req->dataset, "dataset folder (containing mav0/)");
  cmd->add_option("--config", req->preset,
                  "YAML preset (default: configs/euroc.yaml, or sim.yaml for simulated data)");
  cmd->add_option("--out", req->out_dir, "output folder");
  cmd->add_option("--set", req->overrides, "override a parameter: key=value (repeatable)");
  cmd->add_option("--gt", req->gt, "ground truth (TUM or EuRoC CSV); default: the dataset's");
  cmd->add_flag("--print-config", *print_config, "print the resolved configuration and exit");
  cmd->add_flag("--quiet", req->quiet, "no progress bar");
  cmd->callback([req, rc, print_config] {
    if (*print_config) {
      SystemConfig cfg;
      const std::string preset = req->preset.empty() ? defaultPreset(req->dataset) : req->preset;
      std::printf("%s", loadSystemConfig(&cfg, preset, req->overrides).toYaml().c_str());
      return;
    }
    if (req->dataset.empty() || req->out_dir.empty())
      throw CLI::RequiredError(req->dataset.empty() ? "--dataset" : "--out");
    const auto* stop = installStopHandler();
    RunOutcome o = runDataset(*req, stop);
    std::fprintf(stderr, "preset: %s\n", o.preset_used.empty() ? "(built-in defaults)" : o.preset_used.c_str());
    rc->value = reportOutcome(o, "");
  });
}

}  // namespace gvio::cli

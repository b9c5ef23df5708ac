// gvio ros [--config FILE] [--set key=value ...] [--calibration CAMCHAIN.yaml] [--out DIR]
//          [ROS arguments: topic:=/remapped __name:=gvio _param:=value]
// The pipeline live on ROS 1 topics (gvio/ros/ros_node.hpp, docs/ros.md); on Ctrl-C (or
// SIGTERM, or the master shutting the node down) it writes the outputs of `gvio run`.
#include <cstdio>
#include <filesystem>

#include "apps/commands.hpp"
#include "apps/learned_hooks.hpp"
#include "apps/run_common.hpp"
#include "gvio/core/atomic_file.hpp"
#include "gvio/io/dataset_open.hpp"
#include "gvio/ros/ros_node.hpp"

namespace gvio::cli {

namespace fs = std::filesystem;

namespace {

struct RosRequest {
  std::string preset, calibration, out_dir;
  std::vector<std::string> overrides;
  bool print_config = false;
};

void runRos(const RosRequest& req, const std::vector<std::string>& ros_args, ExitCode* rc) {
  for (const std::string& a : ros_args)
    if (a.find(":=") == std::string::npos)
      throw std::runtime_error("unexpected argument '" + a +
                               "' (ROS arguments look like name:=value)");
  SystemConfig cfg;
  RosConfig rcfg;
  ConfigSchema schema;
  bindSystemConfig(schema, &cfg);
  bindRosConfig(schema, &rcfg, "ros");
  if (req.print_config) {
    if (!req.preset.empty()) schema.loadYamlFile(req.preset);
    for (const auto& o : req.overrides) schema.applyOverride(o);
    std::printf("%s", schema.toYaml().c_str());
    return;
  }
  const auto* stop = installStopHandler();
  if (!rosInit(ros_args, "gvio", stop)) {
    rc->value = 130;
    return;
  }
  // Parameters first, the command line last: --config and --set win over the launch file's.
  const RosParams params = rosPrivateParams(schema.keys());
  std::string preset = !req.preset.empty() ? req.preset : params.config;
  if (preset.empty()) {
    const fs::path euroc = fs::path(configDir()) / "euroc.yaml";
    if (fs::exists(euroc)) preset = euroc.string();
  }
  if (!preset.empty()) schema.loadYamlFile(resolveConfigPath(preset, configDir(), "--config"));
  for (const auto& o : params.overrides) schema.applyOverride(o);
  for (const auto& o : req.overrides) schema.applyOverride(o);
  const std::string out_dir = !req.out_dir.empty() ? req.out_dir : params.out;
  if (!out_dir.empty()) ensureWritableDir(out_dir, "--out folder");
  std::string camchain = !req.calibration.empty() ? req.calibration : params.calibration;
  if (camchain.empty()) camchain = cfg.dataset.calibration;
  camchain = resolveConfigPath(camchain, configDir(), "--calibration");
  // dataset.imu_calibration, else the imu.yaml beside the camchain, else the defaults.
  std::vector<std::string> beside;
  if (!camchain.empty()) beside.push_back((fs::path(camchain).parent_path() / "imu.yaml").string());
  const ImuCalibration imu = imuCalibrationFor(cfg.dataset, configDir(), beside);
  if (cfg.dataset.imu_calibration.empty() && (beside.empty() || !fs::is_regular_file(beside[0])))
    std::fprintf(stderr,
                 "gvio ros: note: no IMU calibration (dataset.imu_calibration); using the "
                 "default noise values unless dataset.imu_* set them\n");
  std::optional<RigCalibration> rig;
  if (!camchain.empty()) rig = RigCalibration{readKalibrCamchain(camchain), imu};

  const LearnedHooks learned = learnedHooks(cfg.searaft);
  RosSession session = runRosSession(
      cfg, rcfg, rig, imu, [&](Runner& r) { r.setLearned(learned.stereo, learned.temporal); },
      stop);
  RunOutcome o;
  o.result = std::move(session.result);
  o.preset_used = preset;
  for (const auto& w : o.result.dataset_warnings)
    std::fprintf(stderr, "gvio ros: warning: %s\n", w.c_str());
  if (out_dir.empty()) {
    std::fprintf(stderr, "gvio ros: note: no --out folder, nothing written\n");
  } else {
    nlohmann::json extra;
    extra["ros"] = session.report;
    const DatasetConfig& d = cfg.dataset;
    o.outputs =
        writeRunOutputs(out_dir, o.result, schema,
                        "ros:" + d.cam0_topic + "," + d.cam1_topic + "," + d.imu_topic, "", extra);
    if (!o.outputs.report.empty()) writeHtmlInto(out_dir, &o.outputs);
  }
  rc->value = reportOutcome(o, "gvio ros: ");
}

}  // namespace

void addRos(CLI::App& app, ExitCode* rc) {
  auto* cmd = app.add_subcommand(
      "ros", "run live on ROS 1 camera and IMU topics, publish odometry (docs/ros.md)");
  auto req = std::make_shared<RosRequest>();
  cmd->add_option("--config", req->preset,
                  "YAML preset (default: ~config, else configs/euroc.yaml)");
  cmd->add_option("--set", req->overrides, "override a parameter: key=value (repeatable)");
  cmd->add_option("--calibration", req->calibration,
                  "Kalibr camchain (default: ~calibration, dataset.calibration, else the "
                  "CameraInfo topics)");
  cmd->add_option("--out", req->out_dir,
                  "write trajectory.txt, report.json, ... here when the node stops");
  cmd->add_flag("--print-config", req->print_config, "print the resolved configuration and exit");
  cmd->allow_extras();  // ROS remappings and special arguments
  cmd->callback([cmd, req, rc] { runRos(*req, cmd->remaining(), rc); });
}

}  // namespace gvio::cli

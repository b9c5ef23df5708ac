// The whole system's configuration schema: every numeric key declares its range, the shipped
// presets are inside them, and values outside are refused naming the key.
#include "gvio/pipeline/system_config.hpp"

#include <gtest/gtest.h>

#include <filesystem>

namespace gvio {
namespace {

TEST(SystemConfigRanges, EveryNumericKeyDeclaresARange) {
  SystemConfig cfg;
  ConfigSchema schema;
  bindSystemConfig(schema, &cfg);
  EXPECT_EQ(schema.keysWithoutRange(), std::vector<std::string>{});
  EXPECT_EQ(schema.range("frontend.detector.cell_px"), "[4, 4096]");
  EXPECT_EQ(schema.range("pipeline.success_min_ratio"), "[0, 1]");
  // The defaults themselves are inside the ranges: the printed configuration reads back.
  SystemConfig again;
  ConfigSchema s2;
  bindSystemConfig(s2, &again);
  EXPECT_NO_THROW(s2.loadYamlText(schema.toYaml(), "defaults"));
}

TEST(SystemConfigRanges, EveryShippedPresetIsInRange) {
  int presets = 0;
  for (const auto& e :
       std::filesystem::directory_iterator(std::string(GVIO_SOURCE_DIR) + "/configs")) {
    if (e.path().extension() != ".yaml") continue;
    SystemConfig c;
    EXPECT_NO_THROW(loadSystemConfig(&c, e.path().string(), {})) << e.path();
    ++presets;
  }
  EXPECT_GE(presets, 5);
}

TEST(SystemConfigRanges, IssueCasesAreRefusedNamingTheKey) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"frontend.detector.cell_px=0", "0 is out of range (expected [4, 4096])"},
      {"frontend.klt.win_px=-3", "-3 is out of range (expected [3, 101])"},
      {"frontend.klt.win_px=99999999999", "99999999999 is out of range (expected [3, 101])"},
      {"frontend.klt.win_px=100000", "100000 is out of range (expected [3, 101])"},
      {"pipeline.max_frames=-1", "-1 is out of range (expected [0, 2147483647])"},
      {"pipeline.success_min_ratio=5", "5 is out of range (expected [0, 1])"},
      {"frontend.verifier.eps_geo=-1", "-1 is out of range (expected (0, 3.2])"},
      {"dataset.imu_accel_noise_density=-1", "-1 is out of range (expected >= 0)"},
      {"backend.imu.noise_scale=0", "0 is out of range (expected > 0)"},
      {"pipeline.queue_capacity=0", "0 is out of range (expected [1, 10000])"},
  };
  for (const auto& [set, what] : cases) {
    SystemConfig c;
    const std::string key = set.substr(0, set.find('='));
    try {
      loadSystemConfig(&c, "", {set});
      ADD_FAILURE() << set << " accepted";
    } catch (const ConfigError& e) {
      EXPECT_EQ(std::string(e.what()), "--set: bad value for '" + key + "': " + what);
    }
  }
}

}  // namespace
}  // namespace gvio

// The configuration: a preset YAML (`--config`) and `--set key=value` overrides, bound to the
// whole system's schema with its range checks. Input: the YAML, a line "----", then one
// override per line.
#include <sstream>

#include "fuzz/fuzz_common.hpp"
#include "gvio/pipeline/system_config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto parts = gvio::fuzz::splitParts(data, size, 2);
  const std::string preset = gvio::fuzz::scratchDir() + "/preset.yaml";
  gvio::fuzz::writeBytes(preset, parts[0].data(), parts[0].size());
  std::vector<std::string> overrides;
  std::istringstream lines(parts[1]);
  for (std::string l; std::getline(lines, l);)
    if (!l.empty()) overrides.push_back(l);
  try {
    gvio::SystemConfig cfg;
    (void)gvio::loadSystemConfig(&cfg, parts[0].empty() ? std::string() : preset, overrides);
  } catch (const std::exception&) {
  }
  return 0;
}

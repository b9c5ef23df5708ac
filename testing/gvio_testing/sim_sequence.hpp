#pragma once
// Test helper (gvio::testing target): simulated sequences cached in the build tree
// (GVIO_BINARY_DIR/test_data/<name>), shared by the test binaries that run on the same
// sequence. Concurrent test processes each render into a private folder and publish it with
// an atomic rename.
#include <unistd.h>

#include <filesystem>
#include <string>

#include "gvio/sim/simulator.hpp"

namespace gvio::test_support {

inline std::string ensureSequence(const std::string& name, sim::SimOptions o) {
  namespace fs = std::filesystem;
  const fs::path root = fs::path(GVIO_BINARY_DIR) / "test_data";
  const fs::path target = root / name;
  if (fs::exists(target / "mav0/cam1/data.csv")) return target.string();
  fs::create_directories(root);
  const fs::path tmp = root / (name + ".tmp" + std::to_string(::getpid()));
  fs::remove_all(tmp);
  o.out_dir = tmp.string();
  sim::simulate(o);
  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) fs::remove_all(tmp);  // another process won the race
  return target.string();
}

}  // namespace gvio::test_support

#pragma once
// Test support for gvio/learned's tests (included by *_test.cpp only): the shared SEA-RAFT
// parity fixture (../shared/searaft/fixture/), tensor comparison, and a tiny architecture
// that trains and differentiates in milliseconds.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "gvio/learned/npy.hpp"
#include "gvio/learned/safetensors.hpp"
#include "gvio/learned/searaft_model.hpp"

namespace gvio::searaft::test {

inline const std::string kFixtureDir = std::string(GVIO_SHARED_DIR) + "/searaft/fixture/";

inline at::Tensor tensorOf(const SafetensorsFile& f, const std::string& name) {
  std::vector<float> v = f.floats(name);
  return at::from_blob(v.data(), f.entry(name).shape, at::kFloat).clone();
}

// Largest absolute difference; a shape mismatch fails the test and returns 1e30.
inline double maxAbs(const at::Tensor& a, const at::Tensor& b) {
  EXPECT_EQ(a.sizes(), b.sizes());
  if (a.sizes() != b.sizes()) return 1e30;
  return (a - b).abs().max().item<double>();
}

// A fixture image of case A as float [1,3,128,160] in 0..255 (not normalized).
inline at::Tensor fixtureImage(const std::string& name) {
  const NpyArray a = readNpy(kFixtureDir + "case_a_128x160/" + name);
  const at::Tensor t = at::from_blob(const_cast<uint8_t*>(a.bytes.data()), {128, 160, 3}, at::kByte);
  return t.permute({2, 0, 1}).unsqueeze(0).to(at::kFloat).contiguous();
}

// One block per stage, 4-8 channels, 2 correlation levels of radius 1.
inline ModelConfig tinyConfig() {
  ModelConfig c;
  c.name = "tiny";
  c.blocks[0] = c.blocks[1] = c.blocks[2] = 1;
  c.initial_dim = 4;
  c.block_dims[0] = 4, c.block_dims[1] = 6, c.block_dims[2] = 8;
  c.dim = 8;
  c.radius = 1;
  c.corr_levels = 2;
  c.num_blocks = 1;
  return c;
}

}  // namespace gvio::searaft::test

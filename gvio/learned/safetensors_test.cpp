#include "gvio/learned/safetensors.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <cstdio>
#include <fstream>
#include <unistd.h>

#include "gvio/learned/npy.hpp"

namespace gvio {
namespace {

std::vector<uint8_t> f32Bytes(const std::vector<float>& v) {
  std::vector<uint8_t> b(v.size() * 4);
  std::memcpy(b.data(), v.data(), b.size());
  return b;
}

std::vector<uint8_t> sample() {
  return writeSafetensors({{"a", StDtype::kF32, {2, 2}, f32Bytes({1, 2, 3, 4})},
                           {"n", StDtype::kI64, {}, std::vector<uint8_t>(8, 0)}},
                          {{"format", "pt"}, {"alias.a", "a"}});
}

std::string errorOf(std::vector<uint8_t> bytes) {
  try {
    SafetensorsFile::parse(std::move(bytes), "t.safetensors");
  } catch (const SafetensorsError& e) {
    return e.what();
  }
  return "";
}

TEST(Safetensors, RoundTripAndMetadata) {
  const SafetensorsFile f = SafetensorsFile::parse(sample(), "t");
  ASSERT_EQ(f.entries().size(), 2u);
  EXPECT_EQ(f.entry("a").shape, (std::vector<int64_t>{2, 2}));
  EXPECT_EQ(f.entry("n").shape.size(), 0u);
  EXPECT_EQ(f.entry("n").numel(), 1);
  EXPECT_EQ(f.floats("a"), (std::vector<float>{1, 2, 3, 4}));
  EXPECT_EQ(f.metadata().at("alias.a"), "a");
  EXPECT_THROW(f.entry("b"), SafetensorsError);
  EXPECT_THROW(f.floats("n"), SafetensorsError);  // I64 is not a float tensor
}

TEST(Safetensors, HalfAndBfloat16Convert) {
  // 1.0, -2.0, 0.5, 65504 (max half), a subnormal 2^-24 in F16; 1.0, -3.0 in BF16.
  const std::vector<uint16_t> h = {0x3c00, 0xc000, 0x3800, 0x7bff, 0x0001};
  const std::vector<uint16_t> bf = {0x3f80, 0xc040};
  std::vector<uint8_t> hb(h.size() * 2), bb(bf.size() * 2);
  std::memcpy(hb.data(), h.data(), hb.size());
  std::memcpy(bb.data(), bf.data(), bb.size());
  const SafetensorsFile f = SafetensorsFile::parse(
      writeSafetensors({{"h", StDtype::kF16, {5}, hb}, {"b", StDtype::kBF16, {2}, bb}}), "t");
  const std::vector<float> hv = f.floats("h"), bv = f.floats("b");
  EXPECT_EQ(hv[0], 1.0f);
  EXPECT_EQ(hv[1], -2.0f);
  EXPECT_EQ(hv[2], 0.5f);
  EXPECT_EQ(hv[3], 65504.0f);
  EXPECT_FLOAT_EQ(hv[4], 5.9604645e-8f);
  EXPECT_EQ(bv[0], 1.0f);
  EXPECT_EQ(bv[1], -3.0f);
}

TEST(Safetensors, RejectsShortFile) {
  EXPECT_NE(errorOf({1, 2, 3}).find("shorter than the 8-byte header"), std::string::npos);
}

TEST(Safetensors, RejectsHeaderLongerThanFile) {
  std::vector<uint8_t> b = sample();
  b[0] = 0xff, b[1] = 0xff;
  EXPECT_NE(errorOf(b).find("exceeds the file size"), std::string::npos);
}

TEST(Safetensors, RejectsTruncatedData) {
  std::vector<uint8_t> b = sample();
  b.resize(b.size() - 4);
  EXPECT_NE(errorOf(b).find("outside the data block"), std::string::npos);
}

TEST(Safetensors, RejectsInvalidJson) {
  std::vector<uint8_t> b = sample();
  b[8] = '[';  // '{' -> '['
  EXPECT_NE(errorOf(b).find("JSON"), std::string::npos);
}

TEST(Safetensors, RejectsSizeMismatchUnknownDtypeAndOverlap) {
  auto withHeader = [](const std::string& js, size_t data) {
    std::vector<uint8_t> b;
    b.reserve(8 + js.size() + data);
    const uint64_t n = js.size();
    for (int i = 0; i < 8; ++i) b.push_back(static_cast<uint8_t>(n >> (8 * i)));
    for (char c : js) b.push_back(static_cast<uint8_t>(c));
    b.resize(b.size() + data, 0);
    return b;
  };
  EXPECT_NE(errorOf(withHeader(R"({"a":{"dtype":"F32","shape":[3],"data_offsets":[0,8]}})", 8))
                .find("need 12"),
            std::string::npos);
  EXPECT_NE(errorOf(withHeader(R"({"a":{"dtype":"Q7","shape":[1],"data_offsets":[0,1]}})", 1))
                .find("unknown safetensors dtype"),
            std::string::npos);
  EXPECT_NE(errorOf(withHeader(R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]},)"
                               R"("b":{"dtype":"F32","shape":[2],"data_offsets":[4,12]}})",
                               12))
                .find("overlap"),
            std::string::npos);
  EXPECT_NE(errorOf(withHeader(R"({"a":{"dtype":"F32","shape":[-1],"data_offsets":[0,4]}})", 4))
                .find("negative"),
            std::string::npos);
  EXPECT_NE(errorOf(withHeader(R"({"a":{"dtype":"F32"}})", 0)).find("lacks"), std::string::npos);
}

TEST(Safetensors, MissingFileNamesThePath) {
  try {
    SafetensorsFile::read("/nonexistent/w.safetensors");
    FAIL();
  } catch (const SafetensorsError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/w.safetensors"), std::string::npos);
  }
}

TEST(Safetensors, ReadsTheFixtureWeights) {
  const SafetensorsFile f =
      SafetensorsFile::read(std::string(GVIO_SHARED_DIR) + "/searaft/fixture/weights_S_random.safetensors");
  EXPECT_EQ(f.entries().size(), 256u);
  int64_t n = 0;
  for (const auto& [k, e] : f.entries()) n += e.numel();
  EXPECT_EQ(n, 8892450);
  EXPECT_EQ(f.metadata().at("cnet.layer2.0.downsample.1.weight"), "cnet.layer2.0.bn3.weight");
  EXPECT_EQ(f.entry("cnet.conv1.weight").shape, (std::vector<int64_t>{64, 6, 7, 7}));
}

TEST(Npy, ReadsTheFixtureImage) {
  const NpyArray a = readNpy(std::string(GVIO_SHARED_DIR) + "/searaft/fixture/case_a_128x160/image1.npy");
  EXPECT_EQ(a.descr, "|u1");
  EXPECT_EQ(a.shape, (std::vector<int64_t>{128, 160, 3}));
  EXPECT_EQ(a.bytes.size(), 128u * 160u * 3u);
}

TEST(Npy, Float32RoundTripAndErrors) {
  const std::string path = "/tmp/gvio_npy_test_" + std::to_string(::getpid()) + ".npy";
  const std::vector<float> v = {1.5f, -2.f, 3.f, 4.f, 5.f, 6.f};
  writeNpyF32(path, {1, 2, 3}, v.data());
  NpyArray a = readNpy(path);
  EXPECT_EQ(a.descr, "<f4");
  EXPECT_EQ(a.shape, (std::vector<int64_t>{1, 2, 3}));
  std::vector<float> r(6);
  std::memcpy(r.data(), a.bytes.data(), 24);
  EXPECT_EQ(r, v);
  writeNpyF32(path, {6}, v.data());
  EXPECT_EQ(readNpy(path).shape, (std::vector<int64_t>{6}));
  { std::ofstream(path) << "not npy"; }
  EXPECT_THROW(readNpy(path), NpyError);
  std::remove(path.c_str());
  EXPECT_THROW(readNpy(path), NpyError);
}

TEST(Npy, HeaderFieldsAndShapesThatDoNotFitAreErrors) {
  const std::string path = ::testing::TempDir() + "/gvio_npy_header.npy";
  auto withHeader = [&](const std::string& dict, size_t data_bytes) {
    std::string h = dict;
    h.append((64 - (10 + h.size() + 1) % 64) % 64, ' ');
    h.push_back('\n');
    std::ofstream out(path, std::ios::binary);
    const char magic[8] = {'\x93', 'N', 'U', 'M', 'P', 'Y', 1, 0};
    out.write(magic, 8);
    const uint16_t n = static_cast<uint16_t>(h.size());
    out.put(static_cast<char>(n & 0xff)).put(static_cast<char>(n >> 8));
    out << h << std::string(data_bytes, '\0');
  };
  auto error = [&] {
    try {
      readNpy(path);
    } catch (const NpyError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  withHeader("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }", 24);
  EXPECT_EQ(readNpy(path).shape, (std::vector<int64_t>{2, 3}));
  // Dimensions whose product overflows int64 (found as a class by reading the parser): an
  // error naming the data size, never a wrapped element count.
  withHeader("{'descr': '<f4', 'fortran_order': False, 'shape': (4294967296, 4294967296), }", 24);
  EXPECT_NE(error().find("less than the shape needs"), std::string::npos) << error();
  withHeader("{'descr': '<f4', 'shape': (99999999999999999999, 1), }", 24);
  EXPECT_NE(error().find("dimension too large"), std::string::npos) << error();
  withHeader("{'descr': '<f4', 'fortran_order': True, 'shape': (6,), }", 24);
  EXPECT_NE(error().find("Fortran"), std::string::npos) << error();
  withHeader("{'descr': '', 'shape': (6,), }", 24);
  EXPECT_NE(error().find("no descr"), std::string::npos) << error();
  withHeader("{'descr': '<f4', 'shape' (6,), }", 24);
  EXPECT_NE(error().find("no shape"), std::string::npos) << error();
  withHeader("{'descr': '<f8', 'shape': (3,), }", 24);
  EXPECT_NE(error().find("not supported"), std::string::npos) << error();
  std::remove(path.c_str());
}

}  // namespace
}  // namespace gvio

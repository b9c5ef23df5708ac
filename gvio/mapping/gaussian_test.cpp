#include "gvio/mapping/gaussian.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include <cstdio>
#include <filesystem>

#include "gvio/mapping/gaussian_map.hpp"
#include "gvio/mapping/gaussian_ply.hpp"

namespace gvio {
namespace {

TEST(Gaussian, EigenDecompositionRoundTripsTheCovariance) {
  for (const Vec3& axis : {Vec3(0.3, -0.7, 1.1), Vec3(2.5, 0.1, -0.4), Vec3(0, 0, 0)}) {
    const Mat3 R = so3::exp(axis);
    const Mat3 cov = R * Vec3(1e-4, 4e-6, 2.5e-3).asDiagonal() * R.transpose();
    Vec3 s;
    Quat q;
    covarianceToScaleRotation(cov, 1e-6, 1.0, &s, &q);
    EXPECT_NEAR(q.norm(), 1.0, 1e-12);
    EXPECT_GE(q.w(), 0.0);
    EXPECT_GT(q.toRotationMatrix().determinant(), 0.0);  // right-handed
    EXPECT_LT((scaleRotationToCovariance(s, q) - cov).norm(), 1e-12 + 1e-9 * cov.norm());
    EXPECT_LE(s(0), s(1));
    EXPECT_LE(s(1), s(2));
  }
}

TEST(Gaussian, ScaleRotationGradientMatchesNumericDifferentiation) {
  // L(Sigma) = tr(W Sigma) + 0.5 tr(Sigma V Sigma) with random W, V: a non-linear test loss.
  const Mat3 W = (Mat3() << 1.0, -0.4, 0.3, 0.2, 2.0, -0.7, 0.5, 0.1, -1.3).finished();
  const Mat3 V = (Mat3() << 3.0, 0.5, -0.2, 0.5, 1.0, 0.4, -0.2, 0.4, 2.0).finished();
  auto loss = [&](const Mat3& S) { return (W * S).trace() + 0.5 * (S * V * S).trace(); };
  const Vec3 scale(0.02, 0.05, 0.11);
  const Quat q = so3::expQuat(Vec3(0.4, -1.1, 0.7));
  const Mat3 S0 = scaleRotationToCovariance(scale, q);
  const Mat3 G = W.transpose() + 0.5 * (V * S0 + S0 * V).transpose();  // dL/dSigma
  Vec3 d_l, d_t;
  covarianceGradientToScaleRotation(scale, q, G, &d_l, &d_t);
  const double h = 1e-6;
  for (int k = 0; k < 3; ++k) {
    Vec3 lp = scale, lm = scale;
    lp(k) *= std::exp(h);
    lm(k) *= std::exp(-h);
    const double num_l = (loss(scaleRotationToCovariance(lp, q)) -
                          loss(scaleRotationToCovariance(lm, q))) / (2 * h);
    const Vec3 e = Vec3::Unit(k) * h;
    const double num_t = (loss(scaleRotationToCovariance(scale, q * so3::expQuat(e))) -
                          loss(scaleRotationToCovariance(scale, q * so3::expQuat(-e)))) / (2 * h);
    EXPECT_NEAR(d_l(k), num_l, 1e-6 * std::abs(num_l) + 1e-10) << k;
    EXPECT_NEAR(d_t(k), num_t, 1e-6 * std::abs(num_t) + 1e-10) << k;
  }
  EXPECT_GT(d_t.norm(), 1e-4);
}

TEST(Gaussian, ScalesAreClamped) {
  Vec3 s;
  Quat q;
  covarianceToScaleRotation(Vec3(1e-10, 1e-4, 4.0).asDiagonal(), 1e-3, 0.5, &s, &q);
  EXPECT_DOUBLE_EQ(s(0), 1e-3);
  EXPECT_NEAR(s(1), 1e-2, 1e-12);
  EXPECT_DOUBLE_EQ(s(2), 0.5);
}

TEST(Gaussian, ShDcAndOpacityEncodings) {
  EXPECT_NEAR(shDcFromIntensity(0.5), 0.0, 1e-7);
  EXPECT_NEAR(shDcFromIntensity(1.0), 0.5 / kShC0, 1e-5);
  EXPECT_NEAR(intensityFromShDc(shDcFromIntensity(0.23)), 0.23, 1e-6);
  EXPECT_NEAR(sigmoid(logit(0.8)), 0.8, 1e-12);
  EXPECT_NEAR(logit(0.5), 0.0, 1e-12);
}

std::vector<Gaussian> someGaussians() {
  std::vector<Gaussian> gs;
  for (int i = 0; i < 5; ++i) {
    Gaussian g;
    g.mean = Vec3(0.1 * i, -0.3 * i, 2.0 + i);
    g.scale = Vec3(0.001 * (i + 1), 0.02, 0.05 + 0.01 * i);
    g.rotation = so3::expQuat(Vec3(0.2 * i, -0.1, 0.4));
    if (g.rotation.w() < 0) g.rotation.coeffs() *= -1;
    g.f_dc = {shDcFromIntensity(0.1 * i), shDcFromIntensity(0.2), shDcFromIntensity(0.9)};
    g.opacity = 0.1 + 0.2 * i;
    gs.push_back(g);
  }
  return gs;
}

TEST(GaussianPly, WriteReadRoundTripInThe3dgsLayout) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "gvio_mapping_roundtrip.ply").string();
  const std::vector<Gaussian> gs = someGaussians();
  writeGaussianPly(path, gs);
  // 62 float properties per vertex after the header.
  const auto bytes = std::filesystem::file_size(path);
  std::FILE* f = std::fopen(path.c_str(), "rb");
  ASSERT_NE(f, nullptr);
  std::string head(2000, '\0');
  head.resize(std::fread(&head[0], 1, head.size(), f));
  std::fclose(f);
  const size_t end = head.find("end_header\n");
  ASSERT_NE(end, std::string::npos);
  EXPECT_EQ(bytes - (end + 11), gs.size() * 62 * 4);
  EXPECT_NE(head.find("format binary_little_endian 1.0"), std::string::npos);
  EXPECT_LT(head.find("property float x\n"), head.find("property float nx\n"));
  EXPECT_LT(head.find("property float f_dc_2\n"), head.find("property float f_rest_0\n"));
  EXPECT_LT(head.find("property float f_rest_44\n"), head.find("property float opacity\n"));
  EXPECT_LT(head.find("property float scale_2\n"), head.find("property float rot_0\n"));

  const std::vector<Gaussian> back = readGaussianPly(path);
  ASSERT_EQ(back.size(), gs.size());
  for (size_t i = 0; i < gs.size(); ++i) {
    EXPECT_LT((back[i].mean - gs[i].mean).norm(), 1e-6);
    EXPECT_LT((back[i].scale - gs[i].scale).norm(), 1e-6);
    EXPECT_LT(back[i].rotation.angularDistance(gs[i].rotation), 1e-6);
    EXPECT_NEAR(back[i].rotation.w(), gs[i].rotation.w(), 1e-6);  // w first
    EXPECT_NEAR(back[i].opacity, gs[i].opacity, 1e-6);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(back[i].f_dc[c], gs[i].f_dc[c], 1e-6);
  }
  std::filesystem::remove(path);
}

TEST(GaussianPly, RejectsBadFilesByName) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "gvio_mapping_bad.ply").string();
  {
    std::FILE* f = std::fopen(path.c_str(), "wb");
    std::fputs("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n", f);
    std::fclose(f);
  }
  try {
    readGaussianPly(path);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos);
  }
  // Truncated binary data.
  writeGaussianPly(path, someGaussians());
  std::filesystem::resize_file(path, std::filesystem::file_size(path) - 10);
  EXPECT_THROW(readGaussianPly(path), std::runtime_error);
  // A header promising 1e9 vertices: a clear error before any allocation (no bad_alloc).
  {
    writeGaussianPly(path, someGaussians());
    std::ifstream in(path, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    in.close();
    const std::string from = "element vertex " + std::to_string(someGaussians().size()) + "\n";
    ASSERT_NE(bytes.find(from), std::string::npos);
    bytes.replace(bytes.find(from), from.size(), "element vertex 1000000000\n");
    std::ofstream(path, std::ios::binary) << bytes;
    try {
      readGaussianPly(path);
      FAIL() << "expected an error";
    } catch (const std::runtime_error& e) {
      const std::string m = e.what();
      EXPECT_EQ(m.rfind(path + ": truncated: the header promises 1000000000 vertices of ", 0), 0u)
          << m;
    }
  }
  std::filesystem::remove(path);
  EXPECT_THROW(readGaussianPly(path), std::runtime_error);
}

MapSample sample(const Vec3& p, const Mat3& cov, double intensity) {
  MapSample s;
  s.p_w = p;
  s.cov_w = cov;
  s.intensity = intensity;
  s.footprint_m = 0.01;
  return s;
}

TEST(GaussianMap, InformationWeightedFusionInOneVoxel) {
  MappingConfig cfg;
  cfg.voxel_m = 0.02;
  GaussianMap map(cfg);
  const Mat3 C1 = Vec3(1e-4, 1e-4, 1e-2).asDiagonal(), C2 = Vec3(1e-2, 1e-4, 1e-4).asDiagonal();
  const Vec3 p1(0.001, 0.002, 0.003), p2(0.013, 0.015, 0.017);
  map.insert(sample(p1, C1, 0.2));
  map.insert(sample(p2, C2, 0.4));
  map.insert(sample(Vec3(0.55, 0.0, 0.0), C1, 0.9));  // another voxel
  ASSERT_EQ(map.size(), 2u);
  EXPECT_EQ(map.fusedSamples(), 1);
  const MapEntry& e = map.entries()[0];
  const Mat3 spread = Mat3::Identity() * cfg.voxel_m * cfg.voxel_m / 12.0;
  const Mat3 I1 = (C1 + spread).inverse(), I2 = (C2 + spread).inverse();
  const Vec3 expected = (I1 + I2).inverse() * (I1 * p1 + I2 * p2);
  EXPECT_LT((e.mean() - expected).norm(), 1e-12);
  EXPECT_LT((e.covariance() - (I1 + I2).inverse()).norm(), 1e-12);
  // x mostly from the sample precise in x, z from the one precise in z.
  EXPECT_LT(std::abs(e.mean().x() - p1.x()), 0.25 * std::abs(p2.x() - p1.x()));
  EXPECT_LT(std::abs(e.mean().z() - p2.z()), 0.25 * std::abs(p2.z() - p1.z()));
  const Gaussian g = map.toGaussian(e);
  EXPECT_NEAR(intensityFromShDc(g.f_dc[0]), 0.3, 1e-6);

  // The refinement's prior on the means: the fused propagated covariance, or with the footprint.
  MappingConfig prop_cfg = cfg;
  prop_cfg.photometric_mean_prior_cov = "propagated";
  GaussianMap prop(prop_cfg);
  prop.insert(sample(p1, C1, 0.2));
  prop.insert(sample(p2, C2, 0.4));
  ASSERT_EQ(prop.meanCovariances().size(), 1u);
  EXPECT_LT((prop.meanCovariances()[0] - e.covariance()).norm(), 1e-15);
  MappingConfig fp_cfg = cfg;
  fp_cfg.photometric_mean_prior_cov = "footprint";
  GaussianMap fp(fp_cfg);
  fp.insert(sample(p1, C1, 0.2));
  fp.insert(sample(p2, C2, 0.4));
  const double f = cfg.footprint_k * 0.01;  // both samples' footprint is 1 cm
  EXPECT_LT((fp.meanCovariances()[0] - (e.covariance() + f * f * Mat3::Identity())).norm(), 1e-15);

  // The isotropic baseline averages the same samples with equal weights.
  cfg.covariance_mode = "isotropic";
  GaussianMap iso(cfg);
  iso.insert(sample(p1, C1, 0.2));
  iso.insert(sample(p2, C2, 0.4));
  EXPECT_LT((iso.meanCovariances()[0] - iso.toGaussian(iso.entries()[0]).covariance()).norm(),
            1e-15);  // the drawn sphere
  EXPECT_LT((iso.entries()[0].mean() - 0.5 * (p1 + p2)).norm(), 1e-12);
  EXPECT_LT((iso.toGaussian(iso.entries()[0]).scale - Vec3::Constant(cfg.fixed_scale_m)).norm(),
            1e-12);
}

TEST(GaussianMap, DropsTheLeastInformativeBeyondTheCap) {
  MappingConfig cfg;
  cfg.voxel_m = 0.1;
  cfg.max_gaussians = 3;
  GaussianMap map(cfg);
  for (int i = 0; i < 6; ++i)  // variances 1e-4 * (1 + i): entry i is less informative
    map.insert(sample(Vec3(0.5 * i, 0, 0), Mat3::Identity() * 1e-4 * (1 + i), 0.5));
  EXPECT_EQ(map.enforceLimit(), 3);
  ASSERT_EQ(map.size(), 3u);
  EXPECT_EQ(map.droppedEntries(), 3);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(map.entries()[i].mean().x(), 0.5 * i, 1e-12);
  // The hash was rebuilt: a sample in a kept voxel fuses, one in a dropped voxel is new.
  map.insert(sample(Vec3(0.01, 0, 0), Mat3::Identity() * 1e-4, 0.5));
  EXPECT_EQ(map.size(), 3u);
  map.insert(sample(Vec3(2.5, 0, 0), Mat3::Identity() * 1e-4, 0.5));
  EXPECT_EQ(map.size(), 4u);
}

}  // namespace
}  // namespace gvio

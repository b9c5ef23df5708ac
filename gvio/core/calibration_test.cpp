#include "gvio/core/calibration.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <unistd.h>

namespace gvio {
namespace {

const std::string kShared = GVIO_SHARED_DIR;
const std::string kMav0 = kShared + "/fixtures/euroc/V1_01_static95/mav0";

// Published EuRoC values (V1_01 sensor.yaml).
TEST(Calibration, ReadsEurocSensorYaml) {
  const RigCalibration rig = readEurocCalibration(kMav0);
  const auto p0 = rig.stereo.camera(0).params();
  EXPECT_EQ(rig.stereo.camera(0).width(), 752);
  EXPECT_EQ(rig.stereo.camera(0).height(), 480);
  EXPECT_DOUBLE_EQ(p0[0], 458.654);
  EXPECT_DOUBLE_EQ(p0[3], 248.375);
  EXPECT_DOUBLE_EQ(p0[4], -0.28340811);
  EXPECT_DOUBLE_EQ(p0[7], 1.76187114e-05);
  EXPECT_DOUBLE_EQ(rig.stereo.camera(1).params()[2], 379.999);
  EXPECT_NEAR(rig.stereo.T_b_c(0).translation().x(), -0.0216401454975, 1e-12);
  EXPECT_NEAR(rig.stereo.T_b_c(1).translation().y(), 0.0453689425024, 1e-12);
  EXPECT_DOUBLE_EQ(rig.imu.gyro_noise_density, 1.6968e-04);
  EXPECT_DOUBLE_EQ(rig.imu.accel_random_walk, 3.0e-3);
  EXPECT_DOUBLE_EQ(rig.imu.rate_hz, 200.0);
  EXPECT_DOUBLE_EQ(rig.stereo.rate_hz(), 20.0);
  // EuRoC's baseline is about 11 cm.
  EXPECT_NEAR(rig.stereo.baseline(), 0.110, 0.001);
  // The built-in rig is the same calibration.
  const RigCalibration builtin = eurocRig();
  EXPECT_LT((builtin.stereo.T_c1_c0().matrix() - rig.stereo.T_c1_c0().matrix()).norm(), 1e-9);
}

TEST(Calibration, KalibrCamchainAgreesWithSensorYaml) {
  const StereoCalibration k = readKalibrCamchain(kShared + "/fixtures/calib/euroc_mav/kalibr_imucam_chain.yaml");
  const RigCalibration e = readEurocCalibration(kMav0);
  EXPECT_LT((k.T_b_c(0).matrix() - e.stereo.T_b_c(0).matrix()).norm(), 1e-9);
  EXPECT_LT((k.T_b_c(1).matrix() - e.stereo.T_b_c(1).matrix()).norm(), 1e-9);
  const ImuCalibration imu = readKalibrImu(kShared + "/fixtures/calib/euroc_mav/kalibr_imu_chain.yaml");
  EXPECT_DOUBLE_EQ(imu.gyro_random_walk, 1.9393e-05);
  EXPECT_DOUBLE_EQ(imu.rate_hz, 200.0);
}

TEST(Calibration, KalibrTumViUsesImuToCameraTransforms) {
  const StereoCalibration k = readKalibrCamchain(kShared + "/fixtures/calib/tum_vi/kalibr_imucam_chain.yaml");
  EXPECT_EQ(k.camera(0).type(), "kannala-brandt");
  EXPECT_EQ(k.camera(0).width(), 512);
  // T_cam_imu row 0 translation is 0.0473 (IMU in camera): the inverse is camera in IMU.
  Mat4 T_c_i;
  T_c_i << -0.9995250378696743, 0.029615343885863205, -0.008522328211654736, 0.04727988224914392,
      0.0075019185074052044, -0.03439736061393144, -0.9993800792498829, -0.047443232143367084,
      -0.02989013031643309, -0.998969345370175, 0.03415885127385616, -0.0681999605066297, 0, 0, 0, 1;
  EXPECT_LT((k.T_b_c(0).matrix() - T_c_i.inverse()).norm(), 1e-6);
  // TUM-VI stereo baseline is about 10 cm.
  EXPECT_NEAR(k.baseline(), 0.101, 0.002);
}

// A point seen by both cameras satisfies z_l^T E z_r = 0 with the unit bearings.
TEST(Calibration, EssentialMatrixAnnihilatesTrueCorrespondences) {
  const RigCalibration rig = eurocRig();
  const Mat3 E = rig.stereo.essential();
  const SE3 T_c1_c0 = rig.stereo.T_c1_c0();
  for (double x : {-1.0, 0.0, 0.7})
    for (double z : {0.5, 3.0, 20.0}) {
      const Vec3 p0(x, 0.3, z);
      const Vec3 zl = p0.normalized();
      const Vec3 zr = (T_c1_c0 * p0).normalized();
      EXPECT_LT(std::abs(zl.dot(E * zr)), 1e-12);
      // A wrong match (shifted vertically) violates it.
      const Vec3 wrong = (T_c1_c0 * p0 + Vec3(0, 0.05 * z, 0)).normalized();
      EXPECT_GT(std::abs(zl.dot(E * wrong)), 1e-4);
    }
}

TEST(Calibration, WriteReadRoundTrip) {
  const RigCalibration rig = eurocRig();
  const auto dir = std::filesystem::temp_directory_path() / "gvio_calib_rt";
  for (const char* s : {"cam0", "cam1", "imu0"}) std::filesystem::create_directories(dir / s);
  writeEurocCameraYaml((dir / "cam0/sensor.yaml").string(), rig.stereo.camera(0), rig.stereo.T_b_c(0), 20, "c0");
  writeEurocCameraYaml((dir / "cam1/sensor.yaml").string(), rig.stereo.camera(1), rig.stereo.T_b_c(1), 20, "c1");
  writeEurocImuYaml((dir / "imu0/sensor.yaml").string(), rig.imu);
  const RigCalibration back = readEurocCalibration(dir.string());
  EXPECT_LT((back.stereo.T_c1_c0().matrix() - rig.stereo.T_c1_c0().matrix()).norm(), 1e-9);
  for (int i = 0; i < 8; ++i)
    EXPECT_NEAR(back.stereo.camera(1).params()[i], rig.stereo.camera(1).params()[i], 1e-9);
  EXPECT_NEAR(back.imu.accel_noise_density, rig.imu.accel_noise_density, 1e-12);
  std::filesystem::remove_all(dir);
}

// Kalibr's double-sphere camchain ("ds", intrinsics xi alpha fu fv pu pv) reads, and the
// EuRoC-style writer round-trips the model.
TEST(Calibration, DoubleSphereKalibrAndSensorYaml) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("gvio_calib_ds_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string chain = (dir / "camchain.yaml").string();
  std::ofstream out(chain);
  for (int i = 0; i < 2; ++i) {
    out << "cam" << i << ":\n  camera_model: ds\n  distortion_model: none\n"
        << "  distortion_coeffs: []\n  intrinsics: [-0.17213, 0.59312, 158.286, 158.274, 254.961, "
           "256.889]\n  resolution: [512, 512]\n  T_cam_imu:\n  - [1, 0, 0, "
        << (i == 0 ? "0.05" : "-0.05") << "]\n  - [0, 1, 0, 0]\n  - [0, 0, 1, 0]\n  - [0, 0, 0, 1]\n";
  }
  out.close();
  const StereoCalibration st = readKalibrCamchain(chain);
  ASSERT_EQ(st.camera(0).type(), "double-sphere");
  EXPECT_EQ(st.camera(0).params(),
            (std::vector<double>{158.286, 158.274, 254.961, 256.889, -0.17213, 0.59312}));
  EXPECT_NEAR(st.baseline(), 0.1, 1e-12);
  // Kalibr writer round trip, exactly.
  writeKalibrCamchain((dir / "out.yaml").string(), st);
  const StereoCalibration st2 = readKalibrCamchain((dir / "out.yaml").string());
  EXPECT_EQ(st2.camera(1).params(), st.camera(1).params());
  EXPECT_EQ(st2.T_b_c(1).matrix(), st.T_b_c(1).matrix());
  const RigCalibration euroc = eurocRig();
  writeKalibrCamchain((dir / "euroc.yaml").string(), euroc.stereo);
  const StereoCalibration e2 = readKalibrCamchain((dir / "euroc.yaml").string());
  EXPECT_EQ(e2.camera(0).params(), euroc.stereo.camera(0).params());
  EXPECT_LT((e2.T_b_c(0).matrix() - euroc.stereo.T_b_c(0).matrix()).norm(), 1e-15);
  writeKalibrImu((dir / "imu.yaml").string(), euroc.imu);
  EXPECT_EQ(readKalibrImu((dir / "imu.yaml").string()).gyro_random_walk, euroc.imu.gyro_random_walk);
  const std::string yaml = (dir / "sensor.yaml").string();
  writeEurocCameraYaml(yaml, st.camera(1), st.T_b_c(1), 20, "ds");
  SE3 T;
  const auto back = readEurocCameraYaml(yaml, &T);
  EXPECT_EQ(back->type(), "double-sphere");
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(back->params()[i], st.camera(1).params()[i], 1e-9);
  std::filesystem::remove_all(dir);
}

TEST(Calibration, ErrorsNameFileAndField) {
  const auto dir = std::filesystem::temp_directory_path() / "gvio_calib_bad";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "sensor.yaml").string();
  std::ofstream(path) << "%YAML:1.0\nsensor_type: camera\nresolution: [752, 480]\n";
  try {
    readEurocCameraYaml(path, nullptr);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("camera_model"), std::string::npos);
  }
  std::ofstream(path) << "camera_model: pinhole\ndistortion_model: radtan\nresolution: [752, 480]\n"
                         "intrinsics: [1, 1, 1, 1]\ndistortion_coefficients: [0, 0, 0, 0]\n"
                         "T_BS: {rows: 4, cols: 4, data: [2, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]}\n";
  SE3 T_b_c;
  EXPECT_THROW(readEurocCameraYaml(path, &T_b_c), std::runtime_error);  // not a rotation
  // A resolution beyond int (found by fuzz_calibration: 9.7e20 was cast to int, undefined
  // behaviour), fractional or zero: named before any cast.
  for (const char* res : {"[9.73307e+20, 480]", "[752.5, 480]", "[752, 0]"}) {
    std::ofstream(path) << "camera_model: pinhole\ndistortion_model: radtan\nresolution: " << res
                        << "\nintrinsics: [1, 1, 1, 1]\ndistortion_coefficients: [0, 0, 0, 0]\n"
                           "T_BS: {rows: 4, cols: 4, data: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]}\n";
    try {
      readEurocCameraYaml(path, &T_b_c);
      ADD_FAILURE() << res << " accepted";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("field 'resolution' must be two whole numbers"), std::string::npos)
          << e.what();
    }
  }
  EXPECT_THROW(readEurocCalibration((dir / "nope").string()), std::runtime_error);
  std::filesystem::remove_all(dir);
}


// Copies the V1_01 mav0 yaml files (only those) into a temporary mav0 and lets the test edit
// one: readEurocCalibration must then fail naming that file and field.
std::string calibrationErrorWith(const std::string& which, const std::string& from,
                                 const std::string& to) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("gvio_calib_edit_" + std::to_string(getpid()));
  fs::remove_all(dir);
  for (const char* s : {"cam0", "cam1", "imu0"}) {
    fs::create_directories(dir / s);
    fs::copy_file(fs::path(kMav0) / s / "sensor.yaml", dir / s / "sensor.yaml");
  }
  const fs::path edited = dir / which / "sensor.yaml";
  std::ifstream in(edited);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  in.close();
  const size_t at = text.find(from);
  if (at == std::string::npos) return "test setup: '" + from + "' not in " + edited.string();
  text.replace(at, from.size(), to);
  std::ofstream(edited) << text;
  std::string error;
  try {
    readEurocCalibration(dir.string());
  } catch (const std::runtime_error& e) {
    error = e.what();
  }
  fs::remove_all(dir);
  return error.rfind(edited.string(), 0) == 0 ? error.substr(edited.string().size())
                                               : "wrong file: " + error;
}

TEST(Calibration, NonFiniteExtrinsicsZeroBaselineAndNonPositiveImuNoiseAreErrors) {
  // The unedited copy reads (the helper itself can succeed).
  EXPECT_EQ(calibrationErrorWith("cam0", "T_BS", "T_BS"), "wrong file: ");
  EXPECT_EQ(calibrationErrorWith("cam0", "0.0148655429818", ".nan"),
            ": field 'T_BS' holds a non-finite value (NaN or inf)");
  EXPECT_EQ(calibrationErrorWith("cam1", "0.00786212447038", ".inf"),
            ": field 'T_BS' holds a non-finite value (NaN or inf)");
  // cam1's T_BS replaced by cam0's: zero baseline.
  {
    namespace fs = std::filesystem;
    std::ifstream c0(fs::path(kMav0) / "cam0" / "sensor.yaml"), c1(fs::path(kMav0) / "cam1" / "sensor.yaml");
    std::string t0((std::istreambuf_iterator<char>(c0)), std::istreambuf_iterator<char>());
    std::string t1((std::istreambuf_iterator<char>(c1)), std::istreambuf_iterator<char>());
    const auto block = [](const std::string& t) {
      const size_t a = t.find("T_BS"), b = t.find("]", a);
      return t.substr(a, b - a + 1);
    };
    EXPECT_NE(calibrationErrorWith("cam1", block(t1), block(t0))
                  .find("stereo baseline 0.000000 m): the two cameras need distinct poses"),
              std::string::npos);
  }
  for (const char* field : {"gyroscope_noise_density", "accelerometer_random_walk"}) {
    for (const char* bad : {"0.0", "-1.6968e-04"}) {
      const std::string key = std::string(field) + ": ";
      // Replace the value after the field name, whatever it was.
      namespace fs = std::filesystem;
      std::ifstream in(fs::path(kMav0) / "imu0" / "sensor.yaml");
      std::string t((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      const size_t a = t.find(key) + key.size(), b = t.find_first_of(" \n", a);
      EXPECT_EQ(calibrationErrorWith("imu0", key + t.substr(a, b - a), key + bad),
                ": field '" + std::string(field) + "' must be a positive number, got " + bad);
    }
  }
  EXPECT_EQ(calibrationErrorWith("imu0", "rate_hz: 200", "rate_hz: 0"),
            ": field 'rate_hz' must be a positive number, got 0");
}

}  // namespace
}  // namespace gvio

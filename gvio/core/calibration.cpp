#include "gvio/core/calibration.hpp"

#include "gvio/core/atomic_file.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>

namespace gvio {
namespace {

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw std::runtime_error(path + ": " + what);
}

// EuRoC/OpenCV files start with "%YAML:1.0", which is not a valid YAML directive; drop
// directive lines before handing the text to yaml-cpp.
YAML::Node loadYaml(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail(path, "cannot open file");
  std::stringstream text;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] == '%') {
      text << "\n";
      continue;
    }
    text << line << "\n";
  }
  try {
    return YAML::Load(text.str());
  } catch (const YAML::Exception& e) {
    fail(path, std::string("YAML parse error: ") + e.what());
  }
}

YAML::Node need(const YAML::Node& n, const std::string& key, const std::string& path) {
  if (!n[key]) fail(path, "missing field '" + key + "'");
  return n[key];
}

std::vector<double> doubles(const YAML::Node& n, const std::string& key, const std::string& path) {
  try {
    return need(n, key, path).as<std::vector<double>>();
  } catch (const YAML::Exception&) {
    fail(path, "field '" + key + "' is not a list of numbers");
  }
}

double number(const YAML::Node& n, const std::string& key, const std::string& path) {
  try {
    return need(n, key, path).as<double>();
  } catch (const YAML::Exception&) {
    fail(path, "field '" + key + "' is not a number");
  }
}

// 4x4 either as {rows, cols, data: [16]} (EuRoC) or as a list of 4 rows (Kalibr).
Mat4 matrix4(const YAML::Node& n, const std::string& key, const std::string& path) {
  const YAML::Node m = need(n, key, path);
  std::vector<double> v;
  try {
    if (m.IsMap()) {
      v = m["data"].as<std::vector<double>>();
    } else {
      for (const auto& row : m)
        for (double x : row.as<std::vector<double>>()) v.push_back(x);
    }
  } catch (const YAML::Exception&) {
    fail(path, "field '" + key + "' is not a 4x4 matrix");
  }
  if (v.size() != 16) fail(path, "field '" + key + "' must hold 16 numbers");
  for (double x : v)
    if (!std::isfinite(x)) fail(path, "field '" + key + "' holds a non-finite value (NaN or inf)");
  Mat4 T;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) T(r, c) = v[r * 4 + c];
  const Mat3 R = T.block<3, 3>(0, 0);
  if ((R * R.transpose() - Mat3::Identity()).norm() > 1e-4 || R.determinant() < 0)
    fail(path, "field '" + key + "' is not a rigid transform (rotation not orthonormal)");
  if ((T.block<1, 4>(3, 0) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9)
    fail(path, "field '" + key + "' is not a rigid transform (last row is not [0, 0, 0, 1])");
  return T;
}

// A noise density, random walk or rate: must be > 0 (0 or negative noise makes the IMU
// factors infinitely confident; a rate of 0 has no sample spacing).
double positive(const YAML::Node& n, const std::string& key, const std::string& path) {
  const double v = number(n, key, path);
  if (!(v > 0.0) || !std::isfinite(v))
    fail(path, "field '" + key + "' must be a positive number, got " + need(n, key, path).as<std::string>());
  return v;
}

// The two cameras must be distinct views: a zero baseline (cam1's pose equal to cam0's)
// makes stereo triangulation impossible.
void checkStereoBaseline(const SE3& T_b_c0, const SE3& T_b_c1, const std::string& path) {
  const double baseline = (T_b_c0.inverse() * T_b_c1).translation().norm();
  if (!(baseline > 1e-4))
    fail(path, "cam1's extrinsics put it at cam0's position (stereo baseline " +
                   std::to_string(baseline) + " m): the two cameras need distinct poses");
}

SE3 rigid(const Mat4& T) { return SE3(so3::normalize(T.block<3, 3>(0, 0)), Vec3(T.block<3, 1>(0, 3))); }

std::shared_ptr<const CameraModel> cameraFrom(const YAML::Node& n, const std::string& path,
                                              const std::string& dist_key) {
  const auto res = doubles(n, "resolution", path);
  if (res.size() != 2) fail(path, "field 'resolution' must be [width, height]");
  // Whole pixels in a sane range before the cast to int (9.7e20 was undefined behaviour,
  // found by fuzz_calibration).
  for (double v : res)
    if (!(v >= 1 && v <= 65535 && v == std::floor(v)))
      fail(path, "field 'resolution' must be two whole numbers of pixels in [1, 65535], got [" +
                     std::to_string(res[0]) + ", " + std::to_string(res[1]) + "]");
  const std::string model = need(n, "camera_model", path).as<std::string>();
  const std::string dist = need(n, "distortion_model", path).as<std::string>();
  try {
    return makeCamera(model, dist, static_cast<int>(res[0]), static_cast<int>(res[1]),
                      doubles(n, "intrinsics", path), doubles(n, dist_key, path));
  } catch (const std::invalid_argument& e) {
    fail(path, e.what());
  }
}

}  // namespace

StereoCalibration::StereoCalibration(std::shared_ptr<const CameraModel> cam0,
                                     std::shared_ptr<const CameraModel> cam1, const SE3& T_b_c0,
                                     const SE3& T_b_c1, double rate_hz)
    : cams_{std::move(cam0), std::move(cam1)}, T_b_c_{T_b_c0, T_b_c1}, rate_hz_(rate_hz) {}

Mat3 StereoCalibration::essential() const {
  // A point p_c0 = a z_l and p_c1 = b z_r with p_c0 = R p_c1 + t (T_c0_c1 = (R, t)).
  // Coplanarity of z_l, R z_r and t: z_l . (t x R z_r) = 0  =>  E = [t]x R.
  const SE3 T_c0_c1 = T_b_c_[0].inverse() * T_b_c_[1];
  return so3::hat(T_c0_c1.translation()) * T_c0_c1.rotation();
}

std::shared_ptr<const CameraModel> readEurocCameraYaml(const std::string& path, SE3* T_b_c,
                                                       double* rate_hz) {
  const YAML::Node n = loadYaml(path);
  if (n["sensor_type"] && n["sensor_type"].as<std::string>() != "camera")
    fail(path, "sensor_type is not 'camera'");
  auto cam = cameraFrom(n, path, "distortion_coefficients");
  if (T_b_c) *T_b_c = rigid(matrix4(n, "T_BS", path));
  if (rate_hz) *rate_hz = n["rate_hz"] ? positive(n, "rate_hz", path) : 20.0;
  return cam;
}

ImuCalibration readEurocImuYaml(const std::string& path) {
  const YAML::Node n = loadYaml(path);
  ImuCalibration imu;
  imu.gyro_noise_density = positive(n, "gyroscope_noise_density", path);
  imu.gyro_random_walk = positive(n, "gyroscope_random_walk", path);
  imu.accel_noise_density = positive(n, "accelerometer_noise_density", path);
  imu.accel_random_walk = positive(n, "accelerometer_random_walk", path);
  imu.rate_hz = n["rate_hz"] ? positive(n, "rate_hz", path) : 200.0;
  if (n["T_BS"]) imu.T_b_i = rigid(matrix4(n, "T_BS", path));
  return imu;
}

RigCalibration readEurocCalibration(const std::string& mav0_dir) {
  RigCalibration rig;
  SE3 T0, T1;
  double rate = 20.0;
  auto c0 = readEurocCameraYaml(mav0_dir + "/cam0/sensor.yaml", &T0, &rate);
  auto c1 = readEurocCameraYaml(mav0_dir + "/cam1/sensor.yaml", &T1);
  checkStereoBaseline(T0, T1, mav0_dir + "/cam1/sensor.yaml");
  rig.imu = readEurocImuYaml(mav0_dir + "/imu0/sensor.yaml");
  // Express camera extrinsics relative to the IMU: gvio's body frame is the IMU frame.
  const SE3 T_i_b = rig.imu.T_b_i.inverse();
  rig.stereo = StereoCalibration(c0, c1, T_i_b * T0, T_i_b * T1, rate);
  rig.imu.T_b_i = SE3();
  return rig;
}

StereoCalibration readKalibrCamchain(const std::string& path) {
  const YAML::Node n = loadYaml(path);
  std::shared_ptr<const CameraModel> cams[2];
  SE3 T_b_c[2];
  for (int i = 0; i < 2; ++i) {
    const std::string key = "cam" + std::to_string(i);
    if (!n[key]) fail(path, "missing camera '" + key + "'");
    const YAML::Node c = n[key];
    cams[i] = cameraFrom(c, path, "distortion_coeffs");
    if (c["T_imu_cam"]) {
      T_b_c[i] = rigid(matrix4(c, "T_imu_cam", path));
    } else if (c["T_cam_imu"]) {
      T_b_c[i] = rigid(matrix4(c, "T_cam_imu", path)).inverse();
    } else {
      fail(path, key + ": missing 'T_cam_imu' (or 'T_imu_cam')");
    }
  }
  checkStereoBaseline(T_b_c[0], T_b_c[1], path);
  return StereoCalibration(cams[0], cams[1], T_b_c[0], T_b_c[1]);
}

ImuCalibration readKalibrImu(const std::string& path) {
  const YAML::Node root = loadYaml(path);
  const YAML::Node n = root["imu0"] ? root["imu0"] : root;
  ImuCalibration imu;
  imu.gyro_noise_density = positive(n, "gyroscope_noise_density", path);
  imu.gyro_random_walk = positive(n, "gyroscope_random_walk", path);
  imu.accel_noise_density = positive(n, "accelerometer_noise_density", path);
  imu.accel_random_walk = positive(n, "accelerometer_random_walk", path);
  imu.rate_hz = n["update_rate"] ? positive(n, "update_rate", path) : 200.0;
  return imu;
}

namespace {
void writeT(std::ostream& o, const SE3& T) {
  const Mat4 M = T.matrix();
  o << "T_BS:\n  cols: 4\n  rows: 4\n  data: [";
  o << std::setprecision(12);
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      o << M(r, c);
      if (r * 4 + c < 15) o << ", ";
    }
    if (r < 3) o << "\n         ";
  }
  o << "]\n";
}
}  // namespace

void writeEurocCameraYaml(const std::string& path, const CameraModel& cam, const SE3& T_b_c,
                          double rate_hz, const std::string& comment) {
  std::ostringstream o;
  const auto p = cam.params();
  o << "%YAML:1.0\n# General sensor definitions.\nsensor_type: camera\ncomment: " << comment
    << "\n\n# Sensor extrinsics wrt. the body-frame.\n";
  writeT(o, T_b_c);
  o << "\n# Camera specific definitions.\nrate_hz: " << rate_hz << "\nresolution: [" << cam.width()
    << ", " << cam.height() << "]\n";
  o << std::setprecision(12);
  const bool kb = cam.type() == "kannala-brandt";
  const bool ds = cam.type() == "double-sphere";
  o << "camera_model: " << (ds ? "double-sphere" : "pinhole") << "\nintrinsics: [" << p[0]
    << ", " << p[1] << ", " << p[2] << ", " << p[3] << "] #fu, fv, cu, cv\n";
  o << "distortion_model: " << (ds ? "none" : kb ? "equidistant" : "radial-tangential") << "\n";
  o << "distortion_coefficients: [";
  for (size_t i = 4; i < p.size(); ++i) o << (i > 4 ? ", " : "") << p[i];
  o << "]" << (ds ? " # xi, alpha" : "") << "\n\n";
  writeFileAtomic(path, o.str());
}

void writeKalibrCamchain(const std::string& path, const StereoCalibration& stereo) {
  std::ostringstream o;
  o << std::setprecision(17);
  for (int i = 0; i < 2; ++i) {
    const CameraModel& cam = stereo.camera(i);
    const auto p = cam.params();
    o << "cam" << i << ":\n  T_cam_imu:\n";
    const Mat4 M = stereo.T_b_c(i).inverse().matrix();
    for (int r = 0; r < 4; ++r)
      o << "  - [" << M(r, 0) << ", " << M(r, 1) << ", " << M(r, 2) << ", " << M(r, 3) << "]\n";
    if (cam.type() == "double-sphere") {
      o << "  camera_model: ds\n  distortion_model: none\n  distortion_coeffs: []\n  intrinsics: [" << p[4]
        << ", " << p[5] << ", " << p[0] << ", " << p[1] << ", " << p[2] << ", " << p[3] << "]\n";
    } else {
      o << "  camera_model: pinhole\n  distortion_model: "
        << (cam.type() == "kannala-brandt" ? "equidistant" : "radtan") << "\n  distortion_coeffs: [" << p[4]
        << ", " << p[5] << ", " << p[6] << ", " << p[7] << "]\n  intrinsics: [" << p[0] << ", " << p[1] << ", "
        << p[2] << ", " << p[3] << "]\n";
    }
    o << "  resolution: [" << cam.width() << ", " << cam.height() << "]\n";
  }
  writeFileAtomic(path, o.str());
}

void writeKalibrImu(const std::string& path, const ImuCalibration& imu) {
  std::ostringstream o;
  o << std::setprecision(17) << "imu0:\n"
    << "  accelerometer_noise_density: " << imu.accel_noise_density << "\n"
    << "  accelerometer_random_walk: " << imu.accel_random_walk << "\n"
    << "  gyroscope_noise_density: " << imu.gyro_noise_density << "\n"
    << "  gyroscope_random_walk: " << imu.gyro_random_walk << "\n"
    << "  update_rate: " << imu.rate_hz << "\n";
  writeFileAtomic(path, o.str());
}

void writeEurocImuYaml(const std::string& path, const ImuCalibration& imu) {
  std::ostringstream o;
  o << "%YAML:1.0\n#Default imu sensor yaml file\nsensor_type: imu\ncomment: VI-Sensor IMU "
       "(ADIS16448)\n\n# Sensor extrinsics wrt. the body-frame.\n";
  writeT(o, imu.T_b_i);
  o << std::setprecision(6) << std::scientific;
  o << "rate_hz: " << static_cast<int>(imu.rate_hz) << "\n\n"
    << "# inertial sensor noise model parameters (static)\n"
    << "gyroscope_noise_density: " << imu.gyro_noise_density
    << "     # [ rad / s / sqrt(Hz) ]   ( gyro \"white noise\" )\n"
    << "gyroscope_random_walk: " << imu.gyro_random_walk
    << "       # [ rad / s^2 / sqrt(Hz) ] ( gyro bias diffusion )\n"
    << "accelerometer_noise_density: " << imu.accel_noise_density
    << "  # [ m / s^2 / sqrt(Hz) ]   ( accel \"white noise\" )\n"
    << "accelerometer_random_walk: " << imu.accel_random_walk
    << "    # [ m / s^3 / sqrt(Hz) ].  ( accel bias diffusion )\n\n";
  writeFileAtomic(path, o.str());
}

RigCalibration eurocRig() {
  Mat4 T0, T1;
  T0 << 0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975, 0.999557249008,
      0.0149672133247, 0.025715529948, -0.064676986768, -0.0257744366974, 0.00375618835797,
      0.999660727178, 0.00981073058949, 0.0, 0.0, 0.0, 1.0;
  T1 << 0.0125552670891, -0.999755099723, 0.0182237714554, -0.0198435579556, 0.999598781151,
      0.0130119051815, 0.0251588363115, 0.0453689425024, -0.0253898008918, 0.0179005838253,
      0.999517347078, 0.00786212447038, 0.0, 0.0, 0.0, 1.0;
  auto c0 = std::make_shared<PinholeRadtan>(
      752, 480, std::vector<double>{458.654, 457.296, 367.215, 248.375},
      std::vector<double>{-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05});
  auto c1 = std::make_shared<PinholeRadtan>(
      752, 480, std::vector<double>{457.587, 456.134, 379.999, 255.238},
      std::vector<double>{-0.28368365, 0.07451284, -0.00010473, -3.55590700e-05});
  RigCalibration rig;
  rig.stereo = StereoCalibration(c0, c1, rigid(T0), rigid(T1), 20.0);
  rig.imu = ImuCalibration{};
  return rig;
}

}  // namespace gvio

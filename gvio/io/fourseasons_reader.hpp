#pragma once
// 4Seasons (Wenzel et al., GCPR 2020) recording reader. A recording folder holds
//   times.txt            "frame_id(ns) t(s) exposure(ms)", may list more frames than images
//   imu.txt              "t(ns) wx wy wz ax ay az" (gyro first), 2000 Hz, '#' comments
//   GNSSPoses.txt        "t(ns),tx,ty,tz,qx,qy,qz,qw,scale,fusion_quality,..." keyframes only:
//                        T_world_cam0 (camToWorld) in the SLAM world; translation x scale
//   undistorted_images/cam0|cam1/<ns>.png   rectified pinhole 800x400 (the distribution)
//   distorted_images/cam0|cam1/<ns>.png     raw fisheye (optional download)
// and the calibration/ folder (downloaded separately; found inside the recording, beside it,
// or given): undistorted_calib_{0,1}.txt ("Pinhole fx fy cx cy 0 0 0 0" / "w h" / ...),
// undistorted_calib_stereo.txt (4x4 T_cam1_cam0 of the rectified pair) and camchain.yaml
// (Kalibr, raw KB4 cameras and T_cam_imu). The rectified rig uses the raw cam0 T_cam_imu,
// as DM-VIO and the 4Seasons ORB-SLAM3 config do. Ground truth is converted to the body
// (IMU) frame, T_w_imu = T_w_cam0 T_cam0_imu, and written as a TUM file for evaluation.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "gvio/io/dataset.hpp"
#include "gvio/io/trajectory_io.hpp"
#include "gvio/io/warning_tally.hpp"

namespace gvio {

struct FourSeasonsOptions {
  std::string calibration_dir;  // "" = <rec>/calibration, <rec>/../calibration (or Calibration)
  bool distorted = false;       // raw fisheye images + camchain KB4 instead of rectified
  double stereo_tolerance_s = 1e-3;
  size_t max_frames = 0;
  ImuCalibration imu;  // 4Seasons publishes no IMU noise model: the preset's values
};

class FourSeasonsReader final : public DatasetReader {
 public:
  explicit FourSeasonsReader(const std::string& recording, const FourSeasonsOptions& options = {});
  ~FourSeasonsReader() override;

  bool next(DatasetEvent* event) override;
  const RigCalibration& calibration() const override { return calib_; }
  size_t numFrames() const override { return frames_.size(); }
  std::optional<std::string> groundTruthPath() const override { return gt_file_; }
  std::vector<std::string> warnings() const override;
  std::string name() const override { return name_; }

  const std::vector<StampedPose>& groundTruth() const { return gt_; }
  size_t numImuSamples() const { return imu_.size(); }
  const std::string& calibrationDir() const { return calib_dir_; }

 private:
  struct Frame {
    TimeNs t;
    std::string left, right;
  };
  void readCalibration();
  void readTimes();
  void readImu();
  void readGroundTruth();
  void warn(const std::string& kind, const std::string& example);

  FourSeasonsOptions opt_;
  std::string dir_, name_, calib_dir_, image_dir_;
  RigCalibration calib_;
  SE3 T_c0_i_;  // raw cam0 from IMU (camchain T_cam_imu)
  std::vector<Frame> frames_;
  std::vector<ImuSample> imu_;
  std::vector<StampedPose> gt_;
  std::optional<std::string> gt_file_;
  size_t next_imu_ = 0, next_frame_ = 0, imu_end_ = 0;
  WarningTally warnings_;
};

}  // namespace gvio

#include "gvio/io/trajectory_io.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>

namespace gvio {
namespace {

namespace fs = std::filesystem;

const std::string kShared = std::string(GVIO_SHARED_DIR) + "/fixtures";

class TrajectoryIo : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("gvio_traj_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string file(const std::string& name, const std::string& content = "") {
    const std::string p = (dir_ / name).string();
    if (!content.empty()) std::ofstream(p) << content;
    return p;
  }
  std::string errorOf(const std::function<void()>& f) {
    try {
      f();
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
};

std::vector<GroundTruthState> randomStates(int n) {
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<GroundTruthState> out;
  for (int i = 0; i < n; ++i) {
    GroundTruthState s;
    s.t = 1403715273262142976LL + i * 5000001LL;
    s.T_w_b = SE3(Quat(g(rng), g(rng), g(rng), g(rng)).normalized(), Vec3(g(rng), g(rng), g(rng)));
    s.v_w = Vec3(g(rng), g(rng), g(rng));
    s.b_g = 0.01 * Vec3(g(rng), g(rng), g(rng));
    s.b_a = 0.1 * Vec3(g(rng), g(rng), g(rng));
    out.push_back(s);
  }
  return out;
}

double rotDiff(const SE3& a, const SE3& b) { return a.so3().angularDistance(b.so3()); }

TEST_F(TrajectoryIo, TumRoundTripIsNanosecondExact) {
  std::vector<StampedPose> poses;
  for (const auto& s : randomStates(50)) poses.push_back({s.t, s.T_w_b});
  const std::string p = file("traj.txt");
  writeTumTrajectory(p, poses, {"partial: false", "written by a test"});
  EXPECT_FALSE(fs::exists(p + ".tmp"));
  std::ifstream in(p);
  std::string first, second, third;
  std::getline(in, first);
  std::getline(in, second);
  std::getline(in, third);
  EXPECT_EQ(first, "# partial: false");
  EXPECT_EQ(third.substr(0, third.find(' ')), "1403715273.262142976");
  EXPECT_EQ(detectTrajectoryFormat(p), TrajectoryFormat::kTum);
  const auto back = readTrajectory(p);
  ASSERT_EQ(back.size(), poses.size());
  for (size_t i = 0; i < poses.size(); ++i) {
    EXPECT_EQ(back[i].t, poses[i].t);
    EXPECT_LT((back[i].T_w_b.translation() - poses[i].T_w_b.translation()).norm(), 2e-9);
    EXPECT_LT(rotDiff(back[i].T_w_b, poses[i].T_w_b), 1e-8);
  }
}

TEST_F(TrajectoryIo, EurocRoundTripWithExactHeader) {
  const auto states = randomStates(30);
  const std::string p = file("gt.csv");
  writeEurocGroundTruth(p, states);
  std::ifstream in(p);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header,
            "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], "
            "q_RS_y [], q_RS_z [], v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], "
            "b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], b_w_RS_S_z [rad s^-1], "
            "b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]");
  EXPECT_EQ(detectTrajectoryFormat(p), TrajectoryFormat::kEurocCsv);
  const auto back = readEurocGroundTruth(p);
  ASSERT_EQ(back.size(), states.size());
  for (size_t i = 0; i < states.size(); ++i) {
    EXPECT_EQ(back[i].t, states[i].t);
    EXPECT_LT((back[i].T_w_b.translation() - states[i].T_w_b.translation()).norm(), 2e-9);
    EXPECT_LT(rotDiff(back[i].T_w_b, states[i].T_w_b), 1e-8);
    EXPECT_LT((back[i].v_w - states[i].v_w).norm(), 2e-9);
    EXPECT_LT((back[i].b_g - states[i].b_g).norm(), 2e-9);
    EXPECT_LT((back[i].b_a - states[i].b_a).norm(), 2e-9);
  }
  // The generic reader gives the same poses.
  const auto poses = readTrajectory(p);
  ASSERT_EQ(poses.size(), states.size());
  EXPECT_EQ(poses[3].t, states[3].t);
}

TEST_F(TrajectoryIo, ReadsTheFixtureGroundTruthCsv) {
  const std::string p = kShared + "/euroc/V1_01_static95/mav0/state_groundtruth_estimate0/data.csv";
  EXPECT_EQ(detectTrajectoryFormat(p), TrajectoryFormat::kEurocCsv);
  const auto gt = readEurocGroundTruth(p);
  ASSERT_EQ(gt.size(), 2895u);
  EXPECT_EQ(gt[0].t, 1403715273262142976LL);
  EXPECT_NEAR(gt[0].T_w_b.translation().x(), 0.878895, 1e-12);
  // q = (w, x, y, z) = (0.069433, -0.824237, -0.106942, -0.551702), normalized on read.
  const Quat q0 = Quat(0.069433, -0.824237, -0.106942, -0.551702).normalized();
  EXPECT_NEAR(gt[0].T_w_b.so3().w(), q0.w(), 1e-12);
  EXPECT_NEAR(gt[0].T_w_b.so3().x(), q0.x(), 1e-12);
  EXPECT_NEAR(gt[0].b_g.z(), 0.0770299, 1e-12);
  EXPECT_NEAR(gt[0].b_a.x(), -0.0180115, 1e-12);
  EXPECT_NEAR(gt[0].v_w.z(), -0.00231615, 1e-12);
}

TEST_F(TrajectoryIo, ReadsTheFixtureTumFiles) {
  const auto gt = readTrajectory(kShared + "/eval/tum_fr2_desk/fr2_desk_groundtruth.txt");
  EXPECT_EQ(gt.size(), 20957u);
  EXPECT_EQ(gt[0].t, 1311868163869700000LL);  // "1311868163.8697", exact
  EXPECT_NEAR(gt[0].T_w_b.translation().y(), -1.4217, 1e-12);
  const auto euroc = readTrajectory(kShared + "/euroc-gt/V1_01_easy.txt");
  EXPECT_GT(euroc.size(), 1000u);
}

TEST_F(TrajectoryIo, EurocPoseOnlyCsvReads) {
  const std::string p = file("pq.csv",
                             "#timestamp [ns],p_x,p_y,p_z,q_w,q_x,q_y,q_z\n"
                             "100,1,2,3,1,0,0,0\n"
                             "200, 1.5, 2, 3, 0, 1, 0, 0\n");
  EXPECT_EQ(detectTrajectoryFormat(p), TrajectoryFormat::kEurocCsv);
  const auto gt = readEurocGroundTruth(p);
  ASSERT_EQ(gt.size(), 2u);
  EXPECT_EQ(gt[1].t, 200);
  EXPECT_DOUBLE_EQ(gt[1].T_w_b.translation().x(), 1.5);
  EXPECT_DOUBLE_EQ(gt[1].T_w_b.so3().x(), 1.0);
  EXPECT_EQ(gt[1].v_w, Vec3::Zero());
}

TEST_F(TrajectoryIo, TumWrongFieldCountNamesFileAndLine) {
  const std::string p = file("bad.txt", "# c\n1.0 0 0 0 0 0 0 1\n2.0 0 0 0 0 0 1\n");
  const std::string msg = errorOf([&] { readTumTrajectory(p); });
  EXPECT_NE(msg.find(p + ":3: expected 8 fields"), std::string::npos) << msg;
}

TEST_F(TrajectoryIo, TumNonNumericNamesFileAndLine) {
  const std::string p = file("bad.txt", "1.0 0 0 0 0 0 0 1\n2.0 0 0 x 0 0 0 1\n");
  const std::string msg = errorOf([&] { readTrajectory(p); });
  EXPECT_NE(msg.find(p + ":2: field 4 'x' is not a number"), std::string::npos) << msg;
}

TEST_F(TrajectoryIo, TumBadTimestampAndNanAndZeroQuaternion) {
  const std::string a = file("a.txt", "1.0.0 0 0 0 0 0 0 1\n");
  EXPECT_NE(errorOf([&] { readTumTrajectory(a); }).find(a + ":1: timestamp"), std::string::npos);
  const std::string b = file("b.txt", "1.0 0 nan 0 0 0 0 1\n");
  EXPECT_NE(errorOf([&] { readTumTrajectory(b); }).find(b + ":1: field 3 is not finite"),
            std::string::npos);
  const std::string c = file("c.txt", "1.0 0 0 0 0 0 0 0\n");
  EXPECT_NE(errorOf([&] { readTumTrajectory(c); }).find(c + ":1: quaternion has zero norm"),
            std::string::npos);
}

TEST_F(TrajectoryIo, EurocMalformedRowsNameFileAndLine) {
  const std::string a = file("a.csv", "#timestamp,x\n100,1,2,3,1,0,0,0\n200,1,2,3,1,0,0\n");
  EXPECT_NE(errorOf([&] { readEurocGroundTruth(a); }).find(a + ":3: expected 8 columns"),
            std::string::npos);
  const std::string b = file("b.csv", "#t\n1.5,1,2,3,1,0,0,0\n");
  EXPECT_NE(errorOf([&] { readEurocGroundTruth(b); }).find(b + ":2: timestamp '1.5'"),
            std::string::npos);
  const std::string c = file("c.csv", "#t\n100,1,2,3,1,0\n");
  EXPECT_NE(errorOf([&] { readEurocGroundTruth(c); }).find(c + ":2: expected 8, 11, 14 or 17"),
            std::string::npos);
  const std::string d = file("d.csv", "#t\n100,1,2,3,1,0,0,zz\n");
  EXPECT_NE(errorOf([&] { readEurocGroundTruth(d); }).find(d + ":2: field 8 'zz'"),
            std::string::npos);
}

TEST_F(TrajectoryIo, MissingAndEmptyFiles) {
  EXPECT_NE(errorOf([&] { readTrajectory((dir_ / "none.txt").string()); }).find("cannot open"),
            std::string::npos);
  const std::string e = file("empty.txt", "# only a comment\n\n");
  EXPECT_NE(errorOf([&] { readTrajectory(e); }).find("empty trajectory file"), std::string::npos);
  EXPECT_NE(errorOf([&] { writeTumTrajectory("/nonexistent/dir/t.txt", {}); }).find("cannot open"),
            std::string::npos);
}

}  // namespace
}  // namespace gvio

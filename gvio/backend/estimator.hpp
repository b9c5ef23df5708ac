#pragma once
// Sliding-window stereo-inertial estimator (paper eq. 11): IMU preintegration factors between
// consecutive states, covariance-weighted stereo reprojection factors under a Cauchy loss,
// and a marginalization prior with first-estimate Jacobians. Solved by Levenberg-Marquardt on
// the manifold with the landmarks Schur-eliminated first: gvio's own WindowSolver by default
// (backend.solver.engine = gvio), or Ceres (engine = ceres) for comparison.
//
// Files: estimator.cpp (frame intake, state access, status), estimator_init.cpp
// (initialization, zero-velocity test), estimator_window.cpp (keyframe policy, landmark
// creation, window maintenance), estimator_residuals.cpp (residual assembly and the solve),
// estimator_marginalization.cpp (marginalization prior).
//
// Window: the `num_recent` newest frames plus up to `max_keyframes` older keyframes, every
// state (T_w_b, v_w, b_g, b_a) chained to the next by an IMU factor. A recent frame that is
// not a keyframe is dropped when it leaves the recent set (its visual factors removed, its
// IMU interval merged into the next one's); when there are too many keyframes the oldest is
// marginalized with the landmarks it hosts. Landmarks are created in keyframes only, by
// stereo triangulation, as inverse depth along the left-camera bearing.
//
// Sequential use: addImu() for every sample up to a frame's time, then addFrame().
#include <array>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "gvio/backend/backend_config.hpp"
#include "gvio/backend/preintegration.hpp"
#include "gvio/core/calibration.hpp"
#include "gvio/core/measurements.hpp"
#include "gvio/core/timer.hpp"

namespace ceres {
class Problem;
class CostFunction;
class Manifold;
class LossFunction;
}  // namespace ceres

namespace gvio {

struct VisualTerm;
struct DensePrior;
struct WindowSolverWorkspace;
class WindowSolver;

struct State {
  TimeNs t = 0;
  SE3 T_w_b;
  Vec3 v_w = Vec3::Zero();
  Vec3 b_g = Vec3::Zero();
  Vec3 b_a = Vec3::Zero();
  bool valid = false;
};

enum class EstimatorStatus { kUninitialized, kTracking, kLost, kDiverged };
const char* toString(EstimatorStatus s);

struct BackendStats {
  long frames = 0;
  int num_states = 0;
  int num_keyframes = 0;
  int num_landmarks = 0;
  int num_visual_factors = 0;
  int num_imu_factors = 0;
  int prior_dim = 0;  // tangent dimension of the marginalization prior
  int prior_rank = 0;
  double prior_condition = 0.0;  // largest / smallest eigenvalue of the prior's Hessian
  double prior_max_condition = 0.0;
  long outliers_dropped = 0;   // observations removed by the chi-square test
  long landmarks_dropped = 0;  // landmarks removed (behind a camera, bad depth, no support)
  long marginalizations = 0;
  long frames_dropped = 0;
  long reintegrations = 0;
  int last_iterations = 0;
  double last_final_cost = 0.0;
  std::string init_method;      // "standstill" | "moving" | "given" | ""
  TimeNs init_time = 0;         // frame time at which initialization succeeded
  double init_data_s = 0.0;     // IMU/visual data consumed before initialization (s)
  double marg_max_shift = 0.0;  // debug_check_marginalization: largest pose shift (tangent)
  // Zero-velocity test (backend.zupt.*): run on every frame, also with zupt.enabled false.
  bool last_static = false;          // the newest frame passed it (zero-motion factor if enabled)
  long static_frames = 0;            // frames that passed it (since the last reset)
  long static_speed_violations = 0;  // static frames solved faster than zupt.max_static_speed
  double max_static_speed = 0.0;     // largest solved speed of a static frame (m/s)
};

class Estimator {
 public:
  Estimator(const RigCalibration& rig, const BackendConfig& cfg);
  ~Estimator();
  Estimator(const Estimator&) = delete;
  Estimator& operator=(const Estimator&) = delete;

  void addImu(const ImuSample& s);
  // Processes one frame; returns its state (valid == false before initialization or when
  // the frame could not be processed, e.g. missing IMU data).
  State addFrame(const FrameObservations& obs);

  bool initialized() const { return initialized_; }
  EstimatorStatus status() const { return status_; }
  // Forgets everything (window, landmarks, prior, buffers) but keeps configuration/timers.
  void reset();
  // Skips the initializer: the next frame starts the window at `s` (t is ignored), with the
  // configured initial prior. For tests with known truth and for re-localization.
  void initializeWith(const State& s);
  // Recovery that keeps the world frame: forgets the window, landmarks and prior like reset(),
  // but keeps the IMU samples and the newest state; the next frame starts a new window at that
  // state propagated by the IMU to the frame's time (init method "continued"), with the
  // configured initial prior. False, and nothing changed, without a valid finite newest state.
  bool restartFromLatest();

  // The camera-IMU time offset (s, Kalibr's t_imu = t_cam + offset): the window's estimate
  // when backend.time_offset.estimate, else the configured initial value.
  double timeOffset() const { return td_.x; }
  // The right camera's trigger delay after the left (s; 0 unless estimated).
  double rightTriggerOffset() const { return dtr_.x; }

  const BackendStats& stats() const { return stats_; }
  const TimerRegistry& timers() const { return timers_; }
  const BackendConfig& config() const { return cfg_; }
  std::vector<State> windowStates() const;
  State latestState() const;
  // The window's landmarks in the world frame (id, position): those with a positive finite
  // inverse depth observed by at least `min_frames` frames of the window (a landmark seen
  // only by its host's stereo pair has the depth of one disparity); for the run's sparse map
  // (landmarks.ply) and the report's 3D view.
  std::vector<std::pair<int64_t, Vec3>> landmarkPositions(int min_frames = 1) const;
  // 6x6 covariance of the latest pose in the tangent (dt_w, dphi_b), R = R_est Exp(dphi),
  // from the window's Gauss-Newton Hessian at the current estimate (robustified Jacobians,
  // landmarks Schur-eliminated, prior included). Computed on demand: with the gvio engine by
  // WindowSolver::marginalCovariance (one linearization and one Cholesky), with Ceres by its
  // Jacobian and a dense inverse (~10 ms for 25 states). False when unavailable (not
  // initialized, singular).
  bool latestPoseCovariance(Eigen::Matrix<double, 6, 6>* cov);
  // The same through Ceres whatever the engine (the reference of the fast path's test).
  bool poseCovarianceCeres(Eigen::Matrix<double, 6, 6>* cov);

  struct FrameState;
  struct Landmark;
  struct Prior;
  struct MargProblem;

 private:
  bool tryInitialize(const FrameObservations& obs);
  void startWindow(const FrameObservations& obs, const State& s);
  std::shared_ptr<ImuPreintegrator> preintegrate(TimeNs t0, TimeNs t1, const Vec3& bg,
                                                 const Vec3& ba) const;
  // `from` moved by a preintegrated interval (Forster eq. 33; biases kept).
  State predict(const State& from, const ImuPreintegrator& preint) const;
  bool isKeyframe(const FrameState& f) const;
  bool detectStatic(const FrameState& cur) const;
  void recordStatic(const FrameState& cur);
  void addObservations(FrameState* f, const FrameObservations& obs);
  void createLandmarks(FrameState* f);
  // Bounds of one solve: the configured ones (solve()), or tighter for the marginalization
  // check (converge_fully: tolerances near zero). Passed down, so cfg_ stays as configured.
  struct SolveLimits {  // no defaults of its own: they are the configuration's
    int max_iterations;
    double max_time_s;
    bool converge_fully;
  };
  void solve();
  void solve(const SolveLimits& lim);
  void solveWindow(const SolveLimits& lim);  // with WindowSolver (backend.solver.engine = gvio)
  void fillWindowSolver(WindowSolver* ws, std::vector<std::unique_ptr<ceres::CostFunction>>* owned);
  void solveCeres(const SolveLimits& lim);  // with Ceres (backend.solver.engine = ceres)
  // Every residual block of the window (prior, IMU, bias walk, zero motion, visual), handed to
  // `add` with its loss (nullptr unless with_loss, visual only) and parameter blocks; `add`
  // takes ownership of the cost. One list for both solver engines.
  using ResidualSink =
      std::function<void(ceres::CostFunction*, ceres::LossFunction*, const std::vector<double*>&)>;
  void forEachResidual(bool with_loss, const ResidualSink& add);
  void buildProblem(ceres::Problem* problem, bool with_loss);
  void rejectOutliers();
  void reintegrateIfNeeded();
  void maintainWindow();
  void checkMarginalization();
  void dropFrame(size_t index);
  // Marginalization of the oldest keyframe (estimator_marginalization.cpp): collect the
  // variables and factors, linearize them at the first estimates, Schur-complement the
  // state and its landmarks away, install the prior.
  void marginalizeOldest();
  void addMargVar(MargProblem* mp, double* ptr, FrameState* frame, bool is_pose, int ambient) const;
  std::vector<int64_t> collectMargProblem(MargProblem* mp);
  void linearizeMargFactor(const MargProblem& mp, size_t factor, std::vector<Eigen::MatrixXd>* Jt,
                           Eigen::VectorXd* r0) const;
  void installPrior(MargProblem* mp, const DensePrior& dp);
  void updateStatus(const FrameState& latest);
  void updateStats();
  void pruneImu();
  State toState(const FrameState& f) const;
  std::vector<VisualTerm> visualTerms(const Landmark& lm) const;
  // The visual factor of term v of lm (with the time offset when it is estimated) and its
  // parameter blocks.
  ceres::CostFunction* makeVisualCost(Landmark& lm, const VisualTerm& v) const;
  std::vector<double*> visualParams(Landmark& lm, const VisualTerm& v);
  // Velocity of an observation (px/s) and of a landmark's host bearing (1/s) as linear
  // functions of the time offset: v(td) = v0 + td v1.
  void imageVelocity(const FeatureObservation& o, bool right, Vec2* v0, Vec2* v1) const;
  void bearingVelocity(const Landmark& lm, Vec3* f0, Vec3* f1) const;

  RigCalibration rig_;
  ImuCalibration imu_calib_;  // noise scaled by cfg_.imu_noise_scale
  BackendConfig cfg_;
  Vec3 g_w_;
  std::unique_ptr<ceres::Manifold> pose_manifold_;
  std::unique_ptr<ceres::LossFunction> loss_;
  std::unique_ptr<WindowSolverWorkspace> solver_ws_;  // WindowSolver's scratch, reused

  std::vector<ImuSample> imu_;
  std::deque<FrameObservations> init_frames_;
  std::optional<State> given_init_;
  bool propagate_given_ = false;  // given_init_ is a past state: propagate it to the frame
  bool initialized_ = false;
  EstimatorStatus status_ = EstimatorStatus::kUninitialized;
  int lost_count_ = 0;
  TimeNs first_data_t_ = -1;

  std::deque<std::unique_ptr<FrameState>> window_;
  std::unordered_map<int64_t, Landmark> landmarks_;
  std::unique_ptr<Prior> prior_;
  // Scalar calibration states of the window: the camera-IMU time offset td (when
  // cfg_.time_offset_estimate) and the right camera's trigger delay dtr (also
  // cfg_.time_offset_estimate_right), each with its first estimate once it enters a prior.
  struct ScalarState {
    double x = 0.0;
    bool has_fej = false;
    double fej = 0.0;
  };
  ScalarState td_, dtr_;
  double frame_dt_ = 0.05;  // smoothed interval between frames (s), for imageVelocity()
  ScalarState* scalarState(const double* p) {
    return p == &td_.x ? &td_ : p == &dtr_.x ? &dtr_ : nullptr;
  }
  const ScalarState* scalarState(const double* p) const {
    return p == &td_.x ? &td_ : p == &dtr_.x ? &dtr_ : nullptr;
  }
  bool estimatesRightOffset() const {
    return cfg_.time_offset_estimate && cfg_.time_offset_estimate_right;
  }

  BackendStats stats_;
  TimerRegistry timers_;
};

}  // namespace gvio

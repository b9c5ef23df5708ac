#include "gvio/mapping/map_experiment.hpp"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <stdexcept>

#include "gvio/io/euroc_reader.hpp"
#include "gvio/mapping/gaussian_ply.hpp"
#include "gvio/mapping/image_metrics.hpp"
#include "gvio/mapping/splat_renderer.hpp"

namespace gvio {
namespace {

namespace fs = std::filesystem;

// Yields the dataset's stereo frames whose index is in `wanted`, in order.
template <class F>
void forFrames(const std::string& dataset, const std::set<int>& wanted, int max_frames, F&& f) {
  EurocReaderOptions ro;
  ro.max_frames = max_frames > 0 ? static_cast<size_t>(max_frames) : 0;
  EurocReader reader(dataset, ro);
  DatasetEvent ev;
  const int last = wanted.empty() ? -1 : *wanted.rbegin();
  while (reader.next(&ev)) {
    if (ev.type != DatasetEvent::Type::kFrame) continue;
    if (wanted.count(ev.frame.index)) f(ev.frame, reader.calibration().stereo);
    if (ev.frame.index >= last) break;
  }
}

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

cv::Mat sideBySide(const cv::Mat& render, const cv::Mat& real) {
  cv::Mat r8, diff8;
  render.convertTo(r8, CV_8U, 255.0);
  cv::absdiff(r8, real, diff8);
  cv::Mat out;
  cv::hconcat(std::vector<cv::Mat>{r8, real, diff8}, out);
  return out;
}

}  // namespace

RenderScores renderAndScore(const std::vector<Gaussian>& gaussians, const std::string& dataset,
                            const std::vector<StampedPose>& trajectory,
                            const std::vector<int>& frames, const MappingConfig& cfg,
                            const std::string& out_dir, std::vector<std::string>* warnings) {
  RenderScores rs;
  const SplatRenderer renderer(cfg);
  if (!out_dir.empty()) fs::create_directories(out_dir);
  forFrames(dataset, std::set<int>(frames.begin(), frames.end()), 0,
            [&](const StereoFrame& f, const StereoCalibration& calib) {
              SE3 T_w_b;
              if (!interpolatePose(trajectory, f.t, &T_w_b)) {
                if (warnings)
                  warnings->push_back("frame " + std::to_string(f.index) +
                                      ": no pose in the trajectory, not rendered");
                return;
              }
              const auto t0 = std::chrono::steady_clock::now();
              const RenderResult r =
                  renderer.render(gaussians, calib.camera(0), T_w_b * calib.T_b_c(0));
              FrameScore s;
              s.render_ms = msSince(t0);
              s.frame = f.index;
              s.t = f.t;
              s.psnr = psnr(r.image, f.left);
              s.ssim = ssim(r.image, f.left);
              const cv::Mat covered = r.alpha >= 0.5f;
              s.covered = cv::countNonZero(covered) / static_cast<double>(covered.total());
              s.psnr_covered = s.covered > 0.0 ? psnr(r.image, f.left, covered) : 0.0;
              rs.frames.push_back(s);
              if (!out_dir.empty()) {
                const std::string p =
                    (fs::path(out_dir) / ("render_" + std::to_string(f.index) + ".png")).string();
                if (!cv::imwrite(p, sideBySide(r.image, f.left)))
                  throw std::runtime_error(p + ": cannot write");
              }
            });
  for (const FrameScore& s : rs.frames) {
    rs.mean_psnr += s.psnr / rs.frames.size();
    rs.mean_ssim += s.ssim / rs.frames.size();
    rs.mean_psnr_covered += s.psnr_covered / rs.frames.size();
    rs.mean_covered += s.covered / rs.frames.size();
    rs.mean_render_ms += s.render_ms / rs.frames.size();
  }
  return rs;
}

namespace {

std::vector<int> heldOutFrames(int n, int k, int max_eval) {
  std::vector<int> all;
  for (int kf = 0; kf + k / 2 < n && k >= 2; kf += k)
    if (kf + k < n) all.push_back(kf + k / 2);  // between two keyframes: interpolation
  if (max_eval <= 0 || static_cast<int>(all.size()) <= max_eval) return all;
  std::vector<int> out;
  for (int i = 0; i < max_eval; ++i) out.push_back(all[(i * all.size()) / max_eval]);
  return out;
}

// Refines a copy of the mode's Gaussians once per parameter set, writes and scores each.
void scoreRefinements(const MapExperimentOptions& o, const std::vector<Gaussian>& gs,
                      const std::vector<RefineView>& views, const std::vector<Mat3>& prior,
                      const std::vector<std::string>& params, const std::string& dir,
                      const std::vector<StampedPose>& traj, ModeScore* ms,
                      MapExperimentResult* res) {
  for (const std::string& p : params) {
    MappingConfig rc = o.mapping;
    rc.photometric_params = p;
    RefinedScore rs;
    rs.params = p;
    std::vector<Gaussian> refined = gs;
    rs.refine = refinePhotometric(&refined, views, rc, prior.empty() ? nullptr : &prior);
    std::string rdir;
    if (!dir.empty()) {
      rdir = (fs::path(dir) / (params.size() == 1 ? "refined" : "refined_" + p)).string();
      fs::create_directories(rdir);
      writeGaussianPly((fs::path(rdir) / "map.ply").string(), refined);
    }
    rs.render =
        renderAndScore(refined, o.dataset, traj, res->eval_frames, rc, rdir, &res->warnings);
    ms->refined.push_back(std::move(rs));
  }
}

// Scores one covariance mode's map: writes it, renders the held-out frames, refines it
// photometrically and compares it with the true depth.
ModeScore scoreMode(const MapExperimentOptions& o, const std::string& mode, const GaussianMap& map,
                    const std::vector<StampedPose>& traj, const std::vector<RefineView>& views,
                    const std::map<int, FrameTruth>& truth, const CameraModel& cam0,
                    const std::vector<double>& d2, const std::vector<double>& e2,
                    MapExperimentResult* res) {
  ModeScore ms;
  ms.mode = mode;
  std::vector<Gaussian> gs = map.gaussians();
  if (map.mode() == CovarianceMode::kIsotropic)
    for (Gaussian& g : gs) g.scale = Vec3::Constant(res->isotropic_scale_m);
  ms.gaussians = gs.size();
  const std::string dir = o.out_dir.empty() ? "" : (fs::path(o.out_dir) / ms.mode).string();
  if (!dir.empty()) {
    fs::create_directories(dir);
    writeGaussianPly((fs::path(dir) / "map.ply").string(), gs);
  }
  ms.render = renderAndScore(gs, o.dataset, traj, res->eval_frames, o.mapping, dir, &res->warnings);
  if (o.mapping.photometric_iters > 0 && !views.empty()) {
    // The means' prior: the propagated covariance (uncertainty), the drawn spheres (baselines).
    std::vector<Mat3> prior;
    if (map.mode() == CovarianceMode::kUncertainty) prior = map.meanCovariances();
    std::vector<std::string> params = o.refine_params;
    if (params.empty()) params.push_back(o.mapping.photometric_params);
    scoreRefinements(o, gs, views, prior, params, dir, traj, &ms, res);
  }
  if (res->has_truth) {
    ms.surface = surfaceError(map, truth, cam0);
    if (map.mode() == CovarianceMode::kUncertainty) {
      ms.coverage = coverageFromSquaredDistances(d2);
    } else if (map.mode() == CovarianceMode::kIsotropic) {
      // The spheres read as covariances: sigma = their fixed scale.
      std::vector<double> iso = e2;
      for (double& x : iso) x /= res->isotropic_scale_m * res->isotropic_scale_m;
      ms.coverage = coverageFromSquaredDistances(iso);
    }
  }
  return ms;
}

}  // namespace

MapExperimentResult runMapExperiment(const MapExperimentOptions& o) {
  MapExperimentResult res;
  EurocReaderOptions ro;
  ro.max_frames = o.max_frames > 0 ? static_cast<size_t>(o.max_frames) : 0;
  const EurocReader probe(o.dataset, ro);
  std::string traj_path = o.trajectory;
  if (traj_path.empty()) {
    if (!probe.groundTruthPath())
      throw std::runtime_error(o.dataset + ": no ground truth; pass a trajectory");
    traj_path = *probe.groundTruthPath();
  }
  const std::vector<StampedPose> traj = readTrajectory(traj_path);
  const int n = static_cast<int>(probe.numFrames());
  const int k = std::max(o.keyframe_every, 1);
  std::set<int> keyframes;
  for (int i = 0; i < n; i += k) keyframes.insert(i);
  res.eval_frames = heldOutFrames(n, k, o.max_eval_frames);

  MappingConfig base = o.mapping;
  base.covariance_mode = "uncertainty";
  GaussianMapper mapper(base, o.frontend, probe.calibration().stereo);
  std::vector<GaussianMap> maps;
  for (const std::string& m : o.modes) {
    MappingConfig c = o.mapping;
    c.covariance_mode = m;
    maps.emplace_back(c);
  }
  std::vector<RefineView> views;  // the keyframes' left images, for the refinement
  std::map<int, FrameTruth> truth;
  std::vector<double> d2, e2, footprints;
  const CameraModel& cam0 = probe.calibration().stereo.camera(0);
  forFrames(o.dataset, keyframes, o.max_frames,
            [&](const StereoFrame& f, const StereoCalibration&) {
              SE3 T_w_b;
              if (!interpolatePose(traj, f.t, &T_w_b)) {
                res.warnings.push_back("keyframe " + std::to_string(f.index) + ": no pose");
                return;
              }
              const KeyframePoints kf = mapper.triangulateKeyframe(f, T_w_b);
              ++res.keyframes;
              res.points += kf.samples.size();
              res.verify += kf.verify;
              res.triangulation += kf.triangulation;
              for (GaussianMap& m : maps) GaussianMapper::fuseInto(kf, &m);
              for (const MapSample& s : kf.samples) footprints.push_back(s.footprint_m);
              if (o.mapping.photometric_iters > 0)
                views.push_back(RefineView{f.left.clone(), &cam0, kf.T_w_c0});
              if (!o.truth_depth) return;
              cv::Mat depth = o.truth_depth(f.t);
              if (depth.empty()) return;
              appendCoverageTerms(kf, depth, cam0, &d2, &e2);
              truth[f.index] = FrameTruth{kf.T_w_c0, depth};
            });
  res.has_truth = !truth.empty();
  const TimerRegistry& tm = mapper.timers();
  if (res.keyframes > 0)
    res.mean_keyframe_ms =
        tm.get("mapping.dense_stereo").mean_ms + tm.get("mapping.triangulate").mean_ms;
  res.isotropic_scale_m = o.isotropic_scale_m;
  if (res.isotropic_scale_m <= 0.0 && !footprints.empty()) {
    std::nth_element(footprints.begin(), footprints.begin() + footprints.size() / 2,
                     footprints.end());
    res.isotropic_scale_m =
        std::max(o.mapping.footprint_k * footprints[footprints.size() / 2], o.mapping.min_scale_m);
  }
  for (size_t i = 0; i < maps.size(); ++i) {
    res.modes.push_back(scoreMode(o, o.modes[i], maps[i], traj, views, truth, cam0, d2, e2, &res));
  }
  return res;
}

}  // namespace gvio

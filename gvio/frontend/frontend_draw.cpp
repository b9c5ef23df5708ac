#include "gvio/frontend/frontend_draw.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace gvio {
namespace {

cv::Point pt(const Vec2& v) { return cv::Point(cvRound(v.x()), cvRound(v.y())); }

cv::Mat toBgr(const cv::Mat& gray) {
  cv::Mat bgr;
  cv::cvtColor(gray, bgr, cv::COLOR_GRAY2BGR);
  return bgr;
}

// Blue (0) -> green (0.5) -> red (1).
cv::Scalar ramp(double x) {
  x = std::clamp(x, 0.0, 1.0);
  const double r = std::clamp(2.0 * x - 1.0, 0.0, 1.0) * 255;
  const double b = std::clamp(1.0 - 2.0 * x, 0.0, 1.0) * 255;
  const double g = 255 - r - b;
  return cv::Scalar(b, g, r);
}

cv::Scalar verdictColor(MatchVerdict v) {
  switch (v) {
    case MatchVerdict::kAccepted: return cv::Scalar(0, 200, 0);
    case MatchVerdict::kRejectedUncertainty: return cv::Scalar(0, 140, 255);
    case MatchVerdict::kRejectedEpipolar: return cv::Scalar(0, 0, 255);
    case MatchVerdict::kRejectedDepth: return cv::Scalar(255, 0, 255);
    case MatchVerdict::kInvalid: break;
  }
  return cv::Scalar(128, 128, 128);
}

}  // namespace

cv::Mat drawTracks(const cv::Mat& left, const FrameObservations& obs, const FrameDebug& debug) {
  cv::Mat img = toBgr(left);
  for (size_t i = 0; i < obs.features.size(); ++i) {
    const FeatureObservation& f = obs.features[i];
    const cv::Scalar c = ramp((f.track_length - 1) / 19.0);
    if (i < debug.prev_uv_left.size() && debug.prev_uv_left[i].allFinite())
      cv::line(img, pt(debug.prev_uv_left[i]), pt(f.uv_left), c, 1, cv::LINE_AA);
    cv::circle(img, pt(f.uv_left), 2, c, -1, cv::LINE_AA);
  }
  return img;
}

cv::Mat drawStereo(const cv::Mat& left, const cv::Mat& right, const FrameDebug& debug) {
  const int w = left.cols, h = left.rows;
  cv::Mat canvas(2 * h, 2 * w, CV_8UC3);
  for (int row = 0; row < 2; ++row) {
    toBgr(left).copyTo(canvas(cv::Rect(0, row * h, w, h)));
    toBgr(right).copyTo(canvas(cv::Rect(w, row * h, w, h)));
  }
  // In the right panels each match is drawn as its disparity vector: from the left pixel
  // (in right-panel coordinates) to the matched right pixel, which keeps lines short.
  const cv::Point off(w, 0), dy(0, h);
  for (const StereoAttempt& a : debug.stereo) {
    const cv::Point l = pt(a.uv_left), r = pt(a.uv_right) + off;
    const cv::Scalar vc = verdictColor(a.verdict);
    const int rad = a.temporal ? 1 : 2;
    cv::circle(canvas, l, rad, vc, -1);
    cv::line(canvas, l + off, r, vc, 1, cv::LINE_AA);
    cv::circle(canvas, r, rad, vc, -1);
    if (a.verdict != MatchVerdict::kAccepted || a.temporal) continue;
    const cv::Scalar uc = a.uncertainty < 0 ? cv::Scalar(255, 255, 255) : ramp(a.uncertainty);
    cv::circle(canvas, l + dy, 2, uc, -1);
    cv::line(canvas, l + off + dy, r + dy, uc, 1, cv::LINE_AA);
    cv::circle(canvas, r + dy, 2, uc, -1);
  }
  return canvas;
}

}  // namespace gvio

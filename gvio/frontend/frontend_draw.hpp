#pragma once
// Debug drawings of one processed frame (for `gvio frontend --draw`).
#include <opencv2/core.hpp>

#include "gvio/frontend/frontend.hpp"

namespace gvio {

// Left image with each feature's motion since k-1 (a line from the previous position), dots
// coloured by track length (blue: new, red: >= 20 frames).
cv::Mat drawTracks(const cv::Mat& left, const FrameObservations& obs, const FrameDebug& debug);

// Left | right side by side. Top: each stereo match of the frame as a line coloured by its
// verdict (green accepted, orange uncertainty, red epipolar, magenta depth, grey invalid;
// thin lines: temporally tracked right observations). Bottom: the same pair with accepted
// matches coloured by normalized uncertainty (blue 0 -> red 1; white: matcher has none).
cv::Mat drawStereo(const cv::Mat& left, const cv::Mat& right, const FrameDebug& debug);

}  // namespace gvio

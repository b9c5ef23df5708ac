#pragma once
// Debug drawings of one processed frame (for `gvio frontend --draw`).
#include <opencv2/core.hpp>

#include "gvio/frontend/frontend.hpp"

namespace gvio {

// Left image with each feature's motion since k-1 (a line from the previous position), dots
// coloured by track length (blue: new, red: >= 20 frames).
cv::Mat drawTracks(const cv::Mat& left, const FrameObservations& obs, const FrameDebug& debug);

// Left | right side by side; in the right panels each match is its disparity vector (from the
// left pixel to the right match). Top: every stereo match of the frame coloured by verdict
// (green accepted, orange uncertainty, red epipolar, magenta depth, grey invalid; small dots:
// temporally tracked right observations). Bottom: the accepted new matches coloured by
// normalized uncertainty (blue 0 -> green 0.5 -> red 1; white: the matcher has none).
cv::Mat drawStereo(const cv::Mat& left, const cv::Mat& right, const FrameDebug& debug);

}  // namespace gvio

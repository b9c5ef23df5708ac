#pragma once
// Training data for SEA-RAFT from simulated sequences (`gvio sim --truth`): left -> right
// stereo flow truth from the cam0 depth and the rig, masks, augmentations, and a loader that
// reads frames lazily (only the frames a batch draws are read).
#include <ATen/ATen.h>

#include <cstdint>
#include <opencv2/core.hpp>
#include <random>
#include <string>
#include <vector>

#include "gvio/core/calibration.hpp"

namespace gvio::searaft {

// Dense left -> right truth: flow (CV_32FC2, u then v, right position minus left pixel) and
// valid (CV_8U, 1/0). A left pixel is valid when its depth exists (sim::trueStereoMatch at the
// pixel centre) and it is the nearest surface at its right position: every valid left pixel
// is splatted with its right-camera depth into the right pixels at the floor and ceil of its
// match (a z-buffer, keeping the nearest); a pixel whose depth lies more than 1% + 1 cm behind the
// buffer at its rounded right position is occluded in the right view.
struct StereoTruth {
  cv::Mat flow, valid;
};
StereoTruth stereoFlowTruth(const cv::Mat& depth_left, const StereoCalibration& rig);

// Photometric augmentation (our reading of the official ColorJitter + eraser for gray
// images, plus the gamma/noise of a camera): with probability 1 - asymmetric_prob both images
// get the same brightness gain, contrast and gamma, else each its own; each image gets its
// own Gaussian noise; with eraser_prob 1-2 rectangles of image 2 are filled with its mean.
struct AugmentOptions {
  int crop_h = 256, crop_w = 320;
  double photo_prob = 0.8;       // chance of any gain/contrast/gamma change
  double asymmetric_prob = 0.2;  // chance that the two images are changed independently
  double gain = 0.4;             // brightness factor in [1-gain, 1+gain]
  double contrast = 0.4;         // contrast factor in [1-contrast, 1+contrast] about the mean
  double gamma = 0.3;            // exponent in [1/(1+gamma), 1+gamma]
  double noise_max = 4.0;        // noise sigma (grey levels) uniform in [0, noise_max]
  double eraser_prob = 0.5;
};

// One training example: images [3,H,W] float 0..255 (gray replicated), flow [2,H,W], valid
// [H,W] float 0/1.
struct StereoSample {
  at::Tensor img1, img2, flow, valid;
};

// Random crop (the same window in both images) then the photometric changes.
StereoSample augment(const cv::Mat& left, const cv::Mat& right, const StereoTruth& truth,
                     const AugmentOptions& opt, std::mt19937_64& rng);

// Simulated sequences (folders with mav0/ and mav0/truth/depth). Opening reads only the
// calibration and the frame list; frames are read when drawn.
class StereoDataset {
 public:
  // Throws std::runtime_error naming the folder when it is not a simulated sequence with
  // depth truth.
  explicit StereoDataset(const std::vector<std::string>& dirs);
  size_t numSequences() const { return seqs_.size(); }
  size_t numFrames() const;
  size_t numFrames(size_t seq) const { return seqs_.at(seq).stamps.size(); }
  const StereoCalibration& rig(size_t seq) const { return seqs_.at(seq).rig; }
  // Frame `frame` of sequence `seq`: gray images, the truth and (optional) the cam0 depth.
  void load(size_t seq, size_t frame, cv::Mat* left, cv::Mat* right, StereoTruth* truth,
            cv::Mat* depth = nullptr) const;
  // A batch drawn by `rng` (uniform over all frames), stacked: img [B,3,H,W] etc.
  StereoSample batch(int size, const AugmentOptions& opt, std::mt19937_64& rng) const;

 private:
  struct Seq {
    std::string mav0;
    StereoCalibration rig;
    std::vector<int64_t> stamps;
  };
  std::vector<Seq> seqs_;
};

}  // namespace gvio::searaft

#include "apps/learned_hooks.hpp"
#include "gvio/learned/searaft_matcher.hpp"
#include "gvio/learned/torch_runtime.hpp"

namespace gvio::cli {
LearnedHooks learnedHooks(const SearaftConfig& cfg) {
  const SearaftFactories f = searaftFactories(cfg);
  // LibTorch's process-wide settings are the application's: applied when the pipeline first
  // builds a SEA-RAFT matcher or tracker (a run without SEA-RAFT leaves LibTorch untouched).
  const int threads = cfg.threads;
  LearnedHooks h;
  h.stereo = [f, threads](const FrontendConfig& fc, const StereoCalibration& sc) {
    searaft::configureTorchRuntime(threads);
    return f.stereo(fc, sc);
  };
  h.temporal = [f, threads](const FrontendConfig& fc) {
    searaft::configureTorchRuntime(threads);
    return f.temporal(fc);
  };
  return h;
}
}  // namespace gvio::cli

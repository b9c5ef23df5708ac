#include "apps/learned_hooks.hpp"
#include "gvio/learned/searaft_matcher.hpp"

namespace gvio::cli {
LearnedHooks learnedHooks(const SearaftConfig& cfg) {
  const SearaftFactories f = searaftFactories(cfg);
  return {f.stereo, f.temporal};
}
}  // namespace gvio::cli

#pragma once
// The SEA-RAFT factories the pipeline installs for frontend.stereo.matcher /
// frontend.temporal.tracker "searaft": from gvio/learned when it is built (run_learned.cpp),
// empty otherwise (learned_missing.cpp: the front-end then reports that SEA-RAFT is missing).
#include "gvio/frontend/frontend_config.hpp"
#include "gvio/frontend/stereo_matcher.hpp"

namespace gvio::cli {

struct LearnedHooks {
  LearnedMatcherFactory stereo;
  LearnedFlowFactory temporal;
};
LearnedHooks learnedHooks(const SearaftConfig& cfg);

}  // namespace gvio::cli

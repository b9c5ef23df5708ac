#pragma once
// Pairs poses of two trajectories by timestamp.
#include <cstddef>
#include <utility>
#include <vector>

#include "gvio/core/time.hpp"

namespace gvio {

struct PosePair {
  size_t gt = 0;   // index into the ground truth
  size_t est = 0;  // index into the estimate
};

// evo's rule (evo.core.sync.associate_trajectories): every stamp of the SHORTER trajectory
// (the estimate when both are equally long) takes the nearest stamp of the other one, and
// keeps it if |dt| <= max_dt. Ties go to the earlier stamp (numpy's argmin). A stamp of the
// longer trajectory may serve several pairs. Pairs come in the order of the shorter one.
// Stamps need not be sorted.
std::vector<PosePair> associateByTime(const std::vector<TimeNs>& gt, const std::vector<TimeNs>& est,
                                      TimeNs max_dt);

// TUM RGB-D benchmark's rule (associate.py, used by evaluate_ate.py): all pairs with
// |dt| < max_dt (strict), taken greedily by increasing |dt| (then gt stamp, then est stamp),
// each pose used at most once. Pairs come sorted by ground-truth stamp. (associate.py keys
// poses by stamp, so it would also collapse duplicate stamps; here they stay distinct.)
std::vector<PosePair> associateGreedyUnique(const std::vector<TimeNs>& gt,
                                            const std::vector<TimeNs>& est, TimeNs max_dt);

}  // namespace gvio

// The insertion region (paper Figure 8): where a new CP may go in a channel.
#pragma once

#include <utility>
#include <vector>

#include "core/interval.hpp"
#include "core/model.hpp"

namespace mien {

// Where a new CP may go in a channel between t0 and t1 with all other CPs blocked (Figure 8):
// one entry per time grid point, the value interval (empty if none).
std::vector<std::pair<double, Interval>> insertion_region(Model& model, ChannelId channel, double t0, double t1);

}  // namespace mien

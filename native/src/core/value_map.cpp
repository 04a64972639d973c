#include "core/value_map.hpp"

#include <cmath>

#include <fmt/format.h>

#include "core/error.hpp"

namespace mien {

void check_profile(const ChannelProfile& p, const char* what) {
    if (!std::isfinite(p.min) || !std::isfinite(p.neutral) || !std::isfinite(p.max))
        fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("{}: the profile's min, neutral and max must be finite", what));
    if (!(p.min <= p.neutral && p.neutral <= p.max) || !(p.min < p.max))
        fail(MIEN_ERROR_INVALID_ARGUMENT,
             fmt::format("{}: the profile needs min <= neutral <= max and min < max (got {:g}, {:g}, {:g})", what,
                         p.min, p.neutral, p.max));
}

double side_factor(const ChannelProfile& from, const ChannelProfile& to, double value) {
    const bool above = value >= from.neutral;
    const double width = above ? from.max - from.neutral : from.neutral - from.min;
    if (width <= 0) return 0;
    return (above ? to.max - to.neutral : to.neutral - to.min) / width;
}

double map_value(const ChannelProfile& from, const ChannelProfile& to, double value) {
    // The ends are returned as given, not recomputed, so they correspond exactly.
    if (value == from.neutral) return to.neutral;
    if (value == from.min) return to.min;
    if (value == from.max) return to.max;
    return to.neutral + (value - from.neutral) * side_factor(from, to, value);
}

}  // namespace mien

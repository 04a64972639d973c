#include "check/local_keys.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <optional>

#include "requirements/constraint_text.hpp"
#include "requirements/loader.hpp"

namespace mien {

namespace {

// The row nearest frame t within the loader's tolerance (the first of equally near ones). The
// rows are searched in a window twice as wide, so that rounding at its edges cannot leave out
// a row the loader's own test of the distance accepts.
std::optional<size_t> nearest_row(const Model& model, const TakeColumns& take, double t) {
    const double tolerance = cp_reference_tolerance(model.options());
    const auto at = std::lower_bound(take.frames.begin(), take.frames.end(), t - 2 * tolerance);
    std::optional<size_t> best;
    double best_distance = tolerance;
    for (auto it = at; it != take.frames.end() && *it <= t + 2 * tolerance; ++it) {
        const double d = std::fabs(*it - t);
        if (d <= best_distance && (!best || d < best_distance)) {
            best = static_cast<size_t>(it - take.frames.begin());
            best_distance = d;
        }
    }
    return best;
}

}  // namespace

void add_local_keys(const Model& model, const RequirementsState& state, const TakeColumns& take,
                    const std::string& requirement_text, std::vector<ColumnKey>& keys) {
    toml::table doc;
    try {
        doc = toml::parse(requirement_text);
    } catch (const toml::parse_error&) {
        return;
    }
    const toml::array* list = doc["requirement"].as_array();
    if (!list) return;
    const double fps = model.options().fps;
    for (const toml::node& node : *list) {
        const toml::table* requirement = node.as_table();
        if (!requirement || requirement->get("scope") == nullptr) continue;
        const toml::value<std::string>* scope = requirement->get("scope")->as_string();
        const toml::table* cps = requirement->get("cps") ? requirement->get("cps")->as_table() : nullptr;
        if (!scope || scope->get() != "local" || !cps) continue;
        for (auto&& [name, value] : *cps) {
            const toml::value<std::string>* text = value.as_string();
            if (!text) continue;
            const std::string& ref = text->get();
            const size_t at = ref.rfind('@');
            if (at == std::string::npos || at == 0 || at + 1 == ref.size()) continue;
            TextError error;
            const std::optional<Quantity> q = parse_quantity(ref.substr(at + 1), error);
            if (!q || (q->has_unit() && q->dim != 1) || std::isinf(q->x)) continue;
            ChannelId channel = -1;
            std::string why;
            if (!state.rig.resolve(model, ref.substr(0, at), channel, why)) continue;
            const std::optional<size_t> row = nearest_row(model, take, frame_of(*q, fps, state.time_origin));
            if (!row) continue;
            const ColumnKey key{channel, *row};
            const auto place = std::lower_bound(keys.begin(), keys.end(), key);
            if (place == keys.end() || *place != key) keys.insert(place, key);
        }
    }
}

}  // namespace mien

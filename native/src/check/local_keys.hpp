// The keys of a take that local requirements name, found before the requirements are loaded.
//
// A local requirement names CPs as "channel@time" (the channel's key nearest that time, within
// half a frame). Checking a take on columns loads the requirements into a model without the
// take's keys; for local requirements it then holds just the keys they can name, so that the
// loader resolves each reference to the key it would find among all of them, and the rest of
// the take stays in the columns.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "check/take_columns.hpp"
#include "core/model.hpp"
#include "requirements/state.hpp"

namespace mien {

// One key of a take in columns.
struct ColumnKey {
    ChannelId channel = 0;
    size_t row = 0;
    bool operator==(const ColumnKey&) const = default;
    auto operator<=>(const ColumnKey&) const = default;
};

// The keys the local requirements of `requirement_text` name, nearest first as the loader picks
// them, added to `keys` (kept sorted, no repeats). `model` holds the take's channels (names
// resolve through `state`'s rig map) and its options give the frame rate and the time grid.
// A reference that does not read or names no key adds nothing: loading the file then fails
// and reports it as the engine's model would. A text that is not TOML adds nothing.
void add_local_keys(const Model& model, const RequirementsState& state, const TakeColumns& take,
                    const std::string& requirement_text, std::vector<ColumnKey>& keys);

}  // namespace mien

// A take as columns, what checking a long take needs and no more: one time per row (shared by
// every channel, as in a Live Link Face take) and one 32-bit value per key. About 4 bytes per
// key, where the engine's model holds two variables and their constraint lists per key.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace mien {

struct TakeColumns {
    std::vector<std::string> channels;        // in file order
    std::vector<double> frames;               // one per kept row, strictly increasing
    std::vector<std::vector<float>> values;   // [channel][row]
    size_t rows = 0;       // data rows in the file
    size_t untracked = 0;  // rows skipped because tracking was lost

    size_t row_count() const { return frames.size(); }
    size_t key_count() const { return frames.size() * channels.size(); }
};

}  // namespace mien

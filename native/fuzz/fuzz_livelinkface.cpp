// libFuzzer target: the Live Link Face CSV reader. The first byte picks the frame rate; the
// rest is the file. A take read must hold what mien-check relies on (keys strictly increasing
// in time, one value per key and channel, finite numbers, UTF-8 channel names); an error must
// be a mien::Error whose message, escaped, is valid UTF-8. The column reader
// (check/livelinkface_columns.hpp) must read exactly the texts the full reader reads, with
// identical numbers, and refuse the others.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <optional>
#include <string_view>

#include "check/livelinkface.hpp"
#include "check/livelinkface_columns.hpp"
#include "check/utf8.hpp"
#include "core/error.hpp"

namespace {

void require(bool ok) {
    if (!ok) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size == 0) return 0;
    static constexpr double kRates[] = {30, 24, 25, 60, 29.97, 7.5, 1000, 0.5};
    const double fps = kRates[data[0] % 8];
    std::string_view text(reinterpret_cast<const char*>(data + 1), size - 1);
    const std::optional<mien::TakeColumns> columns = mien::parse_livelinkface_columns(text, fps);
    try {
        mien::LiveLinkTake take = mien::parse_livelinkface_csv(text, "fuzz.csv", fps);
        require(!take.frames.empty() && take.frames.front() == 1.0);
        require(take.values.size() == take.channels.size() && take.lines.size() == take.frames.size());
        for (size_t i = 1; i < take.frames.size(); ++i) require(take.frames[i] > take.frames[i - 1]);
        for (const auto& name : take.channels) require(mien::is_valid_utf8(name) && !name.empty());
        for (const auto& column : take.values) {
            require(column.size() == take.frames.size());
            for (double v : column) require(std::isfinite(v));
        }
        require(take.rows >= take.frames.size() + take.untracked);
        require(columns && columns->channels == take.channels && columns->frames == take.frames);
        require(columns->rows == take.rows && columns->untracked == take.untracked);
        for (size_t c = 0; c < take.channels.size(); ++c)
            for (size_t i = 0; i < take.frames.size(); ++i)
                require(static_cast<double>(columns->values[c][i]) == take.values[c][i]);
    } catch (const mien::Error& e) {
        require(!columns);
        require(mien::is_valid_utf8(mien::escape_invalid_utf8(e.what())));
    }
    return 0;
}

#include "check/livelinkface_columns.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <string_view>
#include <vector>

#include "check/livelinkface.hpp"
#include "core/error.hpp"

#ifndef _WIN32
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#endif

namespace mien {

namespace {

#ifndef _WIN32
// A read-only private mapping of a whole regular file.
class MappedFile {
public:
    explicit MappedFile(const std::string& path) {
        const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
        if (fd < 0) return;
        struct stat st {};
        if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0) {
            size_ = static_cast<size_t>(st.st_size);
            void* p = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd, 0);
            if (p != MAP_FAILED) {
                data_ = static_cast<const char*>(p);
                ::madvise(p, size_, MADV_SEQUENTIAL);
            }
        }
        ::close(fd);
    }
    ~MappedFile() {
        if (data_) ::munmap(const_cast<char*>(data_), size_);
    }
    MappedFile(const MappedFile&) = delete;
    MappedFile& operator=(const MappedFile&) = delete;

    bool ok() const { return data_ != nullptr; }
    std::string_view text() const { return {data_, size_}; }
    // Gives the pages wholly before `offset` back (they are read again from the file if touched).
    void release_before(size_t offset) {
        const size_t page = static_cast<size_t>(::sysconf(_SC_PAGESIZE));
        const size_t end = offset / page * page;
        if (end > released_) ::madvise(const_cast<char*>(data_) + released_, end - released_, MADV_DONTNEED);
        released_ = std::max(released_, end);
    }

private:
    const char* data_ = nullptr;
    size_t size_ = 0;
    size_t released_ = 0;
};
#endif

// The next comma-separated field of `rest` (all of it when there is no comma); false when
// `rest` held no field any more.
bool next_field(std::string_view& rest, bool& more, std::string_view& field) {
    if (!more) return false;
    const void* comma = std::memchr(rest.data(), ',', rest.size());
    if (!comma) {
        field = rest;
        more = false;
        return true;
    }
    const size_t n = static_cast<size_t>(static_cast<const char*>(comma) - rest.data());
    field = rest.substr(0, n);
    rest.remove_prefix(n + 1);
    return true;
}

// The take's rows after the header, as parse_livelinkface_csv reads them; false where it
// would refuse the file.
bool read_rows(std::string_view text, size_t pos, const LiveLinkHeader& header, double fps, TakeColumns& take,
               const std::function<void(size_t)>& release) {
    std::vector<int> channel_of(header.columns, -1);  // per field: its channel, or -1
    for (size_t k = 0; k < header.blend_columns.size(); ++k) channel_of[header.blend_columns[k]] = static_cast<int>(k);
    std::vector<float> row(header.channels.size());
    double t0 = 0, previous_t = 0;
    bool have_first = false;
    size_t since_release = 0;
    while (pos < text.size()) {
        const void* nl = std::memchr(text.data() + pos, '\n', text.size() - pos);
        const size_t end = nl ? static_cast<size_t>(static_cast<const char*>(nl) - text.data()) : text.size();
        std::string_view line = text.substr(pos, end - pos);
        since_release += end + 1 - pos;
        pos = end + 1;
        if (since_release > (8u << 20)) {
            release(pos);
            since_release = 0;
        }
        if (std::memchr(line.data(), '\0', line.size())) return false;
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        if (trim_livelinkface_field(line).empty()) continue;
        ++take.rows;
        std::string_view rest = line, field;
        bool more = true;
        double t = 0;
        long count = 0;
        next_field(rest, more, field);
        if (!more || !parse_livelinkface_timecode(field, t)) return false;
        next_field(rest, more, field);
        if (!parse_livelinkface_count(trim_livelinkface_field(field), count)) return false;
        if (count == 0) {
            ++take.untracked;
            continue;
        }
        size_t fields = 2;
        while (next_field(rest, more, field)) {
            if (fields >= header.columns) return false;
            const int k = channel_of[fields++];
            if (k < 0) continue;
            double v = 0;
            if (!parse_livelinkface_number(field, v)) return false;
            row[static_cast<size_t>(k)] = static_cast<float>(v);
            if (!std::isfinite(row[static_cast<size_t>(k)])) return false;
        }
        if (fields != header.columns) return false;
        if (have_first) {
            if (t < previous_t - 43200.0) t += 86400.0 * std::ceil((previous_t - t) / 86400.0);
            if (!(t > previous_t)) return false;
        }
        const double frame = have_first ? 1.0 + std::round((t - t0) * fps * 1e6) / 1e6 : 1.0;
        if (!take.frames.empty() && !(frame > take.frames.back())) return false;
        previous_t = t;
        if (!have_first) {
            have_first = true;
            t0 = t;
        }
        take.frames.push_back(frame);
        for (size_t k = 0; k < row.size(); ++k) take.values[k].push_back(row[k]);
    }
    return !take.frames.empty();
}

// The whole text; `release(offset)`: the text before `offset` is read.
std::optional<TakeColumns> parse_columns(std::string_view text, double fps, const std::function<void(size_t)>& release) {
    if (!(fps > 0) || !std::isfinite(fps)) return std::nullopt;
    size_t pos = 0;
    if (text.size() >= 3 && std::memcmp(text.data(), "\xEF\xBB\xBF", 3) == 0) pos = 3;
    if (text.size() >= pos + 2 && (std::memcmp(text.data() + pos, "\xFF\xFE", 2) == 0 ||
                                   std::memcmp(text.data() + pos, "\xFE\xFF", 2) == 0))
        return std::nullopt;
    if (pos >= text.size()) return std::nullopt;
    const void* nl = std::memchr(text.data() + pos, '\n', text.size() - pos);
    const size_t end = nl ? static_cast<size_t>(static_cast<const char*>(nl) - text.data()) : text.size();
    std::string_view line = text.substr(pos, end - pos);
    if (std::memchr(line.data(), '\0', line.size())) return std::nullopt;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (trim_livelinkface_field(line).empty()) return std::nullopt;
    TakeColumns take;
    LiveLinkHeader header;
    try {
        header = parse_livelinkface_header(line, "");
    } catch (const Error&) {
        return std::nullopt;
    }
    take.channels = header.channels;
    take.values.resize(take.channels.size());
    // Room for the rows the file's size suggests (the first row's length as the typical one).
    const void* nl2 = end + 1 < text.size() ? std::memchr(text.data() + end + 1, '\n', text.size() - end - 1) : nullptr;
    const size_t first_row = nl2 ? static_cast<size_t>(static_cast<const char*>(nl2) - text.data()) - end : 0;
    if (first_row > 8) {
        const size_t estimate = (text.size() - end) / first_row + 16;
        take.frames.reserve(estimate);
        for (auto& column : take.values) column.reserve(estimate);
    }
    if (!read_rows(text, end + 1, header, fps, take, release)) return std::nullopt;
    return take;
}

}  // namespace

std::optional<TakeColumns> parse_livelinkface_columns(std::string_view text, double fps) {
    return parse_columns(text, fps, [](size_t) {});
}

std::optional<TakeColumns> read_livelinkface_columns(const std::string& path, double fps) {
#ifdef _WIN32
    (void)path;
    (void)fps;
    return std::nullopt;  // the full reader serves
#else
    MappedFile file(path);
    if (!file.ok()) return std::nullopt;
    return parse_columns(file.text(), fps, [&](size_t offset) { file.release_before(offset); });
#endif
}

}  // namespace mien

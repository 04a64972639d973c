#include "lipsync/track_reader.hpp"

#include <algorithm>
#include <array>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "core/error.hpp"

namespace mien::lipsync {

namespace {
constexpr std::array<const char*, 9> kRhubarbShapes = {"A", "B", "C", "D", "E", "F", "G", "H", "X"};
constexpr std::array<const char*, 10> kPrestonBlairShapes = {"AI", "O", "E", "U", "etc", "L", "WQ", "MBP", "FV", "rest"};
}  // namespace

const char* to_string(ShapeSet set) { return set == ShapeSet::Rhubarb ? "rhubarb" : "preston_blair"; }

bool is_shape_of(ShapeSet set, const std::string& shape) {
    auto in = [&](const auto& names) {
        return std::any_of(names.begin(), names.end(), [&](const char* n) { return shape == n; });
    };
    return set == ShapeSet::Rhubarb ? in(kRhubarbShapes) : in(kPrestonBlairShapes);
}

bool is_rest(const std::string& shape) { return shape == "X" || shape == "rest"; }

std::string format_of_path(const std::string& path) {
    std::string ext = std::filesystem::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (ext == ".tsv" || ext == ".txt") return "rhubarb-tsv";
    if (ext == ".json") return "rhubarb-json";
    if (ext == ".xml") return "rhubarb-xml";
    if (ext == ".pgo") return "papagayo-pgo";
    if (ext == ".pg2") return "papagayo-pg2";
    if (ext == ".dat") return "moho-dat";
    fail(MIEN_ERROR_INVALID_ARGUMENT,
         fmt::format("{}: not a timing track by its name: Rhubarb's .tsv, .txt, .json or .xml, Papagayo's .pgo or "
                     ".pg2, or a Moho switch file .dat",
                     path));
}

Track read_track(const std::string& text, const std::string& origin, const std::string& format, double fps) {
    Track t;
    if (format == "rhubarb-tsv") t = read_rhubarb_tsv(text, origin);
    else if (format == "rhubarb-json") t = read_rhubarb_json(text, origin);
    else if (format == "rhubarb-xml") t = read_rhubarb_xml(text, origin);
    else if (format == "papagayo-pgo") t = read_papagayo_pgo(text, origin);
    else if (format == "papagayo-pg2") t = read_papagayo_pg2(text, origin);
    else if (format == "moho-dat") t = read_moho_dat(text, origin, fps);
    else fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("unknown track format '{}'", format));
    t.format = format;
    return t;
}

Track read_track_file(const std::string& path, double fps) {
    const std::string format = format_of_path(path);
    std::ifstream in(path, std::ios::binary);
    if (!in) fail(MIEN_ERROR_IO, fmt::format("{}: cannot open the file", path));
    std::ostringstream ss;
    ss << in.rdbuf();
    if (ss.str().size() > (16u << 20)) fail(MIEN_ERROR_IO, fmt::format("{}: over 16 MiB, not a timing track", path));
    return read_track(ss.str(), path, format, fps);
}

}  // namespace mien::lipsync

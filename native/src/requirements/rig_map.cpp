#include "requirements/rig_map.hpp"

#include <algorithm>
#include <array>
#include <cctype>

#include <fmt/format.h>

namespace mien {

namespace {
constexpr std::array<const char*, 52> kArkit = {
    "eyeBlinkLeft",     "eyeLookDownLeft",   "eyeLookInLeft",      "eyeLookOutLeft",    "eyeLookUpLeft",
    "eyeSquintLeft",    "eyeWideLeft",       "eyeBlinkRight",      "eyeLookDownRight",  "eyeLookInRight",
    "eyeLookOutRight",  "eyeLookUpRight",    "eyeSquintRight",     "eyeWideRight",      "jawForward",
    "jawLeft",          "jawRight",          "jawOpen",            "mouthClose",        "mouthFunnel",
    "mouthPucker",      "mouthLeft",         "mouthRight",         "mouthSmileLeft",    "mouthSmileRight",
    "mouthFrownLeft",   "mouthFrownRight",   "mouthDimpleLeft",    "mouthDimpleRight",  "mouthStretchLeft",
    "mouthStretchRight", "mouthRollLower",   "mouthRollUpper",     "mouthShrugLower",   "mouthShrugUpper",
    "mouthPressLeft",   "mouthPressRight",   "mouthLowerDownLeft", "mouthLowerDownRight", "mouthUpperUpLeft",
    "mouthUpperUpRight", "browDownLeft",     "browDownRight",      "browInnerUp",       "browOuterUpLeft",
    "browOuterUpRight", "cheekPuff",         "cheekSquintLeft",    "cheekSquintRight",  "noseSneerLeft",
    "noseSneerRight",   "tongueOut",
};

bool is_separator(char c) { return c == '_' || c == '.' || c == '-' || c == ' '; }
}  // namespace

std::span<const char* const> arkit_names() { return {kArkit.data(), kArkit.size()}; }

bool is_arkit_name(std::string_view name) {
    return std::any_of(kArkit.begin(), kArkit.end(), [&](const char* n) { return name == n; });
}

std::string channel_key(std::string_view name) {
    // Side given as a separated single letter or word at the end: "_L", ".l", "-Right", " left".
    std::string side;
    std::string_view base = name;
    auto strip = [&](std::string_view suffix_lower, const char* s) {
        if (!side.empty() || base.size() <= suffix_lower.size()) return;
        size_t at = base.size() - suffix_lower.size();
        for (size_t i = 0; i < suffix_lower.size(); ++i)
            if (std::tolower(static_cast<unsigned char>(base[at + i])) != suffix_lower[i]) return;
        bool separated = is_separator(base[at - 1]);
        bool word = suffix_lower.size() > 1;
        // "eyeBlinkLeft", "eyeBlink_L", "eyeBlinkL" (capital L after a lower-case letter).
        bool camel_letter = !word && std::isupper(static_cast<unsigned char>(base[at])) &&
                            std::islower(static_cast<unsigned char>(base[at - 1]));
        if (!(separated || word || camel_letter)) return;
        side = s;
        base = base.substr(0, separated ? at - 1 : at);
    };
    strip("left", "l");
    strip("right", "r");
    strip("l", "l");
    strip("r", "r");
    // Or at the start: "L_", "r.", "Left ", "right-", or a word before a capital ("LeftEyeBlink").
    auto strip_prefix = [&](std::string_view prefix_lower, const char* s) {
        if (!side.empty() || base.size() <= prefix_lower.size() + 1) return;
        for (size_t i = 0; i < prefix_lower.size(); ++i)
            if (std::tolower(static_cast<unsigned char>(base[i])) != prefix_lower[i]) return;
        const char next = base[prefix_lower.size()];
        const bool separated = is_separator(next);
        const bool camel_word = prefix_lower.size() > 1 && std::isupper(static_cast<unsigned char>(next));
        if (!(separated || camel_word)) return;
        side = s;
        base = base.substr(prefix_lower.size() + (separated ? 1 : 0));
    };
    strip_prefix("left", "l");
    strip_prefix("right", "r");
    strip_prefix("l", "l");
    strip_prefix("r", "r");
    std::string key;
    key.reserve(base.size() + 2);
    for (char c : base)
        if (!is_separator(c)) key.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
    if (!side.empty()) key += "|" + side;
    return key;
}

size_t edit_distance(std::string_view a, std::string_view b) {
    std::vector<size_t> row(b.size() + 1);
    for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
    for (size_t i = 1; i <= a.size(); ++i) {
        size_t diag = row[0];
        row[0] = i;
        for (size_t j = 1; j <= b.size(); ++j) {
            size_t up = row[j];
            size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
            row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + cost});
            diag = up;
        }
    }
    return row[b.size()];
}

std::vector<std::string> RigMap::closest(const Model& model, const std::string& name, size_t count) {
    std::string key = channel_key(name);
    std::vector<std::pair<size_t, std::string>> scored;
    for (ChannelId c = 0; c < model.channel_count(); ++c) {
        const std::string& n = model.channel(c).name;
        scored.emplace_back(edit_distance(key, channel_key(n)), n);
    }
    std::stable_sort(scored.begin(), scored.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    std::vector<std::string> out;
    for (size_t i = 0; i < scored.size() && i < count; ++i) out.push_back(scored[i].second);
    return out;
}

bool RigMap::resolve(const Model& model, const std::string& name, ChannelId& out, std::string& why) const {
    if (auto it = table.find(name); it != table.end()) {
        if (auto c = model.find_channel(it->second)) {
            out = *c;
            return true;
        }
        why = fmt::format("the rig map sends '{}' to '{}', which is not a channel of the model", name, it->second);
        return false;
    }
    if (auto c = model.find_channel(name)) {
        out = *c;
        return true;
    }
    std::string key = channel_key(name);
    std::vector<ChannelId> matches;
    for (ChannelId c = 0; c < model.channel_count(); ++c)
        if (channel_key(model.channel(c).name) == key) matches.push_back(c);
    if (matches.size() == 1) {
        out = matches[0];
        return true;
    }
    if (matches.size() > 1) {
        std::string list;
        for (ChannelId c : matches) list += (list.empty() ? "'" : ", '") + model.channel(c).name + "'";
        why = fmt::format("channel name '{}' is ambiguous: it matches {}; add an explicit rig map entry", name,
                          list);
        return false;
    }
    if (model.channel_count() == 0) {
        why = fmt::format("no channel matches '{}': the model has no channels yet", name);
        return false;
    }
    auto near = closest(model, name, 3);
    std::string list;
    for (const auto& n : near) list += (list.empty() ? "'" : ", '") + n + "'";
    why = fmt::format("no channel matches '{}'; closest: {}", name, list);
    if (!is_arkit_name(name)) {
        std::string best;
        size_t best_d = SIZE_MAX;
        for (const char* a : kArkit) {
            size_t d = edit_distance(channel_key(name), channel_key(a));
            if (d < best_d) best_d = d, best = a;
        }
        if (best_d <= 3) why += fmt::format(" ('{}' is not an ARKit name; did you mean '{}'?)", name, best);
    }
    return false;
}

}  // namespace mien

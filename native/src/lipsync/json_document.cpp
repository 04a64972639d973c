#include "lipsync/json_document.hpp"

#include <cmath>
#include <vector>

#include <fmt/format.h>

#include "lipsync/text_lines.hpp"

namespace mien::lipsync {

namespace {

using Json = nlohmann::ordered_json;

// Lines of every '{' and '[' outside strings, in the order they open: the pre-order of the
// parsed tree's containers.
std::vector<int> container_lines(std::string_view v) {
    std::vector<int> lines;
    int line = 1;
    bool in_string = false;
    for (size_t i = 0; i < v.size(); ++i) {
        const char c = v[i];
        if (c == '\n') ++line;
        if (in_string) {
            if (c == '\\') ++i;
            else if (c == '"') in_string = false;
        } else if (c == '"') {
            in_string = true;
        } else if (c == '{' || c == '[') {
            lines.push_back(line);
        }
    }
    return lines;
}

void number_containers(const Json& node, const std::vector<int>& lines, size_t& next,
                       std::map<const Json*, int>& out) {
    if (!node.is_structured()) return;
    out[&node] = next < lines.size() ? lines[next] : 1;
    ++next;
    for (const Json& child : node) number_containers(child, lines, next, out);
}

}  // namespace

JsonDocument::JsonDocument(const std::string& text, const std::string& origin) : origin_(origin) {
    split_lines(text, origin);  // UTF-8 and NUL checks with positions
    const std::string_view v = without_bom(text);
    try {
        root_ = Json::parse(v.begin(), v.end());
    } catch (const nlohmann::json::parse_error& e) {
        int line, column;
        position_of(v, e.byte > 0 ? e.byte - 1 : 0, line, column);
        std::string what = e.what();
        if (auto p = what.find("syntax error"); p != std::string::npos) what = what.substr(p);
        parse_error(origin, line, column, "not valid JSON: " + what);
    }
    size_t next = 0;
    number_containers(root_, container_lines(v), next, lines_);
}

int JsonDocument::line_of(const Json& node) const {
    auto it = lines_.find(&node);
    return it == lines_.end() ? 1 : it->second;
}

void JsonDocument::error(const Json& node, const std::string& message) const {
    parse_error(origin_, line_of(node), 1, message);
}

const Json& JsonDocument::member(const Json& object, const char* key, const char* what) const {
    if (!object.is_object()) error(object, fmt::format("{} must be an object", what));
    auto it = object.find(key);
    if (it == object.end()) error(object, fmt::format("{} has no \"{}\"", what, key));
    return *it;
}

double JsonDocument::number(const Json& object, const char* key, const char* what) const {
    const Json& v = member(object, key, what);
    if (!v.is_number() || !std::isfinite(v.get<double>()))
        error(object, fmt::format("\"{}\" of {} must be a number", key, what));
    return v.get<double>();
}

long JsonDocument::integer(const Json& object, const char* key, const char* what) const {
    const Json& v = member(object, key, what);
    if (!v.is_number_integer()) error(object, fmt::format("\"{}\" of {} must be a whole number", key, what));
    return v.get<long>();
}

std::string JsonDocument::string(const Json& object, const char* key, const char* what) const {
    const Json& v = member(object, key, what);
    if (!v.is_string()) error(object, fmt::format("\"{}\" of {} must be a string", key, what));
    return v.get<std::string>();
}

const Json& JsonDocument::array(const Json& object, const char* key, const char* what) const {
    const Json& v = member(object, key, what);
    if (!v.is_array()) error(object, fmt::format("\"{}\" of {} must be an array", key, what));
    return v;
}

}  // namespace mien::lipsync

// A JSON track file parsed with the line of every object and array, so that a reader can name
// the line of the cue it rejects (nlohmann::json keeps no positions).
#pragma once

#include <map>
#include <string>

#include <nlohmann/json.hpp>

namespace mien::lipsync {

class JsonDocument {
public:
    // Throws a parse error at the line and column where the JSON is malformed.
    JsonDocument(const std::string& text, const std::string& origin);

    const nlohmann::ordered_json& root() const { return root_; }
    int line_of(const nlohmann::ordered_json& node) const;  // 1 for a scalar or an unknown node

    // Members, with errors naming the object's line.
    const nlohmann::ordered_json& member(const nlohmann::ordered_json& object, const char* key,
                                         const char* what) const;
    double number(const nlohmann::ordered_json& object, const char* key, const char* what) const;
    long integer(const nlohmann::ordered_json& object, const char* key, const char* what) const;
    std::string string(const nlohmann::ordered_json& object, const char* key, const char* what) const;
    const nlohmann::ordered_json& array(const nlohmann::ordered_json& object, const char* key, const char* what) const;
    [[noreturn]] void error(const nlohmann::ordered_json& node, const std::string& message) const;

private:
    std::string origin_;
    nlohmann::ordered_json root_;
    std::map<const nlohmann::ordered_json*, int> lines_;
};

}  // namespace mien::lipsync

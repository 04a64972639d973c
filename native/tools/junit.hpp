// The JUnit XML form of a mien-check report, the format CI systems (Jenkins, GitLab, GitHub
// test reporters, Azure) show natively: one <testsuite> per take, one <testcase> per
// requirement checked on it (and the built-in slider-range check), failed with the violations
// it found; a take that could not be read is one <testcase> with an <error>.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace mien::tools {

// The document for a report as --json writes it ({"inputs": [...], ...}).
std::string junit_xml(const nlohmann::ordered_json& report);

// Writes junit_xml(report) to `path` through a temporary file beside it, so a reader never
// sees half a report. Throws std::runtime_error naming the file when it cannot be written
// (its folder must exist, as for --json).
void write_junit(const std::string& path, const nlohmann::ordered_json& report);

// `text` as XML 1.0 character data: markup characters escaped, and every byte that is not
// part of valid UTF-8 or is a character XML forbids written as the text \xNN.
std::string xml_escape(const std::string& text);

}  // namespace mien::tools

#include "junit.hpp"

#include <fmt/format.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>
#include <tuple>
#include <vector>

namespace mien::tools {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

namespace {

// Length of the valid UTF-8 sequence starting at text[i] that XML 1.0 allows, or 0.
size_t xml_char_length(const std::string& text, size_t i) {
    const auto byte = [&](size_t k) { return static_cast<unsigned char>(text[k]); };
    const unsigned char b = byte(i);
    if (b < 0x80) return (b >= 0x20 || b == '\t' || b == '\n' || b == '\r') ? 1 : 0;
    size_t n = b >= 0xF0 && b <= 0xF4 ? 4 : b >= 0xE0 ? 3 : b >= 0xC2 && b < 0xE0 ? 2 : 0;
    if (n == 0 || i + n > text.size()) return 0;
    uint32_t code = b & (0x7F >> n);
    for (size_t k = 1; k < n; ++k) {
        if ((byte(i + k) & 0xC0) != 0x80) return 0;
        code = (code << 6) | (byte(i + k) & 0x3F);
    }
    const bool overlong = (n == 3 && code < 0x800) || (n == 4 && code < 0x10000);
    const bool surrogate = code >= 0xD800 && code <= 0xDFFF;
    if (overlong || surrogate || code > 0x10FFFF || code == 0xFFFE || code == 0xFFFF) return 0;
    return n;
}

std::string text_of(const json& j) { return j.is_string() ? j.get<std::string>() : j.dump(); }

std::string number(const json& j) {
    if (!j.is_number()) return j.is_null() ? "undefined" : text_of(j);
    return fmt::format("{:.6g}", j.get<double>());
}

std::string bound(const json& j, const char* infinite) { return j.is_null() ? infinite : number(j); }

std::string joined(const json& array, const char* sep) {
    std::string out;
    if (!array.is_array()) return out;
    for (const auto& item : array) out += (out.empty() ? "" : sep) + (item.is_string() ? item.get<std::string>() : number(item));
    return out;
}

// One violation record as a line of a failure's text.
std::string record_line(const json& v) {
    std::string line = fmt::format("frame {}  {}  {} {} not in [{}, {}]", joined(v.value("frames", json::array()), "-"),
                                   joined(v.value("channels", json::array()), ","), text_of(v.value("measure", json(""))),
                                   number(v.value("measured", json())), bound(v.value("allowed", json::array())[0], "-inf"),
                                   bound(v.value("allowed", json::array())[1], "inf"));
    if (v.value("kind", "") == "between_keys") line += " (between keys)";
    return line;
}

// A requirement as reports name it: its name and where it was written.
using RequirementKey = std::tuple<std::string, std::string, int64_t>;

RequirementKey key_of(const json& j) {
    return {j.value("requirement", j.value("name", "")), j.value("origin", ""), j.value("line", int64_t{0})};
}

struct TestCase {
    std::string name;
    std::string where;  // "file:line", or empty for built-in checks
    std::vector<const json*> violations;
};

constexpr size_t kLinesPerFailure = 200;  // the rest are in the JSON report

void write_testcase(std::string& out, const std::string& classname, const TestCase& test) {
    out += fmt::format("    <testcase classname=\"{}\" name=\"{}\"", xml_escape(classname), xml_escape(test.name));
    if (test.violations.empty()) {
        out += "/>\n";
        return;
    }
    std::map<std::string, size_t> per_channel;
    for (const json* v : test.violations) per_channel[joined(v->value("channels", json::array()), ",")]++;
    std::string channels;
    for (const auto& [name, count] : per_channel) channels += fmt::format("{}{} ({})", channels.empty() ? "" : ", ", name, count);
    const size_t n = test.violations.size();
    std::string message = fmt::format("{} violation{} in {}; first: {}", n, n == 1 ? "" : "s", channels,
                                      record_line(*test.violations.front()));
    std::string body = test.where.empty() ? std::string() : "requirement written at " + test.where + "\n";
    for (size_t i = 0; i < std::min(n, kLinesPerFailure); ++i) body += record_line(*test.violations[i]) + "\n";
    if (n > kLinesPerFailure) body += fmt::format("... {} more in the JSON report\n", n - kLinesPerFailure);
    out += fmt::format(">\n      <failure type=\"violations\" message=\"{}\">{}</failure>\n    </testcase>\n",
                       xml_escape(message), xml_escape(body));
}

// The test cases of one checked take: every requirement it lists, in the order they were
// written, then the built-in checks and any requirement a violation names that the list lacks.
std::vector<TestCase> testcases_of(const json& entry) {
    std::vector<TestCase> tests;
    std::map<RequirementKey, size_t> index;
    std::map<std::string, size_t> same_name;
    const json requirements = entry.value("requirements", json::array());
    for (const auto& r : requirements) same_name[r.value("name", "")]++;
    for (const auto& r : requirements) {
        const RequirementKey key = key_of(r);
        if (index.count(key)) continue;
        std::string where = fmt::format("{}:{}", std::get<1>(key), std::get<2>(key));
        std::string name = std::get<0>(key);
        if (same_name[name] > 1) name += " (" + where + ")";
        index[key] = tests.size();
        tests.push_back({name, where, {}});
    }
    static const json no_violations = json::array();
    // A reference into the entry: the test cases point at its records.
    const json& violations = entry.contains("violations") ? entry["violations"] : no_violations;
    if (entry.contains("checked") && entry.value("slider_check", true) &&
        !index.count(RequirementKey{"slider range", "", 0})) {
        index[RequirementKey{"slider range", "", 0}] = tests.size();
        tests.push_back({"slider range", "", {}});
    }
    for (const auto& v : violations) {
        const RequirementKey key = key_of(v);
        auto it = index.find(key);
        if (it == index.end()) {
            it = index.emplace(key, tests.size()).first;
            tests.push_back({std::get<0>(key), std::get<1>(key).empty() ? "" : fmt::format("{}:{}", std::get<1>(key), std::get<2>(key)), {}});
        }
        tests[it->second].violations.push_back(&v);
    }
    return tests;
}

}  // namespace

std::string xml_escape(const std::string& text) {
    std::string out;
    out.reserve(text.size());
    for (size_t i = 0; i < text.size();) {
        const size_t n = xml_char_length(text, i);
        if (n == 0) {
            out += fmt::format("\\x{:02X}", static_cast<unsigned char>(text[i]));
            ++i;
            continue;
        }
        switch (text[i]) {
            case '&': out += "&amp;"; break;
            case '<': out += "&lt;"; break;
            case '>': out += "&gt;"; break;
            case '"': out += "&quot;"; break;
            case '\'': out += "&apos;"; break;
            case '\n': out += "&#10;"; break;  // kept in attribute values too
            case '\r': out += "&#13;"; break;
            case '\t': out += "&#9;"; break;
            default: out.append(text, i, n);
        }
        i += n;
    }
    return out;
}

std::string junit_xml(const json& report) {
    std::string suites;
    size_t tests = 0, failures = 0, errors = 0;
    const json inputs = report.value("inputs", json::array());
    for (const auto& entry : inputs) {
        const std::string input = entry.value("input", "");
        std::string cases;
        size_t suite_tests = 0, suite_failures = 0, suite_errors = 0;
        if (entry.value("status", "") == "error") {
            suite_tests = suite_errors = 1;
            const std::string error = entry.value("error", "unknown error");
            cases = fmt::format("    <testcase classname=\"{}\" name=\"read and check\">\n"
                                "      <error type=\"bad input\" message=\"{}\">{}</error>\n    </testcase>\n",
                                xml_escape(input), xml_escape(error), xml_escape(error));
        } else {
            for (const TestCase& test : testcases_of(entry)) {
                write_testcase(cases, input, test);
                ++suite_tests;
                if (!test.violations.empty()) ++suite_failures;
            }
        }
        tests += suite_tests;
        failures += suite_failures;
        errors += suite_errors;
        suites += fmt::format("  <testsuite name=\"{}\" tests=\"{}\" failures=\"{}\" errors=\"{}\" skipped=\"0\">\n",
                              xml_escape(input), suite_tests, suite_failures, suite_errors);
        suites += cases;
        suites += "  </testsuite>\n";
    }
    return fmt::format("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
                       "<testsuites name=\"mien-check\" tests=\"{}\" failures=\"{}\" errors=\"{}\">\n{}</testsuites>\n",
                       tests, failures, errors, suites);
}

void write_junit(const std::string& path, const json& report) {
    const std::string xml = junit_xml(report);
    const fs::path target(path);
    std::error_code ec;
    const fs::path partial = target.string() + ".partial";
    {
        std::ofstream out(partial, std::ios::binary);
        out << xml;
        out.close();
        if (!out) {
            const std::string why = std::strerror(errno);
            fs::remove(partial, ec);
            throw std::runtime_error(fmt::format("cannot write the JUnit report {}: {}", path, why));
        }
    }
    fs::rename(partial, target, ec);
    if (ec) {
        const std::string why = ec.message();
        fs::remove(partial, ec);
        throw std::runtime_error(fmt::format("cannot write the JUnit report {}: {}", path, why));
    }
}

}  // namespace mien::tools

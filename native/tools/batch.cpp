#include "batch.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <condition_variable>
#include <exception>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "junit.hpp"

namespace mien::tools {

namespace fs = std::filesystem;

namespace {

bool is_take(const fs::path& path) {
    std::string ext = path.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return ext == ".csv" || ext == ".blend";
}

bool hidden(const fs::path& path) {
    const std::string name = path.filename().string();
    return !name.empty() && name.front() == '.';
}

}  // namespace

void add_batch_options(CLI::App& app, BatchOptions& options) {
    app.add_option("-j,--jobs", options.jobs, "takes checked at once, each on a thread of its own (default 1; 0: one per core)");
    app.add_option("--junit", options.junit,
                   "write a JUnit XML report to this file: a test suite per take, a test case per requirement");
    app.add_flag("--exit-zero", options.exit_zero,
                 "exit 0 once every report is written, whatever was found (the verdict is the report's \"exit\"); "
                 "for farm tasks, which a non-zero exit would retry");
    app.add_flag("--gate", options.gate,
                 "the inputs are --json reports written before: print their takes and exit with their verdict");
}

std::vector<std::string> expand_inputs(const std::vector<std::string>& inputs) {
    std::vector<std::string> out;
    for (const auto& input : inputs) {
        std::error_code ec;
        if (!fs::is_directory(input, ec)) {
            out.push_back(input);
            continue;
        }
        std::vector<std::string> takes;
        fs::recursive_directory_iterator it(input, fs::directory_options::skip_permission_denied, ec), end;
        if (ec) throw std::runtime_error(fmt::format("cannot list the folder {}: {}", input, ec.message()));
        for (; it != end; it.increment(ec)) {
            if (ec) throw std::runtime_error(fmt::format("cannot list the folder {}: {}", input, ec.message()));
            if (hidden(it->path())) {
                if (it->is_directory(ec)) it.disable_recursion_pending();
                continue;
            }
            if (it->is_regular_file(ec) && is_take(it->path())) takes.push_back(it->path().string());
        }
        if (takes.empty()) throw std::runtime_error(fmt::format("the folder {} holds no take (.csv or .blend)", input));
        std::sort(takes.begin(), takes.end());
        out.insert(out.end(), takes.begin(), takes.end());
    }
    return out;
}

void refuse_output_over_input(const std::string& option, const std::string& output, const std::vector<std::string>& inputs) {
    if (output.empty()) return;
    std::error_code ec;
    for (const auto& input : inputs) {
        const bool same = fs::exists(output, ec) ? fs::equivalent(output, input, ec)
                                                  : fs::weakly_canonical(output, ec) == fs::weakly_canonical(input, ec);
        if (same) throw std::runtime_error(fmt::format("{} {} is an input; it would be overwritten", option, output));
    }
}

void run_in_order(size_t n, unsigned jobs, const std::function<void(size_t)>& work, const std::function<void(size_t)>& done) {
    if (jobs == 0) jobs = std::max(1u, std::thread::hardware_concurrency());
    const size_t threads = std::min<size_t>(jobs, n);
    if (threads <= 1) {
        for (size_t i = 0; i < n; ++i) {
            work(i);
            done(i);
        }
        return;
    }
    std::mutex mutex;
    std::condition_variable finished_one;
    std::vector<char> finished(n, 0);
    std::vector<std::exception_ptr> failures(n);
    std::atomic<size_t> next{0};
    std::atomic<bool> stop{false};
    auto worker = [&] {
        for (size_t i; !stop && (i = next++) < n;) {
            std::exception_ptr failure;
            try {
                work(i);
            } catch (...) {
                failure = std::current_exception();
            }
            {
                std::lock_guard lock(mutex);
                finished[i] = 1;
                failures[i] = failure;
            }
            finished_one.notify_one();
        }
    };
    // On every way out, work not yet begun is called off and the pool is joined. (std::thread,
    // not std::jthread, which not every standard library the release builds use provides.)
    struct Pool {
        std::atomic<bool>& stop;
        std::vector<std::thread> threads;
        ~Pool() {
            stop = true;
            for (auto& t : threads) t.join();
        }
    } pool{stop, {}};
    for (size_t t = 0; t < threads; ++t) pool.threads.emplace_back(worker);
    for (size_t i = 0; i < n; ++i) {
        std::exception_ptr failure;
        {
            std::unique_lock lock(mutex);
            finished_one.wait(lock, [&] { return finished[i] != 0; });
            failure = failures[i];
        }
        if (failure) std::rethrow_exception(failure);
        done(i);
    }
}

int entry_exit_status(const json& entry) {
    const std::string status = entry.value("status", "");
    return status == "pass" ? 0 : status == "error" ? 2 : 1;
}

int worst_exit_status(const json& entries) {
    int worst = 0;
    for (const auto& entry : entries) worst = std::max(worst, entry_exit_status(entry));
    return worst;
}

void print_take_line(const json& entry) {
    const std::string input = entry.value("input", "");
    if (entry_exit_status(entry) == 2) {
        std::fflush(stdout);
        fmt::print(stderr, "mien-check: {}: error: {}\n", input, entry.value("error", "unknown error"));
        return;
    }
    std::string verdict = "PASS";
    const json violations = entry.value("violations", json::array());
    if (!violations.empty()) {
        // Requirements in the order they are first met, as the report lists them.
        std::vector<std::pair<std::string, size_t>> counts;
        for (const auto& v : violations) {
            const std::string name = v.value("requirement", "");
            auto it = std::find_if(counts.begin(), counts.end(), [&](const auto& c) { return c.first == name; });
            if (it == counts.end()) counts.emplace_back(name, 1);
            else ++it->second;
        }
        std::stable_sort(counts.begin(), counts.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
        verdict = fmt::format("{} violation{} (", violations.size(), violations.size() == 1 ? "" : "s");
        for (size_t i = 0; i < counts.size(); ++i) verdict += fmt::format("{}{} {}", i ? ", " : "", counts[i].first, counts[i].second);
        verdict += ")";
    }
    const std::string object = entry.contains("object") ? fmt::format(" object {},", entry.value("object", "")) : "";
    fmt::print("{}:{} {} channels, {} keys, {} constraints checked: {}\n", input, object, entry.value("channels", 0),
               entry.value("keys", 0), entry.value("checked", 0), verdict);
}

void print_total(const json& entries) {
    size_t passed = 0, failed = 0, bad = 0, violations = 0;
    for (const auto& entry : entries) {
        switch (entry_exit_status(entry)) {
            case 0: ++passed; break;
            case 1:
                ++failed;
                violations += entry.value("violations", json::array()).size();
                break;
            default: ++bad;
        }
    }
    fmt::print("{} inputs: {} pass, {} with violations ({} in all), {} bad\n", entries.size(), passed, failed, violations, bad);
}

int run_gate(const std::vector<std::string>& reports, const BatchOptions& options) {
    json merged;
    merged["tool"] = "mien-check";
    merged["gate"] = reports;
    merged["inputs"] = json::array();
    for (const auto& path : reports) {
        json report;
        std::string problem;
        std::ifstream in(path);
        if (!in) {
            problem = fs::exists(path) ? "cannot read the report" : "no report: no such file (did its check run?)";
        } else {
            try {
                report = json::parse(in);
                if (!report.is_object() || report.value("tool", "") != "mien-check" || !report.contains("inputs") ||
                    !report["inputs"].is_array())
                    problem = "not a mien-check --json report";
            } catch (const json::exception& e) {
                problem = fmt::format("not a mien-check --json report: {}", e.what());
            }
        }
        if (!problem.empty()) {
            merged["inputs"].push_back(json{{"input", path}, {"kind", "report"}, {"status", "error"}, {"error", problem}});
            continue;
        }
        for (auto& entry : report["inputs"]) merged["inputs"].push_back(std::move(entry));
    }
    for (const auto& entry : merged["inputs"]) print_take_line(entry);
    print_total(merged["inputs"]);
    const int verdict = worst_exit_status(merged["inputs"]);
    if (!options.junit.empty()) {
        try {
            write_junit(options.junit, merged);
        } catch (const std::exception& e) {
            fmt::print(stderr, "mien-check: error: {}\n", e.what());
            return 2;
        }
    }
    return options.exit_zero ? 0 : verdict;
}

}  // namespace mien::tools

// Batches of takes for mien-check: folders expanded into takes, takes checked on several
// threads and reported in input order, one line per take and a total, and the gate that reads
// reports written earlier (on a farm, by other tasks) and exits with their verdict.
//
// Everything here works on the report's JSON entries (one per input, as --json writes them),
// so a batch line, a JUnit test case and a gate verdict all say what the JSON says.
#pragma once

#include <CLI/CLI.hpp>
#include <cstddef>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace mien::tools {

using json = nlohmann::ordered_json;

struct BatchOptions {
    unsigned jobs = 1;       // threads checking takes; 0: one per core
    std::string junit;       // JUnit XML report to write, or empty
    bool exit_zero = false;  // exit 0 once the reports are written, whatever their verdict
    bool gate = false;       // the inputs are JSON reports: exit with their verdict
};

// Adds -j/--jobs, --junit, --exit-zero and --gate to the command line.
void add_batch_options(CLI::App& app, BatchOptions& options);

// The inputs with every folder replaced by the takes (.csv, .blend) below it, recursively, in
// path order; files are kept as given, even missing ones (they are reported as bad input).
// Throws std::runtime_error for a folder that holds no take, before anything is checked.
std::vector<std::string> expand_inputs(const std::vector<std::string>& inputs);

// Throws std::runtime_error when `output` names one of the inputs (it would be overwritten).
void refuse_output_over_input(const std::string& option, const std::string& output,
                              const std::vector<std::string>& inputs);

// Runs work(0) ... work(n-1) on `jobs` threads (0: one per core) and calls done(i) on the
// calling thread in index order, each as soon as it and every index before it are finished.
// An exception from work(i) is rethrown by this function in place of done(i).
void run_in_order(size_t n, unsigned jobs, const std::function<void(size_t)>& work,
                  const std::function<void(size_t)>& done);

// 0 pass, 1 findings, 2 bad input: the exit status one report entry stands for.
int entry_exit_status(const json& entry);
// The worst of the entries' exit statuses (0 for none).
int worst_exit_status(const json& entries);

// "PATH: 52 channels, 57876 keys, 2043 constraints checked: 65 violations (slider range 52,
// jaw range 8, ...)" on stdout, or "PATH: error: WHAT" on stderr.
void print_take_line(const json& entry);
// "N inputs: P pass, F with violations (V in all), B bad" on stdout.
void print_total(const json& entries);

// The gate: reads each mien-check JSON report in `reports`, prints one line per take and the
// total, writes options.junit if given, and returns the worst verdict (2 for a report that is
// missing or is not a mien-check report).
int run_gate(const std::vector<std::string>& reports, const BatchOptions& options);

}  // namespace mien::tools

// mien-check: check Live Link Face takes (.csv, natively) and Blender scenes (.blend, through
// Blender in the background) against requirement files, for pipelines.
//
//   mien-check INPUT... --requirements FILE [--requirements FILE ...] [--object NAME]
//              [--json REPORT] [--fps N] [--expressions DIR] [--all] [--allow-empty]
//              [--no-slider-check]
//
// Exit status: 0 every input meets every requirement, 1 some input has violations, 2 bad input
// (unreadable file, bad requirements, unknown object, Blender failed, an empty requirement set);
// always with a message. Whatever the input, mien-check exits with one of these (no exception
// leaves main), and everything it prints or writes is valid UTF-8 (check/utf8.hpp).
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#ifdef _WIN32
#define WIN32_LEAN_AND_MEAN
#define NOMINMAX
#define NOGDI
#include <windows.h>
#else
#include <fcntl.h>
#include <malloc.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>
#endif

#include <algorithm>
#include <bit>
#include <cctype>
#include <chrono>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "batch.hpp"
#include "junit.hpp"
#include "mien/check.hpp"
#include "mien/mien.h"
#include "mien/utf8.hpp"

#ifdef _WIN32
// run_blender returns Blender's exit code itself on Windows, where there are no signals.
#define WIFSIGNALED(status) false
#define WTERMSIG(status) 0
#define WEXITSTATUS(status) (status)
#else
extern char** environ;
#endif

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;
using mien::escape_invalid_utf8;

namespace {

using ChannelData = mien::check::Channel;
using mien::check::InputError;
using mien::check::Take;
using CheckSettings = mien::check::Settings;

struct InputResult {
    std::string path;
    std::string kind;
    std::string status;  // "pass", "violations", "error"
    std::string error;
    Take take;
    size_t keys = 0;
    json check;  // the engine's report (mien_check_json)
};

std::string lower_extension(const std::string& path) {
    std::string ext = fs::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return ext;
}

// Phase timings for --timings (stderr), to see where the time of a check goes.
struct Timings {
    bool on = false;
    std::chrono::steady_clock::time_point last = std::chrono::steady_clock::now();
    std::mutex mutex;  // takes may be checked on several threads (-j)
    void mark(const std::string& what) {
        if (!on) return;
        std::lock_guard lock(mutex);
        auto now = std::chrono::steady_clock::now();
        if (on)
            fmt::print(stderr, "mien-check: {:8.3f} s  {}\n", std::chrono::duration<double>(now - last).count(),
                       escape_invalid_utf8(what));
        last = now;
    }
};
Timings timings;

// ---- .blend through Blender -----------------------------------------------------------------

fs::path executable_dir() {
    std::error_code ec;
    fs::path self = fs::read_symlink("/proc/self/exe", ec);
    return ec ? fs::current_path() : self.parent_path();
}

fs::path find_export_script() {
    if (const char* env = std::getenv("MIEN_BLENDER_EXPORT"); env && *env) {
        if (!fs::is_regular_file(env))
            throw InputError(fmt::format("$MIEN_BLENDER_EXPORT is '{}', which is not a file", env));
        return env;
    }
    fs::path dir = executable_dir();
    for (const fs::path& candidate : {dir / "../share/mien/mien_check_export.py", dir / "mien_check_export.py"})
        if (fs::is_regular_file(candidate)) return fs::weakly_canonical(candidate);
    throw InputError(fmt::format("cannot find mien_check_export.py (looked in {}/../share/mien and {}); "
                                 "set $MIEN_BLENDER_EXPORT",
                                 dir.string(), dir.string()));
}

std::string tail_of_file(const fs::path& path, size_t max_lines) {
    std::ifstream in(path);
    std::vector<std::string> lines;
    std::string line;
    while (std::getline(in, line))
        if (!line.empty()) lines.push_back(line);
    std::string out;
    size_t first = lines.size() > max_lines ? lines.size() - max_lines : 0;
    for (size_t i = first; i < lines.size(); ++i) out += "\n    " + lines[i];
    return out;
}

// One .blend's export: the JSON (or {"error": ...}) and its numbers (mien_check_export.py).
struct Export {
    json meta;
    std::vector<float> numbers;
};

std::vector<float> read_floats(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError(fmt::format("the Blender export has no numbers file {}", path.string()));
    in.seekg(0, std::ios::end);
    auto size = static_cast<size_t>(in.tellg());
    if (size % sizeof(float) != 0) throw InputError("the Blender export's numbers file is truncated");
    std::vector<float> out(size / sizeof(float));
    in.seekg(0);
    in.read(reinterpret_cast<char*>(out.data()), static_cast<std::streamsize>(size));
    if (!in) throw InputError("cannot read the Blender export's numbers file");
    static_assert(sizeof(float) == 4 && std::numeric_limits<float>::is_iec559);
    if constexpr (std::endian::native == std::endian::big)
        for (float& f : out) f = std::bit_cast<float>(__builtin_bswap32(std::bit_cast<uint32_t>(f)));
    return out;
}

// ---- a short Blender start ------------------------------------------------------------------
//
// Blender 3.4 spends about half of a background start importing and registering the Python
// of its user interface (scripts/startup: bl_ui, bl_operators, ...; Debian ships them without
// compiled bytecode, and Blender writes none) and the factory add-ons (cycles, glTF, FBX, ...).
// The export needs none of it: only bpy's own modules (scripts/modules). So mien-check points
// BLENDER_SYSTEM_SCRIPTS at a folder of its own holding a link to the real scripts/modules and
// one startup module that disables the factory add-ons before they are enabled. Everything the
// export reads (open_mainfile, F-curves, keyframes, fc.evaluate) is Blender's C code, so the
// numbers are the same (tested: the reports of a full and a short start are byte-identical).
// When Blender's scripts folder cannot be found, or the short start does not reach the export
// script, Blender is run as usual. $MIEN_BLENDER_FULL_START=1 always runs it as usual.

constexpr const char* kNoAddonsStartup = R"(# Written by mien-check: a background export needs no add-ons.
import bpy


def register():
    addons = bpy.context.preferences.addons
    for addon in list(addons):
        addons.remove(addon)


def unregister():
    pass
)";

bool is_blender_scripts_dir(const fs::path& dir) {
    std::error_code ec;
    return fs::is_regular_file(dir / "modules" / "bpy" / "__init__.py", ec) && fs::is_directory(dir / "startup" / "bl_ui", ec);
}

// The executable `name` resolves to (through $PATH when it has no slash), symlinks resolved.
std::optional<fs::path> resolve_executable(const std::string& name) {
    std::error_code ec;
#ifdef _WIN32
    // No execute bit; PATH entries are separated by ';', and "blender" means blender.exe.
    auto usable = [&](const fs::path& p) { return fs::is_regular_file(p, ec); };
    const bool has_folder = name.find_first_of("/\\") != std::string::npos;
    const char separator = ';';
    const std::string file = fs::path(name).has_extension() ? name : name + ".exe";
#else
    auto usable = [&](const fs::path& p) { return fs::is_regular_file(p, ec) && access(p.c_str(), X_OK) == 0; };
    const bool has_folder = name.find('/') != std::string::npos;
    const char separator = ':';
    const std::string& file = name;
#endif
    fs::path found;
    if (has_folder) {
        if (usable(file)) found = file;
    } else if (const char* path = std::getenv("PATH")) {
        std::stringstream dirs(path);
        std::string dir;
        while (std::getline(dirs, dir, separator))
            if (usable(fs::path(dir.empty() ? "." : dir) / file)) {
                found = fs::path(dir.empty() ? "." : dir) / file;
                break;
            }
    }
    if (found.empty()) return std::nullopt;
    fs::path real = fs::canonical(found, ec);
    return ec ? std::nullopt : std::optional<fs::path>(real);
}

// Blender's own system scripts folder: $BLENDER_SYSTEM_SCRIPTS when set, else where the
// layouts Blender is shipped in keep it next to the executable: BIN/X.Y/scripts (blender.org
// builds), BIN/../share/blender/X.Y/scripts or BIN/../share/blender/scripts (distributions).
// Nothing unless exactly one candidate holds bpy's modules and the startup scripts.
std::optional<fs::path> blender_system_scripts(const std::string& blender) {
    if (const char* env = std::getenv("BLENDER_SYSTEM_SCRIPTS"); env && *env)
        return is_blender_scripts_dir(env) ? std::optional<fs::path>(env) : std::nullopt;
    std::optional<fs::path> exe = resolve_executable(blender);
    if (!exe) return std::nullopt;
    const fs::path bin = exe->parent_path();
    std::vector<fs::path> found;
    auto versioned = [&](const fs::path& dir) {
        std::error_code ec;
        for (const auto& entry : fs::directory_iterator(dir, ec)) {
            const std::string name = entry.path().filename().string();
            const size_t dot = name.find('.');
            bool version = dot != std::string::npos && dot > 0 && dot + 1 < name.size() &&
                           std::all_of(name.begin(), name.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)) || c == '.'; });
            if (version && is_blender_scripts_dir(entry.path() / "scripts")) found.push_back(entry.path() / "scripts");
        }
    };
    versioned(bin);
    versioned(bin / ".." / "share" / "blender");
    if (is_blender_scripts_dir(bin / ".." / "share" / "blender" / "scripts")) found.push_back(bin / ".." / "share" / "blender" / "scripts");
    if (found.size() != 1) return std::nullopt;
    std::error_code ec;
    fs::path real = fs::canonical(found.front(), ec);
    return ec ? std::nullopt : std::optional<fs::path>(real);
}

// Lays out the short start's scripts folder in `dir`; false (and nothing to use) on failure.
bool make_short_start_scripts(const fs::path& system_scripts, const fs::path& dir) {
    std::error_code ec;
    fs::create_directories(dir / "startup", ec);
    if (ec) return false;
    fs::create_directory_symlink(system_scripts / "modules", dir / "modules", ec);
    if (ec) return false;
    std::ofstream out(dir / "startup" / "mien_check_no_addons.py");
    out << kNoAddonsStartup;
    out.close();
    return static_cast<bool>(out);
}

#ifdef _WIN32
// One argument of a Windows command line, quoted the way CommandLineToArgvW splits it again.
std::string quote_argument(const std::string& arg) {
    if (!arg.empty() && arg.find_first_of(" \t\n\v\"") == std::string::npos) return arg;
    std::string out = "\"";
    size_t backslashes = 0;
    for (char c : arg) {
        if (c == '\\') {
            ++backslashes;
            continue;
        }
        out.append(c == '"' ? 2 * backslashes + 1 : backslashes, '\\');
        backslashes = 0;
        out += c;
    }
    out.append(2 * backslashes, '\\');
    return out + "\"";
}

// Runs Blender with `args`, stdout and stderr into `log`; `extra_env` ("NAME=value") added to
// the environment it inherits. Returns Blender's exit code.
int run_blender(const std::vector<std::string>& args, const std::vector<std::string>& extra_env, const fs::path& log) {
    std::string command;
    for (const auto& a : args) command += (command.empty() ? "" : " ") + quote_argument(a);
    SECURITY_ATTRIBUTES inherit{sizeof(SECURITY_ATTRIBUTES), nullptr, TRUE};
    HANDLE out = CreateFileA(log.string().c_str(), GENERIC_WRITE, FILE_SHARE_READ, &inherit, CREATE_ALWAYS,
                             FILE_ATTRIBUTE_NORMAL, nullptr);
    HANDLE in = CreateFileA("NUL", GENERIC_READ, FILE_SHARE_READ | FILE_SHARE_WRITE, &inherit, OPEN_EXISTING,
                            FILE_ATTRIBUTE_NORMAL, nullptr);
    if (out == INVALID_HANDLE_VALUE || in == INVALID_HANDLE_VALUE) {
        if (out != INVALID_HANDLE_VALUE) CloseHandle(out);
        if (in != INVALID_HANDLE_VALUE) CloseHandle(in);
        throw InputError(fmt::format("cannot write Blender's log {}: Windows error {}", log.string(), GetLastError()));
    }
    // The child inherits this process's environment; the extra variables are set around its start.
    std::vector<std::pair<std::string, std::optional<std::string>>> saved;
    for (const auto& e : extra_env) {
        std::string name = e.substr(0, e.find('='));
        const char* old = std::getenv(name.c_str());
        saved.emplace_back(name, old ? std::optional<std::string>(old) : std::nullopt);
        SetEnvironmentVariableA(name.c_str(), e.substr(name.size() + 1).c_str());
    }
    STARTUPINFOA startup{};
    startup.cb = sizeof(startup);
    startup.dwFlags = STARTF_USESTDHANDLES;
    startup.hStdInput = in;
    startup.hStdOutput = out;
    startup.hStdError = out;
    PROCESS_INFORMATION process{};
    BOOL started = CreateProcessA(nullptr, command.data(), nullptr, nullptr, TRUE, 0, nullptr, nullptr, &startup, &process);
    DWORD error = started ? 0 : GetLastError();
    for (const auto& [name, value] : saved) SetEnvironmentVariableA(name.c_str(), value ? value->c_str() : nullptr);
    CloseHandle(out);
    CloseHandle(in);
    if (!started)
        throw InputError(fmt::format("cannot run Blender '{}': Windows error {} (install Blender or set $MIEN_BLENDER)",
                                     args.front(), error));
    WaitForSingleObject(process.hProcess, INFINITE);
    DWORD code = 1;
    GetExitCodeProcess(process.hProcess, &code);
    CloseHandle(process.hProcess);
    CloseHandle(process.hThread);
    return static_cast<int>(code);
}
#else
// Runs Blender with `args`, stdout and stderr into `log`; `extra_env` ("NAME=value") added to
// this process's environment. Returns waitpid's status.
int run_blender(const std::vector<std::string>& args, const std::vector<std::string>& extra_env, const fs::path& log) {
    std::vector<std::string> env_strings = extra_env;
    for (char** e = environ; *e; ++e) {
        std::string_view entry(*e);
        bool replaced = std::any_of(extra_env.begin(), extra_env.end(), [&](const std::string& x) {
            return entry.substr(0, entry.find('=') + 1) == std::string_view(x).substr(0, x.find('=') + 1);
        });
        if (!replaced) env_strings.emplace_back(entry);
    }
    std::vector<char*> envp;
    for (auto& e : env_strings) envp.push_back(e.data());
    envp.push_back(nullptr);
    std::vector<std::string> args_copy = args;
    std::vector<char*> argv;
    for (auto& a : args_copy) argv.push_back(a.data());
    argv.push_back(nullptr);

    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
    pid_t pid = 0;
    int rc = posix_spawnp(&pid, args.front().c_str(), &actions, nullptr, argv.data(), envp.data());
    posix_spawn_file_actions_destroy(&actions);
    if (rc != 0)
        throw InputError(fmt::format("cannot run Blender '{}': {} (install Blender, pass --blender PATH or set $MIEN_BLENDER)", args.front(),
                                     std::strerror(rc)));
    int status = 0;
    while (waitpid(pid, &status, 0) < 0) {
        if (errno != EINTR) throw InputError(fmt::format("waiting for Blender failed: {}", std::strerror(errno)));
    }
    return status;
}
#endif

// Runs one Blender for all .blend inputs; returns each input's export (or error).
std::map<std::string, Export> export_blends(const std::vector<std::string>& paths, const std::optional<std::string>& object,
                                          int samples_per_frame, const std::string& blender) {
    std::map<std::string, Export> out;
    if (paths.empty()) return out;
    fs::path script = find_export_script();

    const char* tmp_env = std::getenv("TMPDIR");
    std::string tmpl = fmt::format("{}/mien-check-XXXXXX", tmp_env && *tmp_env ? tmp_env : "/tmp");
    std::vector<char> buf(tmpl.begin(), tmpl.end());
    buf.push_back('\0');
    if (!mkdtemp(buf.data())) throw InputError(fmt::format("cannot create a temporary folder {}: {}", tmpl, std::strerror(errno)));
    fs::path tmp(buf.data());
    struct Cleanup {
        fs::path dir;
        ~Cleanup() {
            std::error_code ec;
            fs::remove_all(dir, ec);
        }
    } cleanup{tmp};

    const fs::path ready = tmp / "ready";  // the export script writes it once bpy works
    std::vector<std::string> args = {blender, "--background", "-noaudio", "--factory-startup", "--disable-autoexec",
                                     "--python-exit-code", "3", "--python", script.string(), "--", "--ready", ready.string()};
    if (object) {
        args.push_back("--object");
        args.push_back(*object);
    }
    args.push_back("--samples-per-frame");
    args.push_back(std::to_string(samples_per_frame));
    std::vector<fs::path> outputs;
    for (size_t i = 0; i < paths.size(); ++i) {
        outputs.push_back(tmp / fmt::format("export-{}.json", i));
        args.push_back("--job");
        args.push_back(fs::absolute(paths[i]).string());
        args.push_back(outputs.back().string());
    }
    fs::path log = tmp / "blender.log";

    int status = 0;
    bool short_start = false;
    const char* full = std::getenv("MIEN_BLENDER_FULL_START");
    if (!(full && *full && std::strcmp(full, "0") != 0)) {
        std::optional<fs::path> system_scripts = blender_system_scripts(blender);
        const fs::path scripts = tmp / "scripts";
        if (system_scripts && make_short_start_scripts(*system_scripts, scripts)) {
            status = run_blender(args, {"BLENDER_SYSTEM_SCRIPTS=" + scripts.string()}, log);
            short_start = fs::exists(ready);
            if (!short_start) timings.mark("short Blender start did not reach the export; running Blender as usual");
        }
    }
    if (!short_start) status = run_blender(args, {}, log);
    if (timings.on) fmt::print(stderr, "mien-check: Blender started {}\n", short_start ? "short (bpy modules only)" : "as usual");
    std::string failure;
    if (WIFSIGNALED(status))
        failure = fmt::format("Blender was killed by signal {}", WTERMSIG(status));
    else if (WEXITSTATUS(status) != 0)
        failure = fmt::format("Blender exited with status {}", WEXITSTATUS(status));

    for (size_t i = 0; i < paths.size(); ++i) {
        std::ifstream in(outputs[i]);
        Export& e = out[paths[i]];
        if (!in) {
            e.meta = json{{"error", fmt::format("{}; its last output:{}",
                                                failure.empty() ? "Blender wrote no export" : failure,
                                                tail_of_file(log, 8))}};
            continue;
        }
        try {
            e.meta = json::parse(in);
            if (!e.meta.contains("error")) e.numbers = read_floats(outputs[i].string() + ".bin");
        } catch (const json::exception& x) {
            e.meta = json{{"error", fmt::format("the Blender export is not valid JSON: {}", x.what())}};
        } catch (const InputError& x) {
            e.meta = json{{"error", x.what()}};
        }
    }
    return out;
}

// The curve between keys as exported (mien_check_export.py): interpolation, left handles and
// right handles (5 n floats) when it has Bezier segments, and Blender's samples (2 m floats).
void between_keys(ChannelData& ch, const float* handles, size_t n, const float* samples, size_t m) {
    if (!handles && m == 0) return;  // straight lines between keys
    for (size_t i = 0; i < m; ++i) {
        // Frames stored as float32 can round onto the previous sample's far from frame 0.
        if (!ch.samples.empty() && !(samples[2 * i] > ch.samples[ch.samples.size() - 2])) continue;
        ch.samples.push_back(samples[2 * i]);
        ch.samples.push_back(samples[2 * i + 1]);
    }
    for (size_t k = 0; k < n; ++k) {
        ch.co.push_back(ch.times[k]);
        ch.co.push_back(ch.values[k]);
    }
    if (!handles) return;  // a curve with F-modifiers, or only easing segments: Blender's samples
    for (size_t k = 0; k < n; ++k) ch.interpolation.push_back(static_cast<int32_t>(handles[k]));  // the enum, as floats
    ch.handle_left.assign(handles + n, handles + 3 * n);
    ch.handle_right.assign(handles + 3 * n, handles + 5 * n);
}

Take take_from_export(const Export& x, std::optional<double> fps) {
    const json& j = x.meta;
    if (j.contains("error")) throw InputError(j["error"].get<std::string>());
    Take take;
    take.kind = "blend";
    try {
        take.object = j.at("object").get<std::string>();
        double scene_fps = j.at("fps").get<double>();
        take.fps = fps.value_or(scene_fps);
        if (fps && std::fabs(*fps - scene_fps) > 1e-9)
            take.notes.push_back(fmt::format("--fps {} overrides the scene's {} fps for seconds in requirements", *fps, scene_fps));
        take.extra["scene_fps"] = scene_fps;
        take.extra["frame_start"] = j.at("frame_start");
        take.extra["frame_end"] = j.at("frame_end");
        for (const auto& c : j.at("channels")) {
            ChannelData ch;
            ch.name = c.at("name").get<std::string>();
            ch.value_min = c.at("slider_min").get<double>();
            ch.value_max = c.at("slider_max").get<double>();
            ch.neutral = std::clamp(0.0, ch.value_min, ch.value_max);
            auto offset = c.at("offset").get<size_t>();
            auto n = c.at("keys").get<size_t>();
            bool handles = c.at("handles").get<bool>();
            auto m = c.at("samples").get<size_t>();
            size_t count = 2 * n + (handles ? 5 * n : 0) + 2 * m;
            if (offset > x.numbers.size() || count > x.numbers.size() - offset)
                throw InputError(fmt::format("the Blender export of channel '{}' has fewer numbers than it declares", ch.name));
            const float* p = x.numbers.data() + offset;
            for (size_t i = 0; i < n; ++i) {
                ch.times.push_back(p[2 * i]);
                ch.values.push_back(p[2 * i + 1]);
            }
            between_keys(ch, handles ? p + 2 * n : nullptr, n, p + 2 * n + (handles ? 5 * n : 0), m);
            take.channels.push_back(std::move(ch));
        }
        for (const auto& n : j.at("notes")) take.notes.push_back(n.get<std::string>());
    } catch (const json::exception& e) {
        throw InputError(fmt::format("the Blender export is malformed: {}", e.what()));
    }
    if (take.channels.empty()) throw InputError(fmt::format("object '{}' has no shape keys besides the basis", take.object));
    return take;
}

// The default expression library: installed beside the tool (<prefix>/share/mien/expressions),
// else, for a binary in its build tree, the source tree's expressions/.
std::optional<fs::path> default_expressions() {
    std::error_code ec;
    const fs::path dir = executable_dir();
    if (fs::is_directory(dir / ".." / "share" / "mien" / "expressions", ec))
        return fs::weakly_canonical(dir / ".." / "share" / "mien" / "expressions", ec);
#if defined(MIEN_BUILD_TOOLS_DIR) && defined(MIEN_SOURCE_EXPRESSIONS_DIR)
    if (fs::equivalent(dir, MIEN_BUILD_TOOLS_DIR, ec) && fs::is_directory(MIEN_SOURCE_EXPRESSIONS_DIR, ec))
        return fs::path(MIEN_SOURCE_EXPRESSIONS_DIR);
#endif
    return std::nullopt;
}

// ---- output ---------------------------------------------------------------------------------

std::string num(const json& j) {
    if (j.is_null()) return "undefined";
    double x = j.get<double>();
    if (x == 0) return "0";
    return fmt::format("{:.6g}", x);
}

std::string interval_text(const json& allowed) {
    auto end = [](const json& j, const char* inf) { return j.is_null() ? std::string(inf) : num(j); };
    return fmt::format("[{}, {}]", end(allowed[0], "-inf"), end(allowed[1], "inf"));
}

double excess(const json& v) {
    if (v["measured"].is_null()) return INFINITY;
    double m = v["measured"].get<double>();
    double lo = v["allowed"][0].is_null() ? -INFINITY : v["allowed"][0].get<double>();
    double hi = v["allowed"][1].is_null() ? INFINITY : v["allowed"][1].get<double>();
    return std::max(lo - m, m - hi);
}

std::string join(const json& array, const char* sep, bool numbers) {
    std::string out;
    for (size_t i = 0; i < array.size(); ++i) {
        if (i) out += sep;
        out += numbers ? num(array[i]) : array[i].get<std::string>();
    }
    return out;
}

std::string violation_line(const json& v, double fps) {
    if (v["kind"] == "gap") {
        const double length = v["measured"].get<double>();
        return fmt::format("frame {}-{}  no keys for {} frames ({:.3g} s), more than {} frames ({:.3g} s)",
                           num(v["frames"][0]), num(v["frames"][1]), num(v["measured"]), length / fps,
                           num(v["allowed"][1]), v["allowed"][1].get<double>() / fps);
    }
    std::string where = "frame " + join(v["frames"], "-", true);
    if (v["kind"] == "between_keys")
        where += fmt::format(" (between keys at {} and {})", v["between"][0].is_null() ? "-inf" : num(v["between"][0]),
                             v["between"][1].is_null() ? "inf" : num(v["between"][1]));
    std::string measure = v["measure"].get<std::string>();
    std::string unit = measure == "speed" ? "/frame" : "";
    return fmt::format("{}  {}  {} {}{} not in {}{}", where, join(v["channels"], ",", false), measure, num(v["measured"]),
                       unit, interval_text(v["allowed"]), unit);
}

// One line for the track, one per missed cue with the line of the track that poses it.
void print_lipsync(const json& l) {
    const json& checked = l["checked"];
    fmt::print("  lip-sync {}: {} cues checked, {}\n", escape_invalid_utf8(l["track"].get<std::string>()), checked.size(),
               l["missed"].get<size_t>() == 0 ? std::string("all shown") : fmt::format("{} missed", l["missed"].get<size_t>()));
    for (const auto& note : l["notes"]) fmt::print("    note: {}\n", escape_invalid_utf8(note.get<std::string>()));
    for (const auto& c : checked)
        if (!c["met"].get<bool>())
            fmt::print("    missed: line {} '{}' at {:.2f}-{:.2f} s: {}\n", c["line"].get<int>(), c["shape"].get<std::string>(),
                       c["start"].get<double>(), c["end"].get<double>(), c["reason"].get<std::string>());
}

void print_summary(const InputResult& r, bool all) {
    if (r.status == "error") {
        std::fflush(stdout);
        fmt::print(stderr, "mien-check: {}: error: {}\n", escape_invalid_utf8(r.path), escape_invalid_utf8(r.error));
        return;
    }
    const json& violations = r.check["violations"];
    std::string what = r.take.kind == "blend" ? fmt::format(" object {},", r.take.object) : std::string();
    fmt::print("{}:{} {} channels, {} keys, {} constraints checked: {}\n", escape_invalid_utf8(r.path), what, r.take.channels.size(), r.keys,
               r.check["checked"].get<size_t>(),
               r.status == "pass"   ? std::string("PASS")
               : violations.empty() ? std::string("lip-sync cues missed")
                                    : fmt::format("{} violation{}", violations.size(), violations.size() == 1 ? "" : "s"));
    for (const auto& note : r.take.notes) fmt::print("  note: {}\n", escape_invalid_utf8(note));
    if (r.check.contains("lipsync")) print_lipsync(r.check["lipsync"]);
    if (const size_t across = r.check.value("across_gaps", size_t{0}); across > 0)
        fmt::print("  note: {} rate constraint{} across tracking gaps not evaluated (the keys on both sides of a gap are "
                   "not motion)\n",
                   across, across == 1 ? "" : "s");
    // One group per requirement (and kind of check), in name order.
    std::map<std::pair<std::string, std::string>, std::vector<const json*>> groups;
    for (const auto& v : violations) groups[{v["requirement"].get<std::string>(), v["kind"].get<std::string>()}].push_back(&v);
    for (const auto& [key, list] : groups) {
        const json& first = *list.front();
        std::map<std::string, size_t> per_channel;
        for (const json* v : list) {
            std::string name = join((*v)["channels"], ",", false);
            per_channel[name.empty() ? "the take" : name]++;  // gaps belong to no channel
        }
        std::string channels;
        size_t shown = 0;
        for (const auto& [name, n] : per_channel) {
            if (shown == 4) {
                channels += fmt::format(", +{} more", per_channel.size() - 4);
                break;
            }
            channels += fmt::format("{}{} ({})", shown ? ", " : "", name, n);
            ++shown;
        }
        const json* worst = list.front();
        for (const json* v : list)
            if (excess(*v) > excess(*worst)) worst = v;
        std::string label = key.second == "between_keys" ? " between keys" : key.second == "gap" ? " (tracking gaps)" : std::string();
        std::string where = first["origin"].get<std::string>().empty()
                                ? std::string()
                                : fmt::format(", {}:{}", first["origin"].get<std::string>(), first["line"].get<int>());
        fmt::print("  {}{} [{}, {}{}{}]: {} violation{} in {}\n", key.first, label, first["source"].get<std::string>(),
                   first["scope"].get<std::string>(),
                   first["set"].get<std::string>().empty() ? std::string() : ", set " + first["set"].get<std::string>(),
                   where, list.size(), list.size() == 1 ? "" : "s", channels);
        fmt::print("    worst: {}\n", violation_line(*worst, r.take.fps));
        size_t limit = all ? list.size() : std::min<size_t>(list.size(), 5);
        for (size_t i = 0; i < limit; ++i) fmt::print("    {}\n", violation_line(*list[i], r.take.fps));
        if (limit < list.size()) fmt::print("    ... {} more (all of them with --all or in the --json report)\n", list.size() - limit);
    }
}

// `j` with every string (and key) made valid UTF-8; `escaped` counts the strings that were not.
json utf8_safe(const json& j, size_t& escaped) {
    auto safe = [&](const std::string& s) {
        if (mien::is_valid_utf8(s)) return s;
        ++escaped;
        return mien::escape_invalid_utf8(s);
    };
    if (j.is_string()) return safe(j.get<std::string>());
    if (j.is_array()) {
        json out = json::array();
        for (const auto& x : j) out.push_back(utf8_safe(x, escaped));
        return out;
    }
    if (j.is_object()) {
        json out = json::object();
        for (const auto& [k, v] : j.items()) out[safe(k)] = utf8_safe(v, escaped);
        return out;
    }
    return j;
}

json input_json(const InputResult& r) {
    json j;
    j["input"] = r.path;
    j["kind"] = r.kind;
    j["status"] = r.status;
    if (r.status == "error") {
        j["error"] = r.error;
        return j;
    }
    if (r.take.kind == "blend") j["object"] = r.take.object;
    j["fps"] = r.take.fps;
    j["channels"] = r.take.channels.size();
    j["keys"] = r.keys;
    for (const auto& [k, v] : r.take.extra.items()) j[k] = v;
    j["notes"] = r.take.notes;
    j["checked"] = r.check["checked"];
    j["samples"] = r.check["samples"];
    j["requirements"] = r.check["requirements"];
    if (r.check.contains("slider_check")) j["slider_check"] = r.check["slider_check"];
    j["across_gaps"] = r.check["across_gaps"];
    if (r.check.contains("max_gap")) j["max_gap"] = r.check["max_gap"];
    j["units"] = {{"frames", "frames at fps, counted as the input counts them (a take's first row is frame 1)"},
                  {"speed", "per frame (measured_per_second and allowed_per_second give it per second)"},
                  {"value", "the shape key's own units"}};
    j["violation_count"] = r.check["violations"].size();
    j["violations"] = r.check["violations"];
    if (r.check.contains("lipsync")) j["lipsync"] = r.check["lipsync"];
    return j;
}

// What every input of one run is checked with.
// What checking one input needs besides the input itself.
struct InputSettings {
    const CheckSettings& check;
    const std::optional<std::string>& object;
    std::optional<double> fps;
    const std::map<std::string, Export>& exports;  // of the .blend inputs
    std::string blender_error;                     // why there are no exports, if so
};

// Reads and checks one input into r (status, take, check); never throws. Safe to run for
// several inputs at once on threads of their own.
void check_input(InputResult& r, const InputSettings& settings, bool last) {
    try {
        if (r.kind == "unknown")
            throw InputError(fmt::format("unknown kind of input '{}': expected a .csv (Live Link Face) or a .blend",
                                         fs::path(r.path).extension().string()));
        std::error_code ec;
        if (!fs::exists(r.path, ec)) throw InputError("cannot read it: no such file");
        if (!fs::is_regular_file(r.path, ec)) throw InputError("cannot read it: not a regular file");
        if (r.kind == "csv") {
            // Lip-sync cues are checked on the engine's model with the keys.
            const bool columns = settings.check.columns && settings.check.lipsync_track.empty();
            const double fps = settings.fps.value_or(30.0);
            r.take = mien::check::read_livelinkface(r.path, fps, columns);
            timings.mark("read " + r.path);
            if (settings.object) r.take.notes.push_back("--object applies to .blend inputs; a .csv take is one face");
        } else {
            if (!settings.blender_error.empty()) throw InputError(settings.blender_error);
            r.take = take_from_export(settings.exports.at(r.path), settings.fps);
            timings.mark("read export of " + r.path);
        }
        r.check = mien::check::check_take(r.take, settings.check, r.keys, last);
        const bool missed = r.check.contains("lipsync") && r.check["lipsync"]["missed"].get<size_t>() > 0;
        r.status = r.check["violations"].empty() && !missed ? "pass" : "violations";
    } catch (const InputError& e) {
        r.status = "error";
        r.error = e.what();
    } catch (const std::bad_alloc&) {
        r.status = "error";
        r.error = "out of memory";
    } catch (const std::exception& e) {
        r.status = "error";
        r.error = fmt::format("internal error: {}", e.what());
    }
}

}  // namespace

// Page faults dominate building a model of a long take on virtual machines (4 KiB each; a
// 64 s take touches about 70 MB). glibc backs malloc with transparent huge pages when the
// glibc.malloc.hugetlb tunable is set, which it reads only at process start: so mien-check
// re-executes itself once with it set (about 1 ms), which makes building the model about 4x
// faster here. The variable is put back as it was before Blender is started.
#ifdef __GLIBC__
static void use_huge_pages(char** argv) {
    if (std::getenv("MIEN_CHECK_TUNED")) {
        const char* original = std::getenv("MIEN_CHECK_TUNED");
        if (*original == '\0' || std::strcmp(original, "-") == 0)
            unsetenv("GLIBC_TUNABLES");
        else
            setenv("GLIBC_TUNABLES", original + 1, 1);
        unsetenv("MIEN_CHECK_TUNED");
        return;
    }
    const char* tunables = std::getenv("GLIBC_TUNABLES");
    if (tunables && std::strstr(tunables, "glibc.malloc.hugetlb")) return;  // the caller chose
    std::string marker = tunables ? std::string("=") + tunables : std::string("-");
    std::string value = tunables && *tunables ? std::string(tunables) + ":glibc.malloc.hugetlb=1" : "glibc.malloc.hugetlb=1";
    setenv("MIEN_CHECK_TUNED", marker.c_str(), 1);
    setenv("GLIBC_TUNABLES", value.c_str(), 1);
    execv("/proc/self/exe", argv);
    // Could not re-execute: run as we are.
    unsetenv("MIEN_CHECK_TUNED");
    if (tunables) setenv("GLIBC_TUNABLES", tunables, 1);
    else unsetenv("GLIBC_TUNABLES");
}

// Huge pages pay where the engine's model is built: for a .blend input, a folder (it may hold
// one), --checker engine and --lipsync. A .csv take checked on columns allocates little, and
// re-executing would cost it about a sixth of its time.
static bool builds_engine_models(int argc, char** argv) {
    for (int i = 1; i < argc; ++i) {
        const std::string_view arg = argv[i];
        if (arg == "--lipsync" || arg.starts_with("--lipsync=") || arg == "--checker=engine") return true;
        if (arg == "--checker" && i + 1 < argc && std::string_view(argv[i + 1]) == "engine") return true;
        if (lower_extension(std::string(arg)) == ".blend") return true;
        std::error_code ec;
        if (!arg.starts_with("-") && fs::is_directory(fs::path(arg), ec)) return true;
    }
    return false;
}
#endif

// Two paths name the same file (an output that would overwrite an input).
static bool same_file(const std::string& a, const std::string& b) {
    std::error_code ec;
    if (fs::exists(a, ec) && fs::exists(b, ec)) return fs::equivalent(a, b, ec);
    return fs::weakly_canonical(a, ec) == fs::weakly_canonical(b, ec);
}

// The command: everything but the process set-up of main (and what the CLI fuzz target calls).
int mien_check_main(int argc, char** argv);
int mien_check_main(int argc, char** argv) {
    CLI::App app{"mien-check: check facial shape-key animation (Live Link Face .csv takes, Blender .blend scenes) "
                 "against Mien requirement files.\nExit status: 0 all requirements hold, 1 violations, 2 bad input."};
    std::vector<std::string> inputs;
    std::vector<std::string> requirement_files;
    std::optional<std::string> object;
    std::string json_path;
    std::optional<double> fps;
    bool all = false;
    int samples_per_frame = 4;
    CheckSettings settings;
    std::optional<std::string> expressions_option;
    bool no_slider_check = false;
    app.add_option("INPUT", inputs, "takes and scenes to check: .csv (Live Link Face), .blend, or folders of them")->required();
    app.add_option("--requirements,-r", requirement_files, "requirement file (TOML); repeat the option for more (not with --gate)")
        ->allow_extra_args(false);
    app.add_option("--object", object, "the object whose shape keys a .blend is checked on (default: the only one animated)");
    app.add_option("--json", json_path, "write the full report as JSON to this file");
    app.add_option("--fps", fps, "frame rate: the frames a .csv take is placed on (default 30), and for seconds in "
                                 "requirements (default: 30, or the .blend scene's rate)")
        ->check(CLI::Validator(
            [](std::string& text) -> std::string {
                double x = 0;
                try {
                    size_t used = 0;
                    x = std::stod(text, &used);
                    if (used != text.size()) return "'" + text + "' is not a number";
                } catch (const std::exception&) {
                    return "'" + text + "' is not a number";
                }
                if (!(x > 0) || !std::isfinite(x)) return "the frame rate must be a positive number, not " + text;
                return "";
            },
            "FPS > 0"));
    app.add_option("--samples-per-frame", samples_per_frame,
                   "curve samples per frame between Bezier (non-linear) keys of a .blend (default 4)")
        ->check(CLI::Range(1, 100));
    std::optional<std::string> blender_option;
    app.add_option("--blender", blender_option,
                   "the Blender that reads .blend inputs: a path, or a name looked up on PATH (default: "
                   "$MIEN_BLENDER, else blender)");
    app.add_option("--expressions", expressions_option,
                   "the expression library (a folder of expression files, or one file) that expression-scope "
                   "requirements refer to (default: the library installed with mien-check)");
    app.add_option("--lipsync", settings.lipsync_track,
                   "speech timing track whose cues the animation must show (Rhubarb .tsv/.json/.xml, Papagayo "
                   ".pgo/.pg2, Moho .dat); missed cues count as violations");
    app.add_option("--lipsync-map", settings.lipsync_map, "lip-sync mapping file (TOML, e.g. lipsync/default.toml)");
    app.add_option("--lipsync-start", settings.lipsync_start,
                   "the frame the track's 0 s falls on (default: the time origin, frame 1 of a .csv take, 0 of a .blend)");
    app.add_flag("--allow-empty", settings.allow_empty,
                 "accept requirement files that define no requirement (by default an empty set is an error)");
    app.add_flag("--no-slider-check", no_slider_check,
                 "do not report keys outside their slider range unless a requirement asks for it");
    std::string checker = "auto";
    app.add_option("--checker", checker,
                   "how .csv takes are checked: auto (on columns, with the engine's model where a requirement "
                   "needs it) or engine (always on the engine's model, as .blend scenes are; slower, for "
                   "comparison)")
        ->check(CLI::IsMember({"auto", "engine"}));
    app.add_flag("--all", all, "list every violation in the summary, not the first 5 per requirement");
    app.add_flag("--timings", timings.on, "print how long each phase took (stderr)");
    mien::tools::BatchOptions batch;
    mien::tools::add_batch_options(app, batch);
    try {
        app.parse(argc, argv);
        if (batch.gate) return mien::tools::run_gate(inputs, batch);
        if (requirement_files.empty() && settings.lipsync_track.empty()) throw CLI::RequiredError("--requirements");
        if (!settings.lipsync_track.empty() && settings.lipsync_map.empty()) throw CLI::RequiredError("--lipsync-map");
        for (const std::string* f : {&settings.lipsync_track, &settings.lipsync_map})
            if (!f->empty() && !fs::is_regular_file(*f))
                throw std::runtime_error(fmt::format("cannot read lip-sync file {}: no such file", escape_invalid_utf8(*f)));
        inputs = mien::tools::expand_inputs(inputs);
        mien::tools::refuse_output_over_input("--junit", batch.junit, inputs);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        fmt::print(stderr, "mien-check: {}\nRun with --help for usage.\n", e.what());
        return 2;
    } catch (const std::runtime_error& e) {
        fmt::print(stderr, "mien-check: error: {}\n", e.what());
        return 2;
    }

    std::string blender = "blender";
    if (const char* env = std::getenv("MIEN_BLENDER"); env && *env) blender = env;
    if (blender_option) {
        // Checked before anything runs: a wrong --blender is the caller's mistake, not the
        // .blend's, and would otherwise surface as an error per input.
        if (blender_option->empty() || !resolve_executable(*blender_option)) {
            std::error_code ec;
            const bool has_slash = blender_option->find('/') != std::string::npos;
            const char* why = blender_option->empty()               ? "it is empty"
                              : !has_slash                          ? "not found on PATH"
                              : !fs::exists(*blender_option, ec)    ? "no such file"
                              : !fs::is_regular_file(*blender_option, ec) ? "not a file"
                                                                    : "not executable";
            fmt::print(stderr, "mien-check: error: --blender '{}': {}\n", *blender_option, why);
            return 2;
        }
        blender = *blender_option;
    }

    // Requirement files are shared by every input: an unreadable one is reported once.
    for (const auto& file : requirement_files) {
        std::ifstream probe(file);
        if (!fs::is_regular_file(file) || !probe) {
            fmt::print(stderr, "mien-check: error: cannot read requirements file {}: {}\n", escape_invalid_utf8(file),
                       fs::exists(file) ? "not a readable file" : "no such file");
            return 2;
        }
    }
    settings.requirement_files = requirement_files;
    settings.slider_check = !no_slider_check;
    settings.columns = checker != "engine";
    if (expressions_option) {
        std::error_code ec;
        if (!fs::exists(*expressions_option, ec)) {
            fmt::print(stderr, "mien-check: error: --expressions {}: no such file or folder\n",
                       escape_invalid_utf8(*expressions_option));
            return 2;
        }
        settings.expressions = fs::path(*expressions_option);
    } else {
        settings.expressions = default_expressions();
    }
    // The library is loaded only where it can be used (it costs more than checking a short take).
    settings.expressions_needed = mien::check::needs_expression_library(settings);
    if (timings.on) settings.progress = [](const std::string& what) { timings.mark(what); };
    // The report must not overwrite what is being checked.
    if (!json_path.empty()) {
        std::vector<std::string> read = inputs;
        read.insert(read.end(), requirement_files.begin(), requirement_files.end());
        for (const auto& file : read)
            if (same_file(json_path, file)) {
                fmt::print(stderr, "mien-check: error: --json {} is one of the files being read; choose another report path\n",
                           escape_invalid_utf8(json_path));
                return 2;
            }
    }

    std::vector<InputResult> results(inputs.size());
    std::vector<std::string> blends;
    for (size_t i = 0; i < inputs.size(); ++i) {
        results[i].path = inputs[i];
        std::string ext = lower_extension(inputs[i]);
        results[i].kind = ext == ".csv" ? "csv" : ext == ".blend" ? "blend" : "unknown";
        if (results[i].kind == "blend" && fs::is_regular_file(inputs[i])) blends.push_back(inputs[i]);
    }
    std::map<std::string, Export> exports;
    std::string blender_error;
    try {
        timings.mark("start");
        exports = export_blends(blends, object, samples_per_frame, blender);
        if (!blends.empty()) timings.mark("Blender export");
    } catch (const InputError& e) {
        blender_error = e.what();
    }

    // Takes are checked on threads (-j) and reported in input order as they finish; each
    // take's data is released once reported, so a batch holds only the reports.
    const InputSettings input_settings{settings, object, fps, exports, blender_error};
    json entries = json::array();
    mien::tools::run_in_order(
        results.size(), batch.jobs, [&](size_t i) { check_input(results[i], input_settings, i + 1 == results.size()); },
        [&](size_t i) {
            entries.push_back(input_json(results[i]));
            if (results.size() == 1) print_summary(results[i], all);
            else mien::tools::print_take_line(entries.back());
            results[i] = InputResult{};
        });
    const int exit_code = mien::tools::worst_exit_status(entries);
    if (results.size() > 1) mien::tools::print_total(entries);

    if (!json_path.empty()) {
        json report;
        report["tool"] = "mien-check";
        report["version"] = mien_version_string();
        report["requirements"] = requirement_files;
        report["inputs"] = entries;
        report["exit"] = exit_code;
        size_t escaped = 0;
        report = utf8_safe(report, escaped);
        if (escaped > 0)
            report["escaped"] = fmt::format("{} string{} held bytes that are not UTF-8; each such byte is written as \\xNN",
                                            escaped, escaped == 1 ? "" : "s");
        std::ofstream out(json_path);
        out << report.dump(1) << '\n';
        out.close();
        if (!out) {
            fmt::print(stderr, "mien-check: error: cannot write the report to {}\n", json_path);
            return 2;
        }
    }
    if (!batch.junit.empty()) {
        try {
            mien::tools::write_junit(batch.junit, json{{"inputs", entries}});
        } catch (const std::exception& e) {
            fmt::print(stderr, "mien-check: error: {}\n", e.what());
            return 2;
        }
    }
    return batch.exit_zero ? 0 : exit_code;
}

#ifndef MIEN_CHECK_NO_MAIN
int main(int argc, char** argv) {
#ifdef __GLIBC__
    if (builds_engine_models(argc, argv)) use_huge_pages(argv);
    // A take builds a few hundred thousand variables and constraints in growing vectors; keep
    // freed memory in the heap instead of returning it to the kernel and faulting it back in.
    mallopt(M_MMAP_THRESHOLD, 256 << 20);
    mallopt(M_TRIM_THRESHOLD, 512 << 20);
    mallopt(M_TOP_PAD, 64 << 20);
#endif
    // Whatever goes wrong, the caller gets an exit status of the documented three and a message.
    try {
        return mien_check_main(argc, argv);
    } catch (const std::bad_alloc&) {
        std::fputs("mien-check: error: out of memory\n", stderr);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "mien-check: internal error: %s\n", escape_invalid_utf8(e.what()).c_str());
    } catch (...) {
        std::fputs("mien-check: internal error\n", stderr);
    }
    return 2;
}
#endif

// libFuzzer target: the whole mien-check command on one take, as a pipeline runs it:
// requirement file + Live Link Face take -> check -> JSON report.
//
// Input: an optional first line "#! WORD..." choosing options (fps24, fps60, noslider, empty,
// expr, all), then the requirement file, a line "%%", and the take. Without "%%" the whole
// input is the take, checked against the shipped Live Link Face requirements.
//
// mien-check must exit 0, 1 or 2 (anything else, or an exception out of it, aborts) and, unless
// it exits 2, write a report that is valid JSON (nlohmann::json rejects text that is not UTF-8)
// with the exit status in it.
#include <fcntl.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

int mien_check_main(int argc, char** argv);

namespace fs = std::filesystem;

namespace {

void require(bool ok) {
    if (!ok) std::abort();
}

const fs::path& work_dir() {
    static const fs::path dir = [] {
        fs::path d = fs::temp_directory_path() / ("mien-fuzz-check-" + std::to_string(getpid()));
        fs::create_directories(d);
        return d;
    }();
    return dir;
}

void write(const fs::path& path, std::string_view text) {
    std::ofstream out(path, std::ios::binary);
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
    // mien-check re-executes itself for huge pages only from main, which is not linked here.
    setenv("MIEN_CHECK_TUNED", "-", 1);
    return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    std::string_view input(reinterpret_cast<const char*>(data), size);
    std::vector<std::string> args = {"mien-check"};
    bool expressions = false;  // loading the library costs more than the rest of a small check
    if (input.substr(0, 2) == "#!") {
        const size_t nl = input.find('\n');
        std::istringstream words(std::string(input.substr(2, nl == std::string_view::npos ? input.size() : nl - 2)));
        input.remove_prefix(nl == std::string_view::npos ? input.size() : nl + 1);
        for (std::string w; words >> w;) {
            if (w == "fps24") args.insert(args.end(), {"--fps", "24"});
            if (w == "fps60") args.insert(args.end(), {"--fps", "60"});
            if (w == "noslider") args.push_back("--no-slider-check");
            if (w == "empty") args.push_back("--allow-empty");
            if (w == "all") args.push_back("--all");
            if (w == "expr") expressions = true;
        }
    }
    const fs::path requirements = work_dir() / "requirements.toml";
    const fs::path take = work_dir() / "take.csv";
    const fs::path report = work_dir() / "report.json";
    if (const size_t split = input.find("\n%%\n"); split != std::string_view::npos) {
        write(requirements, input.substr(0, split + 1));
        write(take, input.substr(split + 4));
    } else {
        write(requirements, "[[requirement]]\nname = \"range\"\nconstraint = \"v in [0, 1]\"\n"
                            "[[requirement]]\nname = \"speed\"\nconstraint = \"(v1 - v0) / (t1 - t0) in [-12/s, 12/s]\"\n");
        write(take, input);
    }
    std::error_code ec;
    fs::remove(report, ec);
    args.insert(args.end(), {take.string(), "--requirements", requirements.string(), "--json", report.string()});
    if (expressions) args.insert(args.end(), {"--expressions", MIEN_FUZZ_EXPRESSIONS_DIR});
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    const int rc = mien_check_main(static_cast<int>(args.size()), argv.data());
    require(rc == 0 || rc == 1 || rc == 2);
    std::ifstream in(report, std::ios::binary);
    if (!in) {
        require(rc == 2);
        return 0;
    }
    nlohmann::json j = nlohmann::json::parse(in);  // throws (and so aborts) on invalid JSON or UTF-8
    require(j.at("exit").get<int>() == rc);
    return 0;
}

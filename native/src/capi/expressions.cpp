// C ABI: the expression library and expression actions (paper 2.2, 3.4).
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "capi/arguments.hpp"
#include "capi/handle.hpp"
#include "requirements/loader.hpp"
#include "requirements/state.hpp"

using namespace mien;

namespace {

std::string slurp(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    if (!in) fail(MIEN_ERROR_IO, fmt::format("{}: cannot open the file", p.string()));
    std::ostringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

}  // namespace

extern "C" {

mien_status mien_expressions_load(mien_model* model, const char* path) {
    if (!model || !path) return guarded([] { fail(MIEN_ERROR_INVALID_ARGUMENT, "null argument"); return MIEN_OK; });
    return transactional(model, [&] {
        namespace fs = std::filesystem;
        std::error_code ec;
        fs::path p(path);
        std::vector<fs::path> files;
        if (fs::is_directory(p, ec)) {
            for (const auto& e : fs::directory_iterator(p, ec))
                if (e.is_regular_file() && e.path().extension() == ".toml") files.push_back(e.path());
            if (ec) fail(MIEN_ERROR_IO, fmt::format("{}: {}", path, ec.message()));
            std::sort(files.begin(), files.end());
            if (files.empty()) fail(MIEN_ERROR_NOT_FOUND, fmt::format("{}: no .toml files in this folder", path));
        } else if (fs::exists(p, ec)) {
            files.push_back(p);
        } else {
            fail(MIEN_ERROR_IO, fmt::format("{}: no such file or folder", path));
        }
        std::map<std::string, ExpressionDef> loaded;
        for (const fs::path& f : files) {
            ExpressionDef def = parse_expression(slurp(f), f.string());
            prepare_expression(model->model.options(), def);
            if (auto it = loaded.find(def.name); it != loaded.end())
                fail(MIEN_ERROR_PARSE, fmt::format("{}:{}:1: expression '{}' is also defined in {}", f.string(), def.line,
                                                   def.name, it->second.origin));
            std::string name = def.name;
            loaded.emplace(name, std::move(def));
        }
        for (auto& [name, def] : loaded) model->requirements->expressions[name] = std::move(def);
        return MIEN_OK;
    });
}

mien_status mien_expressions_json(const mien_model* model, const char** out) {
    return guarded([&] {
        MIEN_REQUIRE(model && out, "null argument");
        nlohmann::json list = nlohmann::json::array();
        for (const auto& [name, def] : model->requirements->expressions) {
            nlohmann::json channels = nlohmann::json::array();
            for (const auto& ch : def.channels) channels.push_back(ch.channel);
            list.push_back({{"name", name},
                            {"description", def.description},
                            {"channels", channels},
                            {"snapshot", def.snapshot},
                            {"duration", {def.duration_min, def.duration_max}},
                            {"cps", def.cp_count()},
                            {"set", def.set},
                            {"source", to_string(def.source)},
                            {"origin", def.origin},
                            {"references", def.references}});
        }
        auto* m = const_cast<mien_model*>(model);
        m->out = nlohmann::json{{"expressions", list}}.dump();
        *out = m->out.c_str();
        return MIEN_OK;
    });
}

mien_status mien_expression_insert(mien_model* model, const char* expression, double start, int32_t choice,
                                   uint64_t seed, double intensity, const mien_blocking_policy* policy,
                                   int64_t* out_action) {
    if (!model || !expression) return guarded([] { fail(MIEN_ERROR_INVALID_ARGUMENT, "null argument"); return MIEN_OK; });
    return transactional(model, [&] {
        const BlockingPolicy p = policy_of(policy);
        MIEN_REQUIRE(choice == MIEN_CHOICE_DEFAULT || choice == MIEN_CHOICE_RANDOM,
                     "choice must be MIEN_CHOICE_DEFAULT or MIEN_CHOICE_RANDOM");
        model->model.clear_changed_channels();
        model->conflict = Conflict{};
        int64_t id = insert_action(model->model, *model->requirements, expression, start,
                                   choice == MIEN_CHOICE_RANDOM ? Choice::Random : Choice::Default, seed, intensity, p,
                                   model->conflict);
        if (out_action) *out_action = id;
        return MIEN_OK;
    });
}

mien_status mien_action_remove(mien_model* model, int64_t action) {
    if (!model) return guarded([] { fail(MIEN_ERROR_INVALID_ARGUMENT, "null model"); return MIEN_OK; });
    return transactional(model, [&] {
        remove_action(model->model, *model->requirements, action);
        return MIEN_OK;
    });
}

mien_status mien_actions_json(const mien_model* model, const char** out) {
    return guarded([&] {
        MIEN_REQUIRE(model && out, "null argument");
        nlohmann::json list = nlohmann::json::array();
        for (const ExpressionAction& a : model->requirements->actions) {
            std::vector<int64_t> cps(a.cps.begin(), a.cps.end());
            list.push_back({{"id", a.id},
                            {"expression", a.expression},
                            {"start", a.start},
                            {"cps", cps},
                            {"choice", a.choice},
                            {"seed", a.seed},
                            {"intensity", a.intensity},
                            {"requirement", a.requirement}});
        }
        auto* m = const_cast<mien_model*>(model);
        m->out = nlohmann::json{{"actions", list}}.dump();
        *out = m->out.c_str();
        return MIEN_OK;
    });
}

}  // extern "C"

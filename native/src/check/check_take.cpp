// Checking a take (mien/check.hpp): the take read into channels or columns, a model in
// checking mode with its channels, the expression library and the requirement files, then the
// column checker where the requirements allow it, else the engine's checker, and the report.
#include "mien/check.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <sstream>

#include "capi/handle.hpp"
#include "check/checker.hpp"
#include "check/column_checker.hpp"
#include "check/expression_use.hpp"
#include "check/livelinkface.hpp"
#include "check/livelinkface_columns.hpp"
#include "check/local_keys.hpp"
#include "core/error.hpp"
#include "mien/mien.h"
#include "requirements/loader.hpp"

namespace mien::check {

namespace {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

void mark(const Settings& settings, const std::string& what) {
    if (settings.progress) settings.progress(what);
}

// ---- Live Link Face CSV -------------------------------------------------------------------

// The facts of a .csv take every report gives, from the reader's counts.
void add_csv_facts(Take& take, size_t rows, size_t untracked) {
    take.extra["rows"] = rows;
    take.extra["untracked_rows"] = untracked;
    if (untracked > 0) take.notes.push_back(fmt::format("{} rows without tracking (BlendShapeCount 0) skipped", untracked));
}

// A .csv take as the engine's checker takes it: every channel's keys as times and values.
Take load_csv(const std::string& path, double fps) {
    LiveLinkTake llf;
    try {
        llf = read_livelinkface_csv(path, fps);
    } catch (const Error& e) {
        throw InputError(e.what());
    }
    Take take;
    take.kind = "csv";
    take.fps = fps;
    for (size_t c = 0; c < llf.channels.size(); ++c) {
        Channel ch;
        ch.name = llf.channels[c];
        ch.times = llf.frames;
        ch.values = std::move(llf.values[c]);
        take.channels.push_back(std::move(ch));
    }
    add_csv_facts(take, llf.rows, llf.untracked);
    return take;
}

// A .csv take as columns (check/take_columns.hpp), or, when the fast reader does not take the
// file, as load_csv reads it (which says what is wrong with it).
Take load_csv_columns(const std::string& path, double fps) {
    std::optional<TakeColumns> columns = read_livelinkface_columns(path, fps);
    if (!columns) return load_csv(path, fps);
    Take take;
    take.kind = "csv";
    take.fps = fps;
    for (const std::string& name : columns->channels) {
        Channel ch;
        ch.name = name;
        take.channels.push_back(std::move(ch));
    }
    add_csv_facts(take, columns->rows, columns->untracked);
    take.columns = std::make_shared<const TakeColumns>(std::move(*columns));
    return take;
}

// The keys of a take in columns given to its channels, for the engine's checker.
void expand_columns(Take& take) {
    if (!take.columns) return;
    for (size_t c = 0; c < take.channels.size(); ++c) {
        const std::vector<float>& values = take.columns->values[c];
        take.channels[c].times = take.columns->frames;
        take.channels[c].values.assign(values.begin(), values.end());
    }
    take.columns.reset();
}

// ---- checking through the C ABI -------------------------------------------------------------

struct ModelDeleter {
    void operator()(mien_model* m) const { mien_model_destroy(m); }
};
using ModelPtr = std::unique_ptr<mien_model, ModelDeleter>;

void expect(mien_status status, const std::string& what) {
    if (status != MIEN_OK) throw InputError(fmt::format("{}: {}", what, mien_last_error()));
}

// Freeing a take's model (a few hundred thousand small objects) costs about a third of a CSV
// check; the model of the last input is left to the end of the process instead, except in
// sanitizer builds, whose leak check would report it.
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kFreeLastModel = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kFreeLastModel = true;
#else
constexpr bool kFreeLastModel = false;
#endif
#else
constexpr bool kFreeLastModel = false;
#endif


// The grid only has to tell neighbouring keys apart (checking uses their exact times): whole
// frames when every key is on one, else finer than the closest two keys of a channel.
double time_step_for(const Take& take) {
    bool integral = true;
    double closest = std::numeric_limits<double>::infinity();
    auto scan = [&](const std::vector<double>& times) {
        for (size_t i = 0; i < times.size(); ++i) {
            integral = integral && times[i] == std::floor(times[i]);
            if (i > 0 && times[i] > times[i - 1]) closest = std::min(closest, times[i] - times[i - 1]);
        }
    };
    if (take.columns) scan(take.columns->frames);  // every channel's key times
    for (const auto& ch : take.channels) scan(ch.times);
    return integral ? 1.0 : std::min(1e-3, closest / 4);
}

// Stretches without keys longer than `max_gap` frames (times: every key time of the take, sorted).
std::vector<TakeGap> find_gaps(std::vector<double> times, double max_gap) {
    std::sort(times.begin(), times.end());
    times.erase(std::unique(times.begin(), times.end()), times.end());
    std::vector<TakeGap> gaps;
    for (size_t i = 1; i < times.size(); ++i)
        if (times[i] - times[i - 1] > max_gap * (1 + 1e-9)) gaps.push_back({times[i - 1], times[i]});
    return gaps;
}

// A Live Link Face take samples at 30 or 60 Hz: a stretch of 100 ms without a row is tracking
// lost, not a dropped sample or two.
constexpr double kDefaultTakeMaxGapSeconds = 0.1;

// The cues of the track the animation misses (mien_lipsync_check); a bad track or mapping is
// the input's error.
json check_lipsync(mien_model* model, const Settings& settings) {
    const double start = settings.lipsync_start.value_or(model->requirements->time_origin);
    const char* out = nullptr;
    if (mien_lipsync_check(model, settings.lipsync_track.c_str(), settings.lipsync_map.c_str(), start, &out) != MIEN_OK)
        throw InputError(fmt::format("bad lip-sync track or mapping: {}", mien_last_error()));
    return json::parse(out);
}

// A requirement file's text.
std::string read_requirement_file(const std::string& file) {
    std::ifstream in(file, std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    if (!in) throw InputError(fmt::format("cannot read requirements file {}", file));
    return text.str();
}

// The expression library parsed and prepared once per frame rate and time grid (what preparing
// an expression depends on), and copied into every model that needs it: a take that falls back
// to the engine's model, and every take of a batch, reuse what the first model loaded.
class ExpressionLibraryCache {
public:
    void load_into(mien_model* model, const fs::path& path) {
        const ModelOptions& options = model->model.options();
        const std::pair<double, double> key{options.fps, options.time_step};
        std::lock_guard lock(mutex_);
        if (auto it = loaded_.find(key); it != loaded_.end()) {
            model->requirements->expressions = it->second;
            return;
        }
        expect(mien_expressions_load(model, path.string().c_str()),
               fmt::format("cannot load the expression library {}", path.string()));
        loaded_.emplace(key, model->requirements->expressions);
    }

private:
    std::mutex mutex_;
    std::map<std::pair<double, double>, std::map<std::string, ExpressionDef>> loaded_;
};
ExpressionLibraryCache expression_library;

// A model in checking mode with the take's channels and the expression library (loaded while
// the model is empty, where it is cheap); no keys yet.
ModelPtr make_model(const Take& take, const Settings& settings, std::vector<mien_channel_id>& ids) {
    mien_model_options options;
    mien_model_options_default(&options);
    options.fps = take.fps;
    options.time_step = time_step_for(take);
    mien_model* raw = nullptr;
    expect(mien_model_create(&options, &raw), "cannot create a model");
    ModelPtr model(raw);
    expect(mien_check_mode(model.get(), 1), "cannot enter checking mode");
    ids.clear();
    for (const auto& ch : take.channels) {
        mien_channel_id id = 0;
        expect(mien_channel_add(model.get(), ch.name.c_str(), ch.value_min, ch.value_max, ch.neutral, &id),
               fmt::format("channel '{}'", ch.name));
        ids.push_back(id);
    }
    if (settings.expressions && settings.expressions_needed) expression_library.load_into(model.get(), *settings.expressions);
    // Seconds in requirements count from a take's first row (frame 1); a scene's are counted as
    // the add-on counts them when the same files are loaded in Blender (from frame 0).
    if (take.kind == "csv") model->requirements->time_origin = 1;
    mark(settings, "channels");
    return model;
}

// The requirement files loaded into the model (after its keys, if it has any, so that local
// requirements find the keys they name).
void load_requirement_files(mien_model* model, const Settings& settings) {
    for (const auto& file : settings.requirement_files) {
        const std::string text = read_requirement_file(file);
        try {
            load_requirements(model->model, *model->requirements, text, file);
        } catch (const Error& e) {
            std::string message = e.what();
            if (message.find(file) == std::string::npos) message = fmt::format("{}: {}", file, message);
            if (message.find("expression") != std::string::npos && !settings.expressions)
                message += " (no expression library is loaded: pass --expressions DIR)";
            throw InputError(fmt::format("bad requirements: {}", message));
        }
    }
}

// What the loaded requirements ask of the check: the largest allowed gap and the take's gaps
// (key_times: every key time of the take). Refuses an empty requirement set.
CheckOptions check_options_for(const mien_model* model, const Take& take, const Settings& settings,
                                     std::vector<double> key_times) {
    CheckOptions check_options;
    check_options.slider_range = settings.slider_check;
    size_t requirements = 0;
    for (const auto& text : model->requirements->texts) {
        for (RequirementId id : text.requirements) requirements += id >= 0;
        requirements += text.rules.size();
        if (text.max_gap && *text.max_gap < check_options.max_gap) {
            check_options.max_gap = *text.max_gap;
            check_options.gap_name = "max_gap";
            check_options.gap_origin = text.origin;
            check_options.gap_line = text.max_gap_line;
        }
    }
    if (requirements == 0 && !settings.allow_empty && settings.lipsync_track.empty())
        throw InputError("the requirement set is empty: the requirement files define no requirement, so nothing "
                         "would be checked (pass --allow-empty to accept that)");
    // A take's rows are samples: a long stretch without them is tracking lost. A scene's keys
    // are placed by an animator, so a .blend is only checked for gaps when a file asks.
    if (take.kind == "csv" && !std::isfinite(check_options.max_gap)) check_options.max_gap = kDefaultTakeMaxGapSeconds * take.fps;
    if (std::isfinite(check_options.max_gap)) check_options.gaps = find_gaps(std::move(key_times), check_options.max_gap);
    return check_options;
}

// The take's check as the report holds it. `constraints` (checked on columns): per
// requirement slot, the constraints its template made, which the key-less model cannot count.
json check_result(const CheckReport& report, const CheckOptions& check_options, const Take& take,
                  mien_model* model, const Settings& settings, const std::vector<size_t>* constraints) {
    json result = json::parse(report_json(report, take.fps));
    if (std::isfinite(check_options.max_gap)) result["max_gap"] = check_options.max_gap;
    const char* requirement_list = nullptr;
    expect(mien_requirements_json(model, &requirement_list), "cannot list the requirements");
    result["requirements"] = json::parse(requirement_list)["requirements"];
    if (constraints)
        for (json& r : result["requirements"]) r["constraints"] = constraints->at(r["id"].get<size_t>());
    result["slider_check"] = settings.slider_check;
    if (!settings.lipsync_track.empty()) result["lipsync"] = check_lipsync(model, settings);
    mark(settings, "checked");
    return result;
}

// The model of the last input is left to the end of the process (see kFreeLastModel).
void release_model(ModelPtr& model, bool last, const Settings& settings) {
    if (last && !kFreeLastModel) {
        (void)model.release();  // reclaimed when the process exits, right after the report
        return;
    }
    model.reset();
    mark(settings, "model freed");
}

// The keys local requirements name, set in the model (in channel order, so that CP ids follow
// `named`).
void set_named_keys(mien_model* model, const std::vector<mien_channel_id>& ids, const TakeColumns& columns,
                    const std::vector<ColumnKey>& named) {
    for (size_t first = 0; first < named.size();) {
        const ChannelId channel = named[first].channel;
        std::vector<double> times, values;
        for (; first < named.size() && named[first].channel == channel; ++first) {
            times.push_back(columns.frames[named[first].row]);
            values.push_back(columns.values[static_cast<size_t>(channel)][named[first].row]);
        }
        expect(mien_channel_set_cps(model, ids[static_cast<size_t>(channel)], times.data(), values.data(),
                                    static_cast<int32_t>(times.size()), nullptr),
               "cannot set the keys local requirements name");
    }
}

// A take in columns checked without its keys in the model (check/column_checker.hpp), which
// holds only the keys local requirements name; nothing when the requirements cannot be loaded
// so (a file with an error, which the engine's model then reports) or need the engine (templates
// over keys of expression actions), and the engine checks it.
std::optional<json> check_take_on_columns(const Take& take, const Settings& settings, size_t& keys, bool last) {
    std::vector<mien_channel_id> ids;
    ModelPtr model = make_model(take, settings, ids);
    const TakeColumns& columns = *take.columns;
    std::vector<ColumnKey> named;
    try {
        for (const auto& file : settings.requirement_files)
            add_local_keys(model->model, *model->requirements, columns, read_requirement_file(file), named);
        set_named_keys(model.get(), ids, columns, named);
        load_requirement_files(model.get(), settings);
    } catch (const InputError& e) {
        mark(settings, fmt::format("the requirements cannot be loaded without the keys ({}); checking on the engine's model",
                                 e.what()));
        return std::nullopt;
    }
    if (std::string why = column_check_unsupported(model->model, columns, named); !why.empty()) {
        mark(settings, fmt::format("{}; checking on the engine's model", why));
        return std::nullopt;
    }
    mark(settings, "requirements loaded (no keys in the model)");
    const CheckOptions check_options = check_options_for(model.get(), take, settings, columns.frames);
    const ColumnCheck check = check_columns(model->model, columns, named, check_options);
    keys = columns.key_count();
    mark(settings, "checked on columns");
    json result = check_result(check.report, check_options, take, model.get(), settings, &check.constraints);
    release_model(model, last, settings);
    return result;
}

}  // namespace

json check_take(Take& take, const Settings& settings, size_t& keys, bool last) {
    if (take.columns) {
        if (std::optional<json> result = check_take_on_columns(take, settings, keys, last)) return std::move(*result);
        expand_columns(take);
    }
    std::vector<mien_channel_id> ids;
    ModelPtr model = make_model(take, settings, ids);
    keys = 0;
    for (size_t c = 0; c < take.channels.size(); ++c) {
        const auto& ch = take.channels[c];
        if (ch.times.size() > static_cast<size_t>(std::numeric_limits<int32_t>::max()))
            throw InputError(fmt::format("channel '{}' has more keys than the engine takes", ch.name));
        if (mien_channel_set_cps(model.get(), ids[c], ch.times.data(), ch.values.data(),
                                 static_cast<int32_t>(ch.times.size()), nullptr) != MIEN_OK)
            throw InputError(mien_last_error());
        keys += ch.times.size();
    }
    load_requirement_files(model.get(), settings);
    mark(settings, "keys set, requirements loaded (templates expanded)");
    std::vector<double> times;
    for (const auto& ch : take.channels) times.insert(times.end(), ch.times.begin(), ch.times.end());
    const CheckOptions check_options = check_options_for(model.get(), take, settings, std::move(times));
    // Between keys: Bezier segments evaluated exactly by the engine, the rest from Blender's samples.
    std::vector<mien_check_curve> curves;
    for (size_t c = 0; c < take.channels.size(); ++c) {
        const auto& ch = take.channels[c];
        if (ch.co.empty()) continue;
        const bool handles = !ch.interpolation.empty();
        curves.push_back({ids[c], static_cast<int32_t>(ch.co.size() / 2), ch.co.data(),
                          handles ? ch.handle_left.data() : nullptr, handles ? ch.handle_right.data() : nullptr,
                          handles ? ch.interpolation.data() : nullptr, static_cast<int32_t>(ch.samples.size() / 2),
                          ch.samples.empty() ? nullptr : ch.samples.data()});
    }
    expect(mien_check_curves(model.get(), curves.data(), static_cast<int32_t>(curves.size())),
           fmt::format("the curves between keys of {}", take.object.empty() ? "the take" : "object '" + take.object + "'"));
    CheckReport report = check_model(model->model, model->check.get(), check_options);
    json result = check_result(report, check_options, take, model.get(), settings, nullptr);
    release_model(model, last, settings);
    return result;
}

Take read_livelinkface(const std::string& path, double fps, bool columns) {
    return columns ? load_csv_columns(path, fps) : load_csv(path, fps);
}

bool needs_expression_library(const Settings& settings) {
    if (!settings.lipsync_track.empty()) return true;  // its mapping names expressions
    for (const auto& file : settings.requirement_files) {
        std::ifstream in(file, std::ios::binary);
        std::ostringstream text;
        text << in.rdbuf();
        if (!in || may_name_an_expression(text.str())) return true;
    }
    return false;
}

}  // namespace mien::check

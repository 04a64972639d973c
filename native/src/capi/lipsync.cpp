// C ABI: speech timing tracks as storyboard requirements and viseme actions.
#include <nlohmann/json.hpp>

#include "capi/arguments.hpp"
#include "capi/handle.hpp"
#include "lipsync/cue_check.hpp"
#include "lipsync/insertion.hpp"
#include "lipsync/mapping.hpp"
#include "lipsync/track_reader.hpp"
#include "requirements/state.hpp"

using namespace mien;
using namespace mien::lipsync;

namespace {

struct Inputs {
    Track track;
    Mapping mapping;
};

Inputs read_inputs(const mien_model* model, const char* track_path, const char* map_path, double start_frame) {
    MIEN_REQUIRE(track_path && map_path, "null argument");
    MIEN_REQUIRE(std::isfinite(start_frame), "start_frame must be finite");
    return {read_track_file(track_path, model->model.options().fps), read_mapping_file(map_path)};
}

// The track and what became of each cue: kept (a mouth-shape change), rest, or dropped.
nlohmann::json track_json(const Track& t, const Plan& plan, double fps, double start_frame) {
    nlohmann::json cues = nlohmann::json::array();
    for (size_t i = 0; i < t.cues.size(); ++i) {
        const Cue& c = t.cues[i];
        cues.push_back({{"index", i},
                        {"start", c.start},
                        {"end", c.end},
                        {"shape", c.shape},
                        {"line", c.line},
                        {"frame_start", start_frame + c.start * fps},
                        {"frame_end", start_frame + c.end * fps},
                        {"status", "merged"}});
    }
    for (const PlannedCue& p : plan.kept) {
        cues[p.cue]["status"] = "kept";
        cues[p.cue]["target"] = p.target;
        cues[p.cue]["expression"] = p.mapping->expression;
        cues[p.cue]["window"] = {p.window_lo, p.window_hi};
    }
    for (const PlannedCue& p : plan.rests) cues[p.cue]["status"] = "rest";
    for (const DroppedCue& d : plan.dropped) {
        cues[d.cue]["status"] = "dropped";
        cues[d.cue]["reason"] = d.reason;
    }
    return {{"origin", origin_of(t)},
            {"set", set_of(t)},
            {"track", t.origin},
            {"format", t.format},
            {"shapes", to_string(t.shapes)},
            {"sound", t.sound},
            {"duration", t.duration},
            {"start_frame", start_frame},
            {"hold_frames", plan.hold_frames},
            {"notes", t.notes},
            {"cues", cues}};
}

const char* keep(mien_model* model, const nlohmann::json& j) {
    model->out = j.dump();
    return model->out.c_str();
}

}  // namespace

extern "C" {

mien_status mien_lipsync_read(mien_model* model, const char* track_path, const char* map_path, double start_frame,
                              const char** out) {
    return guarded([&] {
        MIEN_REQUIRE(model && out, "null argument");
        const Inputs in = read_inputs(model, track_path, map_path, start_frame);
        const double fps = model->model.options().fps;
        const Plan plan = plan_cues(in.track, in.mapping, fps, start_frame, model->model.grid(VarKind::Time).step);
        *out = keep(model, track_json(in.track, plan, fps, start_frame));
        return MIEN_OK;
    });
}

mien_status mien_lipsync_insert(mien_model* model, const char* track_path, const char* map_path, double start_frame,
                                int32_t choice, uint64_t seed, const char** out) {
    if (!model) return guarded([] { fail(MIEN_ERROR_INVALID_ARGUMENT, "null model"); return MIEN_OK; });
    return transactional(model, [&] {
        MIEN_REQUIRE(choice == MIEN_CHOICE_DEFAULT || choice == MIEN_CHOICE_RANDOM,
                     "choice must be MIEN_CHOICE_DEFAULT or MIEN_CHOICE_RANDOM");
        const Inputs in = read_inputs(model, track_path, map_path, start_frame);
        model->model.clear_changed_channels();
        model->conflict = Conflict{};
        const Insertion ins = insert_lipsync(model->model, *model->requirements, in.track, in.mapping, start_frame,
                                             choice == MIEN_CHOICE_RANDOM ? Choice::Random : Choice::Default, seed,
                                             model->conflict);
        nlohmann::json j = track_json(in.track, ins.plan, model->model.options().fps, start_frame);
        nlohmann::json actions = nlohmann::json::array();
        for (const InsertedViseme& v : ins.visemes) {
            const size_t cue = ins.plan.kept[v.planned].cue;
            j["cues"][cue]["action"] = v.action;
            j["cues"][cue]["peak"] = model->model.cp_time(v.peak);
            actions.push_back(v.action);
        }
        j["actions"] = actions;
        j["choice"] = choice;
        j["seed"] = seed;
        if (out) *out = keep(model, j);
        return MIEN_OK;
    });
}

mien_status mien_lipsync_remove(mien_model* model, const char* origin) {
    if (!model || !origin) return guarded([] { fail(MIEN_ERROR_INVALID_ARGUMENT, "null argument"); return MIEN_OK; });
    return transactional(model, [&] {
        model->model.clear_changed_channels();
        remove_lipsync(model->model, *model->requirements, origin);
        return MIEN_OK;
    });
}

mien_status mien_lipsync_check(mien_model* model, const char* track_path, const char* map_path, double start_frame,
                               const char** out) {
    return guarded([&] {
        MIEN_REQUIRE(model && out, "null argument");
        const Inputs in = read_inputs(model, track_path, map_path, start_frame);
        const TrackCheck check = check_track(model->model, *model->requirements, in.track, in.mapping, start_frame);
        nlohmann::json j = track_json(in.track, check.plan, model->model.options().fps, start_frame);
        nlohmann::json results = nlohmann::json::array();
        for (const CueCheck& c : check.cues) {
            const Cue& cue = in.track.cues[c.cue];
            nlohmann::json r{{"index", c.cue}, {"shape", cue.shape}, {"line", cue.line}, {"start", cue.start},
                             {"end", cue.end}, {"rest", c.rest}, {"met", c.met}};
            if (c.met) r["at"] = c.at;
            else r["reason"] = c.reason;
            results.push_back(std::move(r));
        }
        j["checked"] = results;
        j["missed"] = check.missed;
        *out = keep(model, j);
        return MIEN_OK;
    });
}

}  // extern "C"

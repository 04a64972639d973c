// Rhubarb Lip Sync's outputs: TSV (`seconds<TAB>shape`, the last line marks the end), JSON and
// XML (`mouthCues` with start, end and value). Shapes are A-H and X.
#include <fmt/format.h>

#include "lipsync/json_document.hpp"
#include "lipsync/text_lines.hpp"
#include "lipsync/track_reader.hpp"
#include "lipsync/xml_reader.hpp"

namespace mien::lipsync {

namespace {

void require_rhubarb_shape(const std::string& origin, int line, int column, const std::string& shape) {
    if (!is_shape_of(ShapeSet::Rhubarb, shape))
        parse_error(origin, line, column,
                    fmt::format("'{}' is not one of Rhubarb's mouth shapes A, B, C, D, E, F, G, H, X", shape));
}

Track new_track(const std::string& origin) {
    Track t;
    t.origin = origin;
    t.shapes = ShapeSet::Rhubarb;
    return t;
}

}  // namespace

Track read_rhubarb_tsv(const std::string& text, const std::string& origin) {
    Track track = new_track(origin);
    struct Row { double time; std::string shape; int line; };
    std::vector<Row> rows;
    for (const TextLine& l : split_lines(text, origin)) {
        const std::string_view s = trim(l.text);
        if (s.empty()) continue;
        const size_t sep = s.find_first_of(" \t");
        if (sep == std::string_view::npos)
            parse_error(origin, l.number, 1, "expected 'seconds<TAB>shape'");
        double t;
        if (!parse_number(s.substr(0, sep), t) || t < 0)
            parse_error(origin, l.number, 1, fmt::format("'{}' is not a time in seconds (0 or more)", s.substr(0, sep)));
        const std::string_view rest = trim(s.substr(sep));
        const std::string shape(rest);
        const int column = static_cast<int>(rest.data() - l.text.data()) + 1;
        require_rhubarb_shape(origin, l.number, column, shape);
        if (!rows.empty() && t < rows.back().time)
            parse_error(origin, l.number, 1,
                        fmt::format("{:.3f} s is before the time of line {} ({:.3f} s): times must not decrease", t,
                                    rows.back().line, rows.back().time));
        rows.push_back({t, shape, l.number});
    }
    if (rows.size() < 2)
        parse_error(origin, rows.empty() ? 1 : rows.back().line, 1,
                    "a TSV track needs at least two lines: its cues and the line that marks the end");
    for (size_t i = 0; i + 1 < rows.size(); ++i)
        track.cues.push_back({rows[i].time, rows[i + 1].time, rows[i].shape, rows[i].line});
    const Row& last = rows.back();
    if (last.shape != "X" && last.shape != "A")
        track.notes.push_back(fmt::format("{}:{}: the last line marks the end of the track at {:.2f} s; its shape '{}' "
                                          "is not shown (Rhubarb ends every track with a closed mouth)",
                                          origin, last.line, last.time, last.shape));
    track.duration = last.time;
    finish_track(track);
    return track;
}

Track read_rhubarb_json(const std::string& text, const std::string& origin) {
    Track track = new_track(origin);
    const JsonDocument doc(text, origin);
    const auto& root = doc.root();
    if (!root.is_object()) doc.error(root, "a Rhubarb JSON track is an object with \"mouthCues\"");
    if (auto m = root.find("metadata"); m != root.end()) {
        if (!m->is_object()) doc.error(root, "\"metadata\" must be an object");
        if (m->contains("soundFile")) track.sound = doc.string(*m, "soundFile", "the metadata");
        if (m->contains("duration")) track.duration = doc.number(*m, "duration", "the metadata");
    }
    for (const auto& cue : doc.array(root, "mouthCues", "the track")) {
        const int line = doc.line_of(cue);
        const double start = doc.number(cue, "start", "a mouth cue");
        const double end = doc.number(cue, "end", "a mouth cue");
        const std::string shape = doc.string(cue, "value", "a mouth cue");
        if (start < 0) doc.error(cue, fmt::format("the cue starts before 0 s ({})", start));
        if (end < start) doc.error(cue, fmt::format("the cue ends ({}) before it starts ({})", end, start));
        require_rhubarb_shape(origin, line, 1, shape);
        track.cues.push_back({start, end, shape, line});
    }
    finish_track(track);
    return track;
}

Track read_rhubarb_xml(const std::string& text, const std::string& origin) {
    Track track = new_track(origin);
    const auto root = read_xml(text, origin);
    if (root->name != "rhubarbResult")
        parse_error(origin, root->line, root->column,
                    fmt::format("the root element is <{}>, not Rhubarb's <rhubarbResult>", root->name));
    const XmlElement* cues = nullptr;
    for (const auto& child : root->children) {
        if (child->name == "metadata") {
            for (const auto& m : child->children) {
                if (m->name == "soundFile") track.sound = std::string(trim(m->text));
                if (m->name == "duration" && !parse_number(trim(m->text), track.duration))
                    parse_error(origin, m->line, m->column, fmt::format("'{}' is not a duration in seconds", m->text));
            }
        } else if (child->name == "mouthCues") {
            cues = child.get();
        }
    }
    if (!cues) parse_error(origin, root->line, root->column, "<rhubarbResult> has no <mouthCues>");
    for (const auto& cue : cues->children) {
        if (cue->name != "mouthCue")
            parse_error(origin, cue->line, cue->column, fmt::format("<{}> inside <mouthCues>: expected <mouthCue>", cue->name));
        double times[2];
        const char* keys[2] = {"start", "end"};
        for (int k = 0; k < 2; ++k) {
            const std::string* a = cue->attribute(keys[k]);
            if (!a) parse_error(origin, cue->line, cue->column, fmt::format("<mouthCue> has no '{}' attribute", keys[k]));
            if (!parse_number(trim(*a), times[k]) || times[k] < 0)
                parse_error(origin, cue->line, cue->column,
                            fmt::format("'{}' of <mouthCue> is '{}', not a time in seconds", keys[k], *a));
        }
        if (times[1] < times[0])
            parse_error(origin, cue->line, cue->column, fmt::format("the cue ends ({}) before it starts ({})", times[1], times[0]));
        const std::string shape(trim(cue->text));
        require_rhubarb_shape(origin, cue->line, cue->column, shape);
        track.cues.push_back({times[0], times[1], shape, cue->line});
    }
    finish_track(track);
    return track;
}

}  // namespace mien::lipsync

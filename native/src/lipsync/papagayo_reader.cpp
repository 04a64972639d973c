// Papagayo's documents: `.pgo` ("lipsync version 1", line based, nesting shown by tabs) and
// `.pg2` (the same document as JSON), and the Moho switch file `.dat` both tools export.
// Phonemes have a start frame only: each holds until the next one in time, and at most to the
// end of its word (end frames are inclusive). Frame f starts at f / fps seconds.
#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/error.hpp"
#include "lipsync/json_document.hpp"
#include "lipsync/text_lines.hpp"
#include "lipsync/track_reader.hpp"

namespace mien::lipsync {

namespace {

struct Phoneme {
    long frame = 0, word_end = 0;  // word_end inclusive
    std::string text;
    int line = 0;
};
struct Phrase {
    std::string text;
    long start = 0, end = 0;
    int line = 0;
};

// Preston Blair's names, or Rhubarb's letters with Papagayo's "rest" for X (its rhubarb set).
ShapeSet shape_set_of(std::vector<Phoneme>& phonemes, const std::string& origin) {
    auto all = [&](ShapeSet set) {
        return std::all_of(phonemes.begin(), phonemes.end(), [&](const Phoneme& p) {
            return is_shape_of(set, p.text) || (set == ShapeSet::Rhubarb && p.text == "rest");
        });
    };
    if (all(ShapeSet::PrestonBlair)) return ShapeSet::PrestonBlair;
    if (all(ShapeSet::Rhubarb)) {
        for (Phoneme& p : phonemes)
            if (p.text == "rest") p.text = "X";
        return ShapeSet::Rhubarb;
    }
    for (const Phoneme& p : phonemes)
        if (!is_shape_of(ShapeSet::PrestonBlair, p.text) && !is_shape_of(ShapeSet::Rhubarb, p.text))
            parse_error(origin, p.line, 1,
                        fmt::format("phoneme '{}' is of neither the Preston Blair set (AI, O, E, U, etc, L, WQ, MBP, "
                                    "FV, rest) nor Rhubarb's (A-H, rest): convert the voice to one of them in Papagayo",
                                    p.text));
    parse_error(origin, phonemes.front().line, 1, "the phonemes mix the Preston Blair and the Rhubarb sets");
}

void note_overlapping_phrases(Track& track, const std::vector<Phrase>& phrases) {
    for (size_t i = 1; i < phrases.size(); ++i)
        for (size_t j = 0; j < i; ++j)
            if (phrases[i].start <= phrases[j].end && phrases[j].start <= phrases[i].end)
                track.notes.push_back(fmt::format(
                    "{}:{}: phrase \"{}\" (frames {}-{}) overlaps phrase \"{}\" of line {} (frames {}-{}): each "
                    "phoneme holds until the next one in time",
                    track.origin, phrases[i].line, phrases[i].text, phrases[i].start, phrases[i].end, phrases[j].text,
                    phrases[j].line, phrases[j].start, phrases[j].end));
}

void build_cues(Track& track, std::vector<Phoneme> phonemes, double fps) {
    if (phonemes.empty()) parse_error(track.origin, 1, 1, "the voice has no phonemes");
    track.shapes = shape_set_of(phonemes, track.origin);
    std::stable_sort(phonemes.begin(), phonemes.end(), [](const Phoneme& a, const Phoneme& b) { return a.frame < b.frame; });
    for (size_t i = 0; i < phonemes.size(); ++i) {
        const Phoneme& p = phonemes[i];
        if (i + 1 < phonemes.size() && phonemes[i + 1].frame == p.frame) {
            track.notes.push_back(fmt::format("{}:{}: phoneme '{}' at frame {} is replaced by '{}' of line {} at the "
                                              "same frame",
                                              track.origin, p.line, p.text, p.frame, phonemes[i + 1].text,
                                              phonemes[i + 1].line));
            continue;
        }
        long end = std::max(p.word_end + 1, p.frame + 1);
        if (i + 1 < phonemes.size()) end = std::min(end, phonemes[i + 1].frame);
        track.cues.push_back({static_cast<double>(p.frame) / fps, static_cast<double>(end) / fps, p.text, p.line});
    }
    finish_track(track);
}

class LineCursor {
public:
    LineCursor(const std::string& text, const std::string& origin) : lines_(split_lines(text, origin)), origin_(origin) {}
    const TextLine& next(const char* what) {
        if (i_ >= lines_.size())
            parse_error(origin_, lines_.empty() ? 1 : lines_.back().number + 1, 1,
                        fmt::format("the file ends where {} was expected", what));
        return lines_[i_++];
    }
    long integer(const char* what) {
        const TextLine& l = next(what);
        long v;
        if (!parse_int(trim(l.text), v) || v < 0)
            parse_error(origin_, l.number, 1, fmt::format("expected {} (a whole number), found '{}'", what, trim(l.text)));
        return v;
    }
    std::string_view text(const char* what) { return trim(next(what).text); }
    int number() const { return i_ == 0 ? 1 : lines_[i_ - 1].number; }

private:
    std::vector<TextLine> lines_;
    size_t i_ = 0;
    const std::string& origin_;
};

std::vector<std::string_view> words_of(std::string_view s) {
    std::vector<std::string_view> out;
    size_t i = 0;
    while (i < s.size()) {
        while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
        const size_t b = i;
        while (i < s.size() && s[i] != ' ' && s[i] != '\t') ++i;
        if (i > b) out.push_back(s.substr(b, i - b));
    }
    return out;
}

long word_field(std::string_view field, const std::string& origin, int line, const char* what) {
    long v;
    if (!parse_int(field, v) || v < 0)
        parse_error(origin, line, 1, fmt::format("{} is '{}', not a frame number", what, field));
    return v;
}

}  // namespace

Track read_papagayo_pgo(const std::string& text, const std::string& origin) {
    Track track;
    track.origin = origin;
    LineCursor in(text, origin);
    if (in.text("the header") != "lipsync version 1")
        parse_error(origin, in.number(), 1, "a Papagayo .pgo file starts with 'lipsync version 1'");
    track.sound = std::string(in.text("the sound file"));
    const long fps = in.integer("the frame rate");
    if (fps <= 0) parse_error(origin, in.number(), 1, "the frame rate must be more than 0");
    track.fps = static_cast<double>(fps);
    track.duration = static_cast<double>(in.integer("the sound's length in frames")) / track.fps;
    const long voices = in.integer("the number of voices");
    if (voices < 1) parse_error(origin, in.number(), 1, "the document has no voice");
    std::vector<Phoneme> phonemes;
    std::vector<Phrase> phrases;
    for (long v = 0; v < voices; ++v) {
        const std::string voice(in.text("a voice's name"));
        const int voice_line = in.number();
        in.next("the voice's text");
        const long n_phrases = in.integer("the number of phrases");
        for (long p = 0; p < n_phrases; ++p) {
            Phrase phrase{std::string(in.text("a phrase's text")), 0, 0, 0};
            phrase.line = in.number();
            phrase.start = in.integer("the phrase's start frame");
            phrase.end = in.integer("the phrase's end frame");
            const long n_words = in.integer("the number of words");
            for (long w = 0; w < n_words; ++w) {
                const auto fields = words_of(in.text("a word line ('word start end phonemes')"));
                const int line = in.number();
                if (fields.size() != 4) parse_error(origin, line, 1, "a word line is 'word start end phonemes'");
                const long word_end = word_field(fields[2], origin, line, "the word's end frame");
                const long n_phonemes = word_field(fields[3], origin, line, "the number of phonemes");
                for (long k = 0; k < n_phonemes; ++k) {
                    const auto ph = words_of(in.text("a phoneme line ('frame phoneme')"));
                    const int pline = in.number();
                    if (ph.size() != 2) parse_error(origin, pline, 1, "a phoneme line is 'frame phoneme'");
                    if (v == 0) phonemes.push_back({word_field(ph[0], origin, pline, "the phoneme's frame"), word_end,
                                                    std::string(ph[1]), pline});
                }
            }
            if (v == 0) phrases.push_back(phrase);
        }
        if (v > 0)
            track.notes.push_back(fmt::format("{}:{}: voice \"{}\" is not read: a track is the first voice's", origin,
                                              voice_line, voice));
    }
    note_overlapping_phrases(track, phrases);
    build_cues(track, std::move(phonemes), track.fps);
    return track;
}

Track read_papagayo_pg2(const std::string& text, const std::string& origin) {
    Track track;
    track.origin = origin;
    const JsonDocument doc(text, origin);
    const auto& root = doc.root();
    if (!root.is_object()) doc.error(root, "a Papagayo .pg2 document is a JSON object");
    track.fps = doc.number(root, "fps", "the document");
    if (!(track.fps > 0)) doc.error(root, "\"fps\" must be more than 0");
    if (root.contains("sound_path")) track.sound = doc.string(root, "sound_path", "the document");
    if (root.contains("sound_duration")) track.duration = doc.number(root, "sound_duration", "the document") / track.fps;
    const auto& voices = doc.array(root, "voices", "the document");
    if (voices.empty()) doc.error(root, "the document has no voice");
    std::vector<Phoneme> phonemes;
    std::vector<Phrase> phrases;
    for (const auto& phrase : doc.array(voices[0], "phrases", "a voice")) {
        phrases.push_back({doc.string(phrase, "text", "a phrase"), doc.integer(phrase, "start_frame", "a phrase"),
                           doc.integer(phrase, "end_frame", "a phrase"), doc.line_of(phrase)});
        for (const auto& word : doc.array(phrase, "words", "a phrase")) {
            const long word_end = doc.integer(word, "end_frame", "a word");
            for (const auto& ph : doc.array(word, "phonemes", "a word")) {
                const long frame = doc.integer(ph, "frame", "a phoneme");
                if (frame < 0) doc.error(ph, "a phoneme's frame is negative");
                phonemes.push_back({frame, word_end, doc.string(ph, "text", "a phoneme"), doc.line_of(ph)});
            }
        }
    }
    for (size_t v = 1; v < voices.size(); ++v)
        track.notes.push_back(fmt::format("{}:{}: voice \"{}\" is not read: a track is the first voice's", origin,
                                          doc.line_of(voices[v]),
                                          voices[v].is_object() && voices[v].contains("name") && voices[v]["name"].is_string()
                                              ? voices[v]["name"].get<std::string>() : std::string("?")));
    note_overlapping_phrases(track, phrases);
    build_cues(track, std::move(phonemes), track.fps);
    return track;
}

Track read_moho_dat(const std::string& text, const std::string& origin, double fps) {
    if (!(fps > 0) || !std::isfinite(fps))
        fail(MIEN_ERROR_INVALID_ARGUMENT,
             fmt::format("{}: a Moho switch file holds frame numbers only: its frame rate must be given", origin));
    Track track;
    track.origin = origin;
    track.fps = fps;
    std::vector<Phoneme> rows;
    bool header = false;
    for (const TextLine& l : split_lines(text, origin)) {
        const std::string_view s = trim(l.text);
        if (s.empty()) continue;
        if (!header) {
            if (s != "MohoSwitch1") parse_error(origin, l.number, 1, "a Moho switch file starts with 'MohoSwitch1'");
            header = true;
            continue;
        }
        const auto fields = words_of(s);
        if (fields.size() != 2) parse_error(origin, l.number, 1, "expected 'frame shape'");
        const long frame = word_field(fields[0], origin, l.number, "the frame");
        if (frame < 1) parse_error(origin, l.number, 1, "Moho frames count from 1");
        if (!rows.empty() && frame <= rows.back().frame + 1)
            parse_error(origin, l.number, 1, fmt::format("frame {} is not after frame {} of line {}", frame,
                                                         rows.back().frame + 1, rows.back().line));
        // Stored 0-based, each held until the next; the last line is held for one frame.
        rows.push_back({frame - 1, frame - 1, std::string(fields[1]), l.number});
    }
    if (!header) parse_error(origin, 1, 1, "a Moho switch file starts with 'MohoSwitch1'");
    for (size_t i = 0; i + 1 < rows.size(); ++i) rows[i].word_end = rows[i + 1].frame - 1;
    track.notes.push_back(fmt::format("{}: a Moho switch file holds whole frames (read at {} fps): cues shorter than a "
                                      "frame were lost when it was written, and every time is a frame's start",
                                      origin, fps));
    build_cues(track, std::move(rows), fps);
    return track;
}

}  // namespace mien::lipsync

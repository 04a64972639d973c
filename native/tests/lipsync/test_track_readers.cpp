// The six track formats, read from files the tests write, including the edge cases the tools
// produce: cues shorter than a frame, overlapping Papagayo phrases, an X at the end, Windows
// line endings and a byte-order mark; and bad files, which name file:line.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "files.hpp"
#include "lipsync/track_reader.hpp"

using namespace mien::lipsync;
using ::testing::HasSubstr;

namespace {

class Readers : public mien_test::TrackFiles {
protected:
    // The message of the error reading `name` with `text` throws (the test fails if none).
    std::string error_of(const std::string& name, const std::string& text, double fps = 24) {
        const std::string path = write(name, text);
        try {
            read_track_file(path, fps);
        } catch (const mien::Error& e) {
            EXPECT_EQ(e.status(), MIEN_ERROR_PARSE) << e.what();
            const std::string msg = e.what();
            EXPECT_EQ(msg.rfind(path + ":", 0), 0u) << msg;  // starts with the file's name
            return msg.substr(path.size());
        }
        ADD_FAILURE() << name << " was read without an error";
        return {};
    }
};

void expect_cue(const Cue& c, double start, double end, const std::string& shape) {
    EXPECT_NEAR(c.start, start, 1e-9);
    EXPECT_NEAR(c.end, end, 1e-9);
    EXPECT_EQ(c.shape, shape);
}

// Rhubarb's own example (hello-there), with a cue shorter than a 24 fps frame (0.14-0.15).
const char* kTsv = "0.00\tX\n0.14\tC\n0.15\tE\n0.19\tB\n0.73\tX\n0.77\tX\n";

}  // namespace

TEST_F(Readers, RhubarbTsvCuesEndAtTheNextLineAndTheLastMarksTheEnd) {
    const Track t = read_track_file(write("line.tsv", kTsv), 0);
    EXPECT_EQ(t.format, "rhubarb-tsv");
    EXPECT_EQ(t.shapes, ShapeSet::Rhubarb);
    ASSERT_EQ(t.cues.size(), 5u);
    expect_cue(t.cues[0], 0.00, 0.14, "X");
    expect_cue(t.cues[1], 0.14, 0.15, "C");  // 10 ms: shorter than a frame, still a cue
    expect_cue(t.cues[4], 0.73, 0.77, "X");  // the X at the end is a cue up to the end mark
    EXPECT_DOUBLE_EQ(t.duration, 0.77);
    EXPECT_EQ(t.cues[2].line, 3);
}

TEST_F(Readers, WindowsLineEndingsAndAByteOrderMarkReadTheSame) {
    std::string crlf = "\xEF\xBB\xBF";
    for (const char* p = kTsv; *p; ++p) crlf += *p == '\n' ? std::string("\r\n") : std::string(1, *p);
    const Track a = read_track_file(write("a.tsv", kTsv), 0);
    const Track b = read_track_file(write("b.tsv", crlf), 0);
    ASSERT_EQ(a.cues.size(), b.cues.size());
    for (size_t i = 0; i < a.cues.size(); ++i) {
        expect_cue(b.cues[i], a.cues[i].start, a.cues[i].end, a.cues[i].shape);
        EXPECT_EQ(b.cues[i].line, a.cues[i].line);
    }
    // A bad line of a CRLF file is named by its number, counted as Windows counts them.
    EXPECT_THAT(error_of("c.tsv", "\xEF\xBB\xBF" "0.00\tX\r\n0.10\tQ\r\n0.20\tX\r\n"),
                HasSubstr(":2:6: 'Q' is not one of Rhubarb's mouth shapes"));
}

TEST_F(Readers, RhubarbTsvErrorsNameTheLine) {
    EXPECT_THAT(error_of("a.tsv", "0.00\tX\n0.30\tA\n0.20\tX\n"), HasSubstr(":3:1: 0.200 s is before the time of line 2"));
    EXPECT_THAT(error_of("b.tsv", "0.00\tX\nabc\tA\n"), HasSubstr(":2:1: 'abc' is not a time in seconds"));
    EXPECT_THAT(error_of("c.tsv", "0.00 X\n0.5\n"), HasSubstr(":2:1: expected 'seconds<TAB>shape'"));
    EXPECT_THAT(error_of("d.tsv", "0.00\tX\n"), HasSubstr(":1:1: a TSV track needs at least two lines"));
    EXPECT_THAT(error_of("e.tsv", "0.00\tX\n0.1\xff\tA\n"), HasSubstr(":2:4: the file is not UTF-8 text"));
    EXPECT_THAT(error_of("f.tsv", "0.00\tX\nnan\tA\n1\tX\n"), HasSubstr(":2:1: 'nan' is not a time"));
}

TEST_F(Readers, RhubarbJsonAndXmlGiveTheSameCues) {
    const std::string json = R"({"metadata": {"soundFile": "hello.wav", "duration": 0.77},
  "mouthCues": [
    {"start": 0.00, "end": 0.14, "value": "X"},
    {"start": 0.14, "end": 0.15, "value": "C"},
    {"start": 0.15, "end": 0.73, "value": "E"},
    {"start": 0.73, "end": 0.77, "value": "X"}
  ]})";
    const std::string xml = "\xEF\xBB\xBF<?xml version=\"1.0\" encoding=\"utf-8\"?>\r\n<rhubarbResult>\r\n"
                            "  <metadata>\r\n    <soundFile>hello &amp; there.wav</soundFile>\r\n"
                            "    <duration>0.77</duration>\r\n  </metadata>\r\n  <mouthCues>\r\n"
                            "    <mouthCue start=\"0.00\" end=\"0.14\">X</mouthCue>\r\n"
                            "    <!-- a comment -->\r\n"
                            "    <mouthCue start=\"0.14\" end=\"0.15\">C</mouthCue>\r\n"
                            "    <mouthCue start='0.15' end='0.73'>E</mouthCue>\r\n"
                            "    <mouthCue start=\"0.73\" end=\"0.77\">X</mouthCue>\r\n"
                            "  </mouthCues>\r\n</rhubarbResult>\r\n";
    const Track j = read_track_file(write("line.json", json), 0);
    const Track x = read_track_file(write("line.xml", xml), 0);
    EXPECT_EQ(j.sound, "hello.wav");
    EXPECT_EQ(x.sound, "hello & there.wav");
    ASSERT_EQ(j.cues.size(), 4u);
    ASSERT_EQ(x.cues.size(), 4u);
    for (size_t i = 0; i < 4; ++i) expect_cue(x.cues[i], j.cues[i].start, j.cues[i].end, j.cues[i].shape);
    EXPECT_EQ(j.cues[1].line, 4);
    EXPECT_EQ(x.cues[1].line, 10);
    EXPECT_DOUBLE_EQ(j.duration, 0.77);
}

TEST_F(Readers, RhubarbJsonAndXmlErrorsNameTheLine) {
    EXPECT_THAT(error_of("a.json", "{\"mouthCues\": [\n {\"start\": 0, \"end\": 0.1, \"value\": \"X\"},\n"
                                   " {\"start\": 0.1, \"value\": \"A\"}]}"),
                HasSubstr(":3:1: a mouth cue has no \"end\""));
    EXPECT_THAT(error_of("b.json", "{\"mouthCues\": [\n {\"start\": 0, \"end\": 0.1, \"value\": \"X\"},\n"
                                   " {\"start\": 0.05, \"end\": 0.2, \"value\": \"A\"}]}"),
                HasSubstr(":3:1: the cue of 'A' starts at 0.050 s, before the cue of line 2 ends"));
    EXPECT_THAT(error_of("c.json", "{\"mouthCues\": [\n {\"start\": 0, \"end\": 0.1,\n \"value\": \"X\"\n"),
                HasSubstr(":4:1: not valid JSON"));
    EXPECT_THAT(error_of("d.xml", "<rhubarbResult>\n<mouthCues>\n<mouthCue start=\"0\" end=\"0.1\">X</mouthCue>\n"
                                  "<mouthCue start=\"0.1\">A</mouthCue>\n</mouthCues>\n</rhubarbResult>\n"),
                HasSubstr(":4:1: <mouthCue> has no 'end' attribute"));
    EXPECT_THAT(error_of("e.xml", "<rhubarbResult>\n<mouthCues>\n<mouthCue start=\"0\" end=\"0.1\">X</mouthCues>\n"),
                HasSubstr(":3:34: </mouthCues> closes <mouthCue> of line 3"));
    EXPECT_THAT(error_of("f.xml", "<!DOCTYPE x>\n<rhubarbResult/>"), HasSubstr(":1:1: a DTD or CDATA section"));
    EXPECT_THAT(error_of("g.xml", "<result/>"), HasSubstr(":1:1: the root element is <result>"));
}

namespace {

// Two phrases of one voice that overlap (frames 10-20 and 18-30), a second voice, and a
// phoneme that holds to its word's end before a pause.
const char* kPgo =
    "lipsync version 1\n"
    "hello.wav\n"
    "24\n"
    "48\n"
    "2\n"
    "\tVoice 1\n"
    "\thello|world\n"
    "\t2\n"
    "\t\thello\n"
    "\t\t10\n"
    "\t\t20\n"
    "\t\t1\n"
    "\t\t\thello 10 20 3\n"
    "\t\t\t\t10 etc\n"
    "\t\t\t\t12 E\n"
    "\t\t\t\t15 O\n"
    "\t\tworld\n"
    "\t\t18\n"
    "\t\t30\n"
    "\t\t1\n"
    "\t\t\tworld 18 30 2\n"
    "\t\t\t\t18 WQ\n"
    "\t\t\t\t25 L\n"
    "\tVoice 2\n"
    "\tbye\n"
    "\t0\n";

}  // namespace

TEST_F(Readers, PapagayoPgoPhonemesHoldUntilTheNextOneAndOverlapsAreNoted) {
    const Track t = read_track_file(write("line.pgo", kPgo), 0);
    EXPECT_EQ(t.shapes, ShapeSet::PrestonBlair);
    EXPECT_EQ(t.sound, "hello.wav");
    EXPECT_DOUBLE_EQ(t.fps, 24);
    EXPECT_DOUBLE_EQ(t.duration, 2.0);
    ASSERT_EQ(t.cues.size(), 5u);
    expect_cue(t.cues[0], 10 / 24.0, 12 / 24.0, "etc");
    expect_cue(t.cues[2], 15 / 24.0, 18 / 24.0, "O");   // cut by the overlapping phrase's first phoneme
    expect_cue(t.cues[3], 18 / 24.0, 25 / 24.0, "WQ");
    expect_cue(t.cues[4], 25 / 24.0, 31 / 24.0, "L");  // the word's end frame 30 is inclusive
    EXPECT_EQ(t.cues[3].line, 22);
    ASSERT_EQ(t.notes.size(), 2u);
    EXPECT_THAT(t.notes[1], HasSubstr(":17: phrase \"world\" (frames 18-30) overlaps phrase \"hello\" of line 9"));
    EXPECT_THAT(t.notes[0], HasSubstr(":24: voice \"Voice 2\" is not read"));
}

TEST_F(Readers, PapagayoPg2IsTheSameDocumentAsJson) {
    const std::string pg2 = R"({"version": 2, "sound_path": "hello.wav", "fps": 24, "sound_duration": 48,
 "num_voices": 1, "voices": [
  {"name": "Voice 1", "start_frame": 10, "end_frame": 30, "text": "hello world", "num_children": 9,
   "phrases": [
    {"id": 0, "text": "hello", "start_frame": 10, "end_frame": 20, "tags": [],
     "words": [{"id": 0, "text": "hello", "start_frame": 10, "end_frame": 20, "tags": [],
       "phonemes": [{"id": 0, "text": "etc", "frame": 10, "tags": []},
                    {"id": 1, "text": "E", "frame": 12, "tags": []},
                    {"id": 2, "text": "O", "frame": 15, "tags": []}]}]},
    {"id": 1, "text": "world", "start_frame": 18, "end_frame": 30, "tags": [],
     "words": [{"id": 0, "text": "world", "start_frame": 18, "end_frame": 30, "tags": [],
       "phonemes": [{"id": 0, "text": "WQ", "frame": 18, "tags": []},
                    {"id": 1, "text": "L", "frame": 25, "tags": []}]}]}],
   "used_phonemes": ["etc", "E", "O", "WQ", "L"]}]})";
    const Track j = read_track_file(write("line.pg2", pg2), 0);
    const Track p = read_track_file(write("line.pgo", kPgo), 0);
    ASSERT_EQ(j.cues.size(), p.cues.size());
    for (size_t i = 0; i < j.cues.size(); ++i) expect_cue(j.cues[i], p.cues[i].start, p.cues[i].end, p.cues[i].shape);
    EXPECT_EQ(j.cues[3].line, 12);
    EXPECT_THAT(j.notes.at(0), HasSubstr("overlaps phrase \"hello\" of line 5"));
}

TEST_F(Readers, PapagayoErrorsNameTheLine) {
    std::string bad = kPgo;
    bad.replace(bad.find("\t\t\t\t12 E"), 8, "\t\t\t\t12 AA0");
    EXPECT_THAT(error_of("a.pgo", bad), HasSubstr(":15:1: phoneme 'AA0' is of neither the Preston Blair set"));
    EXPECT_THAT(error_of("b.pgo", "lipsync version 1\nx.wav\n24\n48\n1\n\tV\n\ttext\n\t1\n\t\tp\n\t\tten\n"),
                HasSubstr(":10:1: expected the phrase's start frame (a whole number), found 'ten'"));
    EXPECT_THAT(error_of("c.pgo", "lipsync version 1\nx.wav\n24\n48\n1\n\tV\n\ttext\n\t1\n"),
                HasSubstr(":9:1: the file ends where a phrase's text was expected"));
    EXPECT_THAT(error_of("d.pgo", "lipsync version 2\n"), HasSubstr(":1:1: a Papagayo .pgo file starts with"));
    EXPECT_THAT(error_of("e.pg2", "{\"fps\": 24, \"voices\": [{\"phrases\": [\n{\"text\": \"a\", \"start_frame\": 0}]}]}"),
                HasSubstr(":2:1: a phrase has no \"end_frame\""));
}

TEST_F(Readers, MohoSwitchFilesAreFramesFromOneAndSayCuesWereLost) {
    // As Rhubarb writes it at 24 fps with Preston Blair names; the last line is the closed mouth.
    const Track t = read_track_file(write("line.dat", "MohoSwitch1\r\n1 rest\r\n4 E\r\n5 O\r\n18 rest\r\n19 rest\r\n"), 24);
    EXPECT_EQ(t.shapes, ShapeSet::PrestonBlair);
    ASSERT_EQ(t.cues.size(), 5u);
    expect_cue(t.cues[0], 0, 3 / 24.0, "rest");
    expect_cue(t.cues[1], 3 / 24.0, 4 / 24.0, "E");
    expect_cue(t.cues[4], 18 / 24.0, 19 / 24.0, "rest");
    ASSERT_FALSE(t.notes.empty());
    EXPECT_THAT(t.notes.back(), HasSubstr("cues shorter than a frame were lost"));
    // Rhubarb's letters without --datUsePrestonBlair.
    const Track r = read_track_file(write("letters.dat", "MohoSwitch1\n1 X\n4 C\n9 X\n"), 30);
    EXPECT_EQ(r.shapes, ShapeSet::Rhubarb);
    expect_cue(r.cues[1], 3 / 30.0, 8 / 30.0, "C");
    EXPECT_THAT(error_of("a.dat", "MohoSwitch1\n1 X\n4 C\n4 D\n"), HasSubstr(":4:1: frame 4 is not after frame 4 of line 3"));
    EXPECT_THAT(error_of("b.dat", "Moho\n1 X\n"), HasSubstr(":1:1: a Moho switch file starts with 'MohoSwitch1'"));
    EXPECT_THAT(error_of("c.dat", "MohoSwitch1\n0 X\n"), HasSubstr(":2:1: Moho frames count from 1"));
    try {
        read_track_file(write("d.dat", "MohoSwitch1\n1 X\n"), 0);
        ADD_FAILURE() << "read without a frame rate";
    } catch (const mien::Error& e) {
        EXPECT_EQ(e.status(), MIEN_ERROR_INVALID_ARGUMENT);
    }
}

TEST_F(Readers, UnknownExtensionsAndMissingFilesAreRefused) {
    EXPECT_THROW(format_of_path("track.wav"), mien::Error);
    try {
        read_track_file((dir_ / "missing.tsv").string(), 24);
        ADD_FAILURE();
    } catch (const mien::Error& e) {
        EXPECT_EQ(e.status(), MIEN_ERROR_IO);
    }
}

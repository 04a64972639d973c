// The Live Link Face CSV reader: the real captures, and bad input of every kind.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>

#include "check/livelinkface.hpp"
#include "core/error.hpp"

namespace mien {
namespace {

const std::string kData = std::string(MIEN_SHARED_DIR) + "/data/livelinkface/";

const std::string kHeader = "Timecode,BlendShapeCount,EyeBlinkLeft,JawOpen,HeadYaw,MouthSmileLeft\n";

// The message of the error a parse throws, with its status.
std::string parse_error(const std::string& text, mien_status expected = MIEN_ERROR_PARSE) {
    try {
        parse_livelinkface_csv(text, "take.csv");
    } catch (const Error& e) {
        EXPECT_EQ(e.status(), expected) << e.what();
        return e.what();
    }
    ADD_FAILURE() << "no error for:\n" << text;
    return "";
}

TEST(LiveLinkFace, RealCaptureFacial) {
    LiveLinkTake take = read_livelinkface_csv(kData + "facial.csv");
    ASSERT_EQ(take.channels.size(), 52u);  // 61 value columns less the 9 head and eye rotations
    EXPECT_EQ(take.channels.front(), "EyeBlinkLeft");
    EXPECT_EQ(take.channels.back(), "TongueOut");
    EXPECT_EQ(take.rows, 1913u);
    EXPECT_EQ(take.untracked, 0u);
    ASSERT_EQ(take.frames.size(), 1913u);
    EXPECT_EQ(take.frames.front(), 1.0);
    // 12:24:24:19.960 to 12:25:28:05.435 is 63.757917 s: frame 1913.7375. Samples come every
    // 1.9995 timecode frames, not 2 (the phone's clock drifts against the timecode), and one
    // sample is missing: 1913 rows over 1912.74 frames.
    EXPECT_DOUBLE_EQ(take.frames.back(), 1913.7375);
    // First value of EyeBlinkLeft, as the 32-bit float ARKit measured.
    EXPECT_EQ(take.values[0][0], static_cast<double>(0.0179804321f));
    size_t above = 0;
    double max = 0;
    for (const auto& ch : take.values)
        for (double v : ch) {
            above += v > 1.0;
            max = std::max(max, v);
        }
    EXPECT_EQ(above, 9u);  // the data README: 9 values above 1.0, max 1.0592
    EXPECT_NEAR(max, 1.0592, 1e-4);
    for (size_t i = 1; i < take.frames.size(); ++i) ASSERT_LT(take.frames[i - 1], take.frames[i]);
}

TEST(LiveLinkFace, RealCaptureApfelSkipsUntrackedRows) {
    LiveLinkTake take = read_livelinkface_csv(kData + "apfel.csv");
    EXPECT_EQ(take.rows, 1926u);
    EXPECT_EQ(take.untracked, 35u);
    EXPECT_EQ(take.frames.size(), 1891u);
    EXPECT_NEAR(take.frames.back(), 1928.0, 0.5);  // the .blend's last key, placed at the rounded frame
    size_t above = 0;
    for (const auto& ch : take.values)
        for (double v : ch) above += v > 1.0;
    EXPECT_EQ(above, 52u);
}

TEST(LiveLinkFace, FramesFollowTheTimecode) {
    // 60 fps timecode, a row every 2 timecode frames; a lost sample leaves a gap.
    std::string text = kHeader +
                       "01:00:00:00.000,61,0.1,0.2,0.5,0.3\n"
                       "01:00:00:02.000,61,0.1,0.2,0.5,0.3\n"
                       "01:00:00:06.010,61,0.1,0.2,0.5,0.3\n"  // 4 timecode frames later: 2 output frames
                       "01:00:00:07.990,0\n"                    // tracking lost
                       "01:00:01:00.000,61,0.1,0.2,0.5,0.3\n";  // next second: 60 timecode frames from the start
    LiveLinkTake take = parse_livelinkface_csv(text, "t.csv");
    EXPECT_EQ(take.frames, (std::vector<double>{1, 2, 4.005, 31}));  // the sub-frame time is kept
    EXPECT_EQ(take.channels, (std::vector<std::string>{"EyeBlinkLeft", "JawOpen", "MouthSmileLeft"}));
    EXPECT_EQ(take.untracked, 1u);
    EXPECT_EQ(take.lines, (std::vector<size_t>{2, 3, 4, 6}));
    EXPECT_EQ(take.values[2][0], static_cast<double>(0.3f));
    // At 60 fps every row lands on its own timecode frame.
    LiveLinkTake at60 = parse_livelinkface_csv(text, "t.csv", 60);
    EXPECT_EQ(at60.frames, (std::vector<double>{1, 3, 7.01, 61}));
    // Below the capture rate no row is lost: rows keep their own times between frames.
    LiveLinkTake at10 = parse_livelinkface_csv(text, "t.csv", 10);
    ASSERT_EQ(at10.frames.size(), 4u);
    EXPECT_DOUBLE_EQ(at10.frames[1], 1.333333);  // 2/60 s at 10 fps, to the micro-frame
    EXPECT_DOUBLE_EQ(at10.frames[2], 2.001667);
    EXPECT_DOUBLE_EQ(at10.frames[3], 11);
    EXPECT_EQ(at10.values[1].size(), 4u);
    // Rows a timecode frame apart meet on one micro-frame only at a rate no take is shown at.
    try {
        parse_livelinkface_csv(text, "t.csv", 1e-6);
        ADD_FAILURE() << "no error";
    } catch (const Error& e) {
        EXPECT_EQ(std::string(e.what()), "t.csv:3: timecode 01:00:00:02.000 falls on the previous tracked row's time at 1e-06 fps");
    }
}

TEST(LiveLinkFace, CrlfBomAndTrailingBlankLines) {
    std::string text = "\xEF\xBB\xBFTimecode,BlendShapeCount,JawOpen\r\n00:00:00:00.0,1,0.5\r\n00:00:00:02.0,1,0.25\r\n\r\n";
    LiveLinkTake take = parse_livelinkface_csv(text, "t.csv");
    EXPECT_EQ(take.frames, (std::vector<double>{1, 2}));
    EXPECT_EQ(take.values[0], (std::vector<double>{0.5, 0.25}));
}

TEST(LiveLinkFace, MidnightWrap) {
    std::string text = "Timecode,BlendShapeCount,JawOpen\n23:59:59:58.0,1,0.5\n00:00:00:00.0,1,0.25\n";
    EXPECT_EQ(parse_livelinkface_csv(text, "t.csv").frames, (std::vector<double>{1, 2}));
}

TEST(LiveLinkFace, UnreadableFile) {
    try {
        read_livelinkface_csv("/nonexistent/take.csv");
        FAIL() << "no error";
    } catch (const Error& e) {
        EXPECT_EQ(e.status(), MIEN_ERROR_IO);
        EXPECT_EQ(std::string(e.what()), "/nonexistent/take.csv: cannot open file: No such file or directory");
    }
}

TEST(LiveLinkFace, BadInputNamesFileLineAndProblem) {
    EXPECT_EQ(parse_error(""), "take.csv:1: empty file: expected the Live Link Face header 'Timecode,BlendShapeCount,...'");
    EXPECT_EQ(parse_error("frame,value\n1,0.5\n"),
              "take.csv:1: not a Live Link Face take: the header must start with 'Timecode,BlendShapeCount,' and "
              "name the blendshapes, found 'frame,value'");
    EXPECT_EQ(parse_error("Timecode,BlendShapeCount,JawOpen,JawOpen\n"), "take.csv:1: column 'JawOpen' appears twice");
    EXPECT_EQ(parse_error("Timecode,BlendShapeCount,JawOpen,\n"), "take.csv:1: column 4 has no name");
    EXPECT_EQ(parse_error("Timecode,BlendShapeCount,HeadYaw\n"), "take.csv:1: the header names no blendshape column");
    EXPECT_EQ(parse_error(kHeader), "take.csv:1: the take has a header but no rows");
    EXPECT_EQ(parse_error(std::string("\xFF\xFET\0i\0m\0", 8)),
              "take.csv:1: the file is UTF-16 text (it starts with a UTF-16 byte-order mark); Live Link Face takes are "
              "UTF-8: save it as UTF-8");
    EXPECT_EQ(parse_error(kHeader + std::string("01:00:00:00.000,61,0.1\0", 24)),
              "take.csv:2: a NUL byte at offset 91: not a text file (or UTF-16 text without a byte-order mark); Live "
              "Link Face takes are UTF-8 text");
    EXPECT_EQ(parse_error("Timecode,BlendShapeCount,Jaw\xE9Open\n"),
              "take.csv:1: the name of column 3, 'Jaw\\xE9Open', is not UTF-8 (byte 4 is 0xE9; bytes that are not "
              "UTF-8 are shown as \\xNN)");
    EXPECT_EQ(parse_error(kHeader + "00:00:00:00.0,0\n"),
              "take.csv:2: the take has no tracked row (BlendShapeCount is 0 everywhere)");
    EXPECT_EQ(parse_error(kHeader + "00:00:00:00.0,61,0.1,0.2,0.5,0.3\n00:00:00:02.0,61,0.1,abc,0.5,0.3\n"),
              "take.csv:3: column 4 (JawOpen): 'abc' is not a number");
    EXPECT_EQ(parse_error(kHeader + "00:00:00:00.0,61,0.1,nan,0.5,0.3\n"),
              "take.csv:2: column 4 (JawOpen): 'nan' is not a number");
    EXPECT_EQ(parse_error(kHeader + "00:00:00:00.0,61,0.1,1e300,0.5,0.3\n"),
              "take.csv:2: column 4 (JawOpen): '1e300' is out of range");
    EXPECT_EQ(parse_error(kHeader + "00:00:00:00.0,61,0.1,,0.5,0.3\n"), "take.csv:2: column 4 (JawOpen): '' is not a number");
    EXPECT_EQ(parse_error(kHeader + "00:00:00:00.0,61,0.1,0.2,0.5\n"),
              "take.csv:2: expected 6 comma-separated fields as in the header, found 5");
    EXPECT_EQ(parse_error(kHeader + "00:00:00:00.0\n"), "take.csv:2: expected 6 comma-separated fields, found 1");
    EXPECT_EQ(parse_error(kHeader + "12:24:24,61,0.1,0.2,0.5,0.3\n"),
              "take.csv:2: bad timecode '12:24:24' (expected HH:MM:SS:FF.fff at 60 fps)");
    EXPECT_EQ(parse_error(kHeader + "12:24:24:61.0,61,0.1,0.2,0.5,0.3\n"),
              "take.csv:2: bad timecode '12:24:24:61.0' (expected HH:MM:SS:FF.fff at 60 fps)");
    EXPECT_EQ(parse_error(kHeader + "12:24:24:01.0,x,0.1,0.2,0.5,0.3\n"),
              "take.csv:2: bad BlendShapeCount 'x' (expected a whole number)");
    EXPECT_EQ(parse_error(kHeader + "12:24:24:02.0,61,0.1,0.2,0.5,0.3\n12:24:24:02.0,61,0.1,0.2,0.5,0.3\n"),
              "take.csv:3: timecode 12:24:24:02.0 is not later than the previous tracked row's 12:24:24:02.0");
}

TEST(LiveLinkFace, RotationColumnsAreNotChannels) {
    for (const char* name : {"HeadYaw", "HeadPitch", "HeadRoll", "LeftEyeYaw", "LeftEyePitch", "LeftEyeRoll", "RightEyeYaw",
                             "RightEyePitch", "RightEyeRoll"})
        EXPECT_TRUE(livelinkface_is_rotation_column(name)) << name;
    EXPECT_FALSE(livelinkface_is_rotation_column("EyeLookInLeft"));
}

}  // namespace
}  // namespace mien

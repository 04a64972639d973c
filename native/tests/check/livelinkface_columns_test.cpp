// The column reader of Live Link Face takes and the fast number reader: both give exactly what
// the full reader and std::from_chars give, on the real captures and on made text.
#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "check/livelinkface.hpp"
#include "check/livelinkface_columns.hpp"
#include "core/error.hpp"

namespace mien {
namespace {

const std::string kData = std::string(MIEN_SHARED_DIR) + "/data/livelinkface/";

void expect_same(const std::string& text, double fps) {
    const std::optional<TakeColumns> columns = parse_livelinkface_columns(text, fps);
    LiveLinkTake take;
    try {
        take = parse_livelinkface_csv(text, "take.csv", fps);
    } catch (const Error&) {
        EXPECT_FALSE(columns) << "the column reader read what the full reader refuses:\n" << text;
        return;
    }
    ASSERT_TRUE(columns) << "the column reader refused a take the full reader reads:\n" << text;
    EXPECT_EQ(columns->channels, take.channels);
    EXPECT_EQ(columns->frames, take.frames);
    EXPECT_EQ(columns->rows, take.rows);
    EXPECT_EQ(columns->untracked, take.untracked);
    for (size_t c = 0; c < take.channels.size(); ++c)
        for (size_t i = 0; i < take.frames.size(); ++i)
            ASSERT_EQ(static_cast<double>(columns->values[c][i]), take.values[c][i]) << take.channels[c] << " row " << i;
}

std::string file_text(const std::string& path) {
    std::string text;
    if (std::FILE* f = std::fopen(path.c_str(), "rb")) {
        char buffer[65536];
        for (size_t n; (n = std::fread(buffer, 1, sizeof buffer, f)) > 0;) text.append(buffer, n);
        std::fclose(f);
    }
    return text;
}

TEST(LiveLinkFaceColumns, RealCapturesAsTheFullReaderReadsThem) {
    for (const char* name : {"facial.csv", "apfel.csv"}) {
        const std::string text = file_text(kData + name);
        ASSERT_FALSE(text.empty()) << name;
        for (double fps : {24.0, 30.0, 60.0}) {
            // The file reader maps the file where the platform has mmap (not on Windows, where
            // the full reader serves); the text reader is the same parser everywhere.
#ifdef _WIN32
            EXPECT_FALSE(read_livelinkface_columns(kData + name, fps)) << name;
            const std::optional<TakeColumns> columns = parse_livelinkface_columns(text, fps);
#else
            const std::optional<TakeColumns> columns = read_livelinkface_columns(kData + name, fps);
            const std::optional<TakeColumns> parsed = parse_livelinkface_columns(text, fps);
            ASSERT_TRUE(parsed) << name;
            ASSERT_TRUE(columns) << name;
            EXPECT_EQ(parsed->values, columns->values) << name;
#endif
            const LiveLinkTake take = read_livelinkface_csv(kData + name, fps);
            ASSERT_TRUE(columns) << name;
            EXPECT_EQ(columns->channels, take.channels);
            EXPECT_EQ(columns->frames, take.frames);
            EXPECT_EQ(columns->untracked, take.untracked);
            EXPECT_EQ(columns->key_count(), take.frames.size() * take.channels.size());
            for (size_t c = 0; c < take.channels.size(); ++c)
                for (size_t i = 0; i < take.frames.size(); ++i)
                    ASSERT_EQ(static_cast<double>(columns->values[c][i]), take.values[c][i]);
        }
    }
}

TEST(LiveLinkFaceColumns, EdgeCasesAsTheFullReaderReadsThem) {
    using namespace std::string_literals;  // "..."s keeps a NUL byte in the text
    const std::string h = "Timecode,BlendShapeCount,JawOpen,HeadYaw,MouthSmileLeft\n";
    const std::string texts[] = {
        ""s,
        "\n"s,
        "\xEF\xBB\xBF"s,
        "\xFF\xFETimecode"s,
        "Timecode,BlendShapeCount\n"s,
        "Timecode,BlendShapeCount,Jaw\xE9" "Open\n00:00:00:00.0,1,0.5\n"s,
        "Timecode,BlendShapeCount,JawOpen,JawOpen\n"s,
        "\xEF\xBB\xBFTimecode,BlendShapeCount,JawOpen\r\n00:00:00:00.0,1,0.5\r\n\r\n"s,
        "Timecode,BlendShapeCount,JawOpen\n00:00:00:00.0,1,0.5"s,
        "Timecode,BlendShapeCount,JawOpen\n00:00:00:00.0,1,0.5\n00:00:00:00.0,1,0.5\n"s,
        "Timecode,BlendShapeCount,JawOpen\n23:59:59:58.0,1,0.5\n00:00:00:00.0,1,0.6\n"s,
        "Timecode,BlendShapeCount,JawOpen\n00:00:00:00.0,0\n00:00:00:02.0,1,1e-3\n"s,
        "Timecode,BlendShapeCount,JawOpen\n00:00:00:00.0,0\n"s,
        "Timecode,BlendShapeCount,JawOpen\n00:00:00:00.0,1, +0.5 \n00:00:00:02.0,1,-0\n"s,
        "Timecode,BlendShapeCount,JawOpen\n00:00:00:00.0,1,.5\n00:00:00:02.0,1,5.\n"s,
        "Timecode,BlendShapeCount,JawOpen\n00:00:00:00.0,1,1e39\n"s,
        "Timecode,BlendShapeCount,JawOpen\n00:00:00:00.0,1,nan\n"s,
        "Timecode,BlendShapeCount,JawOpen\n00:00:00:00.0,1,0.5\0\n"s,
        "Timecode,BlendShapeCount,JawOpen\n00:00:00:00.0,1\n"s,
        "Timecode,BlendShapeCount,JawOpen\n00:00:00:00.0\n"s,
        "Timecode,BlendShapeCount,JawOpen\n00:00:00:00.0,1,0.5,0.6\n"s,
        "Timecode,BlendShapeCount,JawOpen\n00:00:61:00.0,1,0.5\n"s,
    };
    for (const std::string& t : texts) expect_same(t, 30);
    expect_same(h + "00:00:00:00.000,61,0.1,9,0.2\n00:00:00:01.999,61,0.3,9,0.4\n00:00:00:03.998,61,0.5,9,0.6\n", 24);
    expect_same(h + "00:00:00:00.000,61,0.1,9,0.2\n00:00:00:00.001,61,0.3,9,0.4\n", 1e-5);
}

// The fast path of parse_livelinkface_number against std::from_chars, digit by digit.
TEST(LiveLinkFaceColumns, NumbersAsFromChars) {
    std::mt19937_64 random(7);
    char buffer[64];
    auto expect_from_chars = [&](const std::string& s) {
        double fast = 0, general = 0;
        const bool ok = parse_livelinkface_number(s, fast);
        const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), general);
        ASSERT_TRUE(ok && ec == std::errc() && ptr == s.data() + s.size()) << s;
        ASSERT_EQ(std::signbit(fast), std::signbit(general)) << s;
        ASSERT_EQ(fast, general) << s;
        ASSERT_EQ(static_cast<float>(fast), static_cast<float>(general)) << s;
    };
    for (int i = 0; i < 200000; ++i) {
        const int digits = 1 + static_cast<int>(random() % 15);
        const int point = static_cast<int>(random() % static_cast<uint64_t>(digits));
        std::string s = random() % 2 ? "-" : "";
        for (int d = 0; d < digits; ++d) {
            if (d == point && d > 0) s += '.';
            s += static_cast<char>('0' + random() % 10);
        }
        expect_from_chars(s);
    }
    for (int i = 0; i < 100000; ++i) {  // as Live Link Face and Python write them
        std::snprintf(buffer, sizeof buffer, "%.*f", static_cast<int>(1 + random() % 9),
                      std::ldexp(static_cast<double>(random() % (1u << 30)), -30));
        expect_from_chars(buffer);
    }
    for (const char* s : {"0", "-0", "1", "0.1", "0.30000000000000", "999999999999999", "0.000000000000001",
                          "123456789012345", "-1.5"})
        expect_from_chars(s);
}

}  // namespace
}  // namespace mien

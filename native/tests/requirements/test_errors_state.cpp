// Bad input names file, line and column and applies nothing; the state survives a round trip.
#include "helpers.hpp"

using namespace mien_test;

namespace {

// A second model with the same channels and keys, as after reopening the .blend file.
void copy_keys(const ModelPtr& from, ModelPtr& to) {
    for (int c = 0; c < from.model().channel_count(); ++c) {
        const auto& ch = from.model().channel(c);
        if (ch.cps.empty()) continue;
        std::vector<double> t, v;
        for (auto id : ch.cps) t.push_back(from.model().cp_time(id)), v.push_back(from.model().cp_value(id));
        set_cps(to, ch.name.c_str(), t, v);
    }
}

struct Snapshot {
    std::multiset<ConstraintKey> constraints;
    size_t requirements = 0, texts = 0, expressions = 0, actions = 0;
    size_t cps = 0;
    explicit Snapshot(const ModelPtr& m) {
        constraints = constraint_set(m.model());
        for (size_t i = 0; i < m.model().requirement_slots(); ++i)
            requirements += m.model().requirement_alive(static_cast<mien::RequirementId>(i)) ? 1 : 0;
        texts = m->requirements->texts.size();
        expressions = m->requirements->expressions.size();
        actions = m->requirements->actions.size();
        for (int c = 0; c < m.model().channel_count(); ++c) cps += m.model().channel(c).cps.size();
    }
    bool operator==(const Snapshot&) const = default;
};

// Load text that must fail: the status, and a message starting "origin:line:column: " that
// names the problem; nothing applied (the valid first requirement of the file is not kept
// either). Columns count from 1; a column inside a constraint string points at the character
// of the constraint text where the problem is.
void expect_rejected(ModelPtr& m, const std::string& text, mien_status status, int line, int column,
                     const std::string& words) {
    Snapshot before(m);
    EXPECT_EQ(mien_requirements_load_string(m, text.c_str(), "bad.toml"), status) << text;
    std::string msg = mien_last_error();
    EXPECT_EQ(msg.rfind("bad.toml:" + std::to_string(line) + ":" + std::to_string(column) + ": ", 0), 0u) << msg;
    EXPECT_NE(msg.find(words), std::string::npos) << msg;
    EXPECT_TRUE(Snapshot(m) == before) << "something was applied: " << msg;
}

const std::string kGood = "[[requirement]]\nname = \"ok\"\nscope = \"channel\"\nchannel = \"jawOpen\"\nconstraint = \"v <= 0.8\"\n";

class BadInput : public ::testing::Test {
protected:
    void SetUp() override {
        set_cps(m, "jawOpen", {0, 10, 20}, {0, 0.5, 0});
        ASSERT_EQ(mien_expressions_load(m, (expressions_dir() + "/blink.toml").c_str()), MIEN_OK);
    }
    ModelPtr m;
};

// Column of character `offset` of a constraint string whose opening quote follows `prefix`
// (e.g. `constraint = ` puts the quote at column 14 and the text's first character at 15).
int text_column(const std::string& prefix, int offset) { return static_cast<int>(prefix.size()) + 2 + offset; }
const std::string kC = "constraint = ";

TEST_F(BadInput, MalformedToml) {
    // TOML syntax errors: toml++ reports the line and the column where it stopped.
    expect_rejected(m, kGood + "\n[[requirement]\nname = \"x\"\n", MIEN_ERROR_PARSE, 7, 15, "");
    expect_rejected(m, kGood + "name = = 3\n", MIEN_ERROR_PARSE, 6, 8, "");
    expect_rejected(m, kGood + "[[requirement]]\nname = \"x\"\nconstraint = \"v in [0, 1\"\n", MIEN_ERROR_PARSE, 8,
                    text_column(kC, 10), "']'");
    expect_rejected(m, kGood + "[[requirement]]\nname = \"x\"\nconstrain = \"v <= 1\"\n", MIEN_ERROR_PARSE, 8, 1,
                    "unknown key 'constrain'");
    expect_rejected(m, kGood + "[[requirement]]\nname = \"x\"\nconstraint = 42\n", MIEN_ERROR_PARSE, 8, 14,
                    "must be a string");
    expect_rejected(m, kGood + "[[requirement]]\nname = \"x\"\nconstraint = \"v > 0.5\"\n", MIEN_ERROR_PARSE, 8,
                    text_column(kC, 2), "strict");
    expect_rejected(m, kGood + "[[requirement]]\nname = \"x\"\nconstraint = \"v <= (1\"\n", MIEN_ERROR_PARSE, 8,
                    text_column(kC, 5), "expected a number");
    expect_rejected(m, kGood + "[[requirement]]\nname = \"x\"\nconstraint = \"v + <= 1\"\n", MIEN_ERROR_PARSE, 8,
                    text_column(kC, 4), "unexpected '<'");
    expect_rejected(m, kGood + "[[requirement]]\nname = \"x\"\nscope = \"global\"\nconstraint = \"v <= 1\"\n",
                    MIEN_ERROR_PARSE, 8, 9, "unknown scope");
    expect_rejected(m, kGood + "[[requirement]]\nname = \"x\"\nsource = \"director\"\nconstraint = \"v <= 1\"\n",
                    MIEN_ERROR_PARSE, 8, 10, "unknown source");
    expect_rejected(m, kGood + "[[requirement]]\nname = \"ok\"\nconstraint = \"v <= 1\"\n", MIEN_ERROR_PARSE, 7, 8,
                    "duplicate requirement name");
    expect_rejected(m, "requirement = 3\n", MIEN_ERROR_PARSE, 1, 15, "array of tables");
}

TEST_F(BadInput, UnknownUnit) {
    expect_rejected(m, kGood + "[[requirement]]\nname = \"gap\"\nconstraint = \"t1 - t0 >= 2fortnights\"\n",
                    MIEN_ERROR_PARSE, 8, text_column(kC, 12), "unknown unit 'fortnights'");
    expect_rejected(m, kGood + "[[requirement]]\nname = \"gap\"\nconstraint = \"t1 - t0 >= 2 weeks\"\n",
                    MIEN_ERROR_PARSE, 8, text_column(kC, 13), "unknown unit 'weeks'");
    expect_rejected(m, kGood + "[[requirement]]\nname = \"sp\"\nconstraint = \"(v1 - v0) / (t1 - t0) <= 3 per hour\"\n",
                    MIEN_ERROR_PARSE, 8, text_column(kC, 31), "time unit after 'per'");
    // In a time range: "1 hour", the unit starts at offset 2 of the string at column 11.
    expect_rejected(m, kGood + "[[requirement]]\nname = \"q\"\nscope = \"channel\"\nchannel = \"jawOpen\"\n"
                               "during = [\"1 hour\", \"2s\"]\nconstraint = \"v <= 1\"\n",
                    MIEN_ERROR_PARSE, 10, 14, "unknown unit 'hour'");
    // A time unit on a value, a rate on a time: the column is the bound's.
    expect_rejected(m, kGood + "[[requirement]]\nname = \"q\"\nconstraint = \"v <= 3s\"\n", MIEN_ERROR_PARSE, 8,
                    text_column(kC, 5), "the upper bound is a time, but the expression is a value");
    expect_rejected(m, kGood + "[[requirement]]\nname = \"q\"\nconstraint = \"t1 - t0 >= 3/s\"\n", MIEN_ERROR_PARSE, 8,
                    text_column(kC, 11), "a rate");
    expect_rejected(m, kGood + "[[requirement]]\nname = \"q\"\nconstraint = \"v in [0, 2ms]\"\n", MIEN_ERROR_PARSE, 8,
                    text_column(kC, 9), "the upper bound");
    expect_rejected(m, kGood + "[[requirement]]\nname = \"q\"\nconstraint = \"1f <= t1 - t0 <= 2/s\"\n", MIEN_ERROR_PARSE,
                    8, text_column(kC, 17), "the upper bound is a rate (per time), but the expression is a time");
    expect_rejected(m, kGood + "[[requirement]]\nname = \"q\"\nconstraint = \"v = 1/s\"\n", MIEN_ERROR_PARSE, 8,
                    text_column(kC, 4), "the lower bound");
    // Adding a time to a value.
    expect_rejected(m, kGood + "[[requirement]]\nname = \"q\"\nconstraint = \"v + 2s <= 1\"\n", MIEN_ERROR_PARSE, 8,
                    text_column(kC, 2), "cannot add a value and a time");
}

TEST_F(BadInput, ColumnPointsIntoTheConstraint) {
    Snapshot before(m);
    EXPECT_EQ(mien_requirements_load_string(m, "[[requirement]]\nconstraint = \"t1 - t0 >= 2xx\"\n", "bad.toml"),
              MIEN_ERROR_PARSE);
    // the string starts at column 14 (its quote), "xx" at offset 12 of the text: column 14 + 1 + 12
    EXPECT_EQ(std::string(mien_last_error()).rfind("bad.toml:2:27:", 0), 0u) << mien_last_error();
    EXPECT_TRUE(Snapshot(m) == before);
}

TEST_F(BadInput, ReversedInterval) {
    // The column is the interval's '['.
    expect_rejected(m, kGood + "[[requirement]]\nname = \"r\"\nconstraint = \"v in [0.8, 0.2]\"\n", MIEN_ERROR_PARSE, 8,
                    text_column(kC, 5), "reversed interval");
    // Units are converted before comparing: 1 s is 30 frames at 30 fps, more than 20 frames.
    expect_rejected(m, kGood + "[[requirement]]\nname = \"r\"\nconstraint = \"t1 - t0 in [1s, 20f]\"\n",
                    MIEN_ERROR_PARSE, 8, text_column(kC, 11), "reversed interval");
    // A time range: the column is the array's '['.
    expect_rejected(m, kGood + "[[requirement]]\nname = \"r\"\nscope = \"channel\"\nchannel = \"jawOpen\"\n"
                               "during = [\"3s\", \"1s\"]\nconstraint = \"v <= 1\"\n",
                    MIEN_ERROR_PARSE, 10, 10, "reversed interval");
    // The double-sided form: the column is its start.
    expect_rejected(m, kGood + "[[requirement]]\nname = \"r\"\nconstraint = \"0.9 <= v <= 0.1\"\n", MIEN_ERROR_PARSE, 8,
                    text_column(kC, 0), "reversed interval");
}

TEST_F(BadInput, ConstraintOnACpThatCannotExist) {
    // A template has a CP and its neighbour, not a third one.
    expect_rejected(m, kGood + "[[requirement]]\nname = \"c\"\nconstraint = \"t2 - t0 >= 1f\"\n", MIEN_ERROR_PARSE, 8,
                    text_column(kC, 0), "cannot exist");
    expect_rejected(m, kGood + "[[requirement]]\nname = \"c\"\nconstraint = \"t1 - t0 >= 1f\"\n"
                               "[[requirement]]\nname = \"d\"\nconstraint = \"v1 - v7 >= 0\"\n",
                    MIEN_ERROR_PARSE, 11, text_column(kC, 5), "v7 refers to a CP that cannot exist");
    // The blink has 4 CPs per eye.
    expect_rejected(m, kGood + "[[requirement]]\nname = \"c\"\nscope = \"expression\"\nexpression = \"blink\"\n"
                               "constraint = \"L1.t - L5.t <= 300ms\"\n",
                    MIEN_ERROR_PARSE, 10, text_column(kC, 7), "no CP 'L5'");
    // A local CP at a frame with no key: the column is the CP reference's string.
    expect_rejected(m, kGood + "[[requirement]]\nname = \"c\"\nscope = \"local\"\ncps = { A = \"jawOpen@15\" }\n"
                               "constraint = \"A.v <= 0.3\"\n",
                    MIEN_ERROR_NOT_FOUND, 9, 13, "no CP at frame 15");
    // A local constraint naming a CP that is not in its 'cps'.
    expect_rejected(m, kGood + "[[requirement]]\nname = \"c\"\nscope = \"local\"\ncps = { A = \"jawOpen@10\" }\n"
                               "constraint = \"A.v - B.v <= 0.3\"\n",
                    MIEN_ERROR_PARSE, 10, text_column(kC, 6), "'B' is not a CP of this requirement");
    // A coupled requirement pairs two channels.
    expect_rejected(m, kGood + "[[requirement]]\nname = \"c\"\nscope = \"coupled\"\n"
                               "channels = [\"jawOpen\", \"mouthClose\"]\nconstraint = \"v2 <= 1\"\n",
                    MIEN_ERROR_PARSE, 10, text_column(kC, 0), "cannot exist");
    // An expression file naming a CP it does not have: line 4, the text starts at column 4.
    Snapshot before(m);
    std::string path = write_temp("ghost.toml", "name = \"ghost\"\nconstraints = [\n  \"A1.v = 0\",\n  \"A3.v = 0\",\n]\n"
                                                "[cps.A]\nchannel = \"jawOpen\"\ntimes = [0, 5]\nvalues = [0, 0.5]\n");
    EXPECT_EQ(mien_expressions_load(m, path.c_str()), MIEN_ERROR_PARSE);
    std::string msg = mien_last_error();
    EXPECT_EQ(msg.rfind(path + ":4:4: ", 0), 0u) << msg;
    EXPECT_NE(msg.find("A3"), std::string::npos) << msg;
    EXPECT_TRUE(Snapshot(m) == before);
}

TEST_F(BadInput, UnmatchedChannelNameNamesTheClosest) {
    expect_rejected(m, kGood + "[[requirement]]\nname = \"u\"\nscope = \"channel\"\nchannel = \"jawOpn\"\n"
                               "constraint = \"v <= 1\"\n",
                    MIEN_ERROR_NOT_FOUND, 9, 11, "closest: 'jawOpen'");
    // The second name of the list (its quote at column 29).
    expect_rejected(m, kGood + "[[requirement]]\nname = \"u\"\nscope = \"coupled\"\n"
                               "channels = [\"browDownLeft\", \"browDwnRight\"]\nsymmetric = true\n",
                    MIEN_ERROR_NOT_FOUND, 9, 29, "'browDownRight'");
    // In a local CP reference.
    expect_rejected(m, kGood + "[[requirement]]\nname = \"u\"\nscope = \"local\"\ncps = { A = \"jawOpne@10\" }\n"
                               "constraint = \"A.v <= 0.3\"\n",
                    MIEN_ERROR_NOT_FOUND, 9, 13, "'jawOpen'");
    // An expression whose channel the rig does not have fails at insertion, naming its file.
    ModelPtr bare(30, false);
    mien_channel_id c;
    ASSERT_EQ(mien_channel_add(bare, "eyeBlinkLeft", 0, 1, 0, &c), MIEN_OK);
    ASSERT_EQ(mien_expressions_load(bare, (expressions_dir() + "/blink.toml").c_str()), MIEN_OK);
    Snapshot before(bare);
    int64_t id;
    EXPECT_EQ(mien_expression_insert(bare, "blink", 0, MIEN_CHOICE_DEFAULT, 0, 1, nullptr, &id), MIEN_ERROR_NOT_FOUND);
    std::string msg = mien_last_error();
    // The line of blink.toml's `channel = "eyeBlinkRight"` (the name's quote at column 11).
    int right_line = 0;
    {
        std::ifstream in(expressions_dir() + "/blink.toml");
        std::string l;
        for (int n = 1; std::getline(in, l); ++n)
            if (l == "channel = \"eyeBlinkRight\"") right_line = n;
    }
    ASSERT_GT(right_line, 0);
    EXPECT_EQ(msg.rfind(expressions_dir() + "/blink.toml:" + std::to_string(right_line) + ":11: ", 0), 0u) << msg;
    EXPECT_NE(msg.find("eyeBlinkRight"), std::string::npos) << msg;
    EXPECT_NE(msg.find("closest: 'eyeBlinkLeft'"), std::string::npos) << msg;
    EXPECT_TRUE(Snapshot(bare) == before);
}

TEST_F(BadInput, ExpressionWithNoSolution) {
    Snapshot before(m);
    std::string path = write_temp("impossible.toml",
                                  "name = \"impossible\"\n"
                                  "constraints = [\n"
                                  "  \"A2.t - A1.t in [100ms, 200ms]\",\n"
                                  "  \"A3.t - A2.t >= 100ms\",\n"
                                  "  \"A3.t - A1.t <= 150ms\",\n"
                                  "]\n"
                                  "[cps.A]\nchannel = \"jawOpen\"\ntimes = [\"0ms\", \"150ms\", \"300ms\"]\nvalues = [0, 0.5, 0]\n");
    EXPECT_EQ(mien_expressions_load(m, path.c_str()), MIEN_ERROR_PARSE);
    std::string msg = mien_last_error();
    EXPECT_EQ(msg.rfind(path + ":", 0), 0u) << msg;
    EXPECT_NE(msg.find("no solution"), std::string::npos) << msg;
    // The position is one of the three constraints that cannot hold together (each is on its
    // own line, its text starting at column 4).
    int line = std::stoi(msg.substr(path.size() + 1));
    EXPECT_GE(line, 3);
    EXPECT_LE(line, 5);
    EXPECT_EQ(msg.rfind(path + ":" + std::to_string(line) + ":4: ", 0), 0u) << msg;
    EXPECT_TRUE(Snapshot(m) == before);
    // A value range with no room on the grid.
    std::string p2 = write_temp("empty.toml", "name = \"empty\"\nconstraints = [\"A1.v in [0.5, 0.6]\", \"A1.v - A2.v = 0\", "
                                              "\"A2.v <= 0.2\"]\n[cps.A]\nchannel = \"jawOpen\"\ntimes = [0, 5]\nvalues = [0, 0]\n");
    EXPECT_EQ(mien_expressions_load(m, p2.c_str()), MIEN_ERROR_PARSE);
    EXPECT_NE(std::string(mien_last_error()).find("no solution"), std::string::npos) << mien_last_error();
    // One of the three constraint strings of line 2 (texts at columns 17, 39 and 58).
    std::string m2 = mien_last_error();
    EXPECT_TRUE(m2.rfind(p2 + ":2:17: ", 0) == 0 || m2.rfind(p2 + ":2:39: ", 0) == 0 || m2.rfind(p2 + ":2:58: ", 0) == 0)
        << m2;
    EXPECT_TRUE(Snapshot(m) == before);
    // Solvable at 30 fps but not at 24: the closing must last exactly 2 frames at 30 fps
    // (66.7 ms), which no whole frame at 24 fps (41.7, 83.3 ms) lies close to. The same file
    // loads into a 30 fps model and is rejected, naming the constraint, at 24 fps.
    std::string p3 = write_temp("rate.toml", "name = \"rate\"\nconstraints = [\"A2.t - A1.t in [60ms, 70ms]\"]\n"
                                             "[cps.A]\nchannel = \"jawOpen\"\ntimes = [\"0ms\", \"66ms\"]\nvalues = [0, 1]\n");
    EXPECT_EQ(mien_expressions_load(m, p3.c_str()), MIEN_OK) << mien_last_error();
    ModelPtr slow(24);
    Snapshot before24(slow);
    EXPECT_EQ(mien_expressions_load(slow, p3.c_str()), MIEN_ERROR_PARSE);
    std::string m3 = mien_last_error();
    EXPECT_EQ(m3.rfind(p3 + ":2:17: ", 0), 0u) << m3;
    EXPECT_NE(m3.find("at 24 fps"), std::string::npos) << m3;
    EXPECT_TRUE(Snapshot(slow) == before24);
}

TEST_F(BadInput, ExpressionFileErrors) {
    Snapshot before(m);
    struct Bad {
        const char* text;
        int line, column;
        const char* words;
    };
    std::vector<Bad> bads = {
        {"name = \"x\"\n[cps.A]\nchannel = \"jawOpen\"\ntimes = [0, 5]\nvalues = [0]\n", 2, 1, "2 times but 1 values"},
        {"name = \"x\"\n[cps.A]\nchannel = \"jawOpen\"\ntimes = [5, 0]\nvalues = [0, 1]\n", 4, 13, "increase"},
        {"name = \"x\"\n[cps.A]\nchannel = \"jawOpen\"\ntimes = [\"0ms\", \"5 moons\"]\nvalues = [0, 1]\n", 4, 20,
         "unknown unit 'moons'"},
        {"name = \"x\"\n[cps.A1]\nchannel = \"jawOpen\"\ntimes = [0]\nvalues = [0]\n", 2, 6, "not ending in a digit"},
        {"description = \"x\"\n[cps.A]\nchannel = \"jawOpen\"\ntimes = [0]\nvalues = [0]\n", 1, 1, "needs a 'name'"},
        {"name = \"x\"\nconstraints = [\"A1.v in [1, 0]\"]\n[cps.A]\nchannel = \"jawOpen\"\ntimes = [0]\nvalues = [0]\n", 2,
         25, "reversed"},
        {"name = \"x\"\n[cps.A]\nchannel = \"jawOpen\"\ntimes = [0]\nvalues = [0]\nrange = [1, 0]\n", 6, 9, "reversed"},
        // Malformed TOML (an unclosed table header).
        {"name = \"x\"\n[cps.A\nchannel = \"jawOpen\"\n", 2, 7, ""},
        // Frames and seconds in one channel's times, either way round (0 belongs to both).
        {"name = \"x\"\n[cps.A]\nchannel = \"jawOpen\"\ntimes = [\"0ms\", \"120ms\", 5]\nvalues = [0, 0.5, 0]\n", 4, 26,
         "cps.A mixes frames and seconds"},
        {"name = \"x\"\n[cps.A]\nchannel = \"jawOpen\"\ntimes = [0, \"3f\", \"0.5s\"]\nvalues = [0, 0.5, 0]\n", 4, 19,
         "mixes frames and seconds"},
        // A unit where a time was expected.
        {"name = \"x\"\nspan = \"3/s\"\n[cps.A]\nchannel = \"jawOpen\"\ntimes = [0]\nvalues = [0]\n", 2, 8,
         "not a rate"},
    };
    for (size_t i = 0; i < bads.size(); ++i) {
        std::string path = write_temp("bad" + std::to_string(i) + ".toml", bads[i].text);
        EXPECT_NE(mien_expressions_load(m, path.c_str()), MIEN_OK) << bads[i].text;
        std::string msg = mien_last_error();
        EXPECT_EQ(msg.rfind(path + ":" + std::to_string(bads[i].line) + ":" + std::to_string(bads[i].column) + ": ", 0),
                  0u)
            << msg;
        EXPECT_NE(msg.find(bads[i].words), std::string::npos) << msg;
        EXPECT_TRUE(Snapshot(m) == before);
    }
    EXPECT_EQ(mien_expressions_load(m, "/no/such/folder"), MIEN_ERROR_IO);
    EXPECT_EQ(mien_requirements_load_file(m, "/no/such/file.toml"), MIEN_ERROR_IO);
    EXPECT_TRUE(Snapshot(m) == before);
}

TEST_F(BadInput, ExpressionTimesStartAtZeroInEitherUnit) {
    const std::pair<const char*, const char*> channels[] = {
        {"[0, \"120ms\", \"0.3s\"]", "[0, 0.5, 0]"}, {"[\"0f\", \"120ms\"]", "[0, 0.5]"}, {"[\"0ms\", 3, \"9f\"]", "[0, 0.5, 0]"}};
    for (const auto& [times, values] : channels) {
        const std::string path = write_temp("zero.toml", std::string("name = \"zero\"\n[cps.A]\nchannel = \"jawOpen\"\ntimes = ") +
                                                             times + "\nvalues = " + values + "\n");
        EXPECT_EQ(mien_expressions_load(m, path.c_str()), MIEN_OK) << times << ": " << mien_last_error();
    }
}

TEST(State, RoundTripRestoresRequirementsActionsAndLocals) {
    ModelPtr a;
    ASSERT_EQ(mien_expressions_load(a, expressions_dir().c_str()), MIEN_OK);
    set_cps(a, "jawOpen", {0, 10, 30}, {0, 0.4, 0});
    set_cps(a, "browDownLeft", {0, 20}, {0, 0.3});
    set_cps(a, "browDownRight", {0, 20}, {0, 0.3});
    for (const auto& f : toml_files(examples_dir()))
        ASSERT_EQ(mien_requirements_load_file(a, f.c_str()), MIEN_OK) << mien_last_error();
    int64_t act = -1;
    ASSERT_EQ(mien_expression_insert(a, "blink", 40, MIEN_CHOICE_RANDOM, 9, 0.8, nullptr, &act), MIEN_OK)
        << mien_last_error();
    ASSERT_EQ(mien_expression_insert(a, "smile", 80, MIEN_CHOICE_DEFAULT, 0, 1, nullptr, &act), MIEN_OK)
        << mien_last_error();
    mien_cp_id jaw = a.model().channel(channel(a, "jawOpen")).cps[1];
    mien_requirement_id local = -1;
    ASSERT_EQ(mien_local_add(a, "jaw-here", MIEN_LOCAL_VALUE_RANGE, &jaw, 1, 0.3, 0.5, nullptr, &local), MIEN_OK)
        << mien_last_error();
    ASSERT_EQ(mien_set_posed(a, "shot-012", 0), MIEN_OK);
    // The blink's requirement from the repertoire's expression rule, withdrawn for it alone.
    const auto& blink = a->requirements->actions.front();
    ASSERT_EQ(blink.expression, "blink");
    ASSERT_EQ(blink.rule_requirements.size(), 1u);
    ASSERT_EQ(mien_requirement_posed(a, blink.rule_requirements[0].requirement, 0), MIEN_OK);
    ASSERT_EQ(mien_rig_map(a, "custom", "jawOpen"), MIEN_OK);
    auto gone = requirements_named(a.model(), "keys-apart");
    ASSERT_EQ(gone.size(), 1u);
    ASSERT_EQ(mien_requirement_remove(a, gone[0]), MIEN_OK);  // removed requirements stay removed
    const char* s = nullptr;
    ASSERT_EQ(mien_state_json(a, &s), MIEN_OK);
    std::string state = s;

    // A second model with the same channels and keys, as after reopening the .blend file.
    ModelPtr b;
    copy_keys(a, b);
    ASSERT_EQ(mien_state_restore(b, state.c_str()), MIEN_OK) << mien_last_error();
    auto names = [](mien_model* m) {
        std::multiset<std::tuple<std::string, std::string, std::string, bool, size_t>> out;
        const auto listed = json_of(mien_requirements_json, m);  // a range-for over a temporary's member would dangle
        for (const auto& r : listed["requirements"])
            out.insert({r["name"].get<std::string>(), r["set"].get<std::string>(), r["scope"].get<std::string>(),
                        r["posed"].get<bool>(), r["constraints"].get<size_t>()});
        return out;
    };
    EXPECT_EQ(names(a), names(b));
    EXPECT_TRUE(requirements_named(b.model(), "keys-apart").empty());
    EXPECT_FALSE(requirements_named(b.model(), "speed-limit").empty());
    EXPECT_EQ(constraint_set(a.model()).size(), constraint_set(b.model()).size());
    EXPECT_EQ(b->requirements->actions.size(), 2u);
    ASSERT_EQ(b->requirements->actions.front().rule_requirements.size(), 1u);
    EXPECT_FALSE(b.model().requirement(b->requirements->actions.front().rule_requirements[0].requirement).posed);
    EXPECT_EQ(b->requirements->locals.size(), 1u);
    EXPECT_EQ(b->requirements->rig.table.at("custom"), "jawOpen");
    EXPECT_TRUE(all_satisfied(b.model()));
    // The restored state saves to the same JSON.
    ASSERT_EQ(mien_state_json(b, &s), MIEN_OK);
    EXPECT_EQ(nlohmann::json::parse(s), nlohmann::json::parse(state));

    // Restoring onto a model that lacks the action's keys fails and changes nothing.
    ModelPtr c;
    Snapshot before(c);
    EXPECT_EQ(mien_state_restore(c, state.c_str()), MIEN_ERROR_NOT_FOUND);
    EXPECT_TRUE(Snapshot(c) == before);
    EXPECT_EQ(mien_state_restore(c, "{not json"), MIEN_ERROR_PARSE);
    EXPECT_EQ(mien_state_restore(c, "{\"mien_state\": 99}"), MIEN_ERROR_PARSE);
    EXPECT_TRUE(Snapshot(c) == before);
}

}  // namespace

namespace {

TEST(State, ActionsAndLocalsWhoseKeysWereDeletedDoNotBreakTheState) {
    // Replacing a channel's keys (as a resync from Blender does) leaves an action on it and a
    // local constraint on it without constraints (their CPs are gone). Saving and restoring
    // must still work and give the same constraints.
    ModelPtr a;
    ASSERT_EQ(mien_expressions_load(a, expressions_dir().c_str()), MIEN_OK);
    set_cps(a, "jawOpen", {0, 10, 30}, {0, 0.4, 0});
    int64_t kept = -1, broken = -1;
    ASSERT_EQ(mien_expression_insert(a, "smile", 40, MIEN_CHOICE_DEFAULT, 0, 1, nullptr, &kept), MIEN_OK)
        << mien_last_error();
    ASSERT_EQ(mien_expression_insert(a, "blink", 100, MIEN_CHOICE_DEFAULT, 0, 1, nullptr, &broken), MIEN_OK)
        << mien_last_error();
    mien_cp_id jaw = a.model().channel(channel(a, "jawOpen")).cps[1];
    mien_requirement_id local = -1;
    ASSERT_EQ(mien_local_add(a, "jaw-here", MIEN_LOCAL_VALUE_RANGE, &jaw, 1, 0.3, 0.5, nullptr, &local), MIEN_OK)
        << mien_last_error();
    ASSERT_NE(a->requirements->find_action(broken), nullptr);
    const mien::RequirementId blink_req = a->requirements->find_action(broken)->requirement;
    ASSERT_GT(a.model().constraints_of_requirement(blink_req).size(), 0u);
    std::vector<double> rt, rv;
    for (auto id : a.model().channel(channel(a, "eyeBlinkRight")).cps)
        rt.push_back(a.model().cp_time(id)), rv.push_back(a.model().cp_value(id));
    set_cps(a, "eyeBlinkRight", rt, rv);              // same keys, new CPs: the blink's are gone
    set_cps(a, "jawOpen", {0, 10, 30}, {0, 0.4, 0});  // and the local's
    EXPECT_EQ(a.model().constraints_of_requirement(local).size(), 0u);
    EXPECT_EQ(a.model().constraints_of_requirement(blink_req).size(), 0u);
    // Counted by the constraints' own requirement field too (not through the tuple maps).
    auto alive_except = [](const mien::Model& M, std::set<mien::RequirementId> skip) {
        size_t n = 0;
        for (mien::ConstraintId k = 0; k < M.constraint_count(); ++k)
            if (M.constraint(k).alive && !skip.count(M.constraint(k).requirement)) ++n;
        return n;
    };
    const char* s = nullptr;
    ASSERT_EQ(mien_state_json(a, &s), MIEN_OK) << mien_last_error();
    std::string state = s;
    auto doc = nlohmann::json::parse(state);
    EXPECT_EQ(doc["actions"].size(), 1u);
    EXPECT_EQ(doc["actions"][0]["id"], kept);
    EXPECT_EQ(doc["locals"].size(), 0u);

    ModelPtr b;
    copy_keys(a, b);
    ASSERT_EQ(mien_state_restore(b, state.c_str()), MIEN_OK) << mien_last_error();
    ASSERT_EQ(b->requirements->actions.size(), 1u);
    EXPECT_EQ(b->requirements->actions[0].expression, "smile");
    EXPECT_TRUE(b->requirements->locals.empty());
    EXPECT_EQ(alive_except(a.model(), {blink_req, local}), alive_except(b.model(), {}));
    EXPECT_EQ(alive_except(a.model(), {}), alive_except(b.model(), {}));
    EXPECT_EQ(constraint_set(a.model()).size(), constraint_set(b.model()).size());
    EXPECT_GT(b.model().constraints_of_requirement(b->requirements->actions[0].requirement).size(), 0u);
    EXPECT_TRUE(all_satisfied(b.model()));

    // A state written with null CPs (before this was fixed) restores too, without them.
    doc["locals"] = nlohmann::json::array({{{"name", "old"}, {"kind", MIEN_LOCAL_VALUE_RANGE}, {"lo", 0}, {"hi", 1},
                                            {"posed", true}, {"cps", nlohmann::json::array({nullptr})}}});
    ModelPtr c;
    for (int ch = 0; ch < a.model().channel_count(); ++ch) {
        const auto& chan = a.model().channel(ch);
        if (chan.cps.empty()) continue;
        std::vector<double> t, v;
        for (auto id : chan.cps) t.push_back(a.model().cp_time(id)), v.push_back(a.model().cp_value(id));
        set_cps(c, chan.name.c_str(), t, v);
    }
    ASSERT_EQ(mien_state_restore(c, doc.dump().c_str()), MIEN_OK) << mien_last_error();
    EXPECT_TRUE(c->requirements->locals.empty());
}

}  // namespace

namespace {

TEST(State, LocalRequirementOfAFileFollowsItsKeyAfterTheKeyMoved) {
    // A file's local requirement names its CP by "channel@time"; once the key has moved the
    // text no longer finds it, but the saved state still binds the requirement to that key.
    ModelPtr a;
    set_cps(a, "jawOpen", {0, 10, 30}, {0, 0.4, 0});
    set_cps(a, "mouthClose", {0, 10, 30}, {0, 0.2, 0});
    const std::string text = "[[requirement]]\nname = \"hold\"\nscope = \"local\"\n"
                             "cps = { A = \"jawOpen@10\", B = \"mouthClose@10\" }\nconstraint = \"A.v - B.v >= 0.1\"\n";
    ASSERT_EQ(mien_requirements_load_string(a, text.c_str(), "local.toml"), MIEN_OK) << mien_last_error();
    mien_cp_id jaw = a.model().channel(channel(a, "jawOpen")).cps[1];
    double t = 14, v = 0.5;
    mien_blocking_policy keep{MIEN_BLOCK_LOCAL, 24};
    ASSERT_EQ(mien_change(a, &jaw, &t, &v, 1, &keep), MIEN_OK) << mien_last_error();
    ASSERT_DOUBLE_EQ(a.model().cp_time(jaw), 14);
    const char* s = nullptr;
    ASSERT_EQ(mien_state_json(a, &s), MIEN_OK);
    std::string state = s;

    ModelPtr b;
    copy_keys(a, b);
    ASSERT_EQ(mien_state_restore(b, state.c_str()), MIEN_OK) << mien_last_error();
    auto ids = requirements_named(b.model(), "hold");
    ASSERT_EQ(ids.size(), 1u);
    auto cs = b.model().constraints_of_requirement(ids[0]);
    ASSERT_EQ(cs.size(), 1u);
    std::set<double> frames;
    for (int i = 0; i < 2; ++i) frames.insert(b.model().cp_time(b.model().var(b.model().constraint(cs[0]).vars[i]).cp));
    EXPECT_EQ(frames, (std::set<double>{10, 14}));  // mouthClose@10 and the moved jawOpen key
    EXPECT_EQ(constraint_set(a.model()).size(), constraint_set(b.model()).size());

    // The key deleted: the state still restores, without that requirement.
    ASSERT_EQ(mien_cp_remove(a, jaw, &keep), MIEN_OK) << mien_last_error();
    ASSERT_EQ(mien_state_json(a, &s), MIEN_OK);
    state = s;
    ModelPtr c;
    copy_keys(a, c);
    ASSERT_EQ(mien_state_restore(c, state.c_str()), MIEN_OK) << mien_last_error();
    EXPECT_TRUE(requirements_named(c.model(), "hold").empty());
    EXPECT_EQ(constraint_set(a.model()).size(), constraint_set(c.model()).size());
    // and saves again (the requirement as removed).
    ASSERT_EQ(mien_state_json(c, &s), MIEN_OK);
    auto doc = nlohmann::json::parse(s);
    ASSERT_EQ(doc["texts"].size(), 1u);
    EXPECT_TRUE(doc["texts"][0]["posed"][0].is_null());
}

}  // namespace

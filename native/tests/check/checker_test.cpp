// The checker on models built here with known violations: each constraint kind (Table 1 and
// the general form), each scope, the slider range, between-key samples; exact violation lists.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "check/checker.hpp"
#include "core/model.hpp"

namespace mien {
namespace {

Slot V(uint8_t cp) { return {cp, VarKind::Value}; }
Slot T(uint8_t cp) { return {cp, VarKind::Time}; }

ConstraintPattern pattern(ConstraintKind kind, std::vector<Slot> slots, Interval allowed, ExprPtr expr = nullptr) {
    ConstraintPattern p;
    p.kind = kind;
    p.arity = static_cast<uint8_t>(slots.size());
    for (size_t i = 0; i < slots.size(); ++i) p.slots[i] = slots[i];
    p.allowed = allowed;
    p.expr = std::move(expr);
    return p;
}

RequirementInfo info(const std::string& name, Scope scope, Source source = Source::Physical,
                     const std::string& set = "test") {
    RequirementInfo i;
    i.name = name;
    i.set = set;
    i.scope = scope;
    i.source = source;
    i.origin = "checker_test";
    i.line = 7;
    return i;
}

Template each_cp(std::vector<ChannelId> channels, ConstraintPattern p, Interval time_range = Interval::all()) {
    Template t;
    t.tuples = TupleKind::EachCp;
    t.channels = std::move(channels);
    t.time_range = time_range;
    t.patterns = {std::move(p)};
    return t;
}

Template consecutive(std::vector<ChannelId> channels, ConstraintPattern p) {
    Template t;
    t.tuples = TupleKind::Consecutive;
    t.channels = std::move(channels);
    t.patterns = {std::move(p)};
    return t;
}

Template paired(ChannelId a, ChannelId b, std::vector<ConstraintPattern> ps) {
    Template t;
    t.tuples = TupleKind::Paired;
    t.channels = {a, b};
    t.patterns = std::move(ps);
    return t;
}

Template fixed(std::vector<CpId> cps, ConstraintPattern p) {
    Template t;
    t.tuples = TupleKind::Fixed;
    t.cps = std::move(cps);
    t.patterns = {std::move(p)};
    return t;
}

// A compact, comparable form of a violation.
struct Row {
    std::string kind, name, scope, constraint;
    std::vector<std::string> channels;
    std::vector<double> frames;
    double measured;
    double lo, hi;
    bool operator==(const Row&) const = default;
};

std::ostream& operator<<(std::ostream& os, const Row& r) {
    os << "{" << r.kind << " '" << r.name << "' " << r.scope << " " << r.constraint << " [";
    for (auto& c : r.channels) os << c << " ";
    os << "] frames [";
    for (double f : r.frames) os << f << " ";
    return os << "] measured " << r.measured << " allowed [" << r.lo << ", " << r.hi << "]}";
}

std::vector<Row> rows(const CheckReport& report) {
    std::vector<Row> out;
    for (const Violation& v : report.violations)
        out.push_back({to_string(v.kind), v.name, v.scope, v.constraint, v.channels, v.frames, v.measured,
                       v.allowed.lo, v.allowed.hi});
    return out;
}

void expect_rows(const CheckReport& report, const std::vector<Row>& expected) {
    std::vector<Row> got = rows(report);
    ASSERT_EQ(got.size(), expected.size()) << "got " << ::testing::PrintToString(got);
    for (size_t i = 0; i < got.size(); ++i) {
        const Row& g = got[i];
        const Row& e = expected[i];
        EXPECT_EQ(g.kind, e.kind) << i;
        EXPECT_EQ(g.name, e.name) << i;
        EXPECT_EQ(g.scope, e.scope) << i;
        EXPECT_EQ(g.constraint, e.constraint) << i;
        EXPECT_EQ(g.channels, e.channels) << i;
        EXPECT_EQ(g.frames, e.frames) << i;
        EXPECT_NEAR(g.measured, e.measured, 1e-12) << i << ": " << g;
        EXPECT_EQ(g.lo, e.lo) << i;
        EXPECT_EQ(g.hi, e.hi) << i;
    }
}

class CheckerTest : public ::testing::Test {
protected:
    CheckerTest() {
        model.set_auto_align(false);
        left = model.add_channel("smileL", 0, 1, 0);
        right = model.add_channel("smileR", 0, 1, 0);
        //                        frames            values
        model.set_cps(left, std::vector<double>{0, 10, 20, 30}, std::vector<double>{0, 0.8, 0.9, 0});
        model.set_cps(right, std::vector<double>{0, 10, 20, 30}, std::vector<double>{0, 0.5, 0.85, 0});
    }
    CpId cp(ChannelId c, int j) const { return model.channel(c).cps[static_cast<size_t>(j)]; }

    Model model;
    ChannelId left = 0, right = 0;
};

TEST_F(CheckerTest, GoodAnimationHasNoViolationAndCountsWhatItChecked) {
    model.add_requirement(info("value range", Scope::General),
                          each_cp({}, pattern(ConstraintKind::Range, {V(0)}, {0, 1})));
    CheckReport report = check_model(model, nullptr);
    EXPECT_TRUE(report.violations.empty());
    EXPECT_EQ(report.checked, 8u);
    EXPECT_EQ(report.keys, 8u);
}

TEST_F(CheckerTest, ValueRangeGeneralScope) {  // (Ib), every channel
    model.add_requirement(info("peak", Scope::General), each_cp({}, pattern(ConstraintKind::Range, {V(0)}, {0, 0.82})));
    expect_rows(check_model(model, nullptr),
                {{"constraint", "peak", "general", "range", {"smileL"}, {20}, 0.9, 0, 0.82},
                 {"constraint", "peak", "general", "range", {"smileR"}, {20}, 0.85, 0, 0.82}});
}

TEST_F(CheckerTest, TimeRangeLocalScope) {  // (Ia) on one CP
    model.add_requirement(info("apex in time", Scope::Local, Source::Storyboard),
                          fixed({cp(left, 1)}, pattern(ConstraintKind::Range, {T(0)}, {12, 16})));
    expect_rows(check_model(model, nullptr),
                {{"constraint", "apex in time", "local", "range", {"smileL"}, {10}, 10, 12, 16}});
}

TEST_F(CheckerTest, SpeedChannelScope) {  // (V) on consecutive CPs of one channel
    model.add_requirement(info("onset speed", Scope::Channel),
                          consecutive({left}, pattern(ConstraintKind::Quotient, {V(1), V(0), T(1), T(0)}, {-0.05, 0.05})));
    expect_rows(check_model(model, nullptr),
                {{"constraint", "onset speed", "channel", "quotient", {"smileL"}, {0, 10}, 0.08, -0.05, 0.05},
                 {"constraint", "onset speed", "channel", "quotient", {"smileL"}, {20, 30}, -0.09, -0.05, 0.05}});
}

TEST_F(CheckerTest, SymmetryCoupledScope) {  // (IIa) and (IIb) on paired CPs of two channels
    model.add_requirement(info("symmetry", Scope::Coupled, Source::Repertoire),
                          paired(left, right,
                                 {pattern(ConstraintKind::Difference, {V(0), V(1)}, {-0.2, 0.2}),
                                  pattern(ConstraintKind::Difference, {T(0), T(1)}, {0, 0})}));
    expect_rows(check_model(model, nullptr),
                {{"constraint", "symmetry", "coupled", "difference", {"smileL", "smileR"}, {10}, 0.3, -0.2, 0.2}});
}

TEST_F(CheckerTest, DurationDifferenceRatioAndDurationRatio) {  // (IIa), (IV), (III), local
    model.add_requirement(info("hold", Scope::Local, Source::Animator),
                          fixed({cp(left, 1), cp(left, 2)}, pattern(ConstraintKind::Difference, {T(1), T(0)}, {12, 40})));
    model.add_requirement(info("right weaker", Scope::Local, Source::Animator),
                          fixed({cp(right, 1), cp(left, 1)}, pattern(ConstraintKind::Ratio, {V(0), V(1)}, {0.7, 0.9})));
    // (t2 - t1) / (t1 - t0) of the left smile: release over application.
    model.add_requirement(info("release vs application", Scope::Local, Source::Repertoire),
                          fixed({cp(left, 0), cp(left, 1), cp(left, 2)},
                                pattern(ConstraintKind::Quotient, {T(2), T(1), T(1), T(0)}, {1.5, 3})));
    expect_rows(check_model(model, nullptr),
                {{"constraint", "release vs application", "local", "quotient", {"smileL"}, {0, 10, 20}, 1, 1.5, 3},
                 {"constraint", "hold", "local", "difference", {"smileL"}, {10, 20}, 10, 12, 40},
                 {"constraint", "right weaker", "local", "ratio", {"smileR", "smileL"}, {10}, 0.625, 0.7, 0.9}});
}

TEST_F(CheckerTest, GeneralConstraintExpressionScope) {  // monotone expression, expression scope
    auto e = std::make_shared<Expr>();
    // v0 + v1 <= 1.6 (both smiles together)
    e->binary(ExprOp::Add, e->variable(0), e->variable(1));
    model.add_requirement(info("smile sum", Scope::Expression, Source::Repertoire),
                          fixed({cp(left, 2), cp(right, 2)},
                                pattern(ConstraintKind::General, {V(0), V(1)}, {-kInf, 1.6}, e)));
    CheckReport report = check_model(model, nullptr);
    expect_rows(report, {{"constraint", "smile sum", "expression", "expression", {"smileL", "smileR"}, {20}, 1.75, -kInf, 1.6}});
    nlohmann::json j = nlohmann::json::parse(report_json(report));
    EXPECT_TRUE(j["violations"][0]["allowed"][0].is_null());  // -inf is null in JSON
    EXPECT_EQ(j["violations"][0]["allowed"][1], 1.6);
}

TEST_F(CheckerTest, WithdrawnRequirementsAreNotChecked) {
    RequirementId id = model.add_requirement(info("peak", Scope::General),
                                             each_cp({}, pattern(ConstraintKind::Range, {V(0)}, {0, 0.5})));
    EXPECT_EQ(check_model(model, nullptr).violations.size(), 3u);
    model.set_posed(id, false);
    CheckReport report = check_model(model, nullptr);
    EXPECT_TRUE(report.violations.empty());
    EXPECT_EQ(report.checked, 0u);
}

TEST_F(CheckerTest, ActualValuesNotTheGrid) {
    // 0.80004 rounds to the 1e-4 grid point 0.8, which a [0, 0.8] range allows; the key does not.
    model.set_cps(left, std::vector<double>{0, 10}, std::vector<double>{0, 0.80004});
    model.add_requirement(info("peak", Scope::Channel), each_cp({left}, pattern(ConstraintKind::Range, {V(0)}, {0, 0.8})));
    expect_rows(check_model(model, nullptr), {{"constraint", "peak", "channel", "range", {"smileL"}, {10}, 0.80004, 0, 0.8}});
}

TEST_F(CheckerTest, SliderRangeWithoutAnyRequirement) {
    model.set_cps(left, std::vector<double>{0, 5, 10}, std::vector<double>{-0.1, 1.0, 1.7});
    expect_rows(check_model(model, nullptr),
                {{"slider_range", "slider range", "channel", "slider", {"smileL"}, {0}, -0.1, 0, 1},
                 {"slider_range", "slider range", "channel", "slider", {"smileL"}, {10}, 1.7, 0, 1}});
}

TEST_F(CheckerTest, SortedByFrameThenRequirementThenChannel) {
    model.add_requirement(info("b-peak", Scope::General), each_cp({}, pattern(ConstraintKind::Range, {V(0)}, {0, 0.4})));
    model.add_requirement(info("a-peak", Scope::General), each_cp({}, pattern(ConstraintKind::Range, {V(0)}, {0, 0.45})));
    std::vector<Row> got = rows(check_model(model, nullptr));
    std::vector<std::string> order;
    for (const Row& r : got) order.push_back(std::to_string(static_cast<int>(r.frames[0])) + " " + r.name + " " + r.channels[0]);
    EXPECT_EQ(order, (std::vector<std::string>{"10 a-peak smileL", "10 a-peak smileR", "10 b-peak smileL", "10 b-peak smileR",
                                               "20 a-peak smileL", "20 a-peak smileR", "20 b-peak smileL", "20 b-peak smileR"}));
}

TEST_F(CheckerTest, BetweenKeysReportsPeakPerGap) {
    model.add_requirement(info("peak", Scope::Channel), each_cp({left}, pattern(ConstraintKind::Range, {V(0)}, {0, 0.95})));
    CheckState state;
    // Overshoot between keys 10 and 20 (peak 1.02 at 15, also above the slider), a smaller one
    // between 20 and 30 (0.97 at 22), a sample on a key (ignored), and one in range.
    state.samples[left] = {{5, 10, 12, 15, 17, 22, 25}, {0.5, 0.99, 0.96, 1.02, 0.98, 0.97, 0.5}};
    CheckReport report = check_model(model, &state);
    EXPECT_EQ(report.samples, 7u);
    expect_rows(report, {{"between_keys", "peak", "channel", "range", {"smileL"}, {15}, 1.02, 0, 0.95},
                         {"between_keys", "slider range", "channel", "slider", {"smileL"}, {15}, 1.02, 0, 1},
                         {"between_keys", "peak", "channel", "range", {"smileL"}, {22}, 0.97, 0, 0.95}});
    ASSERT_EQ(report.violations[0].cps.size(), 2u);
    EXPECT_EQ(report.violations[0].cps[0], cp(left, 1));
    EXPECT_EQ(report.violations[0].cps[1], cp(left, 2));
    EXPECT_EQ(report.violations[0].between, (Interval{10, 20}));
    EXPECT_EQ(report.violations[2].between, (Interval{20, 30}));
}

TEST_F(CheckerTest, BetweenKeysOnlyForValueRangesOfThatChannelAndTime) {
    // Channel-scoped to the right channel, and a left one restricted to frames [0, 12].
    model.add_requirement(info("right peak", Scope::Channel), each_cp({right}, pattern(ConstraintKind::Range, {V(0)}, {0, 0.5})));
    model.add_requirement(info("early peak", Scope::Channel),
                          each_cp({left}, pattern(ConstraintKind::Range, {V(0)}, {0, 0.95}), {0, 12}));
    // A speed limit is no value range: samples do not feed it.
    model.add_requirement(info("speed", Scope::Channel),
                          consecutive({left}, pattern(ConstraintKind::Quotient, {V(1), V(0), T(1), T(0)}, {-1, 1})));
    CheckState state;
    state.samples[left] = {{11, 15}, {0.99, 0.99}};
    CheckReport report = check_model(model, &state);
    // Keys: right channel's 0.85 at 20 breaks "right peak" (0.5 at 10 does not).
    expect_rows(report, {{"between_keys", "early peak", "channel", "range", {"smileL"}, {11}, 0.99, 0, 0.95},
                         {"constraint", "right peak", "channel", "range", {"smileR"}, {20}, 0.85, 0, 0.5}});
}

TEST_F(CheckerTest, BetweenKeysOnlyBeyondTheKeysAroundThem) {
    // Keys 0.8 @10 and 0.9 @20 against [0, 0.85]: the key at 20 is 0.05 out. Between 10 and 20
    // the curve reaches 0.88 (out, but less than the key at 20: reported at the key); between
    // 20 and 30 it overshoots the key to 0.95 (reported); between 0 and 10 it reaches 0.86
    // with both keys inside (reported).
    model.add_requirement(info("peak", Scope::Channel), each_cp({left}, pattern(ConstraintKind::Range, {V(0)}, {0, 0.85})));
    CheckState state;
    state.samples[left] = {{9, 15, 21, 25}, {0.86, 0.88, 0.95, 0.9}};
    CheckReport report = check_model(model, &state);
    expect_rows(report, {{"between_keys", "peak", "channel", "range", {"smileL"}, {9}, 0.86, 0, 0.85},
                         {"constraint", "peak", "channel", "range", {"smileL"}, {20}, 0.9, 0, 0.85},
                         {"between_keys", "peak", "channel", "range", {"smileL"}, {21}, 0.95, 0, 0.85}});
    EXPECT_EQ(report.violations[2].between, (Interval{20, 30}));
}

TEST_F(CheckerTest, JsonRecordHasEveryField) {
    model.add_requirement(info("peak", Scope::General, Source::Physical, "limits"),
                          each_cp({left}, pattern(ConstraintKind::Range, {V(0)}, {0, 0.85})));
    nlohmann::json j = nlohmann::json::parse(report_json(check_model(model, nullptr)));
    ASSERT_EQ(j["violations"].size(), 1u);
    const auto& v = j["violations"][0];
    EXPECT_EQ(v["kind"], "constraint");
    EXPECT_EQ(v["requirement"], "peak");
    EXPECT_EQ(v["source"], "physical");
    EXPECT_EQ(v["set"], "limits");
    EXPECT_EQ(v["scope"], "general");
    EXPECT_EQ(v["constraint"], "range");
    EXPECT_EQ(v["channels"], nlohmann::json::array({"smileL"}));
    EXPECT_EQ(v["frames"], nlohmann::json::array({20.0}));
    EXPECT_EQ(v["cps"], nlohmann::json::array({cp(left, 2)}));
    EXPECT_DOUBLE_EQ(v["measured"].get<double>(), 0.9);
    EXPECT_EQ(v["allowed"], nlohmann::json::array({0.0, 0.85}));
    EXPECT_EQ(v["origin"], "checker_test");
    EXPECT_EQ(v["line"], 7);
    EXPECT_EQ(j["checked"], 4);
    EXPECT_EQ(j["keys"], 8);
}

TEST_F(CheckerTest, SliderRecordNotRepeatedBesideAValueRange) {
    model.set_cps(left, std::vector<double>{0, 5, 10}, std::vector<double>{-0.1, 1.0, 1.7});
    model.add_requirement(info("peak", Scope::Channel), each_cp({left}, pattern(ConstraintKind::Range, {V(0)}, {0, 1.2})));
    // Frame 10 is reported by the requirement only; frame 0 by the slider (the range allows it not either).
    expect_rows(check_model(model, nullptr),
                {{"constraint", "peak", "channel", "range", {"smileL"}, {0}, -0.1, 0, 1.2},
                 {"constraint", "peak", "channel", "range", {"smileL"}, {10}, 1.7, 0, 1.2}});
    CheckOptions no_slider;
    no_slider.slider_range = false;
    model.set_cps(right, std::vector<double>{0, 10}, std::vector<double>{0, 1.5});
    for (const Row& r : rows(check_model(model, nullptr, no_slider))) EXPECT_NE(r.kind, "slider_range");
    EXPECT_EQ(rows(check_model(model, nullptr)).size(), 3u);  // smileR's key at frame 10 by the slider
}

TEST_F(CheckerTest, GapsAreFindingsAndSpeedsAreNotEvaluatedAcrossThem) {
    // smileL jumps by 0.8 over 10 frames at first: a speed violation, unless those frames are
    // a tracking gap.
    model.add_requirement(info("speed", Scope::General),
                          consecutive({}, pattern(ConstraintKind::Quotient, {V(1), V(0), T(1), T(0)}, {-0.05, 0.05})));
    model.add_requirement(info("spacing", Scope::General),
                          consecutive({}, pattern(ConstraintKind::Difference, {T(1), T(0)}, {2, kInf})));
    CheckReport without = check_model(model, nullptr);
    EXPECT_EQ(without.violations.size(), 3u);  // smileL 0-10 and 20-30, smileR 20-30
    CheckOptions options;
    options.gaps = {{0, 10}};
    options.max_gap = 3;
    options.gap_origin = "r.toml";
    options.gap_line = 1;
    CheckReport report = check_model(model, nullptr, options);
    expect_rows(report, {{"gap", "max gap", "general", "max_gap", {}, {0, 10}, 10, 0, 3},
                         {"constraint", "speed", "general", "quotient", {"smileL"}, {20, 30}, -0.09, -0.05, 0.05},
                         {"constraint", "speed", "general", "quotient", {"smileR"}, {20, 30}, -0.085, -0.05, 0.05}});
    EXPECT_EQ(report.across_gaps, 2u);   // the speeds of both channels from frame 0 to 10
    EXPECT_EQ(report.checked, without.checked - 2);  // the spacing across the gap is still checked
    nlohmann::json j = nlohmann::json::parse(report_json(report, 30));
    EXPECT_EQ(j["across_gaps"], 2);
    EXPECT_EQ(j["violations"][0]["kind"], "gap");
    EXPECT_EQ(j["violations"][0]["unit"], "frames");
    EXPECT_DOUBLE_EQ(j["violations"][0]["measured_seconds"].get<double>(), 10.0 / 30);
    EXPECT_EQ(j["violations"][1]["unit"], "per frame");
    EXPECT_DOUBLE_EQ(j["violations"][1]["measured_per_second"].get<double>(), -0.09 * 30);
    EXPECT_EQ(j["violations"][1]["allowed_per_second"], nlohmann::json::array({-0.05 * 30, 0.05 * 30}));
}

}  // namespace
}  // namespace mien

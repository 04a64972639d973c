// Requirement files: scopes, sources and sets, templates that follow the keys, symmetry,
// the rig map, and the shipped example sets (paper 2.3, Example 2, Figure 5).
#include "helpers.hpp"

#include <cmath>

#include "requirements/constraint_text.hpp"
#include "requirements/loader.hpp"

using namespace mien_test;

namespace {

std::string req(const std::string& body) { return "[[requirement]]\n" + body; }
mien_status load_str(mien_model* m, const std::string& text, const char* origin) {
    return mien_requirements_load_string(m, text.c_str(), origin);
}

mien::RequirementId only(const mien::Model& m, const std::string& name) {
    auto ids = requirements_named(m, name);
    EXPECT_EQ(ids.size(), 1u) << name;
    return ids.empty() ? -1 : ids[0];
}

// The count the requirements JSON reports, checked against the constraints listed.
size_t count(const mien::Model& m, mien::RequirementId id) {
    const size_t n = m.constraints_of_requirement(id).size();
    EXPECT_EQ(m.constraint_count_of_requirement(id), n);
    return n;
}

TEST(RequirementText, ParsesTableOneKinds) {
    struct K {
        const char* text;
        mien::ConstraintKind kind;
    };
    std::vector<K> ks = {
        {"t in [0s, 10s]", mien::ConstraintKind::Range},                       // Ia
        {"v in [0, 0.8]", mien::ConstraintKind::Range},                        // Ib
        {"t1 - t0 >= 2f", mien::ConstraintKind::Difference},                   // IIa
        {"v1 - v0 in [-0.2, 0.2]", mien::ConstraintKind::Difference},          // IIb
        {"v1 / v0 in [0.5, 2]", mien::ConstraintKind::Ratio},                  // IV
        {"(v1 - v0) / (t1 - t0) in [-10/s, 10/s]", mien::ConstraintKind::Quotient},  // V
        {"v0 + 2 * v1 <= 1.5", mien::ConstraintKind::General},                 // monotone
    };
    for (const auto& k : ks) {
        mien::TextError e;
        auto c = mien::parse_constraint(k.text, e);
        ASSERT_TRUE(c) << k.text << ": " << e.message;
        mien::CompileContext ctx;
        ctx.fps = 25;
        ctx.resolve = [](const mien::VarRef& v, int& cp, std::string&) {
            cp = v.bare ? 0 : v.position;
            return true;
        };
        ctx.later = [](int a, int b) { return a == 1 && b == 0; };
        mien::ConstraintPattern p;
        ASSERT_TRUE(mien::compile_constraint(*c, ctx, p, e)) << k.text << ": " << e.message;
        EXPECT_EQ(p.kind, k.kind) << k.text;
    }
    // Units: 2f stays 2 frames; 10/s at 25 fps is 0.4 per frame; 10 s is 250 frames.
    mien::TextError e;
    auto q = mien::parse_quantity("10/s", e);
    ASSERT_TRUE(q);
    EXPECT_DOUBLE_EQ(q->in_frames(25), 0.4);
    EXPECT_DOUBLE_EQ(mien::parse_quantity("10s", e)->in_frames(25), 250);
    EXPECT_DOUBLE_EQ(mien::parse_quantity("120ms", e)->in_frames(25), 3);
    EXPECT_DOUBLE_EQ(mien::parse_quantity("3 frames", e)->in_frames(60), 3);
    EXPECT_FALSE(mien::parse_quantity("3 fortnights", e));
}

TEST(RequirementText, TypeThreeRelativeDurationInExpression) {
    // (III) is a quotient of two durations of one channel; in an expression file it is exact.
    mien::ExpressionDef def = mien::parse_expression(R"(name = "x"
constraints = ["(A4.t - A3.t) / (A2.t - A1.t) in [1.5, 2]"]
[cps.A]
channel = "jawOpen"
times = [0, 10, 20, 35]
values = [0, 0.5, 0.5, 0]
)", "x.toml");
    auto ps = mien::expression_patterns(def, def.constraints, 30, 1, {0, 0, 0, 0}, "x.toml");
    ASSERT_EQ(ps.size(), 1u);
    EXPECT_EQ(ps[0].kind, mien::ConstraintKind::Quotient);
}

TEST(Scopes, GeneralCoversEveryChannelAndFollowsNewCps) {
    ModelPtr m;
    set_cps(m, "jawOpen", {0, 10, 20}, {0, 0.5, 0});
    set_cps(m, "eyeBlinkLeft", {5, 8}, {0, 0.9});
    ASSERT_EQ(load_str(m, req("name = \"range\"\nconstraint = \"v in [0, 1]\"\n"
                                                   "[[requirement]]\nname = \"gap\"\nconstraint = \"t1 - t0 >= 2f\"\n"),
                                            "g.toml"),
              MIEN_OK)
        << mien_last_error();
    auto range = only(m.model(), "range"), gap = only(m.model(), "gap");
    EXPECT_EQ(m.model().requirement(range).info.scope, mien::Scope::General);
    EXPECT_EQ(count(m.model(), range), 5u);  // every CP
    EXPECT_EQ(count(m.model(), gap), 3u);    // every neighbouring pair: 2 + 1
    set_cps(m, "mouthClose", {1, 4, 9}, {0, 0.1, 0});
    EXPECT_EQ(count(m.model(), range), 8u);  // channels keyed later are covered too
    EXPECT_EQ(count(m.model(), gap), 5u);
}

TEST(Scopes, ChannelRequirementOnlyOnItsChannelsWithUnits) {
    ModelPtr m(24);
    set_cps(m, "jawOpen", {0, 12, 24}, {0, 0.5, 0});
    set_cps(m, "eyeBlinkLeft", {0, 12}, {0, 0.5});
    ASSERT_EQ(load_str(m, req("name = \"jaw\"\nscope = \"channel\"\nchannel = \"jawOpen\"\n"
                                                   "constraint = \"v <= 0.8\"\n"
                                                   "[[requirement]]\nname = \"lids\"\nscope = \"channel\"\n"
                                                   "channel = \"eyeBlinkLeft\"\n"
                                                   "constraint = \"(v1 - v0) / (t1 - t0) in [-10/s, 10/s]\"\n"),
                                            "c.toml"),
              MIEN_OK)
        << mien_last_error();
    auto jaw = only(m.model(), "jaw"), lids = only(m.model(), "lids");
    EXPECT_EQ(count(m.model(), jaw), 3u);
    ASSERT_EQ(count(m.model(), lids), 1u);
    const auto& k = m.model().constraint(m.model().constraints_of_requirement(lids)[0]);
    EXPECT_EQ(k.kind, mien::ConstraintKind::Quotient);
    EXPECT_DOUBLE_EQ(k.allowed.hi, 10.0 / 24.0);  // per second -> per frame at 24 fps
}

TEST(Scopes, TimeRangeLimitsTheTemplate) {
    ModelPtr m(30);
    set_cps(m, "jawOpen", {0, 20, 40, 70, 100}, {0, 0.05, 0.05, 0.5, 0});
    ASSERT_EQ(load_str(m, req("name = \"quiet\"\nscope = \"channel\"\nchannel = \"jawOpen\"\n"
                                                   "during = [\"0.5s\", \"2.5s\"]\nconstraint = \"v <= 0.1\"\n"),
                                            "s.toml"),
              MIEN_OK)
        << mien_last_error();
    EXPECT_EQ(count(m.model(), only(m.model(), "quiet")), 3u);  // frames 20, 40, 70 lie in [15, 75]
}

TEST(Scopes, SymmetryAddsMissingCpsAndPairsThem) {
    ModelPtr m;
    set_cps(m, "browDownLeft", {0, 10, 20}, {0, 0.5, 0});
    set_cps(m, "browDownRight", {0, 15}, {0, 0.4});
    ASSERT_EQ(load_str(m, req("name = \"sym\"\nscope = \"coupled\"\n"
                                                   "channels = [\"browDownLeft\", \"browDownRight\"]\nsymmetric = true\n"),
                                            "sym.toml"),
              MIEN_OK)
        << mien_last_error();
    const auto& M = m.model();
    const auto& l = M.channel(channel(m, "browDownLeft")).cps;
    const auto& r = M.channel(channel(m, "browDownRight")).cps;
    ASSERT_EQ(l.size(), r.size());
    EXPECT_GE(l.size(), 4u);  // 0, 10, 15, 20 on both sides
    for (size_t i = 0; i < l.size(); ++i) EXPECT_DOUBLE_EQ(M.cp_time(l[i]), M.cp_time(r[i]));
    auto sym = only(M, "sym");
    EXPECT_EQ(M.requirement(sym).info.scope, mien::Scope::Coupled);
    EXPECT_EQ(count(M, sym), 2 * l.size());  // equal time and equal value per pair
}

TEST(Scopes, CoupledOverATimeRangePairsOnlyTheKeysInside) {
    // "During the answer (3 s to 6 s) both lip corners keep within 0.2 of each other", 30 fps:
    // [90, 180] frames holds the pairs at 90, 120 and 150, not those at 0, 30 or 200.
    ModelPtr m(30);
    set_cps(m, "mouthSmileLeft", {0, 30, 90, 120, 150, 200}, {0, 0.1, 0.5, 0.6, 0.5, 0});
    set_cps(m, "mouthSmileRight", {0, 30, 90, 120, 150, 200}, {0, 0.5, 0.45, 0.55, 0.5, 0});
    ASSERT_EQ(load_str(m, req("name = \"even\"\nscope = \"coupled\"\nchannels = [\"mouthSmileLeft\", \"mouthSmileRight\"]\n"
                              "during = [\"3s\", \"6s\"]\nconstraint = \"v0 - v1 in [-0.2, 0.2]\"\n"),
                       "d.toml"),
              MIEN_OK)
        << mien_last_error();
    const auto& M = m.model();
    auto id = only(M, "even");
    std::set<double> frames;
    for (auto c : M.constraints_of_requirement(id)) {
        const auto& k = M.constraint(c);
        ASSERT_EQ(k.kind, mien::ConstraintKind::Difference);
        double ta = M.cp_time(M.var(k.vars[0]).cp), tb = M.cp_time(M.var(k.vars[1]).cp);
        EXPECT_EQ(ta, tb);
        EXPECT_EQ(M.cp(M.var(k.vars[0]).cp).channel, channel(m, "mouthSmileLeft"));
        frames.insert(ta);
    }
    EXPECT_EQ(frames, (std::set<double>{90, 120, 150}));
    // The pair at frame 30 differs by 0.4 but lies outside the range: still satisfied.
    EXPECT_TRUE(satisfied(M, id));
    // A pair of keys inserted inside the range is covered at once.
    mien_blocking_policy p{MIEN_BLOCK_LOCAL, 24};
    mien_cp_id l = -1, r = -1;
    ASSERT_EQ(mien_cp_insert(m, channel(m, "mouthSmileLeft"), 100, 0.55, &p, &l), MIEN_OK) << mien_last_error();
    ASSERT_EQ(mien_cp_insert(m, channel(m, "mouthSmileRight"), 100, 0.5, &p, &r), MIEN_OK) << mien_last_error();
    EXPECT_EQ(count(M, id), 4u);
    EXPECT_TRUE(satisfied(M, id));
    // Moving the inside left key too far from its partner is refused or repaired, never left violated.
    double t = 100, v = 0.95;
    mien_status st = mien_change(m, &l, &t, &v, 1, &p);
    EXPECT_TRUE(st == MIEN_OK || st == MIEN_ERROR_CONFLICT) << st;
    EXPECT_LE(std::fabs(M.cp_value(l) - M.cp_value(r)), 0.2 + 1e-9);
    EXPECT_TRUE(satisfied(M, id));
}

TEST(Scopes, SymmetryFollowsLaterInsertionsAndDeletions) {
    // Example 2: a key inserted on one side later gets its partner on the other side, and
    // removing it removes the partner; the pairs stay equal in time and value.
    ModelPtr m;
    set_cps(m, "browDownLeft", {0, 20}, {0, 0.4});
    set_cps(m, "browDownRight", {0, 20}, {0, 0.4});
    ASSERT_EQ(load_str(m, req("name = \"sym\"\nscope = \"coupled\"\nchannels = [\"browDownLeft\", \"browDownRight\"]\n"
                              "symmetric = true\n"),
                       "sym.toml"),
              MIEN_OK)
        << mien_last_error();
    const auto& M = m.model();
    auto sym = only(M, "sym");
    EXPECT_EQ(count(M, sym), 4u);
    mien_cp_id cp = -1;
    mien_blocking_policy policy{MIEN_BLOCK_LOCAL, 24};
    ASSERT_EQ(mien_cp_insert(m, channel(m, "browDownLeft"), 10, 0.3, &policy, &cp), MIEN_OK) << mien_last_error();
    const auto& l = M.channel(channel(m, "browDownLeft")).cps;
    const auto& r = M.channel(channel(m, "browDownRight")).cps;
    ASSERT_EQ(l.size(), 3u);
    ASSERT_EQ(r.size(), 3u);
    EXPECT_DOUBLE_EQ(M.cp_time(r[1]), 10);
    EXPECT_EQ(count(M, sym), 6u);
    EXPECT_TRUE(satisfied(M, sym));
    EXPECT_DOUBLE_EQ(M.cp_value(l[1]), M.cp_value(r[1]));
    ASSERT_EQ(mien_cp_remove(m, cp, &policy), MIEN_OK) << mien_last_error();
    EXPECT_EQ(M.channel(channel(m, "browDownLeft")).cps.size(), 2u);
    EXPECT_EQ(M.channel(channel(m, "browDownRight")).cps.size(), 2u);
    EXPECT_EQ(count(M, sym), 4u);
}

TEST(Scopes, CoupledRatioRightAtMostPointEightOfLeft) {
    ModelPtr m;
    set_cps(m, "browOuterUpLeft", {0, 10}, {0, 0.5});
    set_cps(m, "browOuterUpRight", {0, 10}, {0, 0.35});
    ASSERT_EQ(load_str(
                  m, req("name = \"ratio\"\nscope = \"coupled\"\nchannels = [\"browOuterUpLeft\", \"browOuterUpRight\"]\n"
                         "constraint = \"browOuterUpRight.v / browOuterUpLeft.v in [0, 0.8]\"\n"),
                  "r.toml"),
              MIEN_OK)
        << mien_last_error();
    auto id = only(m.model(), "ratio");
    ASSERT_EQ(count(m.model(), id), 2u);
    const auto& k = m.model().constraint(m.model().constraints_of_requirement(id)[0]);
    EXPECT_EQ(k.kind, mien::ConstraintKind::Ratio);
    EXPECT_TRUE(satisfied(m.model(), id));
    // Making the right brow too high is refused.
    mien_cp_id right = m.model().channel(channel(m, "browOuterUpRight")).cps[1];
    double t = 10, v = 0.45;
    mien_blocking_policy p{MIEN_BLOCK_KEEP_TIMING | MIEN_BLOCK_KEEP_VALUES, 0};
    mien_status st = mien_change(m, &right, &t, &v, 1, &p);
    // refused, or clamped to the feasible band: never left violated
    EXPECT_TRUE(st == MIEN_OK || st == MIEN_ERROR_CONFLICT) << st;
    EXPECT_LE(m.model().cp_value(right), 0.4 + 1e-9);
    EXPECT_TRUE(satisfied(m.model(), id));
}

TEST(Scopes, LocalRequirementInAFile) {
    ModelPtr m(24);
    set_cps(m, "jawOpen", {24, 48}, {0.2, 0.5});
    ASSERT_EQ(load_str(m, req("name = \"opens\"\nscope = \"local\"\n"
                                                   "cps = { A = \"jawOpen@1s\", B = \"jawOpen@48\" }\n"
                                                   "constraint = \"B.v - A.v >= 0.2\"\n"),
                                            "l.toml"),
              MIEN_OK)
        << mien_last_error();
    auto id = only(m.model(), "opens");
    EXPECT_EQ(m.model().requirement(id).info.scope, mien::Scope::Local);
    EXPECT_EQ(count(m.model(), id), 1u);
    EXPECT_TRUE(satisfied(m.model(), id));
}

TEST(Scopes, ExpressionRuleAppliesToPresentAndFutureActions) {
    ModelPtr m;
    ASSERT_EQ(mien_expressions_load(m, (expressions_dir() + "/blink.toml").c_str()), MIEN_OK);
    int64_t a1 = -1, a2 = -1;
    ASSERT_EQ(mien_expression_insert(m, "blink", 10, MIEN_CHOICE_DEFAULT, 0, 1, nullptr, &a1), MIEN_OK)
        << mien_last_error();
    ASSERT_EQ(load_str(m, req("name = \"slow\"\nscope = \"expression\"\nexpression = \"blink\"\n"
                                                   "constraint = \"L4.t - L1.t >= 300ms\"\n"),
                                            "x.toml"),
              MIEN_OK)
        << mien_last_error();
    EXPECT_EQ(requirements_named(m.model(), "slow").size(), 1u);
    ASSERT_EQ(mien_expression_insert(m, "blink", 100, MIEN_CHOICE_DEFAULT, 0, 1, nullptr, &a2), MIEN_OK)
        << mien_last_error();
    auto ids = requirements_named(m.model(), "slow");
    ASSERT_EQ(ids.size(), 2u);
    for (auto id : ids) {
        EXPECT_EQ(m.model().requirement(id).info.scope, mien::Scope::Expression);
        EXPECT_EQ(count(m.model(), id), 1u);
    }
    // Withdrawing the set also holds for actions inserted afterwards.
    ASSERT_EQ(mien_set_posed(m, "default", 0), MIEN_OK) << mien_last_error();
    int64_t a3 = -1;
    ASSERT_EQ(mien_expression_insert(m, "blink", 200, MIEN_CHOICE_DEFAULT, 0, 1, nullptr, &a3), MIEN_OK);
    ids = requirements_named(m.model(), "slow");
    ASSERT_EQ(ids.size(), 3u);
    for (auto id : ids) EXPECT_FALSE(m.model().requirement(id).posed);
}

TEST(Sources, PoseAndWithdrawRestoreExactlyThePreviousConstraintSet) {
    ModelPtr m;
    ASSERT_EQ(mien_expressions_load(m, expressions_dir().c_str()), MIEN_OK) << mien_last_error();
    set_cps(m, "jawOpen", {0, 10, 30}, {0, 0.4, 0});
    set_cps(m, "browOuterUpLeft", {0, 12, 40}, {0, 0.5, 0});
    set_cps(m, "browOuterUpRight", {0, 12, 40}, {0, 0.3, 0});
    set_cps(m, "browDownLeft", {0, 20}, {0, 0.3});
    set_cps(m, "browDownRight", {0, 20}, {0, 0.3});
    auto empty = constraint_set(m.model());
    ASSERT_EQ(mien_requirements_load_file(m, (examples_dir() + "/arkit-physical.toml").c_str()), MIEN_OK)
        << mien_last_error();
    auto physical = constraint_set(m.model());
    ASSERT_EQ(mien_requirements_load_file(m, (examples_dir() + "/repertoire.toml").c_str()), MIEN_OK)
        << mien_last_error();
    ASSERT_EQ(mien_requirements_load_file(m, (examples_dir() + "/storyboard.toml").c_str()), MIEN_OK)
        << mien_last_error();
    auto all = constraint_set(m.model());
    EXPECT_GT(physical.size(), empty.size());
    EXPECT_GT(all.size(), physical.size());

    // Every requirement carries the source of its file (or its own).
    auto j = json_of(mien_requirements_json, m);
    std::map<std::string, std::string> source_of;
    for (const auto& r : j["requirements"]) source_of[r["name"]] = r["source"];
    EXPECT_EQ(source_of["speed-limit"], "physical");
    EXPECT_EQ(source_of["brow-down-symmetry"], "repertoire");
    EXPECT_EQ(source_of["listening-mouth-closed"], "storyboard");
    EXPECT_EQ(source_of["keys-apart"], "animator");

    // Withdraw by source, then by set: exactly the earlier sets come back.
    ASSERT_EQ(mien_source_posed(m, "storyboard", 0), MIEN_OK);
    ASSERT_EQ(mien_source_posed(m, "animator", 0), MIEN_OK);
    ASSERT_EQ(mien_set_posed(m, "character-repertoire", 0), MIEN_OK);
    EXPECT_EQ(constraint_set(m.model()), physical);
    ASSERT_EQ(mien_set_posed(m, "arkit-physical", 0), MIEN_OK);
    EXPECT_EQ(constraint_set(m.model()), empty);
    ASSERT_EQ(mien_source_posed(m, "physical", 1), MIEN_OK);
    EXPECT_EQ(constraint_set(m.model()), physical);
    ASSERT_EQ(mien_set_posed(m, "character-repertoire", 1), MIEN_OK);
    ASSERT_EQ(mien_set_posed(m, "shot-012", 1), MIEN_OK);
    ASSERT_EQ(mien_set_posed(m, "shot-012-animator", 1), MIEN_OK);
    EXPECT_EQ(constraint_set(m.model()), all);

    // One requirement on its own.
    auto speed = only(m.model(), "speed-limit");
    ASSERT_EQ(mien_requirement_posed(m, speed, 0), MIEN_OK);
    EXPECT_EQ(count(m.model(), speed), 0u);
    ASSERT_EQ(mien_requirement_posed(m, speed, 1), MIEN_OK);
    EXPECT_EQ(constraint_set(m.model()), all);

    EXPECT_EQ(mien_set_posed(m, "no-such-set", 0), MIEN_ERROR_NOT_FOUND);
    EXPECT_NE(std::string(mien_last_error()).find("arkit-physical"), std::string::npos);
    EXPECT_EQ(mien_source_posed(m, "director", 0), MIEN_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(constraint_set(m.model()), all);
}

TEST(Sources, RemoveAndReload) {
    ModelPtr m;
    set_cps(m, "jawOpen", {0, 10}, {0, 0.4});
    std::string text = req("name = \"jaw\"\nscope = \"channel\"\nchannel = \"jawOpen\"\nconstraint = \"v <= 0.8\"\n");
    auto empty = constraint_set(m.model());
    ASSERT_EQ(mien_requirements_load_string(m, text.c_str(), "block"), MIEN_OK);
    auto once = constraint_set(m.model());
    // Loading the same origin again replaces it instead of doubling it.
    ASSERT_EQ(mien_requirements_load_string(m, text.c_str(), "block"), MIEN_OK);
    EXPECT_EQ(requirements_named(m.model(), "jaw").size(), 1u);
    EXPECT_EQ(constraint_set(m.model()).size(), once.size());
    auto id = only(m.model(), "jaw");
    ASSERT_EQ(mien_requirement_remove(m, id), MIEN_OK);
    EXPECT_EQ(constraint_set(m.model()), empty);
    EXPECT_EQ(mien_requirement_remove(m, id), MIEN_ERROR_NOT_FOUND);
}

TEST(Sources, LoadingAViolatedSetIsNotAnError) {
    ModelPtr m;
    set_cps(m, "jawOpen", {0, 10}, {0, 0.95});
    ASSERT_EQ(mien_requirements_load_file(m, (examples_dir() + "/arkit-physical.toml").c_str()), MIEN_OK)
        << mien_last_error();
    EXPECT_FALSE(satisfied(m.model(), only(m.model(), "jaw-limit")));
    EXPECT_DOUBLE_EQ(m.model().cp_value(m.model().channel(channel(m, "jawOpen")).cps[1]), 0.95);  // nothing moved
    // It is reported: which requirement, from which file and line, on which key.
    const char* out = nullptr;
    ASSERT_EQ(mien_check_json(m, &out), MIEN_OK) << mien_last_error();
    auto report = nlohmann::json::parse(out);
    std::vector<nlohmann::json> jaw;
    for (const auto& v : report["violations"])
        if (v["kind"] == "constraint") jaw.push_back(v);
    ASSERT_EQ(jaw.size(), 1u) << report.dump(2);
    EXPECT_EQ(jaw[0]["requirement"], "jaw-limit");
    EXPECT_EQ(jaw[0]["set"], "arkit-physical");
    EXPECT_EQ(jaw[0]["source"], "physical");
    EXPECT_EQ(jaw[0]["frames"], nlohmann::json::array({10.0}));
    EXPECT_EQ(jaw[0]["channels"], nlohmann::json::array({"jawOpen"}));
    EXPECT_EQ(jaw[0]["line"], 21);
    EXPECT_NE(jaw[0]["origin"].get<std::string>().find("arkit-physical.toml"), std::string::npos);
    EXPECT_NEAR(jaw[0]["measured"].get<double>(), 0.95, 1e-9);
    // Withdrawing its set clears the report; the animation is still untouched.
    ASSERT_EQ(mien_set_posed(m, "arkit-physical", 0), MIEN_OK);
    ASSERT_EQ(mien_check_json(m, &out), MIEN_OK);
    const auto withdrawn = nlohmann::json::parse(out);  // named: a range-for over a temporary's member dangles
    for (const auto& v : withdrawn["violations"]) EXPECT_NE(v["kind"], "constraint") << v.dump();
    EXPECT_DOUBLE_EQ(m.model().cp_value(m.model().channel(channel(m, "jawOpen")).cps[1]), 0.95);
}

TEST(Templates, FollowInsertionsAndDeletions) {
    // Figure 5: inserting R between P and Q replaces the P-Q constraint by P-R and R-Q.
    ModelPtr m;
    auto ids = set_cps(m, "jawOpen", {0, 20}, {0, 0.2});
    ASSERT_EQ(load_str(m, req("name = \"step\"\nscope = \"channel\"\nchannel = \"jawOpen\"\n"
                                                   "constraint = \"v1 - v0 in [-0.5, 0.5]\"\n"),
                                            "t.toml"),
              MIEN_OK);
    auto id = only(m.model(), "step");
    const auto& M = m.model();
    auto pairs = [&]() {
        std::set<std::pair<mien::CpId, mien::CpId>> out;
        for (auto c : M.constraints_of_requirement(id)) {
            const auto& k = M.constraint(c);
            out.insert({M.var(k.vars[1]).cp, M.var(k.vars[0]).cp});
        }
        return out;
    };
    mien::CpId P = ids[0], Q = ids[1];
    EXPECT_EQ(pairs(), (std::set<std::pair<mien::CpId, mien::CpId>>{{P, Q}}));
    mien_cp_id R = -1;
    mien_blocking_policy policy{MIEN_BLOCK_LOCAL, 24};
    ASSERT_EQ(mien_cp_insert(m, channel(m, "jawOpen"), 10, 0.1, &policy, &R), MIEN_OK) << mien_last_error();
    EXPECT_EQ(pairs(), (std::set<std::pair<mien::CpId, mien::CpId>>{{P, R}, {R, Q}}));
    ASSERT_EQ(mien_cp_remove(m, R, &policy), MIEN_OK) << mien_last_error();
    EXPECT_EQ(pairs(), (std::set<std::pair<mien::CpId, mien::CpId>>{{P, Q}}));
}

TEST(Templates, PerCpAndGeneralTemplatesFollowInsertionsAndDeletions) {
    // A channel template "v <= 0.8" and a general "keys 2 frames apart" gain and lose
    // constraints with the CPs; a CP inserted where it breaks neither is constrained at once.
    ModelPtr m;
    auto ids = set_cps(m, "jawOpen", {0, 20}, {0, 0.2});
    ASSERT_EQ(load_str(m, req("name = \"cap\"\nscope = \"channel\"\nchannel = \"jawOpen\"\nconstraint = \"v <= 0.8\"\n"
                              "[[requirement]]\nname = \"apart\"\nconstraint = \"t1 - t0 >= 2f\"\n"),
                       "t.toml"),
              MIEN_OK)
        << mien_last_error();
    const auto& M = m.model();
    auto cap = only(M, "cap"), apart = only(M, "apart");
    EXPECT_EQ(count(M, cap), 2u);
    EXPECT_EQ(count(M, apart), 1u);
    mien_blocking_policy policy{MIEN_BLOCK_LOCAL, 24};
    mien_cp_id R = -1;
    ASSERT_EQ(mien_cp_insert(m, channel(m, "jawOpen"), 10, 0.5, &policy, &R), MIEN_OK) << mien_last_error();
    EXPECT_EQ(count(M, cap), 3u);
    EXPECT_EQ(count(M, apart), 2u);
    std::set<mien::CpId> capped;
    for (auto c : M.constraints_of_requirement(cap)) capped.insert(M.var(M.constraint(c).vars[0]).cp);
    EXPECT_EQ(capped, (std::set<mien::CpId>{ids[0], R, ids[1]}));
    // A new channel keyed later is covered by the general template only.
    set_cps(m, "mouthClose", {0, 5, 9}, {0, 0.1, 0});
    EXPECT_EQ(count(M, cap), 3u);
    EXPECT_EQ(count(M, apart), 4u);
    ASSERT_EQ(mien_cp_remove(m, R, &policy), MIEN_OK) << mien_last_error();
    EXPECT_EQ(count(M, cap), 2u);
    EXPECT_EQ(count(M, apart), 3u);
    EXPECT_TRUE(all_satisfied(M));
    // A CP inserted 1 frame from its neighbour breaks "apart": refused or moved, never left violated.
    mien_cp_id S = -1;
    mien_status st = mien_cp_insert(m, channel(m, "jawOpen"), 19, 0.1, &policy, &S);
    EXPECT_TRUE(st == MIEN_OK || st == MIEN_ERROR_CONFLICT) << st;
    EXPECT_TRUE(satisfied(M, apart));
}

TEST(Local, AddRepairsTheAnimation) {
    ModelPtr m;
    auto ids = set_cps(m, "jawOpen", {0, 10, 20}, {0, 0.6, 0});
    mien_blocking_policy policy{MIEN_BLOCK_LOCAL, 24};
    mien_requirement_id id = -1;
    mien_cp_id cp = ids[1];
    ASSERT_EQ(mien_local_add(m, "lower", MIEN_LOCAL_VALUE_RANGE, &cp, 1, 0, 0.3, &policy, &id), MIEN_OK)
        << mien_last_error();
    EXPECT_LE(m.model().cp_value(cp), 0.3 + 1e-9);
    EXPECT_TRUE(satisfied(m.model(), id));
    EXPECT_EQ(m.model().requirement(id).info.scope, mien::Scope::Local);
    EXPECT_EQ(m.model().requirement(id).info.set, "local");
    // Same time for CPs of two channels.
    auto other = set_cps(m, "mouthClose", {3, 12}, {0, 0.2});
    mien_cp_id two[2] = {ids[1], other[1]};
    ASSERT_EQ(mien_local_add(m, "sync", MIEN_LOCAL_SAME_TIME, two, 2, 0, 0, &policy, &id), MIEN_OK)
        << mien_last_error();
    EXPECT_DOUBLE_EQ(m.model().cp_time(ids[1]), m.model().cp_time(other[1]));
    // Bad input: wrong CP count, reversed interval, unknown CP; nothing is added.
    auto before = constraint_set(m.model());
    EXPECT_EQ(mien_local_add(m, "x", MIEN_LOCAL_TIME_DIFF, &cp, 1, 0, 1, &policy, &id), MIEN_ERROR_INVALID_ARGUMENT);
    EXPECT_EQ(mien_local_add(m, "x", MIEN_LOCAL_VALUE_RANGE, &cp, 1, 1, 0, &policy, &id), MIEN_ERROR_INVALID_ARGUMENT);
    mien_cp_id ghost = 12345;
    EXPECT_EQ(mien_local_add(m, "x", MIEN_LOCAL_VALUE_RANGE, &ghost, 1, 0, 1, &policy, &id), MIEN_ERROR_NOT_FOUND);
    EXPECT_EQ(constraint_set(m.model()), before);
}

TEST(Local, ImpossibleLocalConstraintConflictsAndChangesNothing) {
    ModelPtr m;
    auto ids = set_cps(m, "jawOpen", {0, 10, 20}, {0, 0.6, 0});
    ASSERT_EQ(mien_requirements_load_string(m, "[[requirement]]\nname = \"cap\"\nscope = \"channel\"\n"
                                               "channel = \"jawOpen\"\nconstraint = \"v <= 0.8\"\n", "cap.toml"),
              MIEN_OK);
    mien_blocking_policy policy{MIEN_BLOCK_LOCAL, 24};
    mien_requirement_id id = -1;
    mien_cp_id cp = ids[1];
    auto before = constraint_set(m.model());
    // 0.9 <= v contradicts the channel's v <= 0.8: no repair can help.
    EXPECT_EQ(mien_local_add(m, "raise", MIEN_LOCAL_VALUE_RANGE, &cp, 1, 0.9, 1.0, &policy, &id), MIEN_ERROR_CONFLICT);
    EXPECT_EQ(constraint_set(m.model()), before);
    EXPECT_DOUBLE_EQ(m.model().cp_value(cp), 0.6);
    EXPECT_TRUE(m->requirements->locals.empty());
    const char* conflict = nullptr;
    ASSERT_EQ(mien_conflict_json(m, &conflict), MIEN_OK);
    EXPECT_NE(std::string(conflict).find("cap"), std::string::npos) << conflict;
}

TEST(RigMap, ResolvesTheSpellingsOfRealFiles) {
    EXPECT_EQ(mien::channel_key("eyeBlinkLeft"), mien::channel_key("eyeBlink_L"));
    EXPECT_EQ(mien::channel_key("eyeBlinkLeft"), mien::channel_key("EyeBlinkLeft"));
    EXPECT_EQ(mien::channel_key("eyeBlinkLeft"), mien::channel_key("eyeBlink.L"));
    EXPECT_EQ(mien::channel_key("eyeBlinkLeft"), mien::channel_key("eyeBlink_Left"));
    EXPECT_EQ(mien::channel_key("eyeBlinkLeft"), mien::channel_key("eyeBlinkL"));
    EXPECT_NE(mien::channel_key("eyeBlinkLeft"), mien::channel_key("eyeBlinkRight"));
    EXPECT_NE(mien::channel_key("mouthFunnel"), mien::channel_key("mouthFunne"));
    EXPECT_EQ(mien::channel_key("mouthLeft"), mien::channel_key("mouth_L"));
    EXPECT_EQ(mien::arkit_names().size(), 52u);

    EXPECT_EQ(mien::channel_key("eyeBlinkRight"), mien::channel_key("eyeBlink_R"));
    EXPECT_EQ(mien::channel_key("eyeBlinkRight"), mien::channel_key("EyeBlink.r"));
    EXPECT_EQ(mien::channel_key("browInnerUp"), mien::channel_key("BrowInnerUp"));
    EXPECT_NE(mien::channel_key("browInnerUp"), mien::channel_key("browInnerUp_L"));
    // The side at the start, as some rigs name it.
    for (const char* left : {"L_eyeBlink", "l.eyeBlink", "Left eyeBlink", "left_eyeBlink", "LeftEyeBlink", "L-EyeBlink"})
        EXPECT_EQ(mien::channel_key("eyeBlinkLeft"), mien::channel_key(left)) << left;
    for (const char* right : {"R_eyeBlink", "Right.eyeBlink", "RightEyeBlink"})
        EXPECT_EQ(mien::channel_key("eyeBlinkRight"), mien::channel_key(right)) << right;
    // Not a side: a word that only starts with one, a capital letter starting a name.
    EXPECT_NE(mien::channel_key("eyeBlinkLeft"), mien::channel_key("lefteyeBlink"));
    EXPECT_EQ(mien::channel_key("Leftover"), "leftover");
    EXPECT_EQ(mien::channel_key("Lips_Pucker"), "lipspucker");
    EXPECT_EQ(mien::channel_key("RollLower"), "rolllower");

    // The three spellings of real files and Blender's .L / _L / Left conventions, on a rig
    // that has only that spelling (and a jaw no rule can guess).
    for (const char* spelling : {"eyeBlinkLeft", "eyeBlink_L", "EyeBlinkLeft", "eyeBlink.L", "eyeBlink_Left",
                                 "eyeBlink.l", "EyeBlink_L"}) {
        ModelPtr m(30, false);
        mien_channel_id c;
        ASSERT_EQ(mien_channel_add(m, spelling, 0, 1, 0, &c), MIEN_OK);
        ASSERT_EQ(mien_channel_add(m, "Jaw_Drop", 0, 1, 0, &c), MIEN_OK);
        set_cps(m, spelling, {0, 5}, {0, 1});
        ASSERT_EQ(load_str(m, req("name = \"lid\"\nscope = \"channel\"\nchannel = \"eyeBlinkLeft\"\n"
                                                       "constraint = \"v <= 1\"\n"),
                                                "rig.toml"),
                  MIEN_OK)
            << spelling << ": " << mien_last_error();
        EXPECT_EQ(count(m.model(), only(m.model(), "lid")), 2u) << spelling;
        // Explicit table for a name no rule can guess.
        EXPECT_EQ(load_str(m, req("name = \"jaw\"\nscope = \"channel\"\nchannel = \"jawOpen\"\n"
                                                       "constraint = \"v <= 0.8\"\n"),
                                                "jaw.toml"),
                  MIEN_ERROR_NOT_FOUND);
        EXPECT_EQ(mien_rig_map(m, "jawOpen", "Jaw_Dorp"), MIEN_ERROR_NOT_FOUND);
        EXPECT_NE(std::string(mien_last_error()).find("Jaw_Drop"), std::string::npos) << mien_last_error();
        ASSERT_EQ(mien_rig_map(m, "jawOpen", "Jaw_Drop"), MIEN_OK);
        EXPECT_EQ(load_str(m, req("name = \"jaw\"\nscope = \"channel\"\nchannel = \"jawOpen\"\n"
                                                       "constraint = \"v <= 0.8\"\n"),
                                                "jaw.toml"),
                  MIEN_OK)
            << mien_last_error();
    }
}

TEST(RigMap, LeftAndRightNeverMixAndAmbiguityAsksForTheTable) {
    ModelPtr m(30, false);
    mien_channel_id c;
    for (const char* n : {"eyeBlink_L", "eyeBlink_R", "brow.L", "Brow_L"}) ASSERT_EQ(mien_channel_add(m, n, 0, 1, 0, &c), MIEN_OK);
    set_cps(m, "eyeBlink_L", {0, 5}, {0, 1});
    set_cps(m, "eyeBlink_R", {0, 5, 9}, {0, 1, 0});
    ASSERT_EQ(load_str(m, req("name = \"r\"\nscope = \"channel\"\nchannel = \"eyeBlinkRight\"\nconstraint = \"v <= 1\"\n"),
                       "r.toml"),
              MIEN_OK)
        << mien_last_error();
    EXPECT_EQ(count(m.model(), only(m.model(), "r")), 3u);  // the right eye's 3 keys, not the left's 2
    // "browLeft" matches both brow.L and Brow_L: an error that names both and the way out.
    std::string text = req("name = \"b\"\nscope = \"channel\"\nchannel = \"browLeft\"\nconstraint = \"v <= 1\"\n");
    EXPECT_EQ(load_str(m, text, "b.toml"), MIEN_ERROR_NOT_FOUND);
    std::string msg = mien_last_error();
    EXPECT_EQ(msg.rfind("b.toml:4:11: ", 0), 0u) << msg;
    EXPECT_NE(msg.find("'brow.L'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("'Brow_L'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("rig map"), std::string::npos) << msg;
    ASSERT_EQ(mien_rig_map(m, "browLeft", "Brow_L"), MIEN_OK);
    ASSERT_EQ(load_str(m, text, "b.toml"), MIEN_OK) << mien_last_error();
    const auto& M = m.model();
    auto id = only(M, "b");
    EXPECT_EQ(M.requirement(id).tmpl.channels, (std::vector<mien::ChannelId>{channel(m, "Brow_L")}));
    // An empty target removes the entry: the name is ambiguous again.
    ASSERT_EQ(mien_rig_map(m, "browLeft", ""), MIEN_OK);
    EXPECT_EQ(load_str(m, text, "b2.toml"), MIEN_ERROR_NOT_FOUND);
}

TEST(RigMap, LiveLinkFaceNamesRunTheExpressionLibrary) {
    // Live Link Face spells every channel in PascalCase (EyeBlinkLeft, JawOpen, ...).
    ModelPtr m(30, false);
    for (const char* n : mien::arkit_names()) {
        std::string pascal = n;
        pascal[0] = static_cast<char>(std::toupper(pascal[0]));
        mien_channel_id c;
        ASSERT_EQ(mien_channel_add(m, pascal.c_str(), 0, 1, 0, &c), MIEN_OK);
    }
    ASSERT_EQ(mien_expressions_load(m, expressions_dir().c_str()), MIEN_OK) << mien_last_error();
    int64_t id = -1;
    ASSERT_EQ(mien_expression_insert(m, "blink", 10, MIEN_CHOICE_DEFAULT, 0, 1, nullptr, &id), MIEN_OK)
        << mien_last_error();
    EXPECT_EQ(m.model().channel(channel(m, "EyeBlinkLeft")).cps.size(), 4u);
    for (const auto& f : toml_files(examples_dir()))
        EXPECT_EQ(mien_requirements_load_file(m, f.c_str()), MIEN_OK) << f << ": " << mien_last_error();
}

TEST(Examples, EveryShippedRequirementFileLoads) {
    for (double fps : {24.0, 30.0, 60.0}) {
        ModelPtr m(fps);
        ASSERT_EQ(mien_expressions_load(m, expressions_dir().c_str()), MIEN_OK) << mien_last_error();
        for (const auto& f : toml_files(examples_dir())) {
            EXPECT_EQ(mien_requirements_load_file(m, f.c_str()), MIEN_OK) << f << ": " << mien_last_error();
        }
        auto j = json_of(mien_requirements_json, m);
        EXPECT_GE(j["requirements"].size(), 8u);
        for (const auto& r : j["requirements"]) {
            EXPECT_GT(r["line"].get<int>(), 0);
            EXPECT_FALSE(r["origin"].get<std::string>().empty());
        }
    }
}

}  // namespace

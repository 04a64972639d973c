#include "requirements/repetition.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include <fmt/format.h>

#include "core/error.hpp"
#include "requirements/clipboard.hpp"
#include "requirements/loader.hpp"

namespace mien {

namespace {

constexpr size_t kMaxOccurrences = 10000;

uint64_t splitmix64(uint64_t x) {
    x += 0x9e3779b97f4a7c15ull;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
    return x ^ (x >> 31);
}

void check(const RepeatSpec& s, const Grid& tg) {
    for (double x : {s.from, s.to, s.min_interval, s.max_interval})
        if (!std::isfinite(x)) fail(MIEN_ERROR_INVALID_ARGUMENT, "the repetition's frames and intervals must be finite");
    if (s.to < s.from) fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("reversed range [{:g}, {:g}]", s.from, s.to));
    if (!(s.min_interval > 0) || s.max_interval < s.min_interval)
        fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("the interval [{:g}, {:g}] must be positive and not reversed",
                                                      s.min_interval, s.max_interval));
    if (std::ceil(s.min_interval / tg.step - 1e-9) > std::floor(s.max_interval / tg.step + 1e-9))
        fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("the interval [{:g}, {:g}] holds no point of the time grid",
                                                      s.min_interval, s.max_interval));
    if (s.choice != Choice::Default && s.choice != Choice::Random)
        fail(MIEN_ERROR_INVALID_ARGUMENT, "choice must be MIEN_CHOICE_DEFAULT or MIEN_CHOICE_RANDOM");
}

// The interval after occurrence `index`, on the time grid inside [min, max].
double interval(const RepeatSpec& s, const Grid& tg, uint64_t index) {
    const auto lo = static_cast<int64_t>(std::ceil(s.min_interval / tg.step - 1e-9));
    const auto hi = static_cast<int64_t>(std::floor(s.max_interval / tg.step + 1e-9));
    if (s.choice == Choice::Default) return tg.value((lo + hi) / 2);
    const uint64_t r = splitmix64(s.seed ^ splitmix64(index + 0x51ed270b7ull));
    return tg.value(lo + static_cast<int64_t>(r % static_cast<uint64_t>(hi - lo + 1)));
}

CpId earliest(const Model& model, const ExpressionAction& a) {
    return *std::min_element(a.cps.begin(), a.cps.end(),
                             [&](CpId x, CpId y) { return model.cp_time(x) < model.cp_time(y); });
}

// Remove the keys an occurrence at `start` replaces: per channel of the expression, those from
// its first key's frame to its last's (the action is solved here as insert_action will solve it).
void make_room(Model& model, RequirementsState& state, const RepeatSpec& s, double start, uint64_t seed) {
    auto it = state.expressions.find(s.expression);
    if (it == state.expressions.end()) return;  // insert_action names the missing expression
    const ExpressionDef& def = it->second;
    const std::vector<ChannelId> channels = resolve_expression_channels(model, state, def);
    std::vector<ExtraConstraints> extra;
    for (const LoadedText& lt : state.texts)
        for (const ExpressionRule& ru : lt.rules)
            if (ru.expression == def.name && ru.posed) extra.push_back({&ru.constraints, &lt.origin});
    const ActionSolution sol = solve_expression(def, model.options(), s.choice, seed, s.intensity, extra);
    std::map<ChannelId, std::pair<double, double>> spans;
    for (int i = 0; i < def.cp_count(); ++i) {
        auto& span = spans.try_emplace(channels[def.channel_of(i)], INFINITY, -INFINITY).first->second;
        span.first = std::min(span.first, start + sol.times[i]);
        span.second = std::max(span.second, start + sol.times[i]);
    }
    const double half = model.grid(VarKind::Time).step * 0.5;
    std::vector<CpId> gone;
    for (const auto& [c, span] : spans)
        for (CpId id : model.channel(c).cps)
            if (model.cp_time(id) > span.first - half && model.cp_time(id) < span.second + half) gone.push_back(id);
    refuse_action_keys(model, gone, "the occurrence");
    for (CpId id : gone) model.remove_cp(id);
    for (const auto& entry : spans) model.mark_changed(entry.first);
}

}  // namespace

uint64_t occurrence_seed(uint64_t seed, uint64_t index) { return splitmix64(seed + index); }

RepeatResult repeat_expression(Model& model, RequirementsState& state, const RepeatSpec& spec, BlockingPolicy policy,
                               Conflict& conflict) {
    const Grid& tg = model.grid(VarKind::Time);
    check(spec, tg);
    RepeatResult r;
    double start = tg.value(tg.nearest_index(spec.from));
    for (uint64_t k = 0; start <= spec.to + 1e-9; ++k) {
        if (r.actions.size() >= kMaxOccurrences)
            fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("more than {} occurrences: widen the interval", kMaxOccurrences));
        const std::string what = fmt::format("occurrence {} of '{}' at frame {:g}", k + 1, spec.expression, start);
        try {
            if (spec.replace_keys) make_room(model, state, spec, start, occurrence_seed(spec.seed, k));
            const int64_t id = insert_action(model, state, spec.expression, start, spec.choice,
                                             occurrence_seed(spec.seed, k), spec.intensity, policy, conflict);
            if (!r.actions.empty()) {
                const CpId a = earliest(model, *state.find_action(r.actions.back()));
                const CpId b = earliest(model, *state.find_action(id));
                r.spacing.push_back(add_local(model, state,
                                              fmt::format("{} spacing #{}-#{}", spec.expression, r.actions.back(), id),
                                              MIEN_LOCAL_TIME_DIFF, {a, b}, spec.min_interval, spec.max_interval));
                settle_keeping_or_around(model, state.find_action(id)->cps, policy, conflict);
            }
            r.actions.push_back(id);
            r.starts.push_back(start);
        } catch (const Error& e) {
            throw Error(e.status(), fmt::format("{}: {}", what, e.what()));
        }
        start += interval(spec, tg, k);
    }
    if (r.actions.empty()) fail(MIEN_ERROR_INVALID_ARGUMENT, "the range holds no occurrence");
    return r;
}

}  // namespace mien

#include "requirements/loader.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "core/domain_store.hpp"
#include "core/error.hpp"
#include "core/propagator.hpp"
#include "core/solver.hpp"

namespace mien {

std::string format_position(const std::string& origin, int line, int column) {
    return fmt::format("{}:{}:{}", origin.empty() ? "<text>" : origin, line, column);
}

namespace {

constexpr size_t kMaxTextSize = 4u << 20;
constexpr size_t kMaxRequirements = 10000;
constexpr size_t kMaxCpsPerExpression = 512;

[[noreturn]] void fail_at(mien_status status, const std::string& origin, int line, int column, const std::string& msg) {
    throw Error(status, format_position(origin, line, column) + ": " + msg);
}

struct Pos {
    int line = 1, column = 1;
};
Pos pos_of(const toml::node& n) {
    const auto& s = n.source();
    return {static_cast<int>(std::max<uint32_t>(1, s.begin.line)), static_cast<int>(std::max<uint32_t>(1, s.begin.column))};
}
Pos pos_of(const toml::key& k) {
    const auto& s = k.source();
    return {static_cast<int>(std::max<uint32_t>(1, s.begin.line)), static_cast<int>(std::max<uint32_t>(1, s.begin.column))};
}

const char* type_name(const toml::node& n) {
    switch (n.type()) {
        case toml::node_type::string: return "a string";
        case toml::node_type::integer: return "an integer";
        case toml::node_type::floating_point: return "a number";
        case toml::node_type::boolean: return "a boolean";
        case toml::node_type::array: return "an array";
        case toml::node_type::table: return "a table";
        default: return "a date or time";
    }
}

struct Reader {
    const std::string& origin;

    [[noreturn]] void fail(const toml::node& n, const std::string& msg, mien_status st = MIEN_ERROR_PARSE) const {
        Pos p = pos_of(n);
        fail_at(st, origin, p.line, p.column, msg);
    }
    [[noreturn]] void fail(Pos p, const std::string& msg, mien_status st = MIEN_ERROR_PARSE) const {
        fail_at(st, origin, p.line, p.column, msg);
    }

    void check_keys(const toml::table& t, std::initializer_list<const char*> allowed, const char* what) const {
        for (auto&& entry : t) {
            const toml::key& k = entry.first;
            bool ok = std::any_of(allowed.begin(), allowed.end(), [&](const char* a) { return k.str() == a; });
            if (!ok) {
                std::string list;
                for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
                fail(pos_of(k), fmt::format("unknown key '{}' in {} (allowed: {})", k.str(), what, list));
            }
        }
    }
    std::string string(const toml::node& n, const char* key) const {
        if (!n.is_string()) fail(n, fmt::format("'{}' must be a string, not {}", key, type_name(n)));
        return std::string(n.as_string()->get());
    }
    std::optional<std::string> opt_string(const toml::table& t, const char* key) const {
        const toml::node* n = t.get(key);
        if (!n) return std::nullopt;
        return string(*n, key);
    }
    double number(const toml::node& n, const char* key) const {
        if (!n.is_number()) fail(n, fmt::format("'{}' must be a number, not {}", key, type_name(n)));
        double x = n.is_integer() ? static_cast<double>(n.as_integer()->get()) : n.as_floating_point()->get();
        if (!std::isfinite(x)) fail(n, fmt::format("'{}' must be finite", key));
        return x;
    }
    bool boolean(const toml::node& n, const char* key) const {
        if (!n.is_boolean()) fail(n, fmt::format("'{}' must be true or false, not {}", key, type_name(n)));
        return n.as_boolean()->get();
    }
    // A time: a string with a unit ("120ms", "2s", "5f") or a number of frames.
    Quantity time(const toml::node& n, const char* key, bool allow_inf = false) const {
        Quantity q;
        if (n.is_number()) {
            double x = n.is_integer() ? static_cast<double>(n.as_integer()->get()) : n.as_floating_point()->get();
            if (std::isnan(x) || (!allow_inf && std::isinf(x))) fail(n, fmt::format("'{}' must be finite", key));
            q.x = x;
            q.dim = 1;
            return q;
        }
        if (!n.is_string()) fail(n, fmt::format("'{}' must be a time such as \"120ms\", \"2s\" or \"5f\", not {}", key, type_name(n)));
        TextError err;
        auto parsed = parse_quantity(std::string(n.as_string()->get()), err);
        if (!parsed) {
            Pos p = pos_of(n);
            fail(Pos{p.line, p.column + 1 + static_cast<int>(err.offset)}, err.message);
        }
        if (parsed->has_unit() && parsed->dim != 1)
            fail(n, fmt::format("'{}' must be a time (s, ms or f), not a rate", key));
        if (!allow_inf && std::isinf(parsed->x)) fail(n, fmt::format("'{}' must be finite", key));
        q = *parsed;
        q.dim = 1;
        return q;
    }
    Interval time_range(const toml::node& n, const char* key, double fps, double time_origin) const {
        const toml::array* a = n.as_array();
        if (!a || a->size() != 2) fail(n, fmt::format("'{}' must be [from, to], e.g. [\"1s\", \"2.5s\"]", key));
        Interval r{frame_of(time((*a)[0], key, true), fps, time_origin), frame_of(time((*a)[1], key, true), fps, time_origin)};
        if (r.lo > r.hi) fail(n, fmt::format("reversed interval in '{}': {} is after {} (frames)", key, r.lo, r.hi));
        return r;
    }
    std::vector<PlacedConstraint> constraints(const toml::table& t) const {
        std::vector<PlacedConstraint> out;
        auto one = [&](const toml::node& n) {
            if (!n.is_string()) fail(n, fmt::format("a constraint must be a string such as \"t1 - t0 >= 2f\", not {}", type_name(n)));
            std::string s(n.as_string()->get());
            Pos p = pos_of(n);
            TextError err;
            auto parsed = parse_constraint(s, err);
            if (!parsed) fail(Pos{p.line, p.column + 1 + static_cast<int>(err.offset)}, err.message);
            out.push_back(PlacedConstraint{std::move(*parsed), p.line, p.column + 1});
        };
        const toml::node* single = t.get("constraint");
        const toml::node* many = t.get("constraints");
        if (single) one(*single);
        if (many) {
            const toml::array* a = many->as_array();
            if (!a) fail(*many, "'constraints' must be an array of strings");
            for (const toml::node& n : *a) one(n);
        }
        return out;
    }
    toml::table parse(const std::string& text) const {
        if (text.size() > kMaxTextSize) fail_at(MIEN_ERROR_PARSE, origin, 1, 1, "file too large");
        try {
            return toml::parse(text, origin);
        } catch (const toml::parse_error& e) {
            const auto& s = e.source();
            fail_at(MIEN_ERROR_PARSE, origin, static_cast<int>(std::max<uint32_t>(1, s.begin.line)),
                    static_cast<int>(std::max<uint32_t>(1, s.begin.column)), std::string(e.description()));
        }
    }
};

// Where a constraint error points: the string's position plus the offset inside it.
[[noreturn]] void fail_in(mien_status st, const std::string& origin, const PlacedConstraint& c, const TextError& e) {
    fail_at(st, origin, c.line, c.column + static_cast<int>(e.offset), e.message + " (in \"" + c.text.text + "\")");
}

Source source_from(const Reader& r, const toml::node& n) {
    std::string s = r.string(n, "source");
    Source out;
    if (!parse_source(s, out))
        r.fail(n, fmt::format("unknown source '{}' (physical, repertoire, storyboard or animator)", s));
    return out;
}

ChannelId resolve_channel(const Model& model, const RequirementsState& state, const Reader& r, const toml::node& n,
                          const std::string& name) {
    ChannelId c = -1;
    std::string why;
    if (!state.rig.resolve(model, name, c, why)) r.fail(n, why, MIEN_ERROR_NOT_FOUND);
    return c;
}

// ---- requirement files -----------------------------------------------------------------

struct Group {
    TupleKind kind;
    std::vector<ConstraintPattern> patterns;
};

// The CP of the channel nearest to frame t, within half a frame (or half the time grid when
// that is coarser): "jawOpen@48" names the key shown on frame 48, also when it lies between
// frames (a capture's samples keep their own times).
void check_cp_channel_time(const Model& model, ChannelId c, double t, CpId& out, std::string& why) {
    const Channel& ch = model.channel(c);
    double best = cp_reference_tolerance(model.options());
    for (CpId id : ch.cps) {
        const double d = std::fabs(model.cp_time(id) - t);
        if (d <= best && (out < 0 || d < best)) {
            out = id;
            best = d;
        }
    }
    if (out >= 0) return;
    std::string list;
    size_t shown = 0;
    for (CpId id : ch.cps) {
        if (shown++ == 10) {
            list += ", ...";
            break;
        }
        list += fmt::format("{}{:g}", list.empty() ? "" : ", ", model.cp_time(id));
    }
    why = fmt::format("channel '{}' has no CP at frame {:g}{}", ch.name, t,
                      ch.cps.empty() ? " (it has no CPs)" : " (its CPs are at frames " + list + ")");
}

void load_one_requirement(Model& model, RequirementsState& state, LoadedText& loaded, const Reader& r,
                          const toml::table& t, const std::string& file_set, Source file_source, size_t index,
                          const std::vector<LocalBinding>* bindings) {
    r.check_keys(t, {"name", "description", "scope", "set", "source", "channel", "channels", "during", "symmetric",
                     "align", "expression", "cps", "constraint", "constraints"},
                 "a requirement");
    const double fps = model.options().fps;
    RequirementInfo info;
    Pos at = pos_of(t);
    info.origin = r.origin;
    info.line = at.line;
    info.column = at.column;
    info.name = r.opt_string(t, "name").value_or(fmt::format("requirement {}", index + 1));
    info.description = r.opt_string(t, "description").value_or("");
    info.set = file_set;
    if (const toml::node* n = t.get("set")) info.set = r.string(*n, "set");
    if (info.set.empty()) r.fail(t, "the set name must not be empty");
    info.source = file_source;
    if (const toml::node* n = t.get("source")) info.source = source_from(r, *n);

    const toml::node* scope_node = t.get("scope");
    std::string scope = scope_node ? r.string(*scope_node, "scope") : "general";
    if (scope == "general") info.scope = Scope::General;
    else if (scope == "channel") info.scope = Scope::Channel;
    else if (scope == "coupled") info.scope = Scope::Coupled;
    else if (scope == "expression") info.scope = Scope::Expression;
    else if (scope == "local") info.scope = Scope::Local;
    else r.fail(*scope_node, fmt::format("unknown scope '{}' (general, channel, coupled, expression or local)", scope));

    auto forbid = [&](const char* key, const char* why) {
        if (const toml::node* n = t.get(key)) r.fail(*n, fmt::format("'{}' is not allowed in a {} requirement: {}", key, scope, why));
    };

    // Channels named by the requirement, with the names as written (for NAME.t references).
    std::vector<ChannelId> channels;
    std::vector<std::string> written;
    auto read_channels = [&]() {
        if (const toml::node* n = t.get("channel")) {
            written.push_back(r.string(*n, "channel"));
            channels.push_back(resolve_channel(model, state, r, *n, written.back()));
        }
        if (const toml::node* n = t.get("channels")) {
            const toml::array* a = n->as_array();
            if (!a || a->empty()) r.fail(*n, "'channels' must be a non-empty array of channel names");
            for (const toml::node& e : *a) {
                written.push_back(r.string(e, "channels"));
                channels.push_back(resolve_channel(model, state, r, e, written.back()));
            }
        }
        for (size_t i = 0; i < channels.size(); ++i)
            for (size_t j = 0; j < i; ++j)
                if (channels[i] == channels[j])
                    r.fail(t, fmt::format("channel '{}' is listed twice", model.channel(channels[i]).name));
    };

    std::vector<PlacedConstraint> cs = r.constraints(t);
    bool symmetric = false, align = false;
    if (const toml::node* n = t.get("symmetric")) symmetric = r.boolean(*n, "symmetric");
    if (const toml::node* n = t.get("align")) align = r.boolean(*n, "align");
    if (cs.empty() && !symmetric) r.fail(t, "a requirement needs 'constraint' or 'constraints'");

    Interval during = Interval::all();
    if (const toml::node* n = t.get("during")) during = r.time_range(*n, "during", fps, state.time_origin);

    std::vector<std::pair<RequirementInfo, Template>> out;

    if (info.scope == Scope::General || info.scope == Scope::Channel) {
        forbid("expression", "it covers channels, not an expression");
        forbid("cps", "templates cover every CP; use scope = \"local\" for chosen CPs");
        forbid("symmetric", "use scope = \"coupled\"");
        forbid("align", "use scope = \"coupled\"");
        read_channels();
        if (info.scope == Scope::General && !channels.empty())
            r.fail(t, "a general requirement covers every channel; use scope = \"channel\" to name channels");
        if (info.scope == Scope::Channel && channels.empty()) r.fail(t, "a channel requirement needs 'channel' or 'channels'");
        Group each{TupleKind::EachCp, {}}, pairs{TupleKind::Consecutive, {}};
        for (const PlacedConstraint& c : cs) {
            bool any_bare = false, any_pos = false;
            for (const VarRef& v : c.text.vars) (v.bare ? any_bare : any_pos) |= true;
            for (const VarRef& v : c.text.vars) {
                if (!v.name.empty()) {
                    TextError e{v.offset, fmt::format("'{}.{}' names a CP, but a {} requirement is a template: use t and v "
                                                      "for each CP, or t0, v0, t1, v1 for a CP and the next one",
                                                      v.name, v.kind == VarKind::Time ? 't' : 'v', scope)};
                    fail_in(MIEN_ERROR_PARSE, r.origin, c, e);
                }
            }
            if (any_bare && any_pos) {
                TextError e{0, "mixes t/v (each CP) with t0/v1 (neighbouring CPs) in one constraint"};
                fail_in(MIEN_ERROR_PARSE, r.origin, c, e);
            }
            CompileContext ctx;
            ctx.fps = fps;
            ctx.resolve = [&](const VarRef& v, int& cp, std::string& msg) {
                if (v.bare) {
                    cp = 0;
                    return true;
                }
                if (v.position < 0 || v.position > 1) {
                    msg = fmt::format("{}{} refers to a CP that cannot exist: a template relates a CP (t0, v0) and the "
                                      "next one in its channel (t1, v1)",
                                      v.kind == VarKind::Time ? 't' : 'v', v.position);
                    return false;
                }
                cp = v.position;
                return true;
            };
            ctx.later = [](int a, int b) { return a == 1 && b == 0; };
            ConstraintPattern p;
            TextError e;
            if (!compile_constraint(c.text, ctx, p, e)) fail_in(MIEN_ERROR_PARSE, r.origin, c, e);
            (any_bare ? each : pairs).patterns.push_back(p);
        }
        for (Group* g : {&each, &pairs}) {
            if (g->patterns.empty()) continue;
            Template tmpl;
            tmpl.tuples = g->kind;
            tmpl.channels = channels;
            tmpl.time_range = during;
            tmpl.patterns = g->patterns;
            out.emplace_back(info, std::move(tmpl));
        }
    } else if (info.scope == Scope::Coupled) {
        forbid("expression", "it couples channels");
        forbid("cps", "coupled requirements pair the CPs of two channels by index");
        read_channels();
        if (channels.size() != 2)
            r.fail(t, fmt::format("a coupled requirement pairs exactly two channels (got {})", channels.size()));
        Template tmpl;
        tmpl.tuples = TupleKind::Paired;
        tmpl.channels = channels;
        tmpl.time_range = during;
        tmpl.align = align || symmetric;
        if (symmetric) {
            for (VarKind k : {VarKind::Time, VarKind::Value}) {
                ConstraintPattern p;
                p.kind = ConstraintKind::Difference;
                p.arity = 2;
                p.slots[0] = Slot{0, k};
                p.slots[1] = Slot{1, k};
                p.allowed = Interval::point(0);
                tmpl.patterns.push_back(p);
            }
        }
        for (const PlacedConstraint& c : cs) {
            CompileContext ctx;
            ctx.fps = fps;
            ctx.resolve = [&](const VarRef& v, int& cp, std::string& msg) {
                if (v.bare) {
                    msg = "a coupled requirement relates the j-th CPs of two channels: write t0/v0 (first channel), "
                          "t1/v1 (second) or CHANNEL.t / CHANNEL.v";
                    return false;
                }
                if (!v.name.empty()) {
                    for (size_t i = 0; i < 2; ++i) {
                        if (v.name == written[i] || v.name == model.channel(channels[i]).name) {
                            cp = static_cast<int>(i);
                            return true;
                        }
                    }
                    msg = fmt::format("'{}' is not one of the coupled channels ('{}', '{}')", v.name, written[0], written[1]);
                    return false;
                }
                if (v.position > 1) {
                    msg = fmt::format("{}{} refers to a CP that cannot exist: a coupled requirement pairs one CP of each "
                                      "channel (0 = '{}', 1 = '{}')",
                                      v.kind == VarKind::Time ? 't' : 'v', v.position, written[0], written[1]);
                    return false;
                }
                cp = v.position;
                return true;
            };
            ConstraintPattern p;
            TextError e;
            if (!compile_constraint(c.text, ctx, p, e)) fail_in(MIEN_ERROR_PARSE, r.origin, c, e);
            tmpl.patterns.push_back(p);
        }
        out.emplace_back(info, std::move(tmpl));
    } else if (info.scope == Scope::Expression) {
        forbid("channel", "an expression's CPs are named by the expression (R1.t, L2.v, ...)");
        forbid("channels", "an expression's CPs are named by the expression (R1.t, L2.v, ...)");
        forbid("during", "it holds for every action of the expression");
        forbid("cps", "an expression names its own CPs");
        forbid("symmetric", "use constraints on the expression's CPs");
        forbid("align", "use constraints on the expression's CPs");
        const toml::node* en = t.get("expression");
        if (!en) r.fail(t, "an expression requirement needs 'expression' (the name of a loaded expression)");
        std::string name = r.string(*en, "expression");
        auto it = state.expressions.find(name);
        if (it == state.expressions.end()) {
            std::string list;
            for (const auto& [n, d] : state.expressions) list += (list.empty() ? "" : ", ") + n;
            r.fail(*en, fmt::format("unknown expression '{}' ({})", name,
                                    list.empty() ? "no expressions are loaded; load them first" : "loaded: " + list),
                   MIEN_ERROR_NOT_FOUND);
        }
        // Validate the names now; compiled per action.
        for (const PlacedConstraint& c : cs) {
            std::vector<double> neutrals(static_cast<size_t>(it->second.cp_count()), 0.0);
            expression_patterns(it->second, {c}, fps, 1.0, neutrals, r.origin);
        }
        ExpressionRule rule;
        rule.info = info;
        rule.expression = name;
        rule.constraints = cs;
        loaded.rules.push_back(std::move(rule));
        size_t rule_index = loaded.rules.size() - 1;
        for (ExpressionAction& a : state.actions) {
            if (a.expression != name) continue;
            const ExpressionRule& ru = loaded.rules[rule_index];
            std::vector<double> neutrals;
            for (CpId cp : a.cps) neutrals.push_back(model.channel(model.cp(cp).channel).neutral);
            Template tmpl;
            tmpl.tuples = TupleKind::Fixed;
            tmpl.cps = a.cps;
            tmpl.patterns = expression_patterns(it->second, ru.constraints, fps, a.intensity, neutrals, r.origin);
            RequirementId id = model.add_requirement(ru.info, tmpl);
            a.rule_requirements.push_back({loaded.origin, rule_index, id});
        }
        return;
    } else {  // Local
        forbid("channel", "name the CPs in 'cps'");
        forbid("channels", "name the CPs in 'cps'");
        forbid("during", "it holds for the CPs named in 'cps'");
        forbid("expression", "use scope = \"expression\"");
        forbid("symmetric", "use scope = \"coupled\"");
        forbid("align", "use scope = \"coupled\"");
        const toml::node* cn = t.get("cps");
        if (!cn || !cn->is_table() || cn->as_table()->empty())
            r.fail(cn ? *cn : static_cast<const toml::node&>(t),
                   "a local requirement needs 'cps', a table of NAME = \"channel@time\", e.g. { A = \"jawOpen@2s\" }");
        const size_t local_index = loaded.local_cps.size();
        const LocalBinding* bind =
            bindings && local_index < bindings->size() ? &(*bindings)[local_index] : nullptr;
        if (bind && bind->gone) {  // restoring: its CPs had been deleted; keep the slot as removed
            loaded.local_cps.emplace_back();
            loaded.requirements.push_back(-1);
            return;
        }
        const bool use_saved = bind && bind->cps.size() == cn->as_table()->size();
        std::vector<std::string> names;
        std::vector<CpId> cps;
        for (auto&& [k, v] : *cn->as_table()) {
            std::string ref = r.string(v, "cps");
            size_t atp = ref.rfind('@');
            if (atp == std::string::npos || atp == 0 || atp + 1 == ref.size())
                r.fail(v, fmt::format("'{}' is not a CP reference: write \"channel@time\", e.g. \"jawOpen@2s\" or \"jawOpen@48\"", ref));
            std::string chname = ref.substr(0, atp);
            TextError err;
            auto q = parse_quantity(ref.substr(atp + 1), err);
            if (!q || (q->has_unit() && q->dim != 1) || std::isinf(q->x)) {
                Pos p = pos_of(v);
                r.fail(Pos{p.line, p.column + 2 + static_cast<int>(atp + (q ? 0 : err.offset))},
                       q ? std::string("the time of a CP must be a finite time (s, ms, f)") : err.message);
            }
            ChannelId ch = resolve_channel(model, state, r, v, chname);
            CpId id = -1;
            std::string why;
            if (use_saved) {
                CpId saved = bind->cps[names.size()];
                if (model.valid_cp(saved) && model.cp(saved).channel == ch) id = saved;
            }
            if (id < 0) check_cp_channel_time(model, ch, frame_of(*q, fps, state.time_origin), id, why);
            if (id < 0) r.fail(v, "constraint on a CP that does not exist: " + why, MIEN_ERROR_NOT_FOUND);
            if (std::find(cps.begin(), cps.end(), id) != cps.end())
                r.fail(v, fmt::format("'{}' names the same CP as another entry", k.str()));
            names.emplace_back(k.str());
            cps.push_back(id);
        }
        Template tmpl;
        tmpl.tuples = TupleKind::Fixed;
        tmpl.cps = cps;
        for (const PlacedConstraint& c : cs) {
            CompileContext ctx;
            ctx.fps = fps;
            ctx.resolve = [&](const VarRef& v, int& cp, std::string& msg) {
                if (v.name.empty()) {
                    msg = "a local requirement names its CPs: write NAME.t or NAME.v with a NAME from 'cps'";
                    return false;
                }
                auto f = std::find(names.begin(), names.end(), v.name);
                if (f == names.end()) {
                    std::string list;
                    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
                    msg = fmt::format("'{}' is not a CP of this requirement (cps: {})", v.name, list);
                    return false;
                }
                cp = static_cast<int>(f - names.begin());
                return true;
            };
            ctx.later = [&](int a, int b) {
                return model.cp(cps[a]).channel == model.cp(cps[b]).channel && model.cp_time(cps[a]) > model.cp_time(cps[b]);
            };
            ConstraintPattern p;
            TextError e;
            if (!compile_constraint(c.text, ctx, p, e)) fail_in(MIEN_ERROR_PARSE, r.origin, c, e);
            tmpl.patterns.push_back(p);
        }
        loaded.local_cps.push_back(cps);
        out.emplace_back(info, std::move(tmpl));
    }
    for (auto& [i, tm] : out) loaded.requirements.push_back(model.add_requirement(i, std::move(tm)));
}

// [profile.<channel>] tables: min, neutral and max replace the channel's own (its slider range
// and rest) for copy and paste; a key left out keeps the channel's.
void load_profiles(const Model& model, const RequirementsState& state, LoadedText& loaded, const Reader& r,
                   const toml::node& n) {
    const toml::table* t = n.as_table();
    if (!t) r.fail(n, "'profile' must be a table: write each channel's under a [profile.<channel>] header");
    for (auto&& [key, node] : *t) {
        const std::string name(key.str());
        const toml::table* p = node.as_table();
        if (!p) r.fail(node, fmt::format("profile '{}' must be a table of min, neutral and max", name));
        r.check_keys(*p, {"min", "neutral", "max"}, "a profile");
        if (p->empty()) r.fail(pos_of(key), fmt::format("profile '{}' sets none of min, neutral and max", name));
        ChannelId c = -1;
        std::string why;
        if (!state.rig.resolve(model, name, c, why)) r.fail(pos_of(key), why, MIEN_ERROR_NOT_FOUND);
        const Channel& ch = model.channel(c);
        ChannelProfile prof{ch.value_min, ch.neutral, ch.value_max};
        if (const toml::node* x = p->get("min")) prof.min = r.number(*x, "min");
        if (const toml::node* x = p->get("neutral")) prof.neutral = r.number(*x, "neutral");
        if (const toml::node* x = p->get("max")) prof.max = r.number(*x, "max");
        if (!(prof.min <= prof.neutral && prof.neutral <= prof.max && prof.min < prof.max))
            r.fail(pos_of(key), fmt::format("profile '{}' needs min <= neutral <= max and min < max (min {:g}, neutral "
                                            "{:g}, max {:g})",
                                            name, prof.min, prof.neutral, prof.max));
        if (prof.min < ch.value_min || prof.max > ch.value_max)
            r.fail(pos_of(key), fmt::format("profile '{}' [{:g}, {:g}] reaches outside channel '{}' [{:g}, {:g}]", name,
                                            prof.min, prof.max, ch.name, ch.value_min, ch.value_max));
        for (const auto& other : loaded.profiles)
            if (other.channel == c)
                r.fail(pos_of(key), fmt::format("channel '{}' has a profile already (line {})", ch.name, other.line));
        loaded.profiles.push_back({c, prof, pos_of(key).line});
    }
}

}  // namespace

void unload_requirements(Model& model, RequirementsState& state, const std::string& origin) {
    auto it = std::find_if(state.texts.begin(), state.texts.end(), [&](const LoadedText& t) { return t.origin == origin; });
    if (it == state.texts.end()) return;
    for (RequirementId id : it->requirements)
        if (id >= 0 && model.valid_requirement(id)) model.remove_requirement(id);
    for (ExpressionAction& a : state.actions) {
        for (auto& rr : a.rule_requirements)
            if (rr.origin == origin && model.valid_requirement(rr.requirement)) model.remove_requirement(rr.requirement);
        std::erase_if(a.rule_requirements, [&](const auto& rr) { return rr.origin == origin; });
    }
    state.texts.erase(it);
}

void load_requirements(Model& model, RequirementsState& state, const std::string& text, const std::string& origin,
                       const std::vector<LocalBinding>* locals) {
    Reader r{origin};
    toml::table doc = r.parse(text);
    r.check_keys(doc, {"set", "source", "description", "max_gap", "profile", "requirement"}, "a requirement file");
    std::string file_set = "default";
    if (auto s = r.opt_string(doc, "set")) file_set = *s;
    if (file_set.empty()) r.fail(*doc.get("set"), "the set name must not be empty");
    Source file_source = Source::Animator;
    if (const toml::node* n = doc.get("source")) file_source = source_from(r, *n);
    const toml::node* reqs = doc.get("requirement");
    if (reqs && !reqs->is_array_of_tables())
        r.fail(*reqs, "'requirement' must be an array of tables: write each one under a [[requirement]] header");

    unload_requirements(model, state, origin);  // reloading replaces
    LoadedText loaded;
    loaded.origin = origin;
    loaded.text = text;
    if (const toml::node* n = doc.get("max_gap")) {
        const double frames = r.time(*n, "max_gap").in_frames(model.options().fps);
        if (!(frames > 0)) r.fail(*n, "'max_gap' must be a positive time, such as \"100ms\"");
        loaded.max_gap = frames;
        loaded.max_gap_line = pos_of(*n).line;
    }
    if (const toml::node* n = doc.get("profile")) load_profiles(model, state, loaded, r, *n);
    if (reqs) {
        const toml::array& a = *reqs->as_array();
        if (a.size() > kMaxRequirements) r.fail(*reqs, "too many requirements in one file");
        std::set<std::pair<std::string, std::string>> seen;
        for (size_t i = 0; i < a.size(); ++i) {
            const toml::table& t = *a[i].as_table();
            if (auto n = t.get("name"); n && n->is_string()) {
                std::string set = file_set;
                if (auto s = t.get("set"); s && s->is_string()) set = std::string(s->as_string()->get());
                if (!seen.emplace(set, std::string(n->as_string()->get())).second)
                    r.fail(*n, fmt::format("duplicate requirement name '{}' in set '{}'", n->as_string()->get(), set));
            }
            load_one_requirement(model, state, loaded, r, t, file_set, file_source, i, locals);
        }
    }
    state.texts.push_back(std::move(loaded));
}

// ---- expressions ---------------------------------------------------------------------------

int ExpressionDef::cp_count() const {
    int n = 0;
    for (const auto& c : channels) n += static_cast<int>(c.times.size());
    return n;
}

int ExpressionDef::find_cp(const std::string& ref) const {
    int base = 0;
    for (const auto& c : channels) {
        int count = static_cast<int>(c.times.size());
        if (ref == c.alias && count == 1) return base;
        if (ref.size() > c.alias.size() && ref.compare(0, c.alias.size(), c.alias) == 0) {
            std::string digits = ref.substr(c.alias.size());
            if (digits.size() <= 4 && std::all_of(digits.begin(), digits.end(), [](char d) { return std::isdigit(static_cast<unsigned char>(d)); }) &&
                digits[0] != '0') {
                int j = std::stoi(digits);
                if (j >= 1 && j <= count) return base + j - 1;
            }
        }
        base += count;
    }
    return -1;
}

int ExpressionDef::channel_of(int cp) const {
    int base = 0;
    for (size_t i = 0; i < channels.size(); ++i) {
        int count = static_cast<int>(channels[i].times.size());
        if (cp < base + count) return static_cast<int>(i);
        base += count;
    }
    return -1;
}

int ExpressionDef::index_in_channel(int cp) const {
    int base = 0;
    for (const auto& c : channels) {
        int count = static_cast<int>(c.times.size());
        if (cp < base + count) return cp - base;
        base += count;
    }
    return -1;
}

std::string ExpressionDef::cp_name(int cp) const {
    int ch = channel_of(cp);
    if (ch < 0) return "?";
    return channels[ch].alias + std::to_string(index_in_channel(cp) + 1);
}

std::vector<ConstraintPattern> expression_patterns(const ExpressionDef& def, const std::vector<PlacedConstraint>& cs,
                                                   double fps, double intensity, const std::vector<double>& neutrals,
                                                   const std::string& origin) {
    std::vector<ConstraintPattern> out;
    for (const PlacedConstraint& c : cs) {
        CompileContext ctx;
        ctx.fps = fps;
        ctx.scale = intensity;
        ctx.neutral = [&](int cp) { return cp >= 0 && static_cast<size_t>(cp) < neutrals.size() ? neutrals[cp] : 0.0; };
        ctx.resolve = [&](const VarRef& v, int& cp, std::string& msg) {
            if (v.name.empty()) {
                msg = fmt::format("an expression names its CPs: write e.g. {}1.t or {}1.v", def.channels[0].alias,
                                  def.channels[0].alias);
                return false;
            }
            cp = def.find_cp(v.name);
            if (cp < 0) {
                std::string list;
                for (const auto& ch : def.channels)
                    list += fmt::format("{}{}1..{}{}", list.empty() ? "" : ", ", ch.alias, ch.alias, ch.times.size());
                msg = fmt::format("constraint on a CP that cannot exist: expression '{}' has no CP '{}' (its CPs: {})",
                                  def.name, v.name, list);
                return false;
            }
            return true;
        };
        ctx.later = [&](int a, int b) {
            return def.channel_of(a) == def.channel_of(b) && def.index_in_channel(a) > def.index_in_channel(b);
        };
        ConstraintPattern p;
        TextError e;
        if (!compile_constraint(c.text, ctx, p, e)) fail_in(MIEN_ERROR_PARSE, origin, c, e);
        out.push_back(p);
    }
    if (def.snapshot) {
        for (int i = 1; i < def.cp_count(); ++i) {
            ConstraintPattern p;
            p.kind = ConstraintKind::Difference;
            p.arity = 2;
            p.slots[0] = Slot{static_cast<uint8_t>(i), VarKind::Time};
            p.slots[1] = Slot{0, VarKind::Time};
            p.allowed = Interval::point(0);
            out.push_back(p);
        }
    }
    return out;
}

ExpressionDef parse_expression(const std::string& text, const std::string& origin) {
    Reader r{origin};
    toml::table doc = r.parse(text);
    r.check_keys(doc, {"name", "description", "references", "snapshot", "span", "set", "source", "constraint",
                       "constraints", "cps"},
                 "an expression file");
    ExpressionDef def;
    def.origin = origin;
    def.text = text;
    const toml::node* nn = doc.get("name");
    if (!nn) r.fail(Pos{1, 1}, "an expression needs a 'name'");
    def.name = r.string(*nn, "name");
    if (def.name.empty()) r.fail(*nn, "the name must not be empty");
    def.line = pos_of(*nn).line;
    def.description = r.opt_string(doc, "description").value_or("");
    if (const toml::node* n = doc.get("references")) {
        const toml::array* a = n->as_array();
        if (!a) r.fail(*n, "'references' must be an array of strings");
        for (const toml::node& e : *a) def.references.push_back(r.string(e, "references"));
    }
    if (const toml::node* n = doc.get("snapshot")) def.snapshot = r.boolean(*n, "snapshot");
    if (auto s = r.opt_string(doc, "set")) def.set = *s;
    if (def.set.empty()) r.fail(*doc.get("set"), "the set name must not be empty");
    if (const toml::node* n = doc.get("source")) def.source = source_from(r, *n);
    def.span = def.snapshot ? Quantity{0, Unit::Frames, 1} : Quantity{10, Unit::Seconds, 1};
    if (const toml::node* n = doc.get("span")) {
        def.span = r.time(*n, "span");
        if (def.span.x < 0) r.fail(*n, "'span' must not be negative");
    }
    const toml::node* cn = doc.get("cps");
    if (!cn || !cn->is_table() || cn->as_table()->empty())
        r.fail(cn ? pos_of(*cn) : Pos{1, 1}, "an expression needs CPs: one [cps.NAME] table per channel");
    int total = 0;
    for (auto&& [k, v] : *cn->as_table()) {
        ExpressionChannel ch;
        ch.alias = std::string(k.str());
        ch.line = pos_of(k).line;
        bool good_alias = !ch.alias.empty() && std::isalpha(static_cast<unsigned char>(ch.alias[0])) &&
                          !std::isdigit(static_cast<unsigned char>(ch.alias.back())) &&
                          std::all_of(ch.alias.begin(), ch.alias.end(), [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; });
        if (!good_alias)
            r.fail(pos_of(k), fmt::format("'{}' cannot name CPs: use letters, digits and '_', starting with a letter and "
                                          "not ending in a digit (CPs are NAME1, NAME2, ...)", ch.alias));
        const toml::table* t = v.as_table();
        if (!t) r.fail(v, fmt::format("cps.{} must be a table with 'channel', 'times' and 'values'", ch.alias));
        r.check_keys(*t, {"channel", "times", "values", "time", "value", "range"}, "a cps table");
        const toml::node* c = t->get("channel");
        if (!c) r.fail(*t, fmt::format("cps.{} needs a 'channel' (an ARKit name such as \"mouthSmileLeft\")", ch.alias));
        ch.channel = r.string(*c, "channel");
        ch.channel_line = pos_of(*c).line;
        ch.channel_column = pos_of(*c).column;
        for (const auto& other : def.channels)
            if (other.channel == ch.channel) r.fail(*c, fmt::format("channel '{}' is used twice", ch.channel));
        auto list = [&](const char* many, const char* one) -> std::vector<const toml::node*> {
            std::vector<const toml::node*> nodes;
            const toml::node* m = t->get(many);
            const toml::node* o = t->get(one);
            if (m && o) r.fail(*o, fmt::format("give '{}' or '{}', not both", many, one));
            if (m) {
                const toml::array* a = m->as_array();
                if (!a || a->empty()) r.fail(*m, fmt::format("'{}' must be a non-empty array", many));
                for (const toml::node& e : *a) nodes.push_back(&e);
            } else if (o) {
                nodes.push_back(o);
            }
            return nodes;
        };
        auto times = list("times", "time");
        auto values = list("values", "value");
        if (values.empty()) r.fail(*t, fmt::format("cps.{} needs 'values' (the default action's values)", ch.alias));
        if (times.empty() && !def.snapshot)
            r.fail(*t, fmt::format("cps.{} needs 'times' (the default action's times from the start)", ch.alias));
        if (!times.empty() && times.size() != values.size())
            r.fail(*t, fmt::format("cps.{} has {} times but {} values", ch.alias, times.size(), values.size()));
        if (def.snapshot && values.size() != 1)
            r.fail(*t, fmt::format("a snapshot has one CP per channel; cps.{} has {}", ch.alias, values.size()));
        // Frames and seconds in one channel would order its CPs differently at different frame
        // rates; time 0 is the same in both.
        std::optional<bool> channel_in_seconds;  // from its first time that is not 0
        for (size_t i = 0; i < values.size(); ++i) {
            Quantity q = times.empty() ? Quantity{0, Unit::Frames, 1} : r.time(*times[i], "times");
            if (def.snapshot && q.x != 0) r.fail(*times[i], "every CP of a snapshot is at time 0");
            if (q.x < 0) r.fail(*times[i], "times are counted from the start of the action and must not be negative");
            if (q.x != 0) {
                if (!channel_in_seconds) channel_in_seconds = q.in_seconds();
                if (*channel_in_seconds != q.in_seconds())
                    r.fail(*times[i], fmt::format("cps.{} mixes frames and seconds in its 'times': give them all in "
                                                  "seconds (\"120ms\", \"2s\") or all in frames (5, \"5f\")",
                                                  ch.alias));
            }
            if (i > 0 && !(q.in_frames(1000.0) > ch.times.back().in_frames(1000.0)))
                r.fail(*times[i], "times must increase along a channel");
            ch.times.push_back(q);
            ch.values.push_back(r.number(*values[i], "values"));
        }
        if (const toml::node* rg = t->get("range")) {
            const toml::array* a = rg->as_array();
            if (!a || a->size() != 2) r.fail(*rg, "'range' must be [min, max]");
            ch.value_min = r.number((*a)[0], "range");
            ch.value_max = r.number((*a)[1], "range");
            if (ch.value_min > ch.value_max) r.fail(*rg, "reversed interval in 'range'");
        }
        for (size_t i = 0; i < ch.values.size(); ++i)
            if (ch.values[i] < ch.value_min || ch.values[i] > ch.value_max)
                r.fail(*values[i], fmt::format("value {} is outside the channel's range [{}, {}]", ch.values[i],
                                               ch.value_min, ch.value_max));
        total += static_cast<int>(ch.times.size());
        if (static_cast<size_t>(total) > kMaxCpsPerExpression) r.fail(*t, "too many CPs in one expression");
        def.channels.push_back(std::move(ch));
    }
    // Aliases must not shadow each other's CP names (A1 vs. A + "1"...): checked by find_cp on every name.
    for (int cp = 0; cp < total; ++cp)
        if (def.find_cp(def.cp_name(cp)) != cp)
            r.fail(Pos{def.channels[def.channel_of(cp)].line, 1},
                   fmt::format("CP name '{}' is ambiguous between channels; rename a cps table", def.cp_name(cp)));
    def.constraints = r.constraints(doc);
    // Names are checked now (at an arbitrary rate; units are converted per model).
    std::vector<double> neutrals(static_cast<size_t>(total), 0.0);
    expression_patterns(def, def.constraints, 30.0, 1.0, neutrals, origin);
    return def;
}

namespace {

struct Scratch {
    Model model;
    std::vector<CpId> cps;  // flattened order
    // requirement id -> the constraint text it came from, with its file (null: builtin)
    std::vector<std::pair<const PlacedConstraint*, const std::string*>> constraint_of;
};

Scratch build_scratch(const ExpressionDef& def, const ModelOptions& options, double intensity,
                      const std::vector<ExtraConstraints>& extra) {
    ModelOptions o = options;
    o.value_step = options.value_step / intensity;
    o.time_min = 0;
    // A snapshot has span 0; the domain needs some room (its CPs are all fixed at the start).
    o.time_max = std::max(options.time_step, def.span.in_frames(options.fps));
    o.min_gap = options.min_gap;
    Scratch s{Model(o), {}, {}};
    for (const ExpressionChannel& ch : def.channels) {
        ChannelId c = s.model.add_channel(ch.alias, ch.value_min, ch.value_max, ch.value_min);
        std::vector<double> times, values;
        for (size_t i = 0; i < ch.times.size(); ++i) {
            double t = ch.times[i].in_frames(options.fps);
            // Snap preferred times onto the grid, keeping them increasing.
            t = s.model.grid(VarKind::Time).value(s.model.grid(VarKind::Time).nearest_index(t));
            if (!times.empty() && t <= times.back()) t = times.back() + options.time_step;
            times.push_back(std::min(t, o.time_max));
            values.push_back(ch.values[i]);
        }
        // Keep times strictly increasing even when clamped at the span (the solver moves them).
        for (size_t i = times.size(); i-- > 1;)
            if (times[i - 1] >= times[i]) times[i - 1] = times[i] - options.time_step;
        auto ids = s.model.set_cps(c, times, values);
        s.cps.insert(s.cps.end(), ids.begin(), ids.end());
    }
    // The start: the CP with the earliest preferred time is at 0.
    int start = 0;
    for (int i = 1; i < static_cast<int>(s.cps.size()); ++i)
        if (s.model.cp_time(s.cps[i]) < s.model.cp_time(s.cps[start])) start = i;
    RequirementInfo info;
    info.name = "start";
    info.scope = Scope::Expression;
    Template st;
    st.tuples = TupleKind::Fixed;
    st.cps = {s.cps[start]};
    ConstraintPattern p;
    p.kind = ConstraintKind::Range;
    p.arity = 1;
    p.slots[0] = Slot{0, VarKind::Time};
    p.allowed = Interval::point(0);
    st.patterns = {p};
    RequirementId sid = s.model.add_requirement(info, st);
    s.constraint_of.resize(static_cast<size_t>(sid) + 1, {nullptr, nullptr});
    std::vector<double> neutrals(s.cps.size(), 0.0);
    auto add = [&](const PlacedConstraint& c, const std::string& origin) {
        Template t;
        t.tuples = TupleKind::Fixed;
        t.cps = s.cps;
        t.patterns = expression_patterns(def, {c}, options.fps, 1.0, neutrals, origin);
        info.name = c.text.text;
        RequirementId id = s.model.add_requirement(info, t);
        s.constraint_of.resize(static_cast<size_t>(id) + 1, {nullptr, nullptr});
        s.constraint_of[static_cast<size_t>(id)] = {&c, &origin};
    };
    for (const PlacedConstraint& c : def.constraints) add(c, def.origin);
    for (const ExtraConstraints& e : extra)
        for (const PlacedConstraint& c : *e.constraints) add(c, *e.origin);
    if (def.snapshot) {
        Template t;
        t.tuples = TupleKind::Fixed;
        t.cps = s.cps;
        t.patterns = expression_patterns(def, {}, options.fps, 1.0, neutrals, def.origin);
        if (!t.patterns.empty()) s.model.add_requirement(info, t);
    }
    return s;
}

[[noreturn]] void no_solution(const ExpressionDef& def, const Scratch& s, ConstraintId failed, const char* what) {
    if (failed != kNoConstraint && failed < s.model.constraint_count()) {
        RequirementId rq = s.model.constraint(failed).requirement;
        if (rq >= 0 && static_cast<size_t>(rq) < s.constraint_of.size() && s.constraint_of[rq].first) {
            const PlacedConstraint& c = *s.constraint_of[rq].first;
            fail_at(MIEN_ERROR_PARSE, *s.constraint_of[rq].second, c.line, c.column,
                    fmt::format("expression '{}' has no solution{}: \"{}\" cannot hold together with the other "
                                "constraints, the CP order and the span",
                                def.name, what, c.text.text));
        }
    }
    fail_at(MIEN_ERROR_PARSE, def.origin, def.line, 1,
            fmt::format("expression '{}' has no solution{} (its constraints, the CP order and the span of {} frames "
                        "cannot all hold)",
                        def.name, what, s.model.options().time_max));
}

}  // namespace

ActionSolution solve_expression(const ExpressionDef& def, const ModelOptions& options, Choice choice, uint64_t seed,
                                double intensity, const std::vector<ExtraConstraints>& extra) {
    Scratch s = build_scratch(def, options, intensity, extra);
    const Model& m = s.model;
    DomainStore store(m, DomainStore::Default::Base);
    Propagator prop(m);
    for (ConstraintId c = 0; c < m.constraint_count(); ++c)
        if (m.core(c).alive()) prop.enqueue(c);
    ConstraintId failed = prop.run(store);
    std::string at = fmt::format(" at {:g} fps", options.fps);
    if (failed != kNoConstraint) no_solution(def, s, failed, at.c_str());
    SolveRequest req;
    req.choice = choice;
    req.seed = seed;
    req.budget = options.search_budget;
    std::vector<int> order(s.cps.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return m.cp_time(s.cps[a]) < m.cp_time(s.cps[b]); });
    for (int i : order) {
        const ControlPoint& cp = m.cp(s.cps[i]);
        for (VarId v : {cp.time_var, cp.value_var}) {
            req.order.push_back(v);
            req.preferred.push_back(m.grid_of(v).nearest_index(m.var(v).exact));
        }
    }
    SolveResult res = find_solution(m, store, prop, req);
    if (res.status == SolveStatus::GaveUp)
        throw Error(MIEN_ERROR_GAVE_UP, format_position(def.origin, def.line, 1) +
                                            fmt::format(": expression '{}': the search gave up after {} nodes", def.name, res.nodes));
    if (res.status != SolveStatus::Solved) no_solution(def, s, res.failed, at.c_str());
    ActionSolution out;
    for (CpId id : s.cps) {
        const ControlPoint& cp = m.cp(id);
        out.times.push_back(m.grid_of(cp.time_var).value(store.lo(cp.time_var)));
        out.values.push_back(m.grid_of(cp.value_var).value(store.lo(cp.value_var)));
    }
    return out;
}

void prepare_expression(const ModelOptions& options, ExpressionDef& def) {
    solve_expression(def, options, Choice::Default, 0, 1.0, {});
    Scratch s = build_scratch(def, options, 1.0, {});
    DomainStore store(s.model, DomainStore::Default::Base);
    Propagator prop(s.model);
    for (ConstraintId c = 0; c < s.model.constraint_count(); ++c)
        if (s.model.core(c).alive()) prop.enqueue(c);
    prop.run(store);
    def.duration_min = 0;
    def.duration_max = 0;
    for (CpId id : s.cps) {
        Interval t = store.interval(s.model.cp(id).time_var);
        def.duration_min = std::max(def.duration_min, t.lo);
        def.duration_max = std::max(def.duration_max, t.hi);
    }
}

std::vector<ChannelId> resolve_expression_channels(const Model& model, const RequirementsState& state,
                                                   const ExpressionDef& def) {
    std::vector<ChannelId> out;
    for (const ExpressionChannel& ch : def.channels) {
        ChannelId c = -1;
        std::string why;
        if (!state.rig.resolve(model, ch.channel, c, why))
            fail_at(MIEN_ERROR_NOT_FOUND, def.origin, ch.channel_line > 0 ? ch.channel_line : ch.line,
                    ch.channel_column > 0 ? ch.channel_column : 1, fmt::format("expression '{}': {}", def.name, why));
        out.push_back(c);
    }
    return out;
}

namespace {

void add_action_requirements(Model& model, RequirementsState& state, const ExpressionDef& def, ExpressionAction& a) {
    std::vector<double> neutrals;
    for (CpId cp : a.cps) neutrals.push_back(model.channel(model.cp(cp).channel).neutral);
    RequirementInfo info;
    info.name = fmt::format("{} #{}", def.name, a.id);
    info.set = def.set;
    info.source = def.source;
    info.scope = Scope::Expression;
    info.origin = def.origin;
    info.line = def.line;
    info.column = 1;
    info.description = def.description;
    Template t;
    t.tuples = TupleKind::Fixed;
    t.cps = a.cps;
    t.patterns = expression_patterns(def, def.constraints, model.options().fps, a.intensity, neutrals, def.origin);
    if (!t.patterns.empty()) a.requirement = model.add_requirement(info, t);
    for (const LoadedText& lt : state.texts) {
        for (size_t i = 0; i < lt.rules.size(); ++i) {
            const ExpressionRule& ru = lt.rules[i];
            if (ru.expression != def.name) continue;
            Template rt;
            rt.tuples = TupleKind::Fixed;
            rt.cps = a.cps;
            rt.patterns = expression_patterns(def, ru.constraints, model.options().fps, a.intensity, neutrals, lt.origin);
            RequirementId id = model.add_requirement(ru.info, rt);
            if (!ru.posed) model.set_posed(id, false);
            a.rule_requirements.push_back({lt.origin, i, id});
        }
    }
}

const ExpressionDef& find_expression(const RequirementsState& state, const std::string& name) {
    auto it = state.expressions.find(name);
    if (it == state.expressions.end()) {
        std::string list;
        for (const auto& [n, d] : state.expressions) list += (list.empty() ? "" : ", ") + n;
        fail(MIEN_ERROR_NOT_FOUND, fmt::format("unknown expression '{}' ({})", name,
                                               list.empty() ? "no expressions are loaded" : "loaded: " + list));
    }
    return it->second;
}

}  // namespace

int64_t insert_action(Model& model, RequirementsState& state, const std::string& expression, double start,
                      Choice choice, uint64_t seed, double intensity, BlockingPolicy policy, Conflict& conflict) {
    if (!std::isfinite(start)) fail(MIEN_ERROR_INVALID_ARGUMENT, "start must be finite");
    if (!std::isfinite(intensity) || intensity <= 0 || intensity > 4)
        fail(MIEN_ERROR_INVALID_ARGUMENT, "intensity must be in (0, 4]");
    if (choice != Choice::Default && choice != Choice::Random)
        fail(MIEN_ERROR_INVALID_ARGUMENT, "choice must be MIEN_CHOICE_DEFAULT or MIEN_CHOICE_RANDOM");
    const ExpressionDef& def = find_expression(state, expression);
    std::vector<ChannelId> channels = resolve_expression_channels(model, state, def);
    const Grid& tg = model.grid(VarKind::Time);
    double t0 = tg.value(tg.nearest_index(start));
    // The expression's own CSP, with the expression rules of loaded requirement files.
    std::vector<ExtraConstraints> extra;
    for (const LoadedText& lt : state.texts)
        for (const ExpressionRule& ru : lt.rules)
            if (ru.expression == def.name && ru.posed) extra.push_back({&ru.constraints, &lt.origin});
    ActionSolution sol = solve_expression(def, model.options(), choice, seed, intensity, extra);

    ExpressionAction a;
    a.id = state.next_action++;
    a.expression = def.name;
    a.start = t0;
    a.choice = static_cast<int32_t>(choice);
    a.seed = seed;
    a.intensity = intensity;
    // Existing CPs: an action's CP may reuse a CP that symmetric alignment inserted during this
    // very insertion; a collision with a CP that was there before is an error.
    std::set<CpId> before;
    for (ChannelId c : channels)
        for (CpId id : model.channel(c).cps) before.insert(id);
    const Grid& vg = model.grid(VarKind::Value);
    for (int i = 0; i < def.cp_count(); ++i) {
        ChannelId c = channels[def.channel_of(i)];
        const Channel& ch = model.channel(c);
        double t = t0 + sol.times[i];
        double v = ch.neutral + intensity * (sol.values[i] - ch.neutral);
        v = vg.value(vg.nearest_index(v));
        if (v < ch.value_min - 1e-9 || v > ch.value_max + 1e-9)
            fail(MIEN_ERROR_CONFLICT, fmt::format("expression '{}': {} would be {:g}, outside channel '{}' [{:g}, {:g}]",
                                                  def.name, def.cp_name(i), v, ch.name, ch.value_min, ch.value_max));
        CpId existing = -1;
        for (CpId id : ch.cps)
            if (std::fabs(model.cp_time(id) - t) < tg.step * 0.5) existing = id;
        if (existing >= 0) {
            if (before.count(existing))
                fail(MIEN_ERROR_CONFLICT, fmt::format("expression '{}': channel '{}' already has a key at frame {:g} "
                                                      "(where {} would go)",
                                                      def.name, ch.name, model.cp_time(existing), def.cp_name(i)));
            model.assign(model.cp(existing).value_var, vg.nearest_index(v));
            a.cps.push_back(existing);
        } else {
            a.cps.push_back(model.insert_cp(c, t, v));
        }
    }
    add_action_requirements(model, state, def, a);
    int64_t id = a.id;
    std::vector<CpId> set = a.cps;
    state.actions.push_back(std::move(a));
    // First keep the action as solved and repair around it; if the other requirements (speed
    // limits, symmetry, ...) rule that out, let the action's own CPs move too, within its
    // constraints (which are posed now).
    try {
        settle(model, set, policy, conflict);
    } catch (const Error& e) {
        if (e.status() != MIEN_ERROR_CONFLICT) throw;
        Conflict second;
        try {
            settle_around(model, set, policy, second);
        } catch (const Error& e2) {
            if (e2.status() != MIEN_ERROR_CONFLICT) throw;
            fail(MIEN_ERROR_CONFLICT, fmt::format("expression '{}' cannot be inserted at frame {:g}: {}", def.name, t0,
                                                  conflict.message));
        }
        conflict = Conflict{};
    }
    return id;
}

void bind_action(Model& model, RequirementsState& state, ExpressionAction action) {
    const ExpressionDef& def = find_expression(state, action.expression);
    if (static_cast<int>(action.cps.size()) != def.cp_count())
        fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("action of '{}' has {} CPs, the expression has {}", def.name,
                                                      action.cps.size(), def.cp_count()));
    if (!std::isfinite(action.intensity) || action.intensity <= 0 || action.intensity > 4)
        fail(MIEN_ERROR_INVALID_ARGUMENT, "intensity must be in (0, 4]");
    action.requirement = -1;
    action.rule_requirements.clear();
    if (action.id <= 0) action.id = state.next_action;
    if (state.find_action(action.id)) fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("action {} exists already", action.id));
    state.next_action = std::max(state.next_action, action.id + 1);
    add_action_requirements(model, state, def, action);
    state.actions.push_back(std::move(action));
}

void remove_action(Model& model, RequirementsState& state, int64_t id) {
    ExpressionAction* a = state.find_action(id);
    if (!a) fail(MIEN_ERROR_NOT_FOUND, fmt::format("no expression action {}", id));
    if (a->requirement >= 0 && model.valid_requirement(a->requirement)) model.remove_requirement(a->requirement);
    for (auto& rr : a->rule_requirements)
        if (model.valid_requirement(rr.requirement)) model.remove_requirement(rr.requirement);
    std::erase_if(state.actions, [&](const ExpressionAction& x) { return x.id == id; });
}

RequirementId add_local(Model& model, RequirementsState& state, const std::string& name, int32_t kind,
                        const std::vector<CpId>& cps, double lo, double hi) {
    if (std::isnan(lo) || std::isnan(hi)) fail(MIEN_ERROR_INVALID_ARGUMENT, "bounds must not be NaN");
    if (lo > hi) fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("reversed interval [{}, {}]", lo, hi));
    for (CpId c : cps)
        if (!model.valid_cp(c)) fail(MIEN_ERROR_NOT_FOUND, fmt::format("no CP {}", c));
    for (size_t i = 0; i < cps.size(); ++i)
        for (size_t j = 0; j < i; ++j)
            if (cps[i] == cps[j]) fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("CP {} is given twice", cps[i]));
    auto need = [&](size_t n) {
        if (cps.size() != n)
            fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("this kind of local constraint takes {} CPs, got {}", n, cps.size()));
    };
    auto pattern = [](ConstraintKind k, std::initializer_list<Slot> slots, Interval I) {
        ConstraintPattern p;
        p.kind = k;
        p.arity = static_cast<uint8_t>(slots.size());
        std::copy(slots.begin(), slots.end(), p.slots.begin());
        p.allowed = I;
        return p;
    };
    const Interval I{lo, hi};
    std::vector<ConstraintPattern> ps;
    using K = ConstraintKind;
    constexpr VarKind T = VarKind::Time, V = VarKind::Value;
    auto later = [&](size_t a, size_t b) { return model.cp_time(cps[a]) > model.cp_time(cps[b]); };
    switch (kind) {
        case MIEN_LOCAL_TIME_RANGE: need(1); ps.push_back(pattern(K::Range, {{0, T}}, I)); break;
        case MIEN_LOCAL_VALUE_RANGE: need(1); ps.push_back(pattern(K::Range, {{0, V}}, I)); break;
        case MIEN_LOCAL_TIME_DIFF: need(2); ps.push_back(pattern(K::Difference, {{1, T}, {0, T}}, I)); break;
        case MIEN_LOCAL_VALUE_DIFF: need(2); ps.push_back(pattern(K::Difference, {{1, V}, {0, V}}, I)); break;
        case MIEN_LOCAL_VALUE_RATIO: need(2); ps.push_back(pattern(K::Ratio, {{1, V}, {0, V}}, I)); break;
        case MIEN_LOCAL_DURATION_RATIO:
            need(4);
            if (!later(3, 2)) fail(MIEN_ERROR_INVALID_ARGUMENT, "the fourth CP must be later than the third (t3 - t2 > 0)");
            ps.push_back(pattern(K::Quotient, {{1, T}, {0, T}, {3, T}, {2, T}}, I));
            break;
        case MIEN_LOCAL_SPEED:
            need(2);
            if (!later(1, 0)) fail(MIEN_ERROR_INVALID_ARGUMENT, "the second CP must be later than the first (t1 - t0 > 0)");
            ps.push_back(pattern(K::Quotient, {{1, V}, {0, V}, {1, T}, {0, T}}, I));
            break;
        case MIEN_LOCAL_SAME_TIME:
            if (cps.size() < 2) fail(MIEN_ERROR_INVALID_ARGUMENT, "same-time takes at least 2 CPs");
            if (cps.size() > 255) fail(MIEN_ERROR_INVALID_ARGUMENT, "too many CPs");
            for (size_t i = 0; i < cps.size(); ++i)
                for (size_t j = 0; j < i; ++j)
                    if (model.cp(cps[i]).channel == model.cp(cps[j]).channel)
                        fail(MIEN_ERROR_INVALID_ARGUMENT, "two CPs of one channel cannot be at the same time");
            for (size_t i = 1; i < cps.size(); ++i)
                ps.push_back(pattern(K::Difference, {{static_cast<uint8_t>(i), T}, {0, T}}, Interval::point(0)));
            break;
        default: fail(MIEN_ERROR_INVALID_ARGUMENT, fmt::format("unknown local constraint kind {}", kind));
    }
    RequirementInfo info;
    info.name = name.empty() ? fmt::format("local {}", state.locals.size() + 1) : name;
    info.set = "local";
    info.source = Source::Animator;
    info.scope = Scope::Local;
    info.origin = "local";
    info.description = "one-time constraint on chosen CPs";
    Template t;
    t.tuples = TupleKind::Fixed;
    t.cps = cps;
    t.patterns = std::move(ps);
    RequirementId id = model.add_requirement(info, t);
    state.locals.push_back(LocalConstraint{id, info.name, kind, cps, lo, hi});
    return id;
}

// ---- state ------------------------------------------------------------------------------------

LoadedText* RequirementsState::find_text(const std::string& origin) {
    for (auto& t : texts)
        if (t.origin == origin) return &t;
    return nullptr;
}

std::optional<ChannelProfile> RequirementsState::file_profile(ChannelId channel) const {
    for (auto t = texts.rbegin(); t != texts.rend(); ++t)
        for (const auto& p : t->profiles)
            if (p.channel == channel) return p.profile;
    return std::nullopt;
}

ExpressionAction* RequirementsState::find_action(int64_t id) {
    for (auto& a : actions)
        if (a.id == id) return &a;
    return nullptr;
}

void RequirementsState::forget_requirement(RequirementId id) {
    // Keep the position (a reload of the text produces the same sequence; -1 = removed).
    for (auto& t : texts) std::replace(t.requirements.begin(), t.requirements.end(), id, RequirementId{-1});
    for (auto& a : actions) {
        if (a.requirement == id) a.requirement = -1;
        std::erase_if(a.rule_requirements, [&](const auto& rr) { return rr.requirement == id; });
    }
    std::erase_if(locals, [&](const LocalConstraint& l) { return l.requirement == id; });
}

std::shared_ptr<RequirementsState> make_requirements_state() { return std::make_shared<RequirementsState>(); }
std::shared_ptr<RequirementsState> copy_requirements_state(const RequirementsState& s) {
    return std::make_shared<RequirementsState>(s);
}

double frame_of(const Quantity& q, double fps, double origin) {
    const double frames = q.in_frames(fps);
    return q.in_seconds() && std::isfinite(frames) ? frames + origin : frames;
}

double cp_reference_tolerance(const ModelOptions& options) { return std::max(0.5, options.time_step * 0.5); }

}  // namespace mien

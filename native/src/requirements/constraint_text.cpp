#include "requirements/constraint_text.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <limits>
#include <cmath>
#include <map>

#include <fmt/format.h>

namespace mien {

namespace {

constexpr int kFree = 1 << 20;  // dimension of a plain number (adapts to its context)
constexpr size_t kMaxLength = 4096;
constexpr int kMaxDepth = 64;

bool ident_start(char c) { return std::isalpha(static_cast<unsigned char>(c)) || c == '_'; }
bool ident_char(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.'; }

struct ParseFailure {
    size_t offset;
    std::string message;
};

class Parser {
public:
    explicit Parser(const std::string& s, ConstraintText& out) : s_(s), out_(out) {}

    void statement() {
        skip();
        // Leading "a <= expr <= b" form?
        size_t start = pos_;
        bool double_sided = false;
        Quantity first;
        size_t first_at = 0;
        if (looks_like_bound_then_le()) {
            first = bound();
            first_at = bound_at_;
            skip();
            expect("<=", "expected '<=' after the lower bound");
            double_sided = true;
        } else {
            pos_ = start;
        }
        int32_t root = sum(0);
        (void)root;
        skip();
        if (double_sided) {
            out_.interval_offset = start;
            expect("<=", "expected '<= upper bound' (form: lo <= expression <= hi)");
            out_.lo = first;
            out_.lo_offset = first_at;
            out_.hi = bound();
            out_.hi_offset = bound_at_;
        } else if (match_word("in")) {
            skip();
            out_.interval_offset = pos_;
            expect("[", "expected '[' to start the interval (form: expression in [lo, hi])");
            out_.lo = bound();
            out_.lo_offset = bound_at_;
            skip();
            expect(",", "expected ',' between the interval's bounds");
            out_.hi = bound();
            out_.hi_offset = bound_at_;
            skip();
            expect("]", "expected ']' to close the interval");
        } else if (match(">=")) {
            out_.interval_offset = out_.hi_offset = pos_ - 2;
            out_.lo = bound();
            out_.lo_offset = bound_at_;
            out_.hi = Quantity{kInfinity, Unit::None, 0};
        } else if (match("<=")) {
            out_.interval_offset = out_.lo_offset = pos_ - 2;
            out_.lo = Quantity{-kInfinity, Unit::None, 0};
            out_.hi = bound();
            out_.hi_offset = bound_at_;
        } else if (match("==") || match("=")) {
            out_.interval_offset = pos_ - 1;
            out_.lo = bound();
            out_.hi = out_.lo;
            out_.lo_offset = out_.hi_offset = bound_at_;
        } else if (peek() == '>' || peek() == '<') {
            throw ParseFailure{pos_, "strict comparisons are not supported (intervals are closed): use >= or <="};
        } else if (pos_ >= s_.size()) {
            throw ParseFailure{pos_, "missing the allowed range: add 'in [lo, hi]', '>= lo', '<= hi' or '= x'"};
        } else {
            throw ParseFailure{pos_, fmt::format("unexpected '{}'", s_[pos_])};
        }
        skip();
        if (pos_ < s_.size()) throw ParseFailure{pos_, fmt::format("unexpected '{}' after the constraint", s_[pos_])};
        auto finite_or_inf = [](const Quantity& q) { return !std::isnan(q.x); };
        if (!finite_or_inf(out_.lo) || !finite_or_inf(out_.hi)) throw ParseFailure{out_.interval_offset, "NaN bound"};
    }

    Quantity lone_quantity() {
        skip();
        Quantity q = bound();
        skip();
        if (pos_ < s_.size()) throw ParseFailure{pos_, fmt::format("unexpected '{}' after the quantity", s_[pos_])};
        return q;
    }

private:
    static constexpr double kInfinity = std::numeric_limits<double>::infinity();

    char peek(size_t k = 0) const { return pos_ + k < s_.size() ? s_[pos_ + k] : '\0'; }
    void skip() {
        while (pos_ < s_.size() && (s_[pos_] == ' ' || s_[pos_] == '\t')) ++pos_;
    }
    bool match(const char* tok) {
        size_t n = std::char_traits<char>::length(tok);
        if (s_.compare(pos_, n, tok) == 0) {
            pos_ += n;
            return true;
        }
        return false;
    }
    bool match_word(const char* w) {
        size_t n = std::char_traits<char>::length(w);
        if (s_.compare(pos_, n, w) == 0 && !ident_char(peek(n))) {
            pos_ += n;
            return true;
        }
        return false;
    }
    void expect(const char* tok, const char* message) {
        skip();
        if (!match(tok)) throw ParseFailure{pos_, message};
    }

    // Is the text a bound followed by "<=" (the "lo <= expr <= hi" form)?
    bool looks_like_bound_then_le() {
        size_t save = pos_;
        bool ok = false;
        try {
            bound();
            skip();
            ok = s_.compare(pos_, 2, "<=") == 0;
        } catch (const ParseFailure&) {
            ok = false;
        }
        pos_ = save;
        return ok;
    }

    int32_t add(TextNode n) {
        if (out_.nodes.size() >= kMaxLength) throw ParseFailure{n.offset, "constraint too long"};
        out_.nodes.push_back(n);
        return static_cast<int32_t>(out_.nodes.size()) - 1;
    }

    int32_t sum(int depth) {
        int32_t left = term(depth);
        for (;;) {
            skip();
            size_t at = pos_;
            char c = peek();
            if (c != '+' && c != '-') return left;
            ++pos_;
            int32_t right = term(depth);
            TextNode n;
            n.kind = c == '+' ? TextNode::Add : TextNode::Sub;
            n.a = left, n.b = right, n.offset = at;
            left = add(n);
        }
    }
    int32_t term(int depth) {
        int32_t left = factor(depth);
        for (;;) {
            skip();
            size_t at = pos_;
            char c = peek();
            if (c != '*' && c != '/') return left;
            ++pos_;
            int32_t right = factor(depth);
            TextNode n;
            n.kind = c == '*' ? TextNode::Mul : TextNode::Div;
            n.a = left, n.b = right, n.offset = at;
            left = add(n);
        }
    }
    int32_t factor(int depth) {
        if (depth > kMaxDepth) throw ParseFailure{pos_, "expression nested too deeply"};
        skip();
        size_t at = pos_;
        char c = peek();
        if (c == '-') {
            ++pos_;
            int32_t child = factor(depth + 1);
            TextNode n;
            n.kind = TextNode::Neg, n.a = child, n.offset = at;
            return add(n);
        }
        if (c == '+') {
            ++pos_;
            return factor(depth + 1);
        }
        if (c == '(') {
            ++pos_;
            int32_t inner = sum(depth + 1);
            skip();
            if (!match(")")) throw ParseFailure{pos_, "expected ')'"};
            return inner;
        }
        if (std::isdigit(static_cast<unsigned char>(c)) || (c == '.' && std::isdigit(static_cast<unsigned char>(peek(1))))) {
            TextNode n;
            n.kind = TextNode::Number, n.q = number_with_unit(), n.offset = at;
            return add(n);
        }
        if (ident_start(c)) {
            size_t b = pos_;
            while (pos_ < s_.size() && ident_char(s_[pos_])) ++pos_;
            std::string word = s_.substr(b, pos_ - b);
            if (word == "inf") throw ParseFailure{at, "inf is only allowed as an interval bound"};
            VarRef ref;
            ref.offset = at;
            if (word == "t" || word == "v") {
                ref.bare = true;
                ref.kind = word == "t" ? VarKind::Time : VarKind::Value;
            } else if ((word[0] == 't' || word[0] == 'v') && word.size() <= 3 &&
                       std::all_of(word.begin() + 1, word.end(), [](char d) { return std::isdigit(static_cast<unsigned char>(d)); })) {
                ref.kind = word[0] == 't' ? VarKind::Time : VarKind::Value;
                ref.position = std::stoi(word.substr(1));
            } else {
                size_t dot = word.rfind('.');
                if (dot == std::string::npos || dot == 0 || dot + 2 != word.size() ||
                    (word[dot + 1] != 't' && word[dot + 1] != 'v')) {
                    throw ParseFailure{at, fmt::format("'{}' is not a variable: write NAME.t or NAME.v for the time "
                                                       "or value of a CP, or t, v, t0, v1, ... in templates", word)};
                }
                ref.name = word.substr(0, dot);
                ref.kind = word[dot + 1] == 't' ? VarKind::Time : VarKind::Value;
            }
            out_.vars.push_back(ref);
            TextNode n;
            n.kind = TextNode::Var, n.var = static_cast<int32_t>(out_.vars.size()) - 1, n.offset = at;
            return add(n);
        }
        if (c == '\0') throw ParseFailure{pos_, "unexpected end of the constraint"};
        throw ParseFailure{pos_, fmt::format("unexpected '{}'", c)};
    }

    double plain_number() {
        size_t b = pos_;
        while (std::isdigit(static_cast<unsigned char>(peek()))) ++pos_;
        if (peek() == '.') {
            ++pos_;
            while (std::isdigit(static_cast<unsigned char>(peek()))) ++pos_;
        }
        if ((peek() == 'e' || peek() == 'E') &&
            (std::isdigit(static_cast<unsigned char>(peek(1))) ||
             ((peek(1) == '-' || peek(1) == '+') && std::isdigit(static_cast<unsigned char>(peek(2)))))) {
            pos_ += 2;
            while (std::isdigit(static_cast<unsigned char>(peek()))) ++pos_;
        }
        double x = 0;
        auto r = std::from_chars(s_.data() + b, s_.data() + pos_, x);
        if (r.ec != std::errc() || r.ptr != s_.data() + pos_ || !std::isfinite(x))
            throw ParseFailure{b, fmt::format("bad number '{}'", s_.substr(b, pos_ - b))};
        return x;
    }

    // A unit word at pos_ (not consumed unless recognised).
    bool unit_word(Unit& unit) {
        static const std::pair<const char*, Unit> kUnits[] = {
            {"milliseconds", Unit::Milliseconds}, {"millisecond", Unit::Milliseconds}, {"ms", Unit::Milliseconds},
            {"seconds", Unit::Seconds}, {"second", Unit::Seconds}, {"sec", Unit::Seconds}, {"s", Unit::Seconds},
            {"frames", Unit::Frames}, {"frame", Unit::Frames}, {"fr", Unit::Frames}, {"f", Unit::Frames},
        };
        for (const auto& [w, u] : kUnits) {
            if (match_word(w)) {
                unit = u;
                return true;
            }
        }
        return false;
    }

    Quantity number_with_unit() {
        Quantity q;
        q.x = plain_number();
        size_t after = pos_;
        // "120ms", "2 s", "10/s", "10 per second"
        if (ident_start(peek())) {
            size_t b = pos_;
            Unit u;
            if (unit_word(u)) {
                q.unit = u, q.dim = 1;
                return q;
            }
            while (pos_ < s_.size() && ident_char(s_[pos_])) ++pos_;
            throw ParseFailure{b, fmt::format("unknown unit '{}' (times: s, ms, f; rates: /s, /ms, /f)",
                                              s_.substr(b, pos_ - b))};
        }
        skip();
        Unit u;
        if (peek() == '/') {
            size_t slash = pos_;
            ++pos_;
            skip();
            if (unit_word(u)) {
                q.unit = u, q.dim = -1;
                return q;
            }
            pos_ = slash;
            return q;
        }
        if (match_word("per")) {
            skip();
            if (!unit_word(u)) throw ParseFailure{pos_, "expected a time unit after 'per' (second, ms, frame)"};
            q.unit = u, q.dim = -1;
            return q;
        }
        if (unit_word(u)) {
            q.unit = u, q.dim = 1;
            return q;
        }
        // "2 fortnights": a word after a number that is not an operator keyword.
        if (ident_start(peek()) && s_.compare(pos_, 2, "in") != 0) {
            size_t b = pos_;
            while (pos_ < s_.size() && ident_char(s_[pos_])) ++pos_;
            throw ParseFailure{b, fmt::format("unknown unit '{}' (times: s, ms, f; rates: /s, /ms, /f)",
                                              s_.substr(b, pos_ - b))};
        }
        pos_ = after;
        return q;
    }

    // One bound of the interval; bound_at_ is where it starts.
    Quantity bound() {
        skip();
        size_t at = pos_;
        bound_at_ = at;
        bool negative = false;
        if (peek() == '-' || peek() == '+') {
            negative = peek() == '-';
            ++pos_;
            skip();
        }
        Quantity q;
        if (match_word("inf") || match_word("infinity")) {
            q.x = kInfinity;
        } else if (std::isdigit(static_cast<unsigned char>(peek())) ||
                   (peek() == '.' && std::isdigit(static_cast<unsigned char>(peek(1))))) {
            q = number_with_unit();
        } else {
            throw ParseFailure{at, "expected a number (with an optional unit) or inf as a bound"};
        }
        if (negative) q.x = -q.x;
        return q;
    }

    const std::string& s_;
    ConstraintText& out_;
    size_t pos_ = 0;
    size_t bound_at_ = 0;  // where the last bound() began
};

double frames_per_unit(Unit u, double fps) {
    switch (u) {
        case Unit::Seconds: return fps;
        case Unit::Milliseconds: return fps / 1000.0;
        case Unit::Frames:
        case Unit::None: return 1.0;
    }
    return 1.0;
}

const char* dim_name(int dim) {
    switch (dim) {
        case 0: return "a value";
        case 1: return "a time";
        case -1: return "a rate (per time)";
        default: return "a compound quantity";
    }
}

}  // namespace

double Quantity::in_frames(double fps) const {
    if (!has_unit() || std::isinf(x)) return x;
    double f = frames_per_unit(unit, fps);
    return dim >= 0 ? x * std::pow(f, dim) : x / std::pow(f, -dim);
}

std::optional<ConstraintText> parse_constraint(const std::string& text, TextError& error) {
    if (text.size() > kMaxLength) {
        error = {0, "constraint text too long"};
        return std::nullopt;
    }
    ConstraintText out;
    out.text = text;
    try {
        Parser p(text, out);
        p.statement();
    } catch (const ParseFailure& f) {
        error = {f.offset, f.message};
        return std::nullopt;
    }
    return out;
}

std::optional<Quantity> parse_quantity(const std::string& text, TextError& error) {
    if (text.size() > kMaxLength) {
        error = {0, "quantity text too long"};
        return std::nullopt;
    }
    ConstraintText scratch;
    try {
        Parser p(text, scratch);
        return p.lone_quantity();
    } catch (const ParseFailure& f) {
        error = {f.offset, f.message};
        return std::nullopt;
    }
}

namespace {

struct Compiler {
    const ConstraintText& c;
    const CompileContext& ctx;
    std::vector<int> occurrence_cp;              // per VarRef: tuple position
    std::vector<int> occurrence_slot;            // per VarRef: slot
    std::vector<Slot> slots;                     // distinct variables
    std::vector<int> dims;                       // per node

    int dim_of(int32_t i) {
        const TextNode& n = c.nodes[i];
        switch (n.kind) {
            case TextNode::Number: return n.q.has_unit() ? n.q.dim : kFree;
            case TextNode::Var: return c.vars[n.var].kind == VarKind::Time ? 1 : 0;
            case TextNode::Neg: return dims[n.a];
            case TextNode::Add:
            case TextNode::Sub: {
                int a = dims[n.a], b = dims[n.b];
                if (a == kFree) return b;
                if (b == kFree || a == b) return a;
                throw ParseFailure{n.offset, fmt::format("cannot {} {} and {}", n.kind == TextNode::Add ? "add" : "subtract",
                                                         dim_name(a), dim_name(b))};
            }
            case TextNode::Mul: {
                int a = dims[n.a], b = dims[n.b];
                if (a == kFree) return b;
                if (b == kFree) return a;
                return a + b;
            }
            case TextNode::Div: {
                int a = dims[n.a], b = dims[n.b];
                if (b == kFree) return a;
                if (a == kFree) return -b;
                return a - b;
            }
        }
        return kFree;
    }

    // Nodes that are linear in the variables (after units): constant + sum coeff[slot] * slot.
    // A divisor that is identically 0 (`v / 0`, `t1 - t1`, `2 * (v - v)`) makes the constraint
    // undefined for every animation, which is an error in the text, not a finding.
    struct Linear {
        bool linear = false;
        double constant = 0;
        std::array<double, 4> coeff{};
        bool zero() const {
            return linear && constant == 0 && std::all_of(coeff.begin(), coeff.end(), [](double x) { return x == 0; });
        }
        bool is_constant() const {
            return linear && std::all_of(coeff.begin(), coeff.end(), [](double x) { return x == 0; });
        }
    };
    std::vector<Linear> linear;

    void check_defined(int32_t i) {
        const TextNode& n = c.nodes[i];
        Linear out;
        auto arg = [&](int32_t j) -> const Linear& { return linear[static_cast<size_t>(j)]; };
        switch (n.kind) {
            case TextNode::Number:
                out.linear = true;
                out.constant = n.q.in_frames(ctx.fps);
                break;
            case TextNode::Var:
                out.linear = true;
                out.coeff[static_cast<size_t>(slot_of(i))] = 1;
                break;
            case TextNode::Neg:
                out = arg(n.a);
                out.constant = -out.constant;
                for (double& x : out.coeff) x = -x;
                break;
            case TextNode::Add:
            case TextNode::Sub: {
                const Linear &a = arg(n.a), &b = arg(n.b);
                if (!a.linear || !b.linear) break;
                const double sign = n.kind == TextNode::Add ? 1 : -1;
                out.linear = true;
                out.constant = a.constant + sign * b.constant;
                for (size_t k = 0; k < 4; ++k) out.coeff[k] = a.coeff[k] + sign * b.coeff[k];
                break;
            }
            case TextNode::Mul: {
                const Linear &a = arg(n.a), &b = arg(n.b);
                const Linear* scaled = a.is_constant() ? &b : b.is_constant() ? &a : nullptr;
                if (!scaled || !scaled->linear) break;
                const double f = a.is_constant() ? a.constant : b.constant;
                out = *scaled;
                out.constant *= f;
                for (double& x : out.coeff) x *= f;
                break;
            }
            case TextNode::Div: {
                const Linear &a = arg(n.a), &b = arg(n.b);
                if (b.zero())
                    throw ParseFailure{c.nodes[n.b].offset,
                                       "division by zero: this divisor is 0 whatever the keys, so the constraint is "
                                       "undefined everywhere"};
                if (!a.linear || !b.is_constant()) break;
                out = a;
                out.constant /= b.constant;
                for (double& x : out.coeff) x /= b.constant;
                break;
            }
        }
        if (out.is_constant() && !std::isfinite(out.constant))
            throw ParseFailure{n.offset, "this constant is not a finite number (it overflows)"};
        linear[static_cast<size_t>(i)] = out;
    }

    bool is_var(int32_t i) const { return c.nodes[i].kind == TextNode::Var; }
    int slot_of(int32_t i) const { return occurrence_slot[c.nodes[i].var]; }

    int32_t build(Expr& e, int32_t i) const {
        const TextNode& n = c.nodes[i];
        switch (n.kind) {
            case TextNode::Number: return e.constant(n.q.in_frames(ctx.fps));
            case TextNode::Var: {
                int slot = slot_of(i);
                int32_t leaf = e.variable(slot);
                if (ctx.scale != 1.0 && slots[slot].kind == VarKind::Value) {
                    // the unscaled value is n + (v - n) / s
                    double neutral = ctx.neutral ? ctx.neutral(slots[slot].cp) : 0.0;
                    int32_t x = neutral != 0 ? e.binary(ExprOp::Sub, leaf, e.constant(neutral)) : leaf;
                    x = e.binary(ExprOp::Div, x, e.constant(ctx.scale));
                    if (neutral != 0) x = e.binary(ExprOp::Add, x, e.constant(neutral));
                    return x;
                }
                return leaf;
            }
            case TextNode::Neg: return e.unary(ExprOp::Neg, build(e, n.a));
            default: break;
        }
        int32_t a = build(e, n.a);
        int32_t b = build(e, n.b);
        ExprOp op = n.kind == TextNode::Add ? ExprOp::Add
                    : n.kind == TextNode::Sub ? ExprOp::Sub
                    : n.kind == TextNode::Mul ? ExprOp::Mul
                                              : ExprOp::Div;
        return e.binary(op, a, b);
    }
};

}  // namespace

bool compile_constraint(const ConstraintText& c, const CompileContext& ctx, ConstraintPattern& out, TextError& error) {
    Compiler k{c, ctx, {}, {}, {}, {}, {}};
    try {
        // Variables to tuple positions and slots.
        std::map<std::pair<int, int>, int> slot_index;
        for (const VarRef& ref : c.vars) {
            int cp = -1;
            std::string message;
            if (!ctx.resolve || !ctx.resolve(ref, cp, message)) throw ParseFailure{ref.offset, message};
            if (cp < 0 || cp > 255) throw ParseFailure{ref.offset, "CP position out of range"};
            k.occurrence_cp.push_back(cp);
            auto key = std::make_pair(cp, static_cast<int>(ref.kind));
            auto [it, inserted] = slot_index.emplace(key, static_cast<int>(k.slots.size()));
            if (inserted) {
                if (k.slots.size() == 4)
                    throw ParseFailure{ref.offset, "a constraint may involve at most 4 variables"};
                k.slots.push_back(Slot{static_cast<uint8_t>(cp), ref.kind});
            }
            k.occurrence_slot.push_back(it->second);
        }
        if (k.slots.empty()) throw ParseFailure{0, "the constraint has no variables"};
        if (c.nodes.empty()) throw ParseFailure{0, "empty constraint"};
        k.dims.resize(c.nodes.size());
        for (size_t i = 0; i < c.nodes.size(); ++i) k.dims[i] = k.dim_of(static_cast<int32_t>(i));
        k.linear.resize(c.nodes.size());
        for (size_t i = 0; i < c.nodes.size(); ++i) k.check_defined(static_cast<int32_t>(i));
        int32_t root = static_cast<int32_t>(c.nodes.size()) - 1;
        int dim = k.dims[root];
        if (dim == kFree) dim = 0;

        // The interval in engine units.
        auto convert = [&](const Quantity& q, bool upper) {
            if (q.has_unit() && q.dim != dim)
                throw ParseFailure{upper ? c.hi_offset : c.lo_offset,
                                   fmt::format("the {} bound is {}, but the expression is {}", upper ? "upper" : "lower",
                                               dim_name(q.dim), dim_name(dim))};
            return q.in_frames(ctx.fps);
        };
        Interval allowed{convert(c.lo, false), convert(c.hi, true)};
        if (std::isnan(allowed.lo) || std::isnan(allowed.hi)) throw ParseFailure{c.interval_offset, "NaN bound"};
        if (allowed.lo > allowed.hi)
            throw ParseFailure{c.interval_offset, fmt::format("reversed interval: lower bound {} is above upper bound {}",
                                                              allowed.lo, allowed.hi)};
        if (allowed.lo == kInf || allowed.hi == -kInf)
            throw ParseFailure{c.interval_offset, "the interval contains no number"};

        // Recognise the basic kinds of Table 1 (exact reductions).
        const auto& n = c.nodes;
        const TextNode& r = n[root];
        ConstraintPattern p;
        p.allowed = allowed;
        auto slot = [&](int32_t i) { return k.slots[k.slot_of(i)]; };
        auto neutral = [&](const Slot& s) { return ctx.neutral ? ctx.neutral(s.cp) : 0.0; };
        double s = ctx.scale;
        bool scaled = s != 1.0;
        bool basic = false;
        if (r.kind == TextNode::Var) {
            p.kind = ConstraintKind::Range;
            p.arity = 1;
            p.slots[0] = slot(root);
            if (scaled && p.slots[0].kind == VarKind::Value) {
                double nv = neutral(p.slots[0]);
                p.allowed = {nv + s * (allowed.lo - nv), nv + s * (allowed.hi - nv)};
            }
            basic = true;
        } else if ((r.kind == TextNode::Sub || r.kind == TextNode::Div) && k.is_var(r.a) && k.is_var(r.b) &&
                   k.slot_of(r.a) != k.slot_of(r.b)) {
            p.kind = r.kind == TextNode::Sub ? ConstraintKind::Difference : ConstraintKind::Ratio;
            p.arity = 2;
            p.slots[0] = slot(r.a);
            p.slots[1] = slot(r.b);
            bool values = p.slots[0].kind == VarKind::Value;
            basic = true;
            if (scaled && values) {
                double na = neutral(p.slots[0]), nb = neutral(p.slots[1]);
                if (p.kind == ConstraintKind::Difference) {
                    double d = na - nb;
                    p.allowed = {s * (allowed.lo - d) + d, s * (allowed.hi - d) + d};
                } else if (!(na == 0 && nb == 0)) {
                    basic = false;
                }
            }
            if (p.kind == ConstraintKind::Ratio && p.slots[0].kind != p.slots[1].kind) basic = false;
        } else if (r.kind == TextNode::Div && n[r.a].kind == TextNode::Sub && n[r.b].kind == TextNode::Sub) {
            const TextNode& num = n[r.a];
            const TextNode& den = n[r.b];
            if (k.is_var(num.a) && k.is_var(num.b) && k.is_var(den.a) && k.is_var(den.b)) {
                int sa = k.slot_of(num.a), sb = k.slot_of(num.b), sc = k.slot_of(den.a), sd = k.slot_of(den.b);
                bool distinct = sa != sb && sa != sc && sa != sd && sb != sc && sb != sd && sc != sd;
                Slot a = k.slots[sa], b = k.slots[sb], cc = k.slots[sc], d = k.slots[sd];
                bool positive = cc.kind == VarKind::Time && d.kind == VarKind::Time && ctx.later &&
                                ctx.later(cc.cp, d.cp);
                if (distinct && positive && a.kind == b.kind) {
                    p.kind = ConstraintKind::Quotient;
                    p.arity = 4;
                    p.slots = {a, b, cc, d};
                    basic = true;
                    if (scaled && a.kind == VarKind::Value) {
                        if (neutral(a) == neutral(b))
                            p.allowed = {s * allowed.lo, s * allowed.hi};
                        else
                            basic = false;
                    }
                }
            }
        }
        if (!basic) {
            auto e = std::make_shared<Expr>();
            k.build(*e, root);
            p = ConstraintPattern{};
            p.kind = ConstraintKind::General;
            p.arity = static_cast<uint8_t>(k.slots.size());
            for (size_t i = 0; i < k.slots.size(); ++i) p.slots[i] = k.slots[i];
            p.allowed = allowed;
            p.expr = std::move(e);
        }
        out = std::move(p);
        return true;
    } catch (const ParseFailure& f) {
        error = {f.offset, f.message};
        return false;
    }
}

}  // namespace mien

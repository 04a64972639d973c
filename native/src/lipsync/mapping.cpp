#include "lipsync/mapping.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "core/error.hpp"
#include "lipsync/text_lines.hpp"
#include "requirements/constraint_text.hpp"

namespace mien::lipsync {

const ShapeMapping* Mapping::find(ShapeSet set, const std::string& shape) const {
    const auto& table = set == ShapeSet::Rhubarb ? rhubarb : preston_blair;
    auto it = table.find(shape);
    return it == table.end() ? nullptr : &it->second;
}

namespace {

constexpr int kMaxBaseDepth = 8;

struct Reader {
    const std::string& origin;

    [[noreturn]] void fail(const toml::source_region& s, const std::string& msg) const {
        parse_error(origin, static_cast<int>(std::max<uint32_t>(1, s.begin.line)),
                    static_cast<int>(std::max<uint32_t>(1, s.begin.column)), msg);
    }
    void check_keys(const toml::table& t, std::initializer_list<const char*> allowed, const char* what) const {
        for (auto&& entry : t) {
            const toml::key& k = entry.first;  // a named reference: clang 14 cannot capture a structured binding
            if (std::none_of(allowed.begin(), allowed.end(), [&](const char* a) { return k.str() == a; })) {
                std::string list;
                for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
                fail(k.source(), fmt::format("unknown key '{}' in {} (known: {})", k.str(), what, list));
            }
        }
    }
    double number(const toml::node& n, const char* what) const {
        if (auto v = n.value<double>()) return *v;
        fail(n.source(), fmt::format("{} must be a number", what));
    }
    // A duration or rate written with a unit of seconds ("120ms", "8/s"): a mapping serves
    // every frame rate, so frames are refused.
    double seconds_quantity(const toml::node& n, int dim, const char* what) const {
        const auto* s = n.as_string();
        if (!s) fail(n.source(), fmt::format("{} must be a string such as \"{}\"", what, dim > 0 ? "120ms" : "8/s"));
        TextError err;
        auto q = parse_quantity(s->get(), err);
        if (!q) fail(n.source(), fmt::format("{}: {}", what, err.message));
        if (q->dim != dim || !q->in_seconds())
            fail(n.source(), fmt::format("{} must be {} in s or ms (a mapping serves every frame rate)", what,
                                         dim > 0 ? "a time" : "a rate per second"));
        const double x = q->in_frames(1.0);  // at 1 fps, frames are seconds
        if (!(x >= 0) || !std::isfinite(x)) fail(n.source(), fmt::format("{} must be finite and 0 or more", what));
        return x;
    }
    void timing(const toml::table& doc, Timing& t) const {
        if (auto n = doc.get("min_hold")) t.min_hold = seconds_quantity(*n, 1, "min_hold");
        if (auto n = doc.get("tolerance")) t.tolerance = seconds_quantity(*n, 1, "tolerance");
        if (auto n = doc.get("coarticulation")) t.coarticulation = seconds_quantity(*n, 1, "coarticulation");
        if (auto n = doc.get("max_rate")) {
            t.max_rate = seconds_quantity(*n, -1, "max_rate");
            if (!(t.max_rate > 0)) fail(n->source(), "max_rate must be more than 0");
        }
        if (auto n = doc.get("closed_tolerance")) {
            t.closed_tolerance = number(*n, "closed_tolerance");
            if (!(t.closed_tolerance >= 0)) fail(n->source(), "closed_tolerance must be 0 or more");
        }
    }
    ShapeMapping shape(const std::string& name, const toml::node& node) const {
        const auto* t = node.as_table();
        if (!t) fail(node.source(), fmt::format("shape '{}' must be a table", name));
        check_keys(*t, {"expression", "intensity", "ranges", "closed", "description"}, "a shape");
        ShapeMapping m;
        m.shape = name;
        m.origin = fmt::format("{}:{}", origin, node.source().begin.line);
        if (auto e = t->get("expression")) {
            if (!e->is_string()) fail(e->source(), "expression must be a string (an expression's name)");
            m.expression = e->as_string()->get();
        }
        if (auto i = t->get("intensity")) {
            m.intensity = number(*i, "intensity");
            if (!(m.intensity > 0 && m.intensity <= 1)) fail(i->source(), "intensity must be in (0, 1]");
        }
        if (auto c = t->get("closed")) {
            if (!c->is_boolean()) fail(c->source(), "closed must be true or false");
            m.closed = c->as_boolean()->get();
        }
        const auto* ranges = t->get("ranges") ? t->get("ranges")->as_array() : nullptr;
        if (!ranges || ranges->empty())
            fail(node.source(), fmt::format("shape '{}' needs ranges = [[\"channel\", lo, hi], ...]", name));
        for (const toml::node& r : *ranges) {
            const auto* a = r.as_array();
            if (!a || a->size() != 3 || !(*a)[0].is_string())
                fail(r.source(), "a range is [\"channel\", lo, hi]");
            ChannelRange cr{(*a)[0].as_string()->get(), number((*a)[1], "a range's low end"),
                            number((*a)[2], "a range's high end")};
            if (!(cr.lo <= cr.hi)) fail(r.source(), fmt::format("the range of {} is reversed", cr.channel));
            for (const ChannelRange& o : m.ranges)
                if (o.channel == cr.channel) fail(r.source(), fmt::format("{} has two ranges", cr.channel));
            m.ranges.push_back(std::move(cr));
        }
        if (m.closed) {
            auto has = [&](const char* c) {
                return std::any_of(m.ranges.begin(), m.ranges.end(), [&](const ChannelRange& r) { return r.channel == c; });
            };
            if (!has("jawOpen") || !has("mouthClose"))
                fail(node.source(), fmt::format("shape '{}' is closed: it needs ranges of jawOpen and mouthClose", name));
        }
        return m;
    }
    void shapes(const toml::table& doc, const char* key, ShapeSet set, std::map<std::string, ShapeMapping>& out) const {
        const toml::node* n = doc.get(key);
        if (!n) return;
        const auto* t = n->as_table();
        if (!t) fail(n->source(), fmt::format("{} must be a table of shapes", key));
        for (auto&& [k, v] : *t) {
            const std::string name(k.str());
            if (!is_shape_of(set, name))
                fail(k.source(), fmt::format("'{}' is not a shape of the {} set", name, to_string(set)));
            out[name] = shape(name, v);
        }
    }
};

std::string slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) fail(MIEN_ERROR_IO, fmt::format("{}: cannot open the file", path));
    std::ostringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

Mapping parse(const std::string& text, const std::string& origin, int depth) {
    const Reader r{origin};
    split_lines(text, origin);  // UTF-8 and NUL checks with positions
    toml::table doc;
    try {
        doc = toml::parse(std::string(without_bom(text)), origin);
    } catch (const toml::parse_error& e) {
        r.fail(e.source(), std::string(e.description()));
    }
    r.check_keys(doc, {"base", "description", "references", "min_hold", "max_rate", "tolerance", "coarticulation",
                       "closed_tolerance", "rhubarb", "preston_blair"},
                 "the mapping file");
    Mapping m;
    if (auto b = doc.get("base")) {
        if (!b->is_string()) r.fail(b->source(), "base must be a path (a string)");
        if (depth >= kMaxBaseDepth) r.fail(b->source(), "bases nested too deeply (a loop?)");
        const auto path = std::filesystem::path(origin).parent_path() / b->as_string()->get();
        std::error_code ec;
        if (!std::filesystem::is_regular_file(path, ec))
            r.fail(b->source(), fmt::format("the base {} is not a file", path.string()));
        m = parse(slurp(path.string()), path.string(), depth + 1);
    }
    m.origin = origin;
    r.timing(doc, m.timing);
    r.shapes(doc, "rhubarb", ShapeSet::Rhubarb, m.rhubarb);
    r.shapes(doc, "preston_blair", ShapeSet::PrestonBlair, m.preston_blair);
    return m;
}

}  // namespace

Mapping parse_mapping(const std::string& text, const std::string& origin) { return parse(text, origin, 0); }

Mapping read_mapping_file(const std::string& path) { return parse(slurp(path), path, 0); }

}  // namespace mien::lipsync

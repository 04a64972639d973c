#include "lipsync/xml_reader.hpp"

#include <cstdint>

#include <fmt/format.h>

#include "lipsync/text_lines.hpp"

namespace mien::lipsync {

const std::string* XmlElement::attribute(const std::string& key) const {
    for (const auto& [k, v] : attributes)
        if (k == key) return &v;
    return nullptr;
}

namespace {

constexpr int kMaxDepth = 64;

class Parser {
public:
    Parser(std::string_view text, const std::string& origin) : s_(text), origin_(origin) {}

    std::unique_ptr<XmlElement> document() {
        if (starts("<?xml")) skip_past("?>", "the XML declaration is not closed with ?>");
        skip_misc();
        if (at_end() || s_[i_] != '<') error("expected the root element");
        auto root = element(0);
        skip_misc();
        if (!at_end()) error("text after the root element");
        return root;
    }

private:
    std::string_view s_;
    size_t i_ = 0;
    const std::string& origin_;

    bool at_end() const { return i_ >= s_.size(); }
    bool starts(std::string_view p) const { return s_.substr(i_, p.size()) == p; }
    [[noreturn]] void error(const std::string& message) const { error_at(i_, message); }
    [[noreturn]] void error_at(size_t offset, const std::string& message) const {
        int line, column;
        position_of(s_, offset, line, column);
        parse_error(origin_, line, column, message);
    }
    static bool space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }
    static bool name_char(char c) {
        return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-' ||
               c == '.' || c == ':';
    }
    void skip_space() {
        while (!at_end() && space(s_[i_])) ++i_;
    }
    void skip_past(std::string_view end, const char* message) {
        const size_t p = s_.find(end, i_);
        if (p == std::string_view::npos) error(message);
        i_ = p + end.size();
    }
    // Whitespace and comments between elements; anything else XML allows there is refused.
    void skip_misc() {
        for (;;) {
            skip_space();
            if (starts("<!--")) skip_past("-->", "a comment is not closed with -->");
            else if (starts("<!")) error("a DTD or CDATA section: not part of Rhubarb's XML");
            else if (starts("<?")) error("a processing instruction: not part of Rhubarb's XML");
            else return;
        }
    }
    std::string name() {
        const size_t b = i_;
        while (!at_end() && name_char(s_[i_])) ++i_;
        if (i_ == b) error("expected a name");
        return std::string(s_.substr(b, i_ - b));
    }
    void append_utf8(std::string& out, uint32_t cp, size_t at) const {
        if (cp == 0 || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) error_at(at, "a character reference to no character");
        if (cp < 0x80) out += static_cast<char>(cp);
        else if (cp < 0x800) { out += static_cast<char>(0xC0 | (cp >> 6)); out += static_cast<char>(0x80 | (cp & 0x3F)); }
        else if (cp < 0x10000) {
            out += static_cast<char>(0xE0 | (cp >> 12));
            out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
            out += static_cast<char>(0x80 | (cp & 0x3F));
        } else {
            out += static_cast<char>(0xF0 | (cp >> 18));
            out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
            out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
            out += static_cast<char>(0x80 | (cp & 0x3F));
        }
    }
    // Character data up to `stop` with entities decoded.
    std::string characters(char stop) {
        std::string out;
        while (!at_end() && s_[i_] != stop) {
            if (stop != '<' && s_[i_] == '<') error("'<' inside an attribute value");
            if (s_[i_] != '&') { out += s_[i_++]; continue; }
            const size_t at = i_;
            const size_t semi = s_.find(';', i_);
            if (semi == std::string_view::npos || semi - i_ > 12) error("'&' that starts no entity");
            const std::string_view ent = s_.substr(i_ + 1, semi - i_ - 1);
            if (ent == "lt") out += '<';
            else if (ent == "gt") out += '>';
            else if (ent == "amp") out += '&';
            else if (ent == "quot") out += '"';
            else if (ent == "apos") out += '\'';
            else if (ent.size() > 1 && ent[0] == '#') {
                const bool hex = ent[1] == 'x';
                const std::string digits(ent.substr(hex ? 2 : 1));
                if (digits.empty() || digits.find_first_not_of(hex ? "0123456789abcdefABCDEF" : "0123456789") != std::string::npos)
                    error_at(at, fmt::format("'&{};' is not a character reference", ent));
                append_utf8(out, static_cast<uint32_t>(std::stoul(digits, nullptr, hex ? 16 : 10)), at);
            } else {
                error_at(at, fmt::format("unknown entity '&{};'", ent));
            }
            i_ = semi + 1;
        }
        return out;
    }
    std::unique_ptr<XmlElement> element(int depth) {
        if (depth > kMaxDepth) error("elements nested too deeply");
        auto e = std::make_unique<XmlElement>();
        position_of(s_, i_, e->line, e->column);
        ++i_;  // '<'
        e->name = name();
        for (;;) {
            skip_space();
            if (at_end()) error(fmt::format("the tag <{}> is not closed", e->name));
            if (starts("/>")) { i_ += 2; return e; }
            if (s_[i_] == '>') { ++i_; break; }
            const size_t at = i_;
            std::string key = name();
            skip_space();
            if (at_end() || s_[i_] != '=') error(fmt::format("attribute '{}' has no value", key));
            ++i_;
            skip_space();
            if (at_end() || (s_[i_] != '"' && s_[i_] != '\'')) error("an attribute value must be quoted");
            const char quote = s_[i_++];
            std::string value = characters(quote);
            if (at_end()) error("an attribute value is not closed");
            ++i_;
            if (e->attribute(key)) error_at(at, fmt::format("attribute '{}' is given twice", key));
            e->attributes.emplace_back(std::move(key), std::move(value));
        }
        for (;;) {
            e->text += characters('<');
            if (at_end()) error(fmt::format("<{}> of line {} is not closed", e->name, e->line));
            if (starts("</")) {
                i_ += 2;
                const size_t at = i_;
                const std::string closing = name();
                if (closing != e->name)
                    error_at(at, fmt::format("</{}> closes <{}> of line {}", closing, e->name, e->line));
                skip_space();
                if (at_end() || s_[i_] != '>') error("expected '>'");
                ++i_;
                return e;
            }
            if (starts("<!--")) { skip_past("-->", "a comment is not closed with -->"); continue; }
            if (starts("<!") || starts("<?")) error("a DTD, CDATA or processing instruction: not part of Rhubarb's XML");
            e->children.push_back(element(depth + 1));
        }
    }
};

}  // namespace

std::unique_ptr<XmlElement> read_xml(const std::string& text, const std::string& origin) {
    split_lines(text, origin);  // UTF-8 and NUL checks with positions
    return Parser(without_bom(text), origin).document();
}

}  // namespace mien::lipsync

#include "check/expression_use.hpp"

#include <toml++/toml.h>

namespace mien {

bool may_name_an_expression(const std::string& requirement_text) {
    toml::table doc;
    try {
        doc = toml::parse(requirement_text);
    } catch (const toml::parse_error&) {
        return true;
    }
    const toml::node* requirements = doc.get("requirement");
    if (!requirements) return false;
    const toml::array* list = requirements->as_array();
    if (!list || !list->is_array_of_tables()) return true;
    for (const toml::node& node : *list) {
        const toml::node* scope = node.as_table()->get("scope");
        if (!scope) continue;  // general
        const toml::value<std::string>* name = scope->as_string();
        if (!name || name->get() == "expression") return true;
    }
    return false;
}

}  // namespace mien

// A small strict XML reader for the fixed shape of Rhubarb's XML output: elements, attributes,
// text, comments, the XML declaration and the five predefined entities plus character
// references. A DTD, CDATA and processing instructions other than the declaration are refused
// with an error naming the line: Rhubarb writes none of them.
#pragma once

#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace mien::lipsync {

struct XmlElement {
    std::string name;
    std::vector<std::pair<std::string, std::string>> attributes;
    std::string text;  // the character data directly inside, entities decoded
    std::vector<std::unique_ptr<XmlElement>> children;
    int line = 0, column = 0;

    const std::string* attribute(const std::string& key) const;
};

// The document's root element. Throws a parse error at the offending line and column.
std::unique_ptr<XmlElement> read_xml(const std::string& text, const std::string& origin);

}  // namespace mien::lipsync

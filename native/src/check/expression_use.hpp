// Whether a requirement file needs the expression library, read before it is loaded. Loading
// the library (parsing every expression and solving its own CSP) costs more than checking a
// short take, so a check loads it only for files that can name an expression.
#pragma once

#include <string>

namespace mien {

// True when the requirement file's text has an `expression`-scope requirement, or cannot be
// read as a requirement file at all (then the loader reports the error with the library loaded,
// as it would be without this test). False only when no requirement of the file names an
// expression, so loading it without the library gives the same result.
bool may_name_an_expression(const std::string& requirement_text);

}  // namespace mien

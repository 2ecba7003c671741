// Text for HTML and SVG (XML) documents: the report's page and figures, the study's admin page.
#pragma once

#include <string>
#include <string_view>

namespace keypose::detail {

/// XML (and HTML) text or attribute value: & < > " ' escaped, control characters dropped (tab and
/// newline become a space), bytes that are not UTF-8 replaced by U+FFFD, so that the document stays
/// well-formed whatever a file name or a title holds.
std::string xml_escape(std::string_view in);

}  // namespace keypose::detail

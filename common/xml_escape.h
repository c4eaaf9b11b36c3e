// Text put into XML (the SVG valetctl renders and valet-bench plots).
#ifndef VALET_COMMON_XML_ESCAPE_H_
#define VALET_COMMON_XML_ESCAPE_H_

#include <string>
#include <string_view>

namespace valet {

// `text` safe in XML character data and in attribute values of either
// quote: & < > " ' as entities.
std::string XmlEscape(std::string_view text);

}  // namespace valet

#endif  // VALET_COMMON_XML_ESCAPE_H_

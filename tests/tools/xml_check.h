// A small XML well-formedness checker for the SVG valetctl writes: one root
// element, tags nested and closed in order, attributes quoted and unique,
// only the five named entities or numeric references. It counts elements by
// name so a test can compare the picture with the lot. Not a validating
// parser (no DTDs, no namespaces checks): just enough to refuse a broken file.
#ifndef VALET_TESTS_TOOLS_XML_CHECK_H_
#define VALET_TESTS_TOOLS_XML_CHECK_H_

#include <cctype>
#include <map>
#include <set>
#include <string>
#include <string_view>
#include <vector>

namespace valet::testing {

struct XmlCheck {
  bool ok = false;
  std::string error;                  // where and what, when !ok
  std::map<std::string, int> counts;  // element name → how many
  std::vector<std::string> texts;     // every text node, entities left as written
};

inline XmlCheck CheckXml(std::string_view s) {
  XmlCheck r;
  std::size_t i = 0;
  std::vector<std::string> open;
  int roots = 0;
  auto fail = [&](const std::string& what) {
    r.ok = false;
    r.error = "at byte " + std::to_string(i) + ": " + what;
    return r;
  };
  auto name_char = [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == ':' ||
           c == '.';
  };
  auto entity_ok = [&](std::size_t at, std::size_t* len) {
    const auto end = s.find(';', at);
    if (end == std::string_view::npos || end - at > 10) return false;
    const std::string_view e = s.substr(at + 1, end - at - 1);
    *len = end - at + 1;
    static const std::set<std::string_view> named = {"amp", "lt", "gt", "quot", "apos"};
    if (named.count(e)) return true;
    if (e.size() >= 2 && e[0] == '#') {
      const bool hex = e[1] == 'x';
      for (std::size_t k = hex ? 2 : 1; k < e.size(); ++k) {
        if (!(hex ? std::isxdigit(static_cast<unsigned char>(e[k]))
                  : std::isdigit(static_cast<unsigned char>(e[k])))) {
          return false;
        }
      }
      return e.size() > (hex ? 2u : 1u);
    }
    return false;
  };
  while (i < s.size()) {
    if (s[i] != '<') {
      const std::size_t start = i;
      while (i < s.size() && s[i] != '<') {
        if (s[i] == '&') {
          std::size_t len = 0;
          if (!entity_ok(i, &len)) return fail("bad entity in text");
          i += len;
        } else if (s[i] == '>') {
          return fail("'>' in text");
        } else {
          ++i;
        }
      }
      const std::string_view text = s.substr(start, i - start);
      const bool blank = text.find_first_not_of(" \t\r\n") == std::string_view::npos;
      if (!blank) {
        if (open.empty()) return fail("text outside the root element");
        r.texts.emplace_back(text);
      }
      continue;
    }
    if (s.substr(i, 5) == "<?xml") {
      if (i != 0) return fail("XML declaration not at the start");
      const auto end = s.find("?>", i);
      if (end == std::string_view::npos) return fail("unterminated declaration");
      i = end + 2;
      continue;
    }
    if (s.substr(i, 4) == "<!--") {
      const auto end = s.find("-->", i);
      if (end == std::string_view::npos) return fail("unterminated comment");
      i = end + 3;
      continue;
    }
    if (s.substr(i, 2) == "</") {
      i += 2;
      const std::size_t start = i;
      while (i < s.size() && name_char(s[i])) ++i;
      const std::string name(s.substr(start, i - start));
      while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
      if (i >= s.size() || s[i] != '>') return fail("bad end tag </" + name);
      ++i;
      if (open.empty() || open.back() != name) {
        return fail("</" + name + "> closes " + (open.empty() ? "nothing" : "<" + open.back() + ">"));
      }
      open.pop_back();
      continue;
    }
    ++i;  // '<'
    const std::size_t start = i;
    while (i < s.size() && name_char(s[i])) ++i;
    const std::string name(s.substr(start, i - start));
    if (name.empty()) return fail("'<' not followed by a name");
    std::set<std::string> attrs;
    while (true) {
      while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
      if (i >= s.size()) return fail("unterminated <" + name);
      if (s[i] == '>' || s.substr(i, 2) == "/>") break;
      const std::size_t a = i;
      while (i < s.size() && name_char(s[i])) ++i;
      const std::string attr(s.substr(a, i - a));
      if (attr.empty()) return fail("bad attribute in <" + name);
      if (!attrs.insert(attr).second) return fail("attribute " + attr + " twice in <" + name);
      if (i >= s.size() || s[i] != '=') return fail("attribute " + attr + " without a value");
      ++i;
      if (i >= s.size() || (s[i] != '"' && s[i] != '\'')) return fail("unquoted " + attr);
      const char q = s[i++];
      while (i < s.size() && s[i] != q) {
        if (s[i] == '<') return fail("'<' in attribute " + attr);
        if (s[i] == '&') {
          std::size_t len = 0;
          if (!entity_ok(i, &len)) return fail("bad entity in attribute " + attr);
          i += len;
        } else {
          ++i;
        }
      }
      if (i >= s.size()) return fail("unterminated attribute " + attr);
      ++i;
    }
    if (open.empty()) {
      if (++roots > 1) return fail("a second root element <" + name + ">");
    }
    ++r.counts[name];
    if (s[i] == '>') {
      open.push_back(name);
      ++i;
    } else {
      i += 2;
    }
  }
  if (!open.empty()) return fail("<" + open.back() + "> is never closed");
  if (roots != 1) return fail("no root element");
  r.ok = true;
  return r;
}

}  // namespace valet::testing

#endif  // VALET_TESTS_TOOLS_XML_CHECK_H_

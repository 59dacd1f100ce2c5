// A strict little XML reader for tests that check generated files (SVG figures): elements,
// attributes and text, the five predefined entities, the <?xml?> prolog and comments. Anything
// else (DTDs, CDATA, unknown entities, mismatched or unclosed tags, a duplicated attribute,
// content after the root) throws std::runtime_error saying where.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace pm::test {

struct XmlElement {
  std::string name;
  std::map<std::string, std::string> attributes;
  std::vector<XmlElement> children;
  std::string text;  // the concatenated character data directly inside this element

  // Every descendant (and this element) named `tag`, in document order.
  std::vector<const XmlElement*> find_all(const std::string& tag) const;
  const std::string& attribute(const std::string& key) const;  // throws when absent
};

XmlElement parse_xml(const std::string& document);

}  // namespace pm::test

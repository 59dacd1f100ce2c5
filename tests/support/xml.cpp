#include "tests/support/xml.h"

#include <cctype>
#include <stdexcept>

namespace pm::test {

namespace {

class Reader {
public:
  explicit Reader(const std::string& s) : s_(s) {}

  XmlElement document() {
    skip_space();
    if (starts("<?xml")) skip_past("?>");
    skip_misc();
    XmlElement root = element();
    skip_misc();
    if (pos_ != s_.size()) fail("content after the root element");
    return root;
  }

private:
  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error("xml: " + what + " at offset " + std::to_string(pos_));
  }
  bool starts(const char* t) const { return s_.compare(pos_, std::char_traits<char>::length(t), t) == 0; }
  void skip_space() {
    while (pos_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[pos_]))) ++pos_;
  }
  void skip_past(const char* t) {
    const std::size_t at = s_.find(t, pos_);
    if (at == std::string::npos) fail(std::string("missing ") + t);
    pos_ = at + std::char_traits<char>::length(t);
  }
  void skip_misc() {
    for (;;) {
      skip_space();
      if (starts("<!--")) skip_past("-->");
      else return;
    }
  }
  std::string name() {
    const std::size_t start = pos_;
    while (pos_ < s_.size() && (std::isalnum(static_cast<unsigned char>(s_[pos_])) || s_[pos_] == '-' || s_[pos_] == '_' ||
                                s_[pos_] == ':' || s_[pos_] == '.'))
      ++pos_;
    if (pos_ == start) fail("expected a name");
    return s_.substr(start, pos_ - start);
  }
  std::string decode(const std::string& raw) const {
    std::string out;
    for (std::size_t i = 0; i < raw.size(); ++i) {
      if (raw[i] == '<') fail("'<' in character data");
      if (raw[i] != '&') {
        out += raw[i];
        continue;
      }
      const std::size_t end = raw.find(';', i);
      if (end == std::string::npos) fail("unterminated entity");
      const std::string entity = raw.substr(i + 1, end - i - 1);
      if (entity == "amp") out += '&';
      else if (entity == "lt") out += '<';
      else if (entity == "gt") out += '>';
      else if (entity == "quot") out += '"';
      else if (entity == "apos") out += '\'';
      else fail("unknown entity &" + entity + ";");
      i = end;
    }
    return out;
  }
  XmlElement element() {
    if (!starts("<")) fail("expected '<'");
    ++pos_;
    XmlElement e;
    e.name = name();
    for (;;) {
      skip_space();
      if (starts("/>")) {
        pos_ += 2;
        return e;
      }
      if (starts(">")) {
        ++pos_;
        break;
      }
      const std::string key = name();
      skip_space();
      if (!starts("=")) fail("expected '=' after attribute " + key);
      ++pos_;
      skip_space();
      if (pos_ >= s_.size() || (s_[pos_] != '"' && s_[pos_] != '\'')) fail("attribute " + key + " is not quoted");
      const char quote = s_[pos_++];
      const std::size_t end = s_.find(quote, pos_);
      if (end == std::string::npos) fail("unterminated attribute " + key);
      if (!e.attributes.emplace(key, decode(s_.substr(pos_, end - pos_))).second) fail("duplicated attribute " + key);
      pos_ = end + 1;
    }
    for (;;) {  // content
      if (pos_ >= s_.size()) fail("unclosed element <" + e.name + ">");
      if (starts("</")) {
        pos_ += 2;
        if (name() != e.name) fail("mismatched closing tag for <" + e.name + ">");
        skip_space();
        if (!starts(">")) fail("expected '>'");
        ++pos_;
        return e;
      }
      if (starts("<!--")) {
        skip_past("-->");
        continue;
      }
      if (starts("<![CDATA[") || starts("<!")) fail("unsupported markup");
      if (starts("<")) {
        e.children.push_back(element());
        continue;
      }
      const std::size_t end = s_.find('<', pos_);
      if (end == std::string::npos) fail("unclosed element <" + e.name + ">");
      e.text += decode(s_.substr(pos_, end - pos_));
      pos_ = end;
    }
  }

  const std::string& s_;
  std::size_t pos_ = 0;
};

void collect(const XmlElement& e, const std::string& tag, std::vector<const XmlElement*>& out) {
  if (e.name == tag) out.push_back(&e);
  for (const XmlElement& c : e.children) collect(c, tag, out);
}

}  // namespace

std::vector<const XmlElement*> XmlElement::find_all(const std::string& tag) const {
  std::vector<const XmlElement*> out;
  collect(*this, tag, out);
  return out;
}

const std::string& XmlElement::attribute(const std::string& key) const {
  const auto it = attributes.find(key);
  if (it == attributes.end()) throw std::runtime_error("xml: <" + name + "> has no attribute " + key);
  return it->second;
}

XmlElement parse_xml(const std::string& document) { return Reader(document).document(); }

}  // namespace pm::test

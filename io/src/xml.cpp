#include "dnfkit/io/xml.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace dnfkit::io {

XmlNode& XmlNode::add(std::string child_name, std::string child_text) {
  XmlNode& element = children.emplace_back(XmlNode{.name = std::move(child_name)});
  if (!child_text.empty()) element.children.push_back(XmlNode{.text = std::move(child_text)});
  return element;
}

const XmlNode* XmlNode::child(std::string_view child_name) const noexcept {
  for (const auto& c : children) {
    if (!c.is_text() && c.name == child_name) return &c;
  }
  return nullptr;
}

XmlNode* XmlNode::child(std::string_view child_name) noexcept {
  for (auto& c : children) {
    if (!c.is_text() && c.name == child_name) return &c;
  }
  return nullptr;
}

std::string XmlNode::own_text() const {
  std::string out;
  for (const auto& c : children) {
    if (c.is_text()) out += c.text;
  }
  return out;
}

namespace {

void append_string_value(const XmlNode& node, std::string& out) {
  if (node.is_text()) {
    out += node.text;
    return;
  }
  for (const auto& c : node.children) append_string_value(c, out);
}

}  // namespace

std::string XmlNode::string_value() const {
  std::string out;
  append_string_value(*this, out);
  return out;
}

std::string XmlNode::child_text(std::string_view child_name) const {
  const XmlNode* c = child(child_name);
  return c ? c->own_text() : std::string();
}

// Reader ---------------------------------------------------------------------

namespace {

bool is_space(char c) noexcept { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }
bool is_name_start(char c) noexcept {
  const auto u = static_cast<unsigned char>(c);
  return (u >= 'A' && u <= 'Z') || (u >= 'a' && u <= 'z') || u == '_' || u == ':' || u >= 0x80;
}
bool is_name_char(char c) noexcept {
  const auto u = static_cast<unsigned char>(c);
  return is_name_start(c) || (u >= '0' && u <= '9') || u == '-' || u == '.';
}

void append_utf8(std::string& out, std::uint32_t cp) {
  if (cp < 0x80) {
    out += static_cast<char>(cp);
  } else if (cp < 0x800) {
    out += static_cast<char>(0xc0 | (cp >> 6));
    out += static_cast<char>(0x80 | (cp & 0x3f));
  } else if (cp < 0x10000) {
    out += static_cast<char>(0xe0 | (cp >> 12));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3f));
    out += static_cast<char>(0x80 | (cp & 0x3f));
  } else {
    out += static_cast<char>(0xf0 | (cp >> 18));
    out += static_cast<char>(0x80 | ((cp >> 12) & 0x3f));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3f));
    out += static_cast<char>(0x80 | (cp & 0x3f));
  }
}

class Reader {
 public:
  Reader(std::string_view text, const XmlLimits& limits) : s_(text), limits_(limits) {}

  XmlNode document() {
    if (s_.size() > limits_.max_bytes) {
      throw std::runtime_error("XML: document of " + std::to_string(s_.size()) + " bytes exceeds the limit of " +
                               std::to_string(limits_.max_bytes));
    }
    if (s_.substr(0, 3) == "\xEF\xBB\xBF") pos_ = 3;  // a UTF-8 byte order mark
    skip_misc();
    if (at_end() || s_[pos_] != '<') fail("expected the root element");
    XmlNode root = element(1);
    skip_misc();
    if (!at_end()) fail("content after the root element");
    return root;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    const auto line = 1 + std::count(s_.begin(), s_.begin() + static_cast<std::ptrdiff_t>(std::min(pos_, s_.size())), '\n');
    throw std::runtime_error("XML line " + std::to_string(line) + ": " + what);
  }
  [[nodiscard]] bool at_end() const noexcept { return pos_ >= s_.size(); }
  [[nodiscard]] bool starts(std::string_view what) const noexcept { return s_.substr(pos_, what.size()) == what; }
  void skip_space() noexcept {
    while (!at_end() && is_space(s_[pos_])) ++pos_;
  }
  // Moves past the next `end`, failing with `what` when there is none.
  void skip_past(std::string_view end, const char* what) {
    const auto found = s_.find(end, pos_);
    if (found == std::string_view::npos) fail(what);
    pos_ = found + end.size();
  }

  // Whitespace, comments and processing instructions (the declaration too).
  void skip_misc() {
    for (;;) {
      skip_space();
      if (starts("<?")) {
        skip_past("?>", "unterminated processing instruction");
      } else if (starts("<!--")) {
        skip_past("-->", "unterminated comment");
      } else if (starts("<!")) {
        fail("DOCTYPE and other declarations are not accepted");
      } else {
        return;
      }
    }
  }

  std::string name() {
    const auto start = pos_;
    if (at_end() || !is_name_start(s_[pos_])) fail("expected a name");
    while (!at_end() && is_name_char(s_[pos_])) ++pos_;
    return std::string(s_.substr(start, pos_ - start));
  }

  void count_node() {
    if (++nodes_ > limits_.max_nodes) fail("more than " + std::to_string(limits_.max_nodes) + " nodes");
  }

  // An entity or character reference at pos_ ('&'), appended to out.
  void reference(std::string& out) {
    const auto end = s_.find(';', pos_);
    if (end == std::string_view::npos || end - pos_ > 12) fail("unterminated entity reference");
    const auto ref = s_.substr(pos_ + 1, end - pos_ - 1);
    pos_ = end + 1;
    if (ref == "lt") {
      out += '<';
    } else if (ref == "gt") {
      out += '>';
    } else if (ref == "amp") {
      out += '&';
    } else if (ref == "quot") {
      out += '"';
    } else if (ref == "apos") {
      out += '\'';
    } else if (ref.size() >= 2 && ref[0] == '#') {
      const bool hex = ref[1] == 'x';
      const auto digits = ref.substr(hex ? 2 : 1);
      std::uint32_t cp = 0;
      const auto [p, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), cp, hex ? 16 : 10);
      if (digits.empty() || ec != std::errc() || p != digits.data() + digits.size() || cp == 0 || cp > 0x10FFFF ||
          (cp >= 0xD800 && cp <= 0xDFFF)) {
        fail("bad character reference &" + std::string(ref) + ";");
      }
      append_utf8(out, cp);
    } else {
      fail("unknown entity &" + std::string(ref) + ";");
    }
  }

  XmlNode element(std::size_t depth) {
    if (depth > limits_.max_depth) fail("elements nested deeper than " + std::to_string(limits_.max_depth));
    count_node();
    ++pos_;  // '<'
    XmlNode node{.name = name()};
    for (;;) {
      const auto before = pos_;
      skip_space();
      if (at_end()) fail("unterminated start tag <" + node.name + ">");
      if (starts("/>")) {
        pos_ += 2;
        return node;
      }
      if (s_[pos_] == '>') {
        ++pos_;
        break;
      }
      if (pos_ == before) fail("expected whitespace before an attribute of <" + node.name + ">");
      std::string key = name();
      skip_space();
      if (at_end() || s_[pos_] != '=') fail("expected '=' after attribute " + key);
      ++pos_;
      skip_space();
      if (at_end() || (s_[pos_] != '"' && s_[pos_] != '\'')) fail("expected a quoted value of attribute " + key);
      const char quote = s_[pos_++];
      std::string value;
      while (!at_end() && s_[pos_] != quote) {
        if (s_[pos_] == '<') fail("'<' in the value of attribute " + key);
        if (s_[pos_] == '&') {
          reference(value);
        } else {
          value += s_[pos_++];
        }
      }
      if (at_end()) fail("unterminated value of attribute " + key);
      ++pos_;
      node.attributes.emplace_back(std::move(key), std::move(value));
    }
    // Content: text (whitespace-only runs dropped, as pugixml does by
    // default), elements, comments, processing instructions, CDATA.
    std::string text;
    const auto flush_text = [&] {
      if (text.empty()) return;
      if (!std::all_of(text.begin(), text.end(), is_space)) {
        count_node();
        node.children.push_back(XmlNode{.text = std::move(text)});
      }
      text.clear();
    };
    for (;;) {
      if (at_end()) fail("unterminated element <" + node.name + ">");
      const char c = s_[pos_];
      if (c == '&') {
        reference(text);
      } else if (c != '<') {
        text += c;
        ++pos_;
      } else if (starts("</")) {
        flush_text();
        pos_ += 2;
        const auto closing = name();
        if (closing != node.name) fail("</" + closing + "> closes <" + node.name + ">");
        skip_space();
        if (at_end() || s_[pos_] != '>') fail("expected '>' after </" + closing);
        ++pos_;
        return node;
      } else if (starts("<!--")) {
        skip_past("-->", "unterminated comment");
      } else if (starts("<![CDATA[")) {
        const auto start = pos_ + 9;
        skip_past("]]>", "unterminated CDATA section");
        text.append(s_.substr(start, pos_ - 3 - start));
      } else if (starts("<?")) {
        skip_past("?>", "unterminated processing instruction");
      } else if (starts("<!")) {
        fail("declarations are not accepted inside elements");
      } else {
        flush_text();
        node.children.push_back(element(depth + 1));
      }
    }
  }

  std::string_view s_;
  XmlLimits limits_;
  std::size_t pos_ = 0;
  std::size_t nodes_ = 0;
};

void write_start_tag(const XmlNode& node, std::string& out) {
  out += '<';
  out += node.name;
  for (const auto& [key, value] : node.attributes) {
    out += ' ';
    out += key;
    out += "=\"";
    out += xml_escape(value);
    out += '"';
  }
}

// Without any formatting: the content of an element with text in it, where
// indentation would become part of the text.
void write_inline(const XmlNode& node, std::string& out) {
  if (node.is_text()) {
    out += xml_escape(node.text);
    return;
  }
  write_start_tag(node, out);
  if (node.children.empty()) {
    out += " />";
    return;
  }
  out += '>';
  for (const auto& c : node.children) write_inline(c, out);
  out += "</";
  out += node.name;
  out += '>';
}

void write_node(const XmlNode& node, int depth, std::string& out) {
  out.append(static_cast<std::size_t>(depth), '\t');
  const bool has_text = std::any_of(node.children.begin(), node.children.end(), [](const XmlNode& c) { return c.is_text(); });
  if (node.is_text() || node.children.empty() || has_text) {
    write_inline(node, out);
    out += '\n';
    return;
  }
  write_start_tag(node, out);
  out += ">\n";
  for (const auto& c : node.children) write_node(c, depth + 1, out);
  out.append(static_cast<std::size_t>(depth), '\t');
  out += "</";
  out += node.name;
  out += ">\n";
}

}  // namespace

XmlNode parse_xml(std::string_view document, const XmlLimits& limits) { return Reader(document, limits).document(); }

std::string write_xml(const XmlNode& root) {
  std::string out = "<?xml version=\"1.0\"?>\n";
  write_node(root, 0, out);
  return out;
}

std::string xml_escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

}  // namespace dnfkit::io

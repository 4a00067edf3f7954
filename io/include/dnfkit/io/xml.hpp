#pragma once
// The XML of stream descriptions (Lab Streaming Layer's, which XDF files
// carry too) and of the reports' HTML escaping: a small element tree,
// a writer in liblsl's layout (declaration, tab indentation) and a
// defensive reader for what peers send (UDP shortinfo replies, TCP
// fullinfo documents): bounded size, depth and element count; no DOCTYPE
// (so no entity expansion); the five predefined entities, character
// references, comments, processing instructions and CDATA. Attributes are
// read and kept but play no part in LSL.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace dnfkit::io {

/// An element or, with an empty name, a text node.
struct XmlNode {
  std::string name;  ///< empty for a text node
  std::string text;  ///< a text node's characters (an element has none of its own)
  std::vector<std::pair<std::string, std::string>> attributes;
  std::vector<XmlNode> children;

  [[nodiscard]] bool is_text() const noexcept { return name.empty(); }
  /// Appends a child element (with one text child when `text` is not
  /// empty) and returns it.
  XmlNode& add(std::string child_name, std::string child_text = {});
  /// The first child element called `child_name`, or nullptr.
  [[nodiscard]] const XmlNode* child(std::string_view child_name) const noexcept;
  [[nodiscard]] XmlNode* child(std::string_view child_name) noexcept;
  /// The direct text children, concatenated (pugixml's child_value()
  /// for the usual single text child).
  [[nodiscard]] std::string own_text() const;
  /// XPath's string-value: every descendant text node in document order.
  [[nodiscard]] std::string string_value() const;
  /// own_text() of the first child element called `child_name`, "" without one.
  [[nodiscard]] std::string child_text(std::string_view child_name) const;
};

struct XmlLimits {
  std::size_t max_bytes = std::size_t{1} << 20;
  std::size_t max_depth = 32;
  std::size_t max_nodes = 200000;
};

/// Parses a document with one root element. Throws std::runtime_error
/// "XML line L: ..." for malformed input or input past the limits.
XmlNode parse_xml(std::string_view document, const XmlLimits& limits = {});
/// `<?xml version="1.0"?>`, then `root` with one tab per level; an element
/// with text in it is written on one line as it is (so that parse_xml reads
/// back the same text), an empty one as `<name />`.
std::string write_xml(const XmlNode& root);
/// Text or attribute value escaped for XML (& < > " ').
std::string xml_escape(std::string_view text);

}  // namespace dnfkit::io

#pragma once
// Resolver queries: the subset of XPath 1.0 that LSL resolvers send and
// users write, evaluated as a boolean with <info> as the context node
// (../shared/docs/lsl.md section 2), on the outlet's full document.
//
// Supported:
//   - location paths of child steps: name, desc/channels/channel/label
//     (a leading "/info/" or "info/" from the document root is accepted);
//   - literals in '' or "", numbers (123, 1.5, -2);
//   - = != < <= > >= with XPath's rules: a path compared with a literal is
//     true when any selected element's string value matches; with a
//     number, when any element's value read as a number does
//     (nominal_srate=250 matches "250.0000000000000", nominal_srate='250'
//     does not, as in liblsl);
//   - and, or, not(...), parentheses, true(), false(),
//     starts-with(a, b), contains(a, b), string(a), number(a),
//     string-length(a), count(path).
// Anything else (predicates [..], attributes @, axes, arithmetic) is a
// parse error; an outlet answers such a query with silence, as liblsl does
// for a query it cannot parse. Queries are limited in length and nesting,
// so that a peer's datagram costs bounded time.

#include <cstddef>
#include <memory>
#include <string>
#include <string_view>

#include "dnfkit/lsl/stream_info.hpp"

namespace dnfkit::lsl {

inline constexpr std::size_t kMaxQueryBytes = 8192;
inline constexpr std::size_t kMaxQueryDepth = 64;

class Query {
 public:
  /// Throws std::invalid_argument "query: at column C: ..." for a query
  /// outside the subset, longer than kMaxQueryBytes or nested deeper than
  /// kMaxQueryDepth. An empty (or blank) query matches every stream.
  static Query parse(std::string_view text);
  Query(Query&&) noexcept;
  Query& operator=(Query&&) noexcept;
  ~Query();
  /// The query's boolean value with `info` (the <info> element) as context.
  [[nodiscard]] bool matches(const XmlNode& info) const;

  struct Node;

 private:
  explicit Query(std::unique_ptr<Node> root);
  std::unique_ptr<Node> root_;
  bool absolute_ = false;  ///< a path from the document root (/info/...)
};

/// `value` as an XPath literal: in '' unless it holds a ', then in "";
/// "" when it holds both (no XPath 1.0 literal can).
std::string query_literal(std::string_view value);

}  // namespace dnfkit::lsl

#include "dnfkit/lsl/query.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <variant>
#include <vector>

namespace dnfkit::lsl {

enum class CompareOp { eq, ne, lt, le, gt, ge };

struct Query::Node {
  enum class Kind { any, all, chain, literal, number, path, function } kind = Kind::literal;
  std::vector<Node> operands;  // any/all: the terms; chain: the compared values; function: the arguments
  std::vector<CompareOp> ops;  // chain: ops[i] between operands[i] and operands[i + 1]
  std::string text;            // literal: its value; function: its name
  double number = 0;
  bool absolute = false;            // path: from the document root (/info/...)
  std::vector<std::string> steps;   // path: element names, "." for the context node
};

namespace {

using Node = Query::Node;

// Values ---------------------------------------------------------------------

using NodeSet = std::vector<const XmlNode*>;
using Value = std::variant<NodeSet, std::string, double, bool>;

// XPath's number(): optional minus, digits with an optional point; else NaN.
double string_to_number(std::string_view s) {
  const auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; };
  while (!s.empty() && blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && blank(s.back())) s.remove_suffix(1);
  std::size_t i = (!s.empty() && s[0] == '-') ? 1 : 0;
  std::size_t digits = 0;
  for (; i < s.size() && s[i] >= '0' && s[i] <= '9'; ++i) ++digits;
  if (i < s.size() && s[i] == '.') {
    for (++i; i < s.size() && s[i] >= '0' && s[i] <= '9'; ++i) ++digits;
  }
  if (digits == 0 || i != s.size()) return std::nan("");
  double value = 0;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (ec != std::errc() || p != s.data() + s.size()) return std::nan("");
  return value;
}

std::string number_to_string(double x) {
  if (std::isnan(x)) return "NaN";
  if (std::isinf(x)) return x > 0 ? "Infinity" : "-Infinity";
  if (x == 0) return "0";
  char text[64];
  if (x == std::trunc(x) && std::abs(x) < 1e15) {
    std::snprintf(text, sizeof text, "%.0f", x);
  } else {
    std::snprintf(text, sizeof text, "%.17g", x);
  }
  return text;
}

bool to_bool(const Value& v) {
  if (const auto* n = std::get_if<NodeSet>(&v)) return !n->empty();
  if (const auto* s = std::get_if<std::string>(&v)) return !s->empty();
  if (const auto* d = std::get_if<double>(&v)) return *d != 0 && !std::isnan(*d);
  return std::get<bool>(v);
}

std::string to_string(const Value& v) {
  if (const auto* n = std::get_if<NodeSet>(&v)) return n->empty() ? std::string() : n->front()->string_value();
  if (const auto* s = std::get_if<std::string>(&v)) return *s;
  if (const auto* d = std::get_if<double>(&v)) return number_to_string(*d);
  return std::get<bool>(v) ? "true" : "false";
}

double to_number(const Value& v) {
  if (const auto* d = std::get_if<double>(&v)) return *d;
  if (const auto* b = std::get_if<bool>(&v)) return *b ? 1.0 : 0.0;
  return string_to_number(to_string(v));
}

bool compare_numbers(double a, CompareOp op, double b) {
  switch (op) {
    case CompareOp::eq: return a == b;
    case CompareOp::ne: return a != b;
    case CompareOp::lt: return a < b;
    case CompareOp::le: return a <= b;
    case CompareOp::gt: return a > b;
    case CompareOp::ge: return a >= b;
  }
  return false;
}

bool equality(CompareOp op) { return op == CompareOp::eq || op == CompareOp::ne; }

CompareOp mirrored(CompareOp op) {
  switch (op) {
    case CompareOp::lt: return CompareOp::gt;
    case CompareOp::le: return CompareOp::ge;
    case CompareOp::gt: return CompareOp::lt;
    case CompareOp::ge: return CompareOp::le;
    default: return op;
  }
}

// A node set against a value that is not one (XPath 1.0, 3.4).
bool compare_set(const NodeSet& set, CompareOp op, const Value& other) {
  if (const auto* b = std::get_if<bool>(&other)) {
    return equality(op) ? ((!set.empty() == *b) == (op == CompareOp::eq)) : compare_numbers(set.empty() ? 0 : 1, op, *b ? 1 : 0);
  }
  if (const auto* d = std::get_if<double>(&other)) {
    for (const XmlNode* n : set) {
      if (compare_numbers(string_to_number(n->string_value()), op, *d)) return true;
    }
    return false;
  }
  const auto& s = std::get<std::string>(other);
  for (const XmlNode* n : set) {
    if (equality(op) ? ((n->string_value() == s) == (op == CompareOp::eq))
                     : compare_numbers(string_to_number(n->string_value()), op, string_to_number(s))) {
      return true;
    }
  }
  return false;
}

bool compare(const Value& a, CompareOp op, const Value& b) {
  const auto* sa = std::get_if<NodeSet>(&a);
  const auto* sb = std::get_if<NodeSet>(&b);
  if (sa && sb) {
    for (const XmlNode* x : *sa) {
      const auto xs = x->string_value();
      for (const XmlNode* y : *sb) {
        if (equality(op) ? ((xs == y->string_value()) == (op == CompareOp::eq))
                         : compare_numbers(string_to_number(xs), op, string_to_number(y->string_value()))) {
          return true;
        }
      }
    }
    return false;
  }
  if (sa) return compare_set(*sa, op, b);
  if (sb) return compare_set(*sb, mirrored(op), a);
  if (equality(op)) {
    const bool eq = [&] {
      if (std::holds_alternative<bool>(a) || std::holds_alternative<bool>(b)) return to_bool(a) == to_bool(b);
      if (std::holds_alternative<double>(a) || std::holds_alternative<double>(b)) return to_number(a) == to_number(b);
      return to_string(a) == to_string(b);
    }();
    return eq == (op == CompareOp::eq);
  }
  return compare_numbers(to_number(a), op, to_number(b));
}

// Evaluation -------------------------------------------------------------------

struct Context {
  const XmlNode& info;
  XmlNode root;  // the document node above <info>, for absolute paths
};

Value evaluate(const Node& node, const Context& context);

NodeSet select(const Node& path, const Context& context) {
  NodeSet current{path.absolute ? &context.root : &context.info};
  for (const auto& step : path.steps) {
    if (step == ".") continue;
    NodeSet next;
    for (const XmlNode* n : current) {
      for (const auto& c : n->children) {
        if (!c.is_text() && c.name == step) next.push_back(&c);
      }
    }
    current = std::move(next);
    if (current.empty()) break;
  }
  return current;
}

Value call(const Node& f, const Context& context) {
  const auto arg = [&](std::size_t i) { return evaluate(f.operands[i], context); };
  const auto& name = f.text;
  if (name == "not") return !to_bool(arg(0));
  if (name == "true") return true;
  if (name == "false") return false;
  if (name == "starts-with") return to_string(arg(0)).starts_with(to_string(arg(1)));
  if (name == "contains") return to_string(arg(0)).find(to_string(arg(1))) != std::string::npos;
  if (name == "string") return f.operands.empty() ? context.info.string_value() : to_string(arg(0));
  if (name == "number") return f.operands.empty() ? string_to_number(context.info.string_value()) : to_number(arg(0));
  if (name == "string-length") {
    const auto s = f.operands.empty() ? context.info.string_value() : to_string(arg(0));
    double characters = 0;  // UTF-8 code points
    for (const char c : s) characters += (static_cast<unsigned char>(c) & 0xc0) != 0x80 ? 1 : 0;
    return characters;
  }
  if (name == "count") return static_cast<double>(std::get<NodeSet>(arg(0)).size());
  return false;  // not reached: the parser accepts only the names above
}

Value evaluate(const Node& node, const Context& context) {
  switch (node.kind) {
    case Node::Kind::any:
      for (const auto& term : node.operands) {
        if (to_bool(evaluate(term, context))) return true;
      }
      return false;
    case Node::Kind::all:
      for (const auto& term : node.operands) {
        if (!to_bool(evaluate(term, context))) return false;
      }
      return true;
    case Node::Kind::chain: {
      // Left to right, iteratively: a = b = c is (a = b) = c.
      Value value = evaluate(node.operands[0], context);
      for (std::size_t i = 0; i < node.ops.size(); ++i) value = compare(value, node.ops[i], evaluate(node.operands[i + 1], context));
      return value;
    }
    case Node::Kind::literal: return node.text;
    case Node::Kind::number: return node.number;
    case Node::Kind::path: return select(node, context);
    case Node::Kind::function: return call(node, context);
  }
  return false;
}

// Parsing ----------------------------------------------------------------------

struct Token {
  enum class Kind { end, lparen, rparen, comma, slash, op, literal, number, name } kind = Kind::end;
  std::string text;
  CompareOp op = CompareOp::eq;
  double number = 0;
  std::size_t column = 0;
};

bool name_start(char c) {
  const auto u = static_cast<unsigned char>(c);
  return (u >= 'A' && u <= 'Z') || (u >= 'a' && u <= 'z') || u == '_' || u >= 0x80;
}
bool name_char(char c) { return name_start(c) || (c >= '0' && c <= '9') || c == '-' || c == '.'; }
bool digit(char c) { return c >= '0' && c <= '9'; }

class Parser {
 public:
  explicit Parser(std::string_view text) : s_(text) { advance(); }

  Node parse() {
    if (token_.kind == Token::Kind::end) {
      Node always{.kind = Node::Kind::function, .text = "true"};
      return always;
    }
    Node root = or_expr(0);
    if (token_.kind != Token::Kind::end) fail("unexpected '" + token_.text + "'");
    return root;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw std::invalid_argument("query: at column " + std::to_string(token_.column + 1) + ": " + what);
  }

  void advance() {
    while (pos_ < s_.size() && (s_[pos_] == ' ' || s_[pos_] == '\t' || s_[pos_] == '\r' || s_[pos_] == '\n')) ++pos_;
    token_ = Token{.column = pos_};
    if (pos_ >= s_.size()) return;
    const char c = s_[pos_];
    const auto single = [&](Token::Kind kind) {
      token_.kind = kind;
      token_.text = std::string(1, c);
      ++pos_;
    };
    const auto next_is = [&](char n) { return pos_ + 1 < s_.size() && s_[pos_ + 1] == n; };
    if (c == '(') return single(Token::Kind::lparen);
    if (c == ')') return single(Token::Kind::rparen);
    if (c == ',') return single(Token::Kind::comma);
    if (c == '/') {
      if (next_is('/')) fail("'//' is not supported");
      return single(Token::Kind::slash);
    }
    if (c == '=' || c == '<' || c == '>' || (c == '!' && next_is('='))) {
      token_.kind = Token::Kind::op;
      const bool with_equals = c != '=' && next_is('=');
      token_.text = std::string(s_.substr(pos_, with_equals ? 2 : 1));
      token_.op = c == '=' ? CompareOp::eq
                  : c == '!' ? CompareOp::ne
                  : c == '<' ? (with_equals ? CompareOp::le : CompareOp::lt)
                             : (with_equals ? CompareOp::ge : CompareOp::gt);
      pos_ += token_.text.size();
      return;
    }
    if (c == '\'' || c == '"') {
      const auto end = s_.find(c, pos_ + 1);
      if (end == std::string_view::npos) fail("unterminated literal");
      token_.kind = Token::Kind::literal;
      token_.text = std::string(s_.substr(pos_ + 1, end - pos_ - 1));
      pos_ = end + 1;
      return;
    }
    if (digit(c) || ((c == '.' || c == '-') && pos_ + 1 < s_.size() && (digit(s_[pos_ + 1]) || s_[pos_ + 1] == '.'))) {
      const auto start = pos_;
      if (c == '-') ++pos_;
      while (pos_ < s_.size() && digit(s_[pos_])) ++pos_;
      if (pos_ < s_.size() && s_[pos_] == '.') {
        ++pos_;
        while (pos_ < s_.size() && digit(s_[pos_])) ++pos_;
      }
      token_.kind = Token::Kind::number;
      token_.text = std::string(s_.substr(start, pos_ - start));
      token_.number = string_to_number(token_.text);
      if (std::isnan(token_.number)) fail("bad number '" + token_.text + "'");
      return;
    }
    if (c == '.') return single(Token::Kind::name);  // the context node
    if (name_start(c)) {
      const auto start = pos_;
      while (pos_ < s_.size() && name_char(s_[pos_])) ++pos_;
      token_.kind = Token::Kind::name;
      token_.text = std::string(s_.substr(start, pos_ - start));
      return;
    }
    token_.text = std::string(1, c);
    fail("unexpected character '" + token_.text + "'");
  }

  [[nodiscard]] bool keyword(std::string_view word) const { return token_.kind == Token::Kind::name && token_.text == word; }

  void enter(std::size_t depth) const {
    if (depth > kMaxQueryDepth) fail("nested deeper than " + std::to_string(kMaxQueryDepth));
  }

  Node or_expr(std::size_t depth) {
    enter(depth);
    Node first = and_expr(depth);
    if (!keyword("or")) return first;
    Node any{.kind = Node::Kind::any};
    any.operands.push_back(std::move(first));
    while (keyword("or")) {
      advance();
      any.operands.push_back(and_expr(depth));
    }
    return any;
  }

  Node and_expr(std::size_t depth) {
    Node first = comparison(depth);
    if (!keyword("and")) return first;
    Node all{.kind = Node::Kind::all};
    all.operands.push_back(std::move(first));
    while (keyword("and")) {
      advance();
      all.operands.push_back(comparison(depth));
    }
    return all;
  }

  // Equality and relational operators as one left-to-right chain (XPath
  // binds relational tighter; a chain of mixed operators is left as
  // written, which no LSL query needs otherwise).
  Node comparison(std::size_t depth) {
    Node first = primary(depth);
    if (token_.kind != Token::Kind::op) return first;
    Node chain{.kind = Node::Kind::chain};
    chain.operands.push_back(std::move(first));
    while (token_.kind == Token::Kind::op) {
      chain.ops.push_back(token_.op);
      advance();
      chain.operands.push_back(primary(depth));
    }
    return chain;
  }

  Node primary(std::size_t depth) {
    switch (token_.kind) {
      case Token::Kind::lparen: {
        advance();
        Node inner = or_expr(depth + 1);
        if (token_.kind != Token::Kind::rparen) fail("expected ')'");
        advance();
        return inner;
      }
      case Token::Kind::literal: {
        Node n{.kind = Node::Kind::literal, .text = token_.text};
        advance();
        return n;
      }
      case Token::Kind::number: {
        Node n{.kind = Node::Kind::number, .number = token_.number};
        advance();
        return n;
      }
      case Token::Kind::slash:
      case Token::Kind::name: return path_or_call(depth);
      case Token::Kind::end: fail("unexpected end of the query");
      default: fail("unexpected '" + token_.text + "'");
    }
  }

  Node path_or_call(std::size_t depth) {
    Node path{.kind = Node::Kind::path};
    if (token_.kind == Token::Kind::slash) {
      path.absolute = true;
      advance();
      if (token_.kind != Token::Kind::name) fail("expected an element name after '/'");
    }
    std::string name = token_.text;
    advance();
    if (!path.absolute && token_.kind == Token::Kind::lparen) return function(std::move(name), depth);
    path.steps.push_back(std::move(name));
    while (token_.kind == Token::Kind::slash) {
      advance();
      if (token_.kind != Token::Kind::name) fail("expected an element name after '/'");
      path.steps.push_back(token_.text);
      advance();
    }
    if (token_.kind == Token::Kind::lparen) fail("a function call cannot follow a path");
    return path;
  }

  Node function(std::string name, std::size_t depth) {
    enter(depth + 1);
    struct Arity {
      const char* name;
      std::size_t min, max;
    };
    static constexpr Arity kFunctions[] = {{"not", 1, 1},      {"true", 0, 0},     {"false", 0, 0},
                                           {"starts-with", 2, 2}, {"contains", 2, 2}, {"string", 0, 1},
                                           {"number", 0, 1},   {"string-length", 0, 1}, {"count", 1, 1}};
    const Arity* arity = nullptr;
    for (const auto& f : kFunctions) {
      if (name == f.name) arity = &f;
    }
    if (arity == nullptr) fail("unknown function " + name + "()");
    advance();  // '('
    Node call_node{.kind = Node::Kind::function, .text = std::move(name)};
    if (token_.kind != Token::Kind::rparen) {
      for (;;) {
        call_node.operands.push_back(or_expr(depth + 1));
        if (token_.kind != Token::Kind::comma) break;
        advance();
      }
    }
    if (token_.kind != Token::Kind::rparen) fail("expected ')' after the arguments of " + call_node.text + "()");
    if (call_node.operands.size() < arity->min || call_node.operands.size() > arity->max) {
      fail(call_node.text + "() takes " + std::to_string(arity->min) +
           (arity->max != arity->min ? " or " + std::to_string(arity->max) : std::string()) + " argument(s)");
    }
    if (call_node.text == "count" && call_node.operands[0].kind != Node::Kind::path) fail("count() takes a path");
    advance();
    return call_node;
  }

  std::string_view s_;
  std::size_t pos_ = 0;
  Token token_;
};

}  // namespace

namespace {
bool has_absolute_path(const Node& n) {
  if (n.kind == Node::Kind::path && n.absolute) return true;
  for (const auto& o : n.operands) {
    if (has_absolute_path(o)) return true;
  }
  return false;
}
}  // namespace

Query::Query(std::unique_ptr<Node> root) : root_(std::move(root)), absolute_(has_absolute_path(*root_)) {}
Query::Query(Query&&) noexcept = default;
Query& Query::operator=(Query&&) noexcept = default;
Query::~Query() = default;

Query Query::parse(std::string_view text) {
  if (text.size() > kMaxQueryBytes) {
    throw std::invalid_argument("query: " + std::to_string(text.size()) + " bytes, more than the " +
                                std::to_string(kMaxQueryBytes) + " accepted");
  }
  return Query(std::make_unique<Node>(Parser(text).parse()));
}

bool Query::matches(const XmlNode& info) const {
  // Absolute paths start at the document node above <info>: it holds a copy
  // of the document only for a query that has such a path (rare).
  Context context{info, XmlNode{.name = "#document"}};
  if (absolute_) context.root.children.push_back(info);
  return to_bool(evaluate(*root_, context));
}

std::string query_literal(std::string_view value) {
  if (value.find('\'') == std::string_view::npos) return "'" + std::string(value) + "'";
  if (value.find('"') == std::string_view::npos) return "\"" + std::string(value) + "\"";
  return {};
}

}  // namespace dnfkit::lsl

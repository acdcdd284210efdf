#include "semform/kernel/expression.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <numbers>

namespace semform {

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
} // namespace

/// Recursive-descent parser emitting postfix code. Written by hand: the
/// grammar is tiny, we need exact error positions, `feature.param` names
/// and degree-based trigonometry, and Debian's muparser would still need a
/// wrapper for all three.
struct ExpressionParser {
  const std::string& s;
  const VariableResolver& resolve;
  const std::string& item;
  std::size_t pos = 0;
  int depth = 0; ///< nested sub-expressions (brackets, signs, powers) now open
  std::vector<Expression::Instr> code;
  std::vector<int> slots;

  [[noreturn]] void fail(const std::string& msg, std::size_t at) const {
    throw InputError(item, msg + " at position " + std::to_string(at + 1) + " in '" + s + "'");
  }
  void skip() {
    while (pos < s.size() && std::isspace(static_cast<unsigned char>(s[pos])))
      ++pos;
  }
  /// Matches an operator token, including the UTF-8 × ÷ −.
  bool eat(const char* tok) {
    skip();
    const std::size_t n = std::char_traits<char>::length(tok);
    if (s.compare(pos, n, tok) == 0) {
      pos += n;
      return true;
    }
    return false;
  }
  void emit(Expression::Op op, std::size_t at, int arg = 0, double value = 0) {
    code.push_back({op, arg, value, static_cast<int>(at + 1)});
  }

  void parseSum() {
    parseTerm();
    for (;;) {
      skip();
      const std::size_t at = pos;
      if (eat("+"))
        parseTerm(), emit(Expression::Op::Add, at);
      else if (eat("-") || eat("\xE2\x88\x92"))
        parseTerm(), emit(Expression::Op::Sub, at);
      else
        return;
    }
  }
  void parseTerm() {
    parseUnary();
    for (;;) {
      skip();
      const std::size_t at = pos;
      if (eat("*") || eat("\xC3\x97"))
        parseUnary(), emit(Expression::Op::Mul, at);
      else if (eat("/") || eat("\xC3\xB7"))
        parseUnary(), emit(Expression::Op::Div, at);
      else
        return;
    }
  }
  void parseUnary() {
    skip();
    const std::size_t at = pos;
    // Every recursion of the grammar passes here: bounded as the document
    // reader bounds JSON nesting, so no input can exhaust the stack.
    if (++depth > kMaxExpressionDepth)
      fail("nesting is deeper than " + std::to_string(kMaxExpressionDepth) + " levels", at);
    struct Leave {
      int& d;
      ~Leave() { --d; }
    } leave{depth};
    if (eat("-") || eat("\xE2\x88\x92")) {
      parseUnary();
      emit(Expression::Op::Neg, at);
    } else if (eat("+")) {
      parseUnary();
    } else {
      parsePower();
    }
  }
  void parsePower() {
    parsePrimary();
    skip();
    const std::size_t at = pos;
    if (eat("^")) {
      parseUnary();
      emit(Expression::Op::Pow, at);
    }
  }
  void parsePrimary() {
    skip();
    const std::size_t at = pos;
    if (pos >= s.size())
      fail("expected a number, name or '('", at);
    const char c = s[pos];
    if (std::isdigit(static_cast<unsigned char>(c)) || c == '.') {
      const char* begin = s.c_str() + pos;
      char* end = nullptr;
      const double v = std::strtod(begin, &end);
      if (end == begin)
        fail("malformed number", at);
      pos += static_cast<std::size_t>(end - begin);
      if (!std::isfinite(v))
        fail("number out of range", at);
      emit(Expression::Op::Const, at, 0, v);
      return;
    }
    if (eat("(")) {
      parseSum();
      if (!eat(")"))
        fail("expected ')'", pos);
      return;
    }
    if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
      std::string name;
      while (pos < s.size() && (std::isalnum(static_cast<unsigned char>(s[pos])) || s[pos] == '_' || s[pos] == '.'))
        name += s[pos++];
      skip();
      if (pos < s.size() && s[pos] == '(') {
        ++pos;
        int args = 0;
        skip();
        if (!eat(")")) {
          for (;;) {
            parseSum();
            ++args;
            if (eat(")"))
              break;
            if (!eat(","))
              fail("expected ',' or ')'", pos);
          }
        }
        struct Fn {
          const char* name;
          Expression::Op op;
          int minArgs, maxArgs;
        };
        static const Fn fns[] = {{"sqrt", Expression::Op::Sqrt, 1, 1}, {"abs", Expression::Op::Abs, 1, 1},
                                 {"sin", Expression::Op::Sin, 1, 1},   {"cos", Expression::Op::Cos, 1, 1},
                                 {"tan", Expression::Op::Tan, 1, 1},   {"asin", Expression::Op::Asin, 1, 1},
                                 {"acos", Expression::Op::Acos, 1, 1}, {"atan", Expression::Op::Atan, 1, 1},
                                 {"min", Expression::Op::Min, 2, 64},  {"max", Expression::Op::Max, 2, 64}};
        for (const Fn& f : fns)
          if (name == f.name) {
            if (args < f.minArgs || args > f.maxArgs)
              fail("function '" + name + "' takes " +
                       (f.minArgs == f.maxArgs ? std::to_string(f.minArgs) : "at least " + std::to_string(f.minArgs)) +
                       " argument(s), got " + std::to_string(args),
                   at);
            emit(f.op, at, args);
            return;
          }
        fail("unknown function '" + name + "'", at);
      }
      if (name == "pi") {
        emit(Expression::Op::Const, at, 0, std::numbers::pi);
        return;
      }
      const std::optional<int> slot = resolve ? resolve(name) : std::nullopt;
      if (!slot)
        fail("unknown name '" + name + "'", at);
      emit(Expression::Op::Var, at, *slot);
      slots.push_back(*slot);
      return;
    }
    fail(std::string("unexpected '") + c + "'", at);
  }
};

Expression Expression::parse(const std::string& text, const VariableResolver& resolver, const std::string& item) {
  ExpressionParser p{text, resolver, item, 0, 0, {}, {}};
  p.skip();
  if (p.pos >= text.size())
    throw InputError(item, "empty expression");
  p.parseSum();
  p.skip();
  if (p.pos != text.size())
    p.fail("unexpected '" + text.substr(p.pos, 1) + "'", p.pos);
  Expression e;
  e.text_ = text;
  e.item_ = item;
  e.code_ = std::move(p.code);
  std::sort(p.slots.begin(), p.slots.end());
  p.slots.erase(std::unique(p.slots.begin(), p.slots.end()), p.slots.end());
  e.slots_ = std::move(p.slots);
  int depth = 0;
  for (const auto& in : e.code_) {
    switch (in.op) {
    case Op::Const:
    case Op::Var: ++depth; break;
    case Op::Add:
    case Op::Sub:
    case Op::Mul:
    case Op::Div:
    case Op::Pow: --depth; break;
    case Op::Min:
    case Op::Max: depth -= in.arg - 1; break;
    default: break;
    }
    e.maxStack_ = std::max(e.maxStack_, depth);
  }
  return e;
}

Expression Expression::constant(double v) {
  Expression e;
  e.text_ = formatNumber(v);
  e.code_.push_back({Op::Const, 0, v, 1});
  e.maxStack_ = 1;
  return e;
}

double Expression::evaluate(const double* slots) const {
  double small[32] = {};
  std::vector<double> big;
  double* st = small;
  if (maxStack_ > 32) {
    big.resize(static_cast<std::size_t>(maxStack_));
    st = big.data();
  }
  int sp = 0;
  const auto fail = [&](const Instr& in, const std::string& msg) -> double {
    throw InputError(item_, msg + " at position " + std::to_string(in.position) + " in '" + text_ + "'");
  };
  for (const Instr& in : code_) {
    switch (in.op) {
    case Op::Const: st[sp++] = in.value; break;
    case Op::Var: st[sp++] = slots[in.arg]; break;
    case Op::Add: --sp, st[sp - 1] += st[sp]; break;
    case Op::Sub: --sp, st[sp - 1] -= st[sp]; break;
    case Op::Mul: --sp, st[sp - 1] *= st[sp]; break;
    case Op::Div:
      --sp;
      if (st[sp] == 0)
        fail(in, "division by zero");
      st[sp - 1] /= st[sp];
      break;
    case Op::Pow: --sp, st[sp - 1] = std::pow(st[sp - 1], st[sp]); break;
    case Op::Neg: st[sp - 1] = -st[sp - 1]; break;
    case Op::Sqrt:
      if (st[sp - 1] < 0)
        fail(in, "square root of a negative number (" + formatNumber(st[sp - 1]) + ")");
      st[sp - 1] = std::sqrt(st[sp - 1]);
      break;
    case Op::Abs: st[sp - 1] = std::abs(st[sp - 1]); break;
    case Op::Sin: st[sp - 1] = std::sin(st[sp - 1] * kDeg); break;
    case Op::Cos: st[sp - 1] = std::cos(st[sp - 1] * kDeg); break;
    case Op::Tan: st[sp - 1] = std::tan(st[sp - 1] * kDeg); break;
    case Op::Asin:
      if (std::abs(st[sp - 1]) > 1)
        fail(in, "asin of a number outside [-1, 1]");
      st[sp - 1] = std::asin(st[sp - 1]) / kDeg;
      break;
    case Op::Acos:
      if (std::abs(st[sp - 1]) > 1)
        fail(in, "acos of a number outside [-1, 1]");
      st[sp - 1] = std::acos(st[sp - 1]) / kDeg;
      break;
    case Op::Atan: st[sp - 1] = std::atan(st[sp - 1]) / kDeg; break;
    case Op::Min:
    case Op::Max: {
      double r = st[sp - in.arg];
      for (int k = 1; k < in.arg; ++k)
        r = in.op == Op::Min ? std::min(r, st[sp - in.arg + k]) : std::max(r, st[sp - in.arg + k]);
      sp -= in.arg - 1;
      st[sp - 1] = r;
      break;
    }
    }
    if (!std::isfinite(st[sp - 1]))
      fail(in, "the result is not a finite number");
  }
  return st[0];
}

Relation Relation::parse(const std::string& text, const VariableResolver& resolver, const std::string& item) {
  // Find the (single) comparison operator outside parentheses.
  int depth = 0;
  std::size_t at = std::string::npos, len = 0;
  Kind kind = Kind::Equal;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '(')
      ++depth;
    if (c == ')')
      --depth;
    if (depth != 0 || (c != '<' && c != '>' && c != '='))
      continue;
    if (at != std::string::npos)
      throw InputError(item, "more than one comparison at position " + std::to_string(i + 1) + " in '" + text + "'");
    at = i;
    const bool eq = i + 1 < text.size() && text[i + 1] == '=';
    if (c == '=' && !eq)
      throw InputError(item, "use '==' for equality at position " + std::to_string(i + 1) + " in '" + text + "'");
    kind = c == '<'   ? (eq ? Kind::LessEqual : Kind::Less)
           : c == '>' ? (eq ? Kind::GreaterEqual : Kind::Greater)
                      : Kind::Equal;
    len = eq ? 2 : 1;
    i += len - 1;
  }
  if (at == std::string::npos)
    throw InputError(item, "a relation needs one of < <= == >= > in '" + text + "'");
  Relation r;
  r.text_ = text;
  r.kind_ = kind;
  r.lhs_ = Expression::parse(text.substr(0, at), resolver, item);
  try {
    r.rhs_ = Expression::parse(text.substr(at + len), resolver, item);
  } catch (const InputError& e) {
    throw InputError(item, e.message() + " (right-hand side of '" + text + "')");
  }
  return r;
}

bool Relation::holds(const double* slots, double tol) const {
  const double m = margin(slots);
  switch (kind_) {
  case Kind::Less: return m < 0;
  case Kind::LessEqual: return m <= tol;
  case Kind::Equal: return std::abs(m) <= tol;
  case Kind::GreaterEqual: return m >= -tol;
  case Kind::Greater: return m > 0;
  }
  return false;
}

std::vector<int> Relation::slots() const {
  std::vector<int> s = lhs_.slots();
  s.insert(s.end(), rhs_.slots().begin(), rhs_.slots().end());
  std::sort(s.begin(), s.end());
  s.erase(std::unique(s.begin(), s.end()), s.end());
  return s;
}

} // namespace semform

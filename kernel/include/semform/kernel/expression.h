#pragma once

#include "semform/nurbs/error.h"

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace semform {

/// Maps a variable name (`length`, `hole.radius`) to a slot index, or
/// nullopt when the name is unknown.
using VariableResolver = std::function<std::optional<int>(const std::string&)>;

/// Sub-expressions (brackets, signs, powers) nested deeper than this are
/// refused, as JSON nesting is (JsonLimits::maxDepth).
inline constexpr int kMaxExpressionDepth = 64;

/// A parsed arithmetic expression over named variables, compiled once to a
/// postfix program and evaluated without allocation.
///
/// Grammar: numbers, variables (`name` or `feature.name`), `+ - * /` (also
/// `× ÷ −`), `^`, unary minus, parentheses, `pi`, and the functions `sqrt`,
/// `abs`, `sin`, `cos`, `tan`, `asin`, `acos`, `atan` (angles in degrees, as
/// everywhere in semform documents), `min`, `max` (two or more arguments).
class Expression {
public:
  Expression() = default;
  /// Parses `text`; throws InputError naming `item` with the position of the
  /// problem (unknown name, syntax error, nesting deeper than
  /// kMaxExpressionDepth). A null resolver admits no variables.
  static Expression parse(const std::string& text, const VariableResolver& resolver,
                          const std::string& item = "expression");
  /// A constant.
  static Expression constant(double v);

  /// Evaluates with slot values; throws InputError (naming the expression and
  /// position) on division by zero or a result that is not a finite number.
  double evaluate(const double* slots) const;
  const std::string& text() const { return text_; }
  /// Slots the expression reads (sorted, unique).
  const std::vector<int>& slots() const { return slots_; }
  bool isConstant() const { return slots_.empty(); }

private:
  friend struct ExpressionParser;
  enum class Op : unsigned char {
    Const,
    Var,
    Add,
    Sub,
    Mul,
    Div,
    Pow,
    Neg,
    Sqrt,
    Abs,
    Sin,
    Cos,
    Tan,
    Asin,
    Acos,
    Atan,
    Min,
    Max
  };
  struct Instr {
    Op op;
    int arg = 0;      ///< slot (Var), argument count (Min/Max)
    double value = 0; ///< Const
    int position = 0; ///< source column (1-based) for messages
  };
  std::string text_, item_;
  std::vector<Instr> code_;
  std::vector<int> slots_;
  int maxStack_ = 0;
};

/// lhs OP rhs with OP one of < <= == >= >.
class Relation {
public:
  enum class Kind { Less, LessEqual, Equal, GreaterEqual, Greater };
  static Relation parse(const std::string& text, const VariableResolver& resolver,
                        const std::string& item = "relation");

  /// Whether it holds; `==` holds within `tolerance` (absolute).
  bool holds(const double* slots, double tolerance = 1e-9) const;
  /// lhs - rhs (how far from the boundary; sign depends on the kind).
  double margin(const double* slots) const { return lhs_.evaluate(slots) - rhs_.evaluate(slots); }
  Kind kind() const { return kind_; }
  const Expression& lhs() const { return lhs_; }
  const Expression& rhs() const { return rhs_; }
  const std::string& text() const { return text_; }
  std::vector<int> slots() const;

private:
  Expression lhs_, rhs_;
  Kind kind_ = Kind::Equal;
  std::string text_;
};

} // namespace semform

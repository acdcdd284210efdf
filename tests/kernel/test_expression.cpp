#include "semform/kernel/expression.h"
#include "test_util.h"

using namespace semform;
using semform::test::throwsInputError;

namespace {
const VariableResolver vars = [](const std::string& n) -> std::optional<int> {
  if (n == "length")
    return 0;
  if (n == "width")
    return 1;
  if (n == "hole.radius")
    return 2;
  return std::nullopt;
};
const double slots[3] = {30, 20, 4};
double eval(const std::string& s) {
  return Expression::parse(s, vars).evaluate(slots);
}
} // namespace

TEST(Expression, ArithmeticAndPrecedence) {
  EXPECT_DOUBLE_EQ(eval("1 + 2 * 3"), 7);
  EXPECT_DOUBLE_EQ(eval("(1 + 2) * 3"), 9);
  EXPECT_DOUBLE_EQ(eval("-2 ^ 2"), -4);
  EXPECT_DOUBLE_EQ(eval("2 ^ 3 ^ 2"), 512);
  EXPECT_DOUBLE_EQ(eval("length / 2 - width"), -5);
  EXPECT_DOUBLE_EQ(eval("hole.radius * 2"), 8);
  EXPECT_DOUBLE_EQ(eval("width \xC3\xB7 4 \xC3\x97 2 \xE2\x88\x92 1"), 9); // ÷ × −
  EXPECT_DOUBLE_EQ(eval("1e1 + .5"), 10.5);
}

TEST(Expression, FunctionsUseDegrees) {
  EXPECT_NEAR(eval("sin(30)"), 0.5, 1e-15);
  EXPECT_NEAR(eval("cos(60)"), 0.5, 1e-15);
  EXPECT_NEAR(eval("tan(45)"), 1.0, 1e-15);
  EXPECT_NEAR(eval("atan(1)"), 45.0, 1e-13);
  EXPECT_DOUBLE_EQ(eval("sqrt(length * 30)"), 30);
  EXPECT_DOUBLE_EQ(eval("min(length, width, 3)"), 3);
  EXPECT_DOUBLE_EQ(eval("max(length, width)"), 30);
  EXPECT_NEAR(eval("pi"), 3.14159265358979323846, 1e-15);
  EXPECT_TRUE(Expression::parse("2 * pi", vars).isConstant());
  EXPECT_EQ(Expression::parse("length + width * length", vars).slots(), (std::vector<int>{0, 1}));
}

TEST(Expression, ErrorsGiveThePosition) {
  EXPECT_TRUE(throwsInputError([] { eval("length + heigth"); }, "expression", "unknown name 'heigth' at position 10"));
  EXPECT_TRUE(throwsInputError([] { eval("(length + 1"); }, "expression", "expected ')'"));
  EXPECT_TRUE(throwsInputError([] { eval("length +"); }, "expression", "position 9"));
  EXPECT_TRUE(throwsInputError([] { eval("foo(1)"); }, "expression", "unknown function 'foo'"));
  EXPECT_TRUE(throwsInputError([] { eval("min(1)"); }, "expression", "at least 2"));
  EXPECT_TRUE(throwsInputError([] { eval(""); }, "expression", "empty"));
  EXPECT_TRUE(throwsInputError([] { eval("length / (width - 20)"); }, "expression", "division by zero at position 8"));
  EXPECT_TRUE(throwsInputError([] { eval("sqrt(width - 25)"); }, "expression", "negative"));
  EXPECT_TRUE(throwsInputError([] { eval("2 $ 3"); }, "expression", "unexpected '$'"));
}

TEST(Expression, Relations) {
  const Relation r = Relation::parse("height <= width / 2", [](const std::string& n) -> std::optional<int> {
    if (n == "height")
      return 0;
    if (n == "width")
      return 1;
    return std::nullopt;
  });
  double ok[2] = {8, 20}, bad[2] = {12, 20};
  EXPECT_TRUE(r.holds(ok));
  EXPECT_FALSE(r.holds(bad));
  EXPECT_DOUBLE_EQ(r.margin(bad), 2);
  EXPECT_EQ(r.kind(), Relation::Kind::LessEqual);
  EXPECT_TRUE(Relation::parse("length == 2 * 15", vars).holds(slots));
  EXPECT_FALSE(Relation::parse("length > 30", vars).holds(slots));
  EXPECT_TRUE(Relation::parse("min(length, 5) >= 5", vars).holds(slots));
  EXPECT_TRUE(throwsInputError([] { Relation::parse("length = 3", vars); }, "relation", "'=='"));
  EXPECT_TRUE(throwsInputError([] { Relation::parse("length + 3", vars); }, "relation", "needs one of"));
  EXPECT_TRUE(throwsInputError([] { Relation::parse("1 < length < 3", vars); }, "relation", "more than one"));
}

// libFuzzer target: the expression and relation parser (kernel/expression.h)
// on arbitrary text, with a few variables. The contract: an expression is
// parsed and evaluated, or refused with an InputError naming the item —
// never a crash, whatever the nesting (the parser recursed without a limit
// before: 15 000 brackets overflowed the stack).

#include "semform/kernel/expression.h"

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const semform::VariableResolver resolve = [](const std::string& name) -> std::optional<int> {
    if (name == "length" || name == "boss.height")
      return 0;
    if (name == "width" || name == "hole.radius")
      return 1;
    return std::nullopt;
  };
  const double slots[2] = {12.5, -3};
  const auto expect = [&](const semform::InputError& e, const char* item) {
    if (e.item() != item) {
      std::fprintf(stderr, "finding: a refusal that does not name '%s': %s\n", item, e.what());
      std::abort();
    }
  };
  try {
    const semform::Expression e = semform::Expression::parse(text, resolve, "expression");
    try {
      (void)e.evaluate(slots);
    } catch (const semform::InputError& x) {
      expect(x, "expression");
    }
  } catch (const semform::InputError& x) {
    expect(x, "expression");
  }
  try {
    const semform::Relation r = semform::Relation::parse(text, resolve, "relation");
    try {
      (void)r.holds(slots, 1e-9);
    } catch (const semform::InputError& x) {
      expect(x, "relation");
    }
  } catch (const semform::InputError& x) {
    expect(x, "relation");
  }
  return 0;
}

#pragma once

// The one call between semform::io (step.cpp, linked into every program) and
// the STEP plugin libsemform_step.so (step_writer.cpp, the only code that
// links Open CASCADE). Both sides are built together from these headers by
// the same compiler, so the call passes C++ objects; no exception crosses it.

#include "semform/io/step.h"

#include <string>
#include <vector>

namespace semform::io::detail {

struct StepCall {
  const std::string* path = nullptr;
  const std::vector<StepSolid>* solids = nullptr;
  const std::string* units = nullptr;
  StepSummary summary;
  bool failed = false;
  std::string item, message; ///< the InputError when failed
};

/// The plugin's entry point, looked up by name.
inline constexpr const char* kStepEntry = "semform_step_write";
using StepEntry = void (*)(StepCall*);

} // namespace semform::io::detail

#pragma once

// STEP export of exact NURBS B-reps (CLI.md `export`: features.step). The
// translator is Open CASCADE's (STEPCAFControl_Writer), in a plugin
// (libsemform_step.so) loaded on first use: nothing of OCCT shows here, and
// programs that link semform::io load OCCT only when they write STEP.

#include "semform/nurbs/brep.h"

#include <string>
#include <vector>

namespace semform::io {

/// One solid to write: its name (a feature id) and its B-rep, whose face
/// roles name the STEP faces (a solved feature's roles are its class's face names).
struct StepSolid {
  std::string name;
  const nurbs::Brep* brep = nullptr;
};

struct StepSummary {
  std::size_t solids = 0;
  std::size_t faces = 0;
};

/// Writes `solids` as one AP214 STEP file at `path` (atomically: the file
/// appears whole or not at all), each B-rep as a closed solid built from its
/// faces' exact NURBS surfaces (sewn along the shared edges), named by
/// `name`, its faces by their roles. Lengths are in `units` (mm, cm, m, um,
/// in, ft) and are written unscaled. Throws InputError naming the solid
/// when its faces do not sew into one closed solid, or the path when the
/// file cannot be written.
StepSummary writeStep(const std::string& path, const std::vector<StepSolid>& solids, const std::string& units);

/// Whether the STEP plugin loads (loading it if not yet loaded); when not,
/// `why` says where it was looked for. writeStep throws the same reason as
/// an InputError; callers that write several files ask first, so that a
/// missing plugin refuses the export before anything is written.
bool stepWriterAvailable(std::string* why = nullptr);

} // namespace semform::io

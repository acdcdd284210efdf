#pragma once

// The plugins semform keeps out of every process (the STEP translator,
// libsemform_step.so; MPI, libsemform_mpi.so): found where an install or
// this build put them, loaded the first time a process needs one, never
// closed (their libraries' registrations live until the process ends).

#include <string>

namespace semform::io {

/// Where to look for one plugin.
struct PluginPlaces {
  std::string file;      ///< its file name, e.g. "libsemform_step.so"
  std::string envVar;    ///< names the file to load instead of searching (that file only)
  std::string built;     ///< where this build put it
  std::string installed; ///< where the configured install puts it
};

/// The entry point `entry` of the plugin, loaded with `flags` (dlopen's);
/// nullptr with `why` (what was tried, what failed) when it is not found
/// or does not load. Looks, in order: $envVar when set; installed beside
/// the program or library this code is linked into (bin/ → lib/semform/,
/// lib/ → lib/semform/, and beside a library in lib/semform/ itself); the
/// build's place; the installed place.
void* loadPluginEntry(const PluginPlaces& places, const char* entry, int flags, std::string* why);

} // namespace semform::io

// Every command of the command line in one process (the voxel engine's
// entry, engine.cpp, and the fuzz targets): what runHere does not run itself.

#include "cli_common.h"

namespace semform::cli {

int run(std::vector<std::string> args) {
  if (const auto done = runHere(args, false))
    return *done;
  return guarded([&] {
    const std::string cmd = args[0];
    args.erase(args.begin());
    using Command = int (*)(std::vector<std::string>);
    static const std::pair<const char*, Command> kCommands[] = {{"cells", runCells},
                                                                {"export", runExport},
                                                                {"mesh", runMesh},
                                                                {"render", runRender},
                                                                {"check", runCheck},
                                                                {"edit", runEdit},
                                                                {"validate-class", runValidateClass},
                                                                {"serve", runServe},
                                                                {"sweep", runSweep}};
    for (const auto& [name, command] : kCommands)
      if (cmd == name)
        return command(std::move(args));
    throw std::logic_error("the command '" + cmd + "' is listed in cli.cpp but not dispatched");
  });
}

} // namespace semform::cli

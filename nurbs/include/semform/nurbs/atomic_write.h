#pragma once

#include <functional>
#include <ostream>
#include <string>

namespace semform {

/// Refuses (InputError naming the path, the NUL shown as `\0`) a path the
/// file system cannot hold: empty, or with a NUL byte, which the C library
/// would silently cut it at (so `out.json\0.bak` would write `out.json`).
/// Every read and write of a named file goes through this.
void requireValidPath(const std::string& path, const std::string& what = "path");

/// Writes a file atomically: `write` fills a temporary file next to `path`,
/// which is flushed and renamed over `path` only when everything succeeded.
/// On any failure (the callback throws, the disk is full, the folder does
/// not exist) the temporary file is removed, `path` is left as it was, and
/// InputError (naming the path) is thrown; another exception from the
/// callback becomes one ("the disk is full" when the stream failed). `binary` opens in binary mode.
void writeFileAtomically(const std::string& path, const std::function<void(std::ostream&)>& write, bool binary = false);

} // namespace semform

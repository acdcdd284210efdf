// An LD_PRELOAD library for tests/faults/test_write_faults.py: it stands
// between semform and the C library's write() and writev() for regular
// files (not stdout or stderr) and, as the environment asks,
//   SEMFORM_FAULT_WRITE_CHUNK=N      writes at most N bytes per call (short
//                                    writes, which every writer must loop on),
//   SEMFORM_FAULT_WRITE_DELAY_US=U   sleeps U µs before each call (so that a
//                                    SIGKILL lands inside the write itself),
//   SEMFORM_FAULT_ENOSPC_AFTER=B     fails with ENOSPC once B bytes have been
//                                    written in all (a full disk, where no
//                                    small file system can be mounted).
// Why by hand: a fault injector has to sit exactly here; nothing in Debian
// does this for an unmodified process (libfiu needs its own build and hooks).

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <dlfcn.h>
#include <sys/stat.h>
#include <sys/uio.h>
#include <unistd.h>

namespace {

using WriteFn = ssize_t (*)(int, const void*, size_t);
using WritevFn = ssize_t (*)(int, const struct iovec*, int);

long long envNumber(const char* name, long long otherwise) {
  const char* v = std::getenv(name);
  return v && *v ? std::atoll(v) : otherwise;
}

struct Settings {
  long long chunk = envNumber("SEMFORM_FAULT_WRITE_CHUNK", 0);
  long long delayUs = envNumber("SEMFORM_FAULT_WRITE_DELAY_US", 0);
  long long budget = envNumber("SEMFORM_FAULT_ENOSPC_AFTER", -1);
};
const Settings& settings() {
  static const Settings s;
  return s;
}

std::atomic<long long> written{0};

bool regularFile(int fd) {
  struct stat st {};
  return fd > 2 && ::fstat(fd, &st) == 0 && S_ISREG(st.st_mode);
}

/// How many of n bytes this call may write; −1 (errno ENOSPC) for none.
ssize_t allowed(int fd, size_t n) {
  if (n == 0 || !regularFile(fd))
    return static_cast<ssize_t>(n);
  const Settings& s = settings();
  if (s.delayUs > 0)
    ::usleep(static_cast<useconds_t>(s.delayUs));
  long long k = static_cast<long long>(n);
  if (s.chunk > 0 && k > s.chunk)
    k = s.chunk;
  if (s.budget >= 0) {
    const long long before = written.fetch_add(k);
    if (before >= s.budget) {
      errno = ENOSPC;
      return -1;
    }
    if (k > s.budget - before)
      k = s.budget - before;
  }
  return static_cast<ssize_t>(k);
}

WriteFn realWrite() {
  static const auto f = reinterpret_cast<WriteFn>(::dlsym(RTLD_NEXT, "write"));
  return f;
}

} // namespace

extern "C" ssize_t write(int fd, const void* buf, size_t n) {
  const ssize_t k = allowed(fd, n);
  if (k < 0)
    return -1;
  return realWrite()(fd, buf, static_cast<size_t>(k));
}

extern "C" ssize_t writev(int fd, const struct iovec* iov, int count) {
  static const auto real = reinterpret_cast<WritevFn>(::dlsym(RTLD_NEXT, "writev"));
  size_t total = 0;
  for (int i = 0; i < count; ++i)
    total += iov[i].iov_len;
  const ssize_t k = allowed(fd, total);
  if (k < 0)
    return -1;
  if (static_cast<size_t>(k) == total)
    return real(fd, iov, count);
  // A short write: part of the first non-empty buffer (the caller writes the rest).
  for (int i = 0; i < count; ++i)
    if (iov[i].iov_len > 0)
      return realWrite()(fd, iov[i].iov_base, std::min(iov[i].iov_len, static_cast<size_t>(k)));
  return 0;
}

#pragma once

// What `semform serve` admits and how long a connection may take to say
// what it wants (docs/reliability.md, "The server under hostile clients").
//
// cpp-httplib 0.11 (Debian's) bounds each read by a timeout but not a
// request as a whole, and serves every accepted connection on its pool: 40
// clients that each send a header line every 2 s hold 40 workers forever.
// The library has no hook for either rule, so they are written here, on
// the sockets it hands its workers: a cap on open connections in all and
// per client address (a clear 503 past it), and deadlines for the request
// line and headers and for the body, enforced by a watchdog thread that
// shuts down the socket of a connection past its deadline. No deadline runs
// while a request is being handled (a long check is not a slow client).

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

namespace semform::cli {

struct ConnectionLimits {
  std::size_t total = 56;     ///< open connections in all (the worker pool has more threads)
  std::size_t perClient = 32; ///< open connections from one client address
  /// From a connection's first byte awaited (or the end of its last
  /// answer, plus the keep-alive wait) to the end of the request's headers.
  std::chrono::milliseconds headers{5000};
  /// A body has this long, plus its size at bodyBytesPerSecond.
  std::chrono::milliseconds bodyBase{5000};
  double bodyBytesPerSecond = 1 << 20;
};

class ConnectionGuard {
public:
  explicit ConnectionGuard(ConnectionLimits limits);
  ~ConnectionGuard();
  ConnectionGuard(const ConnectionGuard&) = delete;
  ConnectionGuard& operator=(const ConnectionGuard&) = delete;

  /// Registers the connection on `fd` for the calling (worker) thread and
  /// starts its header deadline; nullopt when admitted, else why not (the
  /// caller answers 503 and closes it, then calls release() all the same).
  std::optional<std::string> admit(int fd);
  /// Forgets the calling thread's connection (before its socket is closed).
  void release();

  /// The calling thread's connection awaits its next request (after an
  /// answer): the header deadline, plus `idle` for the keep-alive wait.
  void awaitRequest(std::chrono::milliseconds idle);
  /// Its body of `bytes` (the most it may be, when unknown) is being read.
  void readingBody(std::size_t bytes);
  /// It is being handled: no deadline.
  void handling();

  std::size_t open() const;

private:
  struct Connection {
    int fd = -1; ///< a duplicate of the worker's descriptor: shut down, never reused under us
    std::string client;
    std::chrono::steady_clock::time_point deadline;
    bool timed = true;
  };
  void setDeadline(std::optional<std::chrono::steady_clock::time_point> at);
  void watch();

  ConnectionLimits limits_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  std::map<std::thread::id, Connection> connections_;
  std::map<std::string, std::size_t> perClient_;
  std::thread watchdog_;
};

/// The address of a socket's peer (`peer`) or of its own end, as text and
/// port; false (and "", 0) when it has none.
bool socketAddress(int fd, bool peer, std::string& ip, int& port);

/// Writes a short HTTP answer straight to a socket that httplib will not
/// serve (refused at admission) and lets the client read it before closing.
void answerAndClose(int fd, int status, const std::string& reason, const std::string& jsonBody);

} // namespace semform::cli

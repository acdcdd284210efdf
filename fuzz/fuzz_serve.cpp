// libFuzzer target: the server's request handling — the input sent as raw
// bytes (request line, headers, body) to `semform serve` on
// fuzz/seeds/ops_model.json, running in this process on a loopback port.
// The contract: every request gets an HTTP answer (or, when it is not
// HTTP, the connection is closed) within its deadline, never a 500 (an
// internal error) or a crash, and the server keeps answering.

#include "cli_common.h"

#include <arpa/inet.h>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <netinet/in.h>
#include <poll.h>
#include <string>
#include <sys/socket.h>
#include <unistd.h>

namespace {

std::string roundTrip(int port, const std::string& request) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0) {
    std::perror("finding: the server does not accept connections");
    std::abort();
  }
  (void)::send(fd, request.data(), request.size(), MSG_NOSIGNAL);
  ::shutdown(fd, SHUT_WR); // the request is all there is
  std::string answer;
  char buf[8192];
  for (;;) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 15000) <= 0) {
      std::fprintf(stderr, "finding: no answer within 15 s\n");
      std::abort();
    }
    const ssize_t n = ::recv(fd, buf, sizeof(buf), 0);
    if (n <= 0)
      break;
    answer.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fd);
  return answer;
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const int port =
      semform::cli::startServerForFuzzing(std::string(SEMFORM_SOURCE_DIR) + "/fuzz/seeds/ops_model.json");
  const std::string answer = roundTrip(port, std::string(reinterpret_cast<const char*>(data), size));
  if (answer.rfind("HTTP/1.1 5", 0) == 0 && answer.rfind("HTTP/1.1 503", 0) != 0) {
    std::fprintf(stderr, "finding: an internal error answered:\n%.2000s\n", answer.c_str());
    std::abort();
  }
  // Still serving: a well-formed request is answered after whatever came before.
  static int calls = 0;
  if (++calls % 64 == 0 &&
      roundTrip(port, "GET /api/status HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n").rfind("HTTP/1.1 200", 0) !=
          0) {
    std::fprintf(stderr, "finding: the server stopped answering\n");
    std::abort();
  }
  return 0;
}

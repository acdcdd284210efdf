#include "serve_connections.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

namespace semform::cli {

namespace {

using Clock = std::chrono::steady_clock;

/// The peer's address without its port: one client, however many ports it opens.
std::string clientOf(int fd) {
  std::string ip;
  int port = 0;
  return socketAddress(fd, true, ip, port) ? ip : "?";
}

} // namespace

bool socketAddress(int fd, bool peer, std::string& ip, int& port) {
  sockaddr_storage a{};
  socklen_t len = sizeof(a);
  ip.clear();
  port = 0;
  const auto* sa = reinterpret_cast<sockaddr*>(&a);
  if ((peer ? ::getpeername(fd, reinterpret_cast<sockaddr*>(&a), &len)
            : ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len)) != 0)
    return false;
  char text[INET6_ADDRSTRLEN] = {};
  if (sa->sa_family == AF_INET) {
    const auto* v4 = reinterpret_cast<const sockaddr_in*>(&a);
    ::inet_ntop(AF_INET, &v4->sin_addr, text, sizeof(text));
    port = ntohs(v4->sin_port);
  } else if (sa->sa_family == AF_INET6) {
    const auto* v6 = reinterpret_cast<const sockaddr_in6*>(&a);
    ::inet_ntop(AF_INET6, &v6->sin6_addr, text, sizeof(text));
    port = ntohs(v6->sin6_port);
  }
  ip = text;
  return !ip.empty();
}

ConnectionGuard::ConnectionGuard(ConnectionLimits limits) : limits_(limits), watchdog_([this] { watch(); }) {}

ConnectionGuard::~ConnectionGuard() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  watchdog_.join();
}

std::optional<std::string> ConnectionGuard::admit(int fd) {
  const std::string client = clientOf(fd);
  std::lock_guard<std::mutex> lock(mutex_);
  std::size_t& mine = perClient_[client];
  std::optional<std::string> refusal;
  if (connections_.size() >= limits_.total)
    refusal = "the server has " + std::to_string(connections_.size()) + " connections open, its limit; try again";
  else if (mine >= limits_.perClient)
    refusal = "client " + client + " has " + std::to_string(mine) +
              " connections open, the limit per client; "
              "close some (or reuse them) and try again";
  Connection c;
  c.fd = refusal ? -1 : ::dup(fd);
  c.client = client;
  c.deadline = Clock::now() + limits_.headers;
  ++mine;
  connections_[std::this_thread::get_id()] = c;
  return refusal;
}

void ConnectionGuard::release() {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = connections_.find(std::this_thread::get_id());
  if (it == connections_.end())
    return;
  if (it->second.fd >= 0)
    ::close(it->second.fd);
  const auto pc = perClient_.find(it->second.client);
  if (pc != perClient_.end() && --pc->second == 0)
    perClient_.erase(pc);
  connections_.erase(it);
}

void ConnectionGuard::setDeadline(std::optional<Clock::time_point> at) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = connections_.find(std::this_thread::get_id());
  if (it == connections_.end())
    return;
  it->second.timed = at.has_value();
  if (at)
    it->second.deadline = *at;
}

void ConnectionGuard::awaitRequest(std::chrono::milliseconds idle) {
  setDeadline(Clock::now() + idle + limits_.headers);
}

void ConnectionGuard::readingBody(std::size_t bytes) {
  const auto transfer = std::chrono::duration<double>(static_cast<double>(bytes) / limits_.bodyBytesPerSecond);
  setDeadline(Clock::now() + limits_.bodyBase + std::chrono::duration_cast<Clock::duration>(transfer));
}

void ConnectionGuard::handling() {
  setDeadline(std::nullopt);
}

std::size_t ConnectionGuard::open() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return connections_.size();
}

void ConnectionGuard::watch() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stop_) {
    wake_.wait_for(lock, std::chrono::milliseconds(100));
    const Clock::time_point now = Clock::now();
    for (auto& [thread, c] : connections_)
      if (c.timed && c.fd >= 0 && now > c.deadline) {
        // The worker's read fails at once and it closes the connection.
        ::shutdown(c.fd, SHUT_RDWR);
        c.timed = false;
      }
  }
}

void answerAndClose(int fd, int status, const std::string& reason, const std::string& jsonBody) {
  const std::string head = "HTTP/1.1 " + std::to_string(status) + " " + reason +
                           "\r\nContent-Type: application/json; charset=utf-8\r\nRetry-After: 1\r\n"
                           "Connection: close\r\nContent-Length: " +
                           std::to_string(jsonBody.size()) + "\r\n\r\n";
  const std::string all = head + jsonBody;
  std::size_t sent = 0;
  while (sent < all.size()) {
    const ssize_t n = ::send(fd, all.data() + sent, all.size() - sent, MSG_NOSIGNAL);
    if (n <= 0)
      break;
    sent += static_cast<std::size_t>(n);
  }
  // Closing with the client's request unread would reset the connection
  // and could lose the answer: say we are done, then read what the client
  // still sends, briefly, before closing.
  ::shutdown(fd, SHUT_WR);
  char sink[4096];
  const Clock::time_point end = Clock::now() + std::chrono::milliseconds(500);
  while (Clock::now() < end) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 50) <= 0)
      continue;
    if (::recv(fd, sink, sizeof(sink), 0) <= 0)
      break;
  }
  ::close(fd);
}

} // namespace semform::cli

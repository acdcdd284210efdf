// `semform serve MODEL` (SERVE.md): the Model Validity Manager in the
// browser — one session in memory, a JSON API over it and the page.
//
// HTTP is cpp-httplib (Debian libcpp-httplib-dev), kept to this file. Its
// thread pool serves requests concurrently; one mutex around the session
// applies them one at a time (a read never sees a half-applied edit), and
// every answer is computed under the lock and written after it is released,
// so a slow reader holds a worker thread, never the session. Timeouts bound
// how long a slow or silent client holds a worker. While an edit is being
// checked nothing waits for it: a read gets the committed state's answer
// (kept from when it was last made), or 503 with Retry-After when it was
// never made; another edit, undo, redo or save gets 409.

#include "cli_common.h"
#include "semform/cells/clearance.h"
#include "semform/kernel/json_reader.h"
#include "semform/kernel/json_writer.h"
#include "semform/kernel/model_document.h"
#include "semform/nurbs/atomic_write.h"
#include "semform/nurbs/error.h"
#include "semform/session/scene.h"
#include "semform/validity/class_validation.h"
#include "serve_connections.h"

#include <algorithm>
#include <arpa/inet.h>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <httplib.h>
#include <iostream>
#include <limits>
#include <map>
#include <mutex>
#include <netinet/in.h>
#include <optional>
#include <poll.h>
#include <pthread.h>
#include <set>
#include <sstream>
#include <sys/socket.h>
#include <thread>

#ifndef SEMFORM_WEB_DIR
#define SEMFORM_WEB_DIR ""
#endif

namespace semform::cli {

namespace {

using json = nlohmann::ordered_json;
namespace fs = std::filesystem;

const char* kServeUsage = "semform serve MODEL [--port N] [--host ADDR] [--save FILE] [--token T]";

constexpr std::size_t kMaxBody = 16u << 20; // SERVE.md: 413 past 16 MiB (less under a small --memory)
constexpr int kMaxClassSamples = 4096;
/// Operations one request may carry: at tens of milliseconds each, a list
/// this long holds the session for under a minute (and is cancellable).
constexpr std::size_t kMaxOperations = 1000;
/// How long a connection may wait idle for its next request.
constexpr int kKeepAliveSeconds = 2;

// Debian's cpp-httplib compresses answers whose type is exactly
// "application/json", "application/javascript" or text/* with brotli at its
// highest quality whenever the client accepts it: 70 ms for a 45 kB model
// document, 2 s for three.js. On a session served to this machine or a LAN
// that costs far more than it saves, and the library has no switch for it,
// so these types carry a charset parameter, which its check does not match.
constexpr const char* kJson = "application/json; charset=utf-8";
constexpr const char* kJavaScript = "application/javascript; charset=utf-8";

/// A file of the page, read once at start: requests name assets by their
/// path in this table, never by a path on disk.
struct Asset {
  std::string content, mime;
};

std::string mimeOf(const fs::path& p) {
  const std::string e = p.extension().string();
  if (e == ".html")
    return "text/html; charset=utf-8";
  if (e == ".js" || e == ".mjs")
    return kJavaScript;
  if (e == ".css")
    return "text/css; charset=utf-8";
  if (e == ".svg")
    return "image/svg+xml";
  if (e == ".png")
    return "image/png";
  if (e == ".json")
    return kJson;
  return "application/octet-stream";
}

/// The built page: next to an installed executable (../share/semform/web),
/// else the build tree's web folder.
fs::path webDir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed = exe.parent_path().parent_path() / "share" / "semform" / "web";
    if (fs::exists(installed / "index.html", ec))
      return installed;
  }
  return fs::path(SEMFORM_WEB_DIR);
}

std::map<std::string, Asset> loadAssets(const fs::path& dir) {
  std::map<std::string, Asset> out;
  std::error_code ec;
  if (dir.empty() || !fs::exists(dir / "index.html", ec))
    return out;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec)) {
    if (!it->is_regular_file(ec))
      continue;
    std::ifstream in(it->path(), std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    out["/" + fs::relative(it->path(), dir, ec).generic_string()] = {s.str(), mimeOf(it->path())};
  }
  return out;
}

/// Set while a request is handled when its connection must close after the
/// answer (a body left unread: what follows it is not a request).
thread_local bool closeAfterAnswer = false;

/// The answer in `res` ends its connection (see closeAfterAnswer).
void closeAfter(httplib::Response& res) {
  res.set_header("Connection", "close");
  closeAfterAnswer = true;
}

/// A connection's socket as httplib's Stream: reads buffered, each read and
/// write bounded by its timeout (as httplib's own SocketStream, which is not
/// part of its interface).
class ConnectionStream final : public httplib::Stream {
public:
  ConnectionStream(int fd, int readTimeoutMs, int writeTimeoutMs)
      : fd_(fd), readMs_(readTimeoutMs), writeMs_(writeTimeoutMs) {}
  bool is_readable() const override { return begin_ < end_ || wait(POLLIN, readMs_); }
  bool is_writable() const override { return wait(POLLOUT, writeMs_); }
  ssize_t read(char* ptr, size_t size) override {
    if (begin_ == end_) {
      if (!wait(POLLIN, readMs_))
        return -1;
      const ssize_t n = ::recv(fd_, buffer_, sizeof(buffer_), 0);
      if (n <= 0)
        return n;
      begin_ = 0;
      end_ = static_cast<std::size_t>(n);
    }
    const std::size_t n = std::min(size, end_ - begin_);
    std::memcpy(ptr, buffer_ + begin_, n);
    begin_ += n;
    return static_cast<ssize_t>(n);
  }
  ssize_t write(const char* ptr, size_t size) override {
    if (!is_writable())
      return -1;
    return ::send(fd_, ptr, size, MSG_NOSIGNAL);
  }
  void get_remote_ip_and_port(std::string& ip, int& port) const override { socketAddress(fd_, true, ip, port); }
  void get_local_ip_and_port(std::string& ip, int& port) const override { socketAddress(fd_, false, ip, port); }
  socket_t socket() const override { return fd_; }

private:
  bool wait(short events, int ms) const {
    pollfd p{fd_, events, 0};
    return ::poll(&p, 1, ms) > 0 && (p.revents & events);
  }
  int fd_, readMs_, writeMs_;
  char buffer_[4096];
  std::size_t begin_ = 0, end_ = 0;
};

/// cpp-httplib 0.11 listens with a backlog of 5 (compiled into Debian's
/// library): a burst of clients past it can be refused. listen() again on
/// the bound socket raises it (Linux updates the backlog of a listening socket).
///
/// Each accepted connection is served here rather than by the library's
/// own loop, which bounds each read but neither the request as a whole nor
/// the connections open (see serve_connections.h): admitted under the caps
/// (a 503 past them), timed by the guard while it is read, its requests
/// handed to the library's process_request one after another (keep-alive).
class HttpServer : public httplib::Server {
public:
  explicit HttpServer(ConnectionGuard& guard) : guard_(guard) {}
  void raiseBacklog(int n) { ::listen(svr_sock_, n); }

private:
  static constexpr int kRequestsPerConnection = 100;

  bool process_and_close_socket(socket_t sock) override {
    if (const auto refusal = guard_.admit(sock)) {
      guard_.release();
      answerAndClose(sock, 503, "Service Unavailable", json({{"error", *refusal}, {"revision", -1}}).dump());
      return true;
    }
    ConnectionStream stream(sock, static_cast<int>(read_timeout_sec_ * 1000 + read_timeout_usec_ / 1000),
                            static_cast<int>(write_timeout_sec_ * 1000 + write_timeout_usec_ / 1000));
    bool ok = false;
    for (int left = kRequestsPerConnection; left > 0 && svr_sock_ != INVALID_SOCKET; --left) {
      // The next request, or the end of the keep-alive wait (the stop of the
      // server is seen within a tenth of a second).
      bool ready = false;
      for (int waited = 0; waited < kKeepAliveSeconds * 1000 && svr_sock_ != INVALID_SOCKET && !ready; waited += 100) {
        pollfd p{sock, POLLIN, 0};
        ready = ::poll(&p, 1, 100) > 0;
      }
      if (!ready)
        break;
      bool closed = false;
      closeAfterAnswer = false;
      ok = process_request(stream, left == 1, closed, nullptr);
      if (!ok || closed || closeAfterAnswer)
        break;
    }
    guard_.release();
    ::shutdown(sock, SHUT_RDWR);
    ::close(sock);
    return ok;
  }

  ConnectionGuard& guard_;
};

bool isLoopback(const std::string& host) {
  return host == "127.0.0.1" || host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}

/// What the server holds: the session and what guards it.
/// A read's answer, kept for the revision it was made at.
struct Published {
  int revision = -1;
  std::string body, type, revisionHeader;
};

struct Server {
  std::timed_mutex mutex;
  session::Session session;
  session::SceneCache scene; ///< display meshes, guarded by `mutex` with the session
  std::string savePath;
  std::string token;
  std::map<std::string, Asset> assets;
  /// Host header values that name this server ("127.0.0.1:8737", ...);
  /// empty for a wildcard address (then --token guards it).
  std::set<std::string> hosts;
  std::size_t maxBody = kMaxBody;
  JsonLimits limits; ///< for request bodies (within the memory budget)
  ConnectionGuard* guard = nullptr;
  // The edit in progress, read without the session's lock (GET /api/status).
  std::atomic<bool> busy{false}, cancel{false}, stopping{false};
  std::atomic<int> progress{0}, total{0}, revision{0};
  /// The reads' last answers (GET path and query), for reads during an edit.
  std::mutex publishedMutex;
  std::map<std::string, Published> published;
  explicit Server(session::Session s) : session(std::move(s)) {}
};

/// Takes the session's lock unless an edit is being checked; false then
/// (the caller answers without waiting for it).
bool lockUnlessBusy(Server& S, std::unique_lock<std::timed_mutex>& lock) {
  while (!lock.try_lock_for(std::chrono::milliseconds(5)))
    if (S.busy)
      return false;
  return true;
}

/// The Host header values a browser sends for this server: the address it
/// listens on, and for a loopback one every loopback name, with the port
/// (without it too on port 80).
std::set<std::string> hostNames(const std::string& host, int port) {
  if (host == "0.0.0.0" || host == "::")
    return {};
  std::vector<std::string> names{host.find(':') != std::string::npos ? "[" + host + "]" : host};
  if (isLoopback(host))
    for (const char* n : {"127.0.0.1", "localhost", "[::1]"})
      names.emplace_back(n);
  std::set<std::string> out;
  for (const auto& n : names) {
    out.insert(n + ":" + std::to_string(port));
    if (port == 80)
      out.insert(n);
  }
  return out;
}

std::string lower(std::string s) {
  for (char& c : s)
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

/// Why a request is refused as one a page of another site could have sent
/// (cross-site request forgery, DNS rebinding), as (status, message); or
/// nullopt. A page served by this server passes every rule.
std::optional<std::pair<int, std::string>> crossSite(const httplib::Request& req, const Server& S) {
  const std::string host = lower(req.get_header_value("Host"));
  if (!S.hosts.empty() && !S.hosts.count(host))
    return std::make_pair(421, "Host '" + host + "' is not this server's address (" + *S.hosts.begin() +
                                   "): a request for another name is refused (DNS rebinding)");
  if (req.has_header("Origin") && lower(req.get_header_value("Origin")) != "http://" + host)
    return std::make_pair(403, "Origin '" + req.get_header_value("Origin") +
                                   "' is not this server's page: requests from other sites are refused");
  const std::string site = lower(req.get_header_value("Sec-Fetch-Site"));
  if (!site.empty() && site != "same-origin" && site != "none")
    return std::make_pair(403, "the browser says this request comes from another site (Sec-Fetch-Site: " + site +
                                   "): refused");
  if (req.method == "POST") {
    std::string type = lower(req.get_header_value("Content-Type"));
    type = type.substr(0, type.find(';'));
    while (!type.empty() && type.back() == ' ')
      type.pop_back();
    if (type != "application/json")
      return std::make_pair(415, "a POST needs 'Content-Type: application/json'" +
                                     (type.empty() ? std::string(" (none was given)") : " (got '" + type + "')") +
                                     ", which a page of another site cannot send without asking first");
  }
  return std::nullopt;
}

void sendError(httplib::Response& res, int status, const std::string& message, int revision,
               const std::string& pointer = "");

void sendJson(httplib::Response& res, int status, const json& body) {
  // No answer carries null for a number that is not finite (as the CLI
  // refuses to print one): the request is refused, naming where.
  if (const std::string at = firstNonFinite(body); !at.empty()) {
    const InputError e = nonFiniteResult(at);
    const int revision =
        body.contains("revision") && body["revision"].is_number_integer() ? body["revision"].get<int>() : -1;
    sendError(res, 400, e.what(), revision, at);
    return;
  }
  res.status = status;
  // Replace, not throw, should a byte that is not UTF-8 reach a string (a
  // request path, a message): an answer is always sent.
  res.set_content(body.dump(-1, ' ', false, json::error_handler_t::replace), kJson);
}

void sendError(httplib::Response& res, int status, const std::string& message, int revision,
               const std::string& pointer) {
  json j = {{"error", validUtf8(shortenQuoted(message))}};
  if (!pointer.empty())
    j["pointer"] = validUtf8(pointer);
  j["revision"] = revision;
  sendJson(res, status, j);
}

/// Bad input as a status (400 unless told) with the message, and the JSON
/// pointer when the error names one.
void sendInputError(httplib::Response& res, const InputError& e, int status, int revision) {
  const auto* d = dynamic_cast<const DocumentError*>(&e);
  sendError(res, status, e.what(), revision, d ? d->pointer() : "");
}

/// The answer with `revision` first.
json withRevision(const json& body, int revision) {
  json j = {{"revision", revision}};
  for (auto it = body.begin(); it != body.end(); ++it)
    if (it.key() != "revision")
      j[it.key()] = it.value();
  return j;
}

/// The feature list the page edits: every parameter with its value and range.
json featureTable(const session::Session& s) {
  json out = json::array();
  const ModelDocument& doc = s.document();
  for (const FeatureInstance& f : doc.features) {
    const FeatureClass* c = doc.findClass(f.className);
    json params = json::array();
    std::string nature = "additive";
    if (c) {
      nature = c->nature == Nature::Subtractive ? "subtractive" : "additive";
      const std::vector<double> values = parameterValues(*c, f.params);
      for (std::size_t k = 0; k < c->parameters.size(); ++k) {
        json p = {{"name", c->parameters[k].name}, {"value", values[k]}};
        if (c->parameters[k].range)
          p["range"] = {c->parameters[k].range->first, c->parameters[k].range->second};
        params.push_back(p);
      }
    }
    out.push_back({{"id", f.id}, {"class", f.className}, {"nature", nature}, {"parameters", params}});
  }
  return out;
}

/// The feature ids every operation refers to exist when it runs (counting
/// the list's own adds and removes): else a 404 naming the operation.
std::optional<std::pair<std::string, std::string>> unknownFeature(const std::vector<Operation>& ops,
                                                                  std::vector<std::string> ids) {
  std::set<std::string> known(ids.begin(), ids.end());
  const Operation all = groupOf(ops); // a group's operations in line
  for (const Operation& op : all.ops) {
    if (op.kind == Operation::Kind::Add && op.added) {
      known.insert(op.added->id);
      continue;
    }
    if (op.kind != Operation::Kind::Modify && op.kind != Operation::Kind::Remove)
      continue;
    if (!known.count(op.feature))
      return std::make_pair(op.pointer + "/feature", "unknown feature '" + op.feature + "'");
    if (op.kind == Operation::Kind::Remove)
      known.erase(op.feature);
  }
  return std::nullopt;
}

bool truthy(const httplib::Request& req, const char* name) {
  if (!req.has_param(name))
    return false;
  const std::string v = req.get_param_value(name);
  return v.empty() || v == "1" || v == "true" || v == "yes";
}

/// The `gap` query parameter of GET /api/cells (CLI.md `cells --gap G`):
/// a positive length; InputError naming it otherwise.
double gapParameter(const std::string& text) {
  char* end = nullptr;
  const double g = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0')
    throw InputError("gap", "expects a positive length in model units, got '" + text + "'");
  cells::validateGap(g);
  return g;
}

std::string sizeText(std::size_t bytes) {
  return bytes % (1u << 20) == 0 ? std::to_string(bytes >> 20) + " MiB" : std::to_string(bytes) + " bytes";
}

/// Whether the request may go on (else the refusal is in `res`): not
/// cross-site, and carrying the token when the server has one.
bool admitted(const httplib::Request& req, httplib::Response& res, const Server& S) {
  if (const auto refusal = crossSite(req, S)) {
    sendError(res, refusal->first, refusal->second, -1);
    return false;
  }
  if (S.token.empty() || req.path.rfind("/api/", 0) != 0)
    return true;
  if (req.get_header_value("Authorization") == "Bearer " + S.token)
    return true;
  res.set_header("WWW-Authenticate", "Bearer");
  sendError(res, 401, "this server needs 'Authorization: Bearer <token>' (the --token it was started with)", -1);
  return false;
}

/// A POST handler: the body read through `reader`, counted as it arrives
/// (chunked or not) and refused past the limit, then the request judged
/// (admitted()) before `handle(req, body, res)` runs.
template <class Handle> httplib::Server::HandlerWithContentReader withBody(Server& S, Handle handle) {
  return [&S, handle](const httplib::Request& req, httplib::Response& res, const httplib::ContentReader& reader) {
    std::string body;
    bool over = false;
    const bool read = reader([&](const char* data, std::size_t n) {
      if (body.size() + n > S.maxBody) {
        over = true;
        return false;
      }
      body.append(data, n);
      return true;
    });
    S.guard->handling();
    if (over || !read) {
      closeAfter(res);
      if (over || res.status == 413)
        sendError(res, 413, "request body over the limit of " + sizeText(S.maxBody), -1);
      else
        sendError(res, 400, "the request body could not be read (the client stopped sending it)", -1);
      return;
    }
    if (!admitted(req, res, S))
      return;
    handle(req, body, res);
  };
}

/// The body parsed as JSON within the server's limits; an empty body is
/// named as such (not a syntax error at line 1).
nlohmann::json parseBody(const std::string& body, const Server& S, const char* expected) {
  if (body.empty())
    throw DocumentError("request body", "", std::string("the body is empty: expected ") + expected);
  return parseJsonText(body, "request body", S.limits);
}

void routes(httplib::Server& http, Server& S) {
  // Before a request is routed (its headers read, its body not yet): a POST
  // must frame its body (no Content-Length and no chunking would be read
  // until the client closes) within the size limit; every other request is
  // judged here (cross-site, token), a POST once its body is read (so that
  // no unread body is left on the connection).
  http.set_pre_routing_handler([&S](const httplib::Request& req, httplib::Response& res) {
    if (req.method == "POST") {
      const bool chunked = lower(req.get_header_value("Transfer-Encoding")).find("chunked") != std::string::npos;
      if (!chunked && !req.has_header("Content-Length")) {
        sendError(res, 411, "a POST needs a Content-Length header (0 when it has no body)", -1);
        return httplib::Server::HandlerResponse::Handled;
      }
      const std::string declared = req.get_header_value("Content-Length");
      if (!chunked &&
          (declared.empty() || declared.size() > 19 || declared.find_first_not_of("0123456789") != std::string::npos)) {
        closeAfter(res);
        sendError(res, 400, "Content-Length '" + declared + "' is not a number of bytes", -1);
        return httplib::Server::HandlerResponse::Handled;
      }
      const std::size_t length = chunked ? S.maxBody : std::stoull(declared);
      // A body somewhat over the limit is read and dropped (httplib does,
      // bounded by the body deadline), so that a client still sending it
      // sees the 413; one claimed far over it is not waited for.
      if (length > 4 * S.maxBody) {
        closeAfter(res);
        sendError(res, 413,
                  "request body of " + std::to_string(length) + " bytes, over the limit of " + sizeText(S.maxBody), -1);
        return httplib::Server::HandlerResponse::Handled;
      }
      S.guard->readingBody(length);
      return httplib::Server::HandlerResponse::Unhandled;
    }
    S.guard->handling();
    return admitted(req, res, S) ? httplib::Server::HandlerResponse::Unhandled
                                 : httplib::Server::HandlerResponse::Handled;
  });
  // After every answer: the connection waits for its next request.
  http.set_logger([&S](const httplib::Request&, const httplib::Response&) {
    S.guard->awaitRequest(std::chrono::seconds(kKeepAliveSeconds));
  });
  http.set_error_handler([&S](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty())
      return;
    if (res.status == 413)
      sendError(res, 413, "request body over the limit of " + sizeText(S.maxBody), -1);
    else if (res.status == 404)
      sendError(res, 404, "no such path: " + req.method + " " + req.path, -1);
    else
      sendError(res, res.status, "HTTP " + std::to_string(res.status), -1);
  });
  http.set_exception_handler([](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
    std::string what = "internal error";
    try {
      std::rethrow_exception(ep);
    } catch (const std::exception& e) {
      what = std::string("internal error: ") + e.what();
    } catch (...) {
    }
    sendError(res, 500, what, -1);
  });

  // Every API handler runs under the session's lock; InputErrors are 400s.
  // A read's answer is kept for its revision and served from there while an
  // edit is being checked (the committed state's, as it was made).
  const auto api = [&S](auto body) {
    return [&S, body](const httplib::Request& req, httplib::Response& res) {
      const std::string key = req.path + (truthy(req, "voxel_only") ? "?voxel_only" : "") +
                              (req.has_param("gap") ? "?gap=" + req.get_param_value("gap") : "");
      std::unique_lock<std::timed_mutex> lock(S.mutex, std::defer_lock);
      if (!lockUnlessBusy(S, lock)) {
        {
          std::lock_guard<std::mutex> p(S.publishedMutex);
          const auto it = S.published.find(key);
          if (it != S.published.end() && it->second.revision == S.revision.load()) {
            if (!it->second.revisionHeader.empty())
              res.set_header("X-Semform-Revision", it->second.revisionHeader);
            res.status = 200;
            res.set_content(it->second.body, it->second.type);
            return;
          }
        }
        res.set_header("Retry-After", "1");
        sendError(res, 503,
                  "busy: an edit is being checked and this answer was not made before it (GET /api/status shows the "
                  "edit; POST /api/cancel stops it)",
                  S.revision.load());
        return;
      }
      try {
        body(req, res);
      } catch (const InputError& e) {
        sendInputError(res, e, 400, S.session.revision());
      }
      if (res.status == 200) {
        std::lock_guard<std::mutex> p(S.publishedMutex);
        S.published[key] = {S.session.revision(), res.body, res.get_header_value("Content-Type"),
                            res.get_header_value("X-Semform-Revision")};
      }
    };
  };

  http.Get("/api/model", api([&S](const httplib::Request&, httplib::Response& res) {
             json classes = json::object();
             for (const auto& [name, c] : S.session.document().classes)
               classes[name] = json::parse(c->source.dump());
             sendJson(res, 200,
                      {{"revision", S.session.revision()},
                       {"document", S.session.documentJson()},
                       {"features", featureTable(S.session)},
                       {"classes", classes},
                       {"solvable", S.session.solvable()},
                       {"can_undo", S.session.canUndo()},
                       {"can_redo", S.session.canRedo()}});
           }));
  http.Get("/api/check", api([&S](const httplib::Request&, httplib::Response& res) {
             sendJson(res, 200, withRevision(S.session.check(), S.session.revision()));
           }));
  http.Get("/api/cells", api([&S](const httplib::Request& req, httplib::Response& res) {
             session::CellsOptions o;
             o.voxelOnly = truthy(req, "voxel_only");
             if (req.has_param("gap"))
               o.gap = gapParameter(req.get_param_value("gap"));
             sendJson(res, 200, withRevision(S.session.cells(o), S.session.revision()));
           }));
  // A POST's body under the session's lock as well.
  const auto apiBody = [&S](auto body) {
    return withBody(S, [&S, body](const httplib::Request& req, const std::string& text, httplib::Response& res) {
      std::unique_lock<std::timed_mutex> lock(S.mutex, std::defer_lock);
      if (!lockUnlessBusy(S, lock)) {
        sendError(res, 409,
                  "busy: an edit is being checked; wait for it (GET /api/status) or cancel it (POST /api/cancel)",
                  S.revision.load());
        return;
      }
      try {
        body(req, text, res);
      } catch (const session::Cancelled& e) {
        sendError(res, S.stopping ? 503 : 409, e.what(), S.session.revision());
      } catch (const InputError& e) {
        sendInputError(res, e, 400, S.session.revision());
      }
      S.revision = S.session.revision();
    });
  };
  http.Post("/api/ops", apiBody([&S](const httplib::Request& req, const std::string& text, httplib::Response& res) {
              const nlohmann::json body = parseBody(text, S, "an operation list");
              if (body.is_array() && body.size() > kMaxOperations) {
                sendError(res, 413,
                          "request body: " + std::to_string(body.size()) + " operations, more than the " +
                              std::to_string(kMaxOperations) + " one request may carry; send them in several requests",
                          S.session.revision());
                return;
              }
              std::vector<Operation> ops = parseOperations(body, "request body");
              if (truthy(req, "atomic") && !ops.empty())
                ops = {groupOf(ops)}; // the list as one group (edit --atomic)
              if (const auto bad = unknownFeature(ops, S.session.featureIds())) {
                sendError(res, 404, "request body#" + bad->first + ": " + bad->second, S.session.revision(),
                          bad->first);
                return;
              }
              session::EditOptions eo;
              eo.accept = truthy(req, "accept");
              eo.keepGoing = truthy(req, "keep_going");
              eo.cancel = &S.cancel;
              eo.progress = &S.progress;
              S.progress = 0;
              S.total = static_cast<int>(ops.size());
              S.cancel = S.stopping.load();
              S.busy = true;
              struct Idle {
                Server& S;
                ~Idle() { S.busy = false; }
              } idle{S};
              const json out = S.session.apply(ops, eo);
              sendJson(res, 200, withRevision(out, S.session.revision()));
            }));
  // The edit in progress, answered without waiting for it; and its cancellation.
  http.Get("/api/status", [&S](const httplib::Request&, httplib::Response& res) {
    sendJson(res, 200,
             {{"revision", S.revision.load()},
              {"busy", S.busy.load()},
              {"operation", S.progress.load()},
              {"operations", S.total.load()},
              {"connections", S.guard->open()}});
  });
  http.Post("/api/cancel", withBody(S, [&S](const httplib::Request&, const std::string&, httplib::Response& res) {
              const bool busy = S.busy.load();
              if (busy)
                S.cancel = true;
              sendJson(res, 200, {{"revision", S.revision.load()}, {"cancelling", busy}});
            }));
  const auto history = [&S, apiBody](bool undo) {
    return apiBody([&S, undo](const httplib::Request&, const std::string&, httplib::Response& res) {
      if (!(undo ? S.session.undo() : S.session.redo())) {
        sendError(res, 409, undo ? "nothing to undo" : "nothing to redo", S.session.revision());
        return;
      }
      sendJson(
          res, 200,
          {{"revision", S.session.revision()}, {"can_undo", S.session.canUndo()}, {"can_redo", S.session.canRedo()}});
    });
  };
  http.Post("/api/undo", history(true));
  http.Post("/api/redo", history(false));
  http.Get("/api/scene.glb", api([&S](const httplib::Request&, httplib::Response& res) {
             if (!S.session.solvable()) {
               sendError(res, 409, "the model does not solve, so it has no geometry to show", S.session.revision());
               return;
             }
             res.set_header("X-Semform-Revision", std::to_string(S.session.revision()));
             res.set_content(session::sceneGlb(S.session, {}, &S.scene), "model/gltf-binary");
           }));
  http.Post("/api/save", apiBody([&S](const httplib::Request&, const std::string&, httplib::Response& res) {
              if (S.savePath.empty()) {
                sendError(res, 403, "saving is off: start the server with --save FILE", S.session.revision());
                return;
              }
              S.session.save(S.savePath);
              sendJson(res, 200, {{"revision", S.session.revision()}, {"saved", S.savePath}});
            }));
  // Class validation reads a copy of the class library, so it runs outside
  // the session's lock: a long validation does not hold up edits.
  http.Post("/api/validate-class",
            withBody(S, [&S](const httplib::Request&, const std::string& text, httplib::Response& res) {
              int revision = -1;
              ModelDocument library;
              std::string name;
              try {
                const nlohmann::json body = parseBody(text, S, "{\"class\": NAME}");
                JsonView v(body, "request body", "");
                v.expectObject({"class", "samples", "seed", "definition"});
                name = v["class"].string();
                const int samples = v.has("samples") ? v["samples"].integer(1, kMaxClassSamples) : 64;
                const std::uint64_t seed =
                    v.has("seed") ? static_cast<std::uint64_t>(v["seed"].integer(0, std::numeric_limits<int>::max()))
                                  : 1;
                {
                  std::unique_lock<std::timed_mutex> lock(S.mutex, std::defer_lock);
                  if (!lockUnlessBusy(S, lock)) {
                    sendError(res, 409,
                              "busy: an edit is being checked; wait for it (GET /api/status) or cancel it (POST "
                              "/api/cancel)",
                              S.revision.load());
                    return;
                  }
                  revision = S.session.revision();
                  library = S.session.document();
                }
                library.features.clear();
                library.modelConstraints.clear();
                if (v.has("definition")) {
                  // A draft of the class from the class editor, validated in place of
                  // the library's (the session's classes are left as they are).
                  nlohmann::json lib = {{"semform", 1}, {"classes", {{name, body["definition"]}}}};
                  ModelDocument draft;
                  try {
                    draft = parseModel(lib.dump(), library.path);
                  } catch (const DocumentError& e) {
                    std::string p = e.pointer();
                    const std::string prefix = "/classes/" + name;
                    if (p.rfind(prefix, 0) == 0)
                      p = "/definition" + p.substr(prefix.size());
                    sendError(res, 400, "request body#" + p + ": " + e.message(), revision, p);
                    return;
                  }
                  library.classes[name] = draft.classes.at(name);
                }
                const validity::ClassValidation cv = validity::validateClass(library, name, samples, seed);
                sendJson(res, 200, withRevision(validity::toJson(cv), revision));
              } catch (const InputError& e) {
                // An unknown class is a missing resource (the message says "did you mean").
                const bool unknown = !library.classes.empty() && !library.findClass(name);
                sendInputError(res, e, unknown ? 404 : 400, revision);
              }
            }));

  // The page: only the assets read at start.
  http.Get(R"(/(.*))", [&S](const httplib::Request& req, httplib::Response& res) {
    const std::string path = req.path == "/" ? "/index.html" : req.path;
    if (path.rfind("/api/", 0) == 0) {
      res.status = 404;
      return;
    }
    const auto it = S.assets.find(path);
    if (it == S.assets.end()) {
      if (S.assets.empty() && path == "/index.html") {
        res.status = 503;
        res.set_content("semform serve: the page was not built (npm was missing when semform was built); the JSON "
                        "API under /api/ works.\n",
                        "text/plain; charset=utf-8");
        return;
      }
      res.status = 404;
      return;
    }
    res.set_header("Cache-Control", "no-cache");
    res.set_content(it->second.content, it->second.mime);
  });
}

/// The server as `semform serve` runs it: limits within the session's
/// memory budget, the worker pool, timeouts and the routes.
void configure(HttpServer& http, Server& S, ConnectionGuard& guard, const session::SessionOptions& so) {
  S.guard = &guard;
  S.limits = session::documentLimits(so);
  S.maxBody = std::min(kMaxBody, S.limits.maxBytes);
  // More workers than admitted connections: an admitted one never waits
  // for a worker, and one past the caps still gets its 503 at once.
  http.new_task_queue = [] { return new httplib::ThreadPool(72); };
  http.set_payload_max_length(S.maxBody);
  http.set_read_timeout(5, 0);
  http.set_write_timeout(10, 0);
  http.set_keep_alive_timeout(kKeepAliveSeconds);
  http.set_tcp_nodelay(true); // headers and body go out as written (no Nagle delay on small answers)
  routes(http, S);
}

} // namespace

int runServe(std::vector<std::string> args) {
  CommandLine cl(kServeUsage,
                 "\n\nThe Model Validity Manager in the browser: keeps one modelling session in memory and serves\n"
                 "the page and its JSON API (SERVE.md). Prints 'serving http://HOST:PORT/' when ready; Ctrl-C\n"
                 "finishes the request in progress and exits.\n"
                 "  --port N      default 8737; 0 picks a free port\n"
                 "  --host ADDR   default 127.0.0.1; another address needs --token\n"
                 "  --save FILE   where POST /api/save writes the model (else saving is refused)\n"
                 "  --token T     every /api request must carry 'Authorization: Bearer T'\n");
  const std::string& portText = cl.option("--port");
  const std::string& hostText = cl.option("--host");
  const std::string& save = cl.option("--save");
  const std::string& token = cl.option("--token");
  const std::string& modelPath = cl.positional("MODEL");
  if (!cl.parse(args))
    return kExitOk;
  const CommonOptions& common = cl.common();
  const int port = portText.empty() ? 8737 : static_cast<int>(wholeNumberOption(portText, "--port", 0, 65535));
  const std::string host = hostText.empty() ? "127.0.0.1" : hostText;
  if (!isLoopback(host) && token.empty())
    throw UsageError{"--host " + host + " is reachable from other machines: give --token T as well"};
  if (!save.empty())
    requireValidPath(save, "--save");
  if (!save.empty() && fs::is_directory(save))
    throw UsageError{"--save " + save + " is a directory; name the file to write"};

  session::SessionOptions so = sessionOptions(common);
  Server S(session::Session::load(modelPath, so));
  S.savePath = save;
  S.token = token;
  const fs::path page = webDir();
  S.assets = loadAssets(page);
  if (S.assets.empty())
    std::cerr << "semform serve: the page's assets were not found (" << page.string() << "); serving the API only\n";

  // SIGINT / SIGTERM go to one thread that stops the server; blocked
  // everywhere else (the worker threads inherit this mask).
  sigset_t stopSignals;
  sigemptyset(&stopSignals);
  sigaddset(&stopSignals, SIGINT);
  sigaddset(&stopSignals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stopSignals, nullptr);

  ConnectionGuard guard({});
  HttpServer http(guard);
  configure(http, S, guard, so);
  const int bound = port == 0 ? http.bind_to_any_port(host) : (http.bind_to_port(host, port) ? port : -1);
  if (bound < 0)
    throw InputError("--port", "cannot listen on " + host + ":" + std::to_string(port) +
                                   " (in use, or not an address of this machine)");
  http.raiseBacklog(256);
  S.hosts = hostNames(host, bound);
  const bool v6 = host.find(':') != std::string::npos;
  std::cout << "serving http://" << (v6 ? "[" + host + "]" : host) << ":" << bound << "/" << std::endl;

  std::atomic<bool> stopping{false};
  std::thread signalWaiter([&] {
    int sig = 0;
    sigwait(&stopSignals, &sig);
    if (stopping.exchange(true))
      return;
    // An edit in progress stops at its next operation (rolled back whole);
    // one operation that still runs past the grace period (a long check) is
    // not waited for: the session is in memory only, and a save in progress
    // writes a temporary file that is renamed only when complete.
    S.stopping = true;
    S.cancel = true;
    std::thread([] {
      std::this_thread::sleep_for(std::chrono::seconds(10));
      std::_Exit(kExitOk);
    }).detach();
    http.stop();
  });
  http.listen_after_bind();
  if (!stopping.exchange(true)) {
    // listen ended on its own (an error): wake the signal thread.
    pthread_kill(signalWaiter.native_handle(), SIGTERM);
  }
  signalWaiter.join();
  return kExitOk;
}

int startServerForFuzzing(const std::string& modelPath) {
  // One server for the process, as `semform serve MODEL --port 0` but with
  // no Host rule (the fuzzer cannot know the port) and no page.
  struct Running {
    Server S;
    ConnectionGuard guard{ConnectionLimits{}};
    HttpServer http{guard};
    std::thread thread;
    int port = -1;
    explicit Running(session::Session s) : S(std::move(s)) {}
  };
  static Running* r = [&] {
    session::SessionOptions so;
    so.exactTier = false;
    so.hints = false;
    auto* run = new Running(session::Session::load(modelPath, so));
    configure(run->http, run->S, run->guard, so);
    run->port = run->http.bind_to_any_port("127.0.0.1");
    run->thread = std::thread([run] { run->http.listen_after_bind(); });
    return run;
  }();
  return r->port;
}

} // namespace semform::cli

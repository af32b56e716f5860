// The HTTP server of `texforge view` (see http.hpp): request parsing and path checks as pure
// functions, then a poll-based accept loop with one thread per connection.
#include "web/http.hpp"

#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <list>
#include <memory>
#include <mutex>
#include <thread>

#include "core/error.hpp"
#include "core/file.hpp"

namespace texforge::web {

namespace {

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out)
    if (c >= 'A' && c <= 'Z') c = char(c - 'A' + 'a');
  return out;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

// RFC 9110 token characters (method and header names).
bool is_token(std::string_view s) {
  if (s.empty()) return false;
  for (unsigned char c : s)
    if (!(std::isalnum(c) || std::strchr("!#$%&'*+-.^_`|~", c) != nullptr) || c == 0) return false;
  return true;
}

bool is_visible(std::string_view s) {
  for (unsigned char c : s)
    if (c <= 0x20 || c >= 0x7f) return false;
  return !s.empty();
}

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

const char* reason(int status) {
  switch (status) {
    case 200: return "OK";
    case 206: return "Partial Content";
    case 304: return "Not Modified";
    case 400: return "Bad Request";
    case 404: return "Not Found";
    case 405: return "Method Not Allowed";
    case 408: return "Request Timeout";
    case 411: return "Length Required";
    case 413: return "Content Too Large";
    case 422: return "Unprocessable Content";
    case 416: return "Range Not Satisfiable";
    case 431: return "Request Header Fields Too Large";
    case 500: return "Internal Server Error";
    case 503: return "Service Unavailable";
    default: return "Error";
  }
}

HttpResponse error_response(int status) {
  HttpResponse r;
  r.status = status;
  r.content_type = "text/plain; charset=utf-8";
  r.body = std::to_string(status) + " " + reason(status) + "\n";
  return r;
}

}  // namespace

const std::string* HttpRequest::header(std::string_view name) const {
  for (const auto& [k, v] : headers)
    if (k == name) return &v;
  return nullptr;
}

ParseResult parse_request_head(std::string_view buffer, const BodyRule& bodies) {
  ParseResult result;
  // The head ends at the first blank line (CRLF CRLF, or bare LF LF as many servers accept).
  const size_t crlf = buffer.find("\r\n\r\n"), lf = buffer.find("\n\n");
  if (crlf == std::string_view::npos && lf == std::string_view::npos) {
    // Control bytes can never start a valid head: refuse them now rather than at the timeout.
    for (unsigned char c : buffer.substr(0, std::min(buffer.size(), max_request_head)))
      if ((c < 0x20 && c != '\r' && c != '\n' && c != '\t') || c == 0x7f) {
        result.status = ParseStatus::bad_request;
        return result;
      }
    result.status = buffer.size() > max_request_head ? ParseStatus::too_large : ParseStatus::incomplete;
    return result;
  }
  const bool use_crlf = crlf != std::string_view::npos && (lf == std::string_view::npos || crlf < lf);
  const size_t head_end = use_crlf ? crlf : lf, consumed = use_crlf ? crlf + 4 : lf + 2;
  if (consumed > max_request_head) {
    result.status = ParseStatus::too_large;
    return result;
  }
  result.status = ParseStatus::bad_request;
  std::string_view head = buffer.substr(0, head_end);
  // Split into lines (CRLF or LF).
  std::vector<std::string_view> lines;
  while (!head.empty()) {
    size_t nl = head.find('\n');
    std::string_view line = head.substr(0, nl);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines.push_back(line);
    if (nl == std::string_view::npos) break;
    head.remove_prefix(nl + 1);
  }
  if (lines.empty()) return result;

  // Request line: METHOD SP TARGET SP HTTP/1.x, single spaces.
  HttpRequest& req = result.request;
  const std::string_view rl = lines[0];
  const size_t s1 = rl.find(' ');
  if (s1 == std::string_view::npos) return result;
  const size_t s2 = rl.find(' ', s1 + 1);
  if (s2 == std::string_view::npos || rl.find(' ', s2 + 1) != std::string_view::npos) return result;
  const std::string_view method = rl.substr(0, s1), target = rl.substr(s1 + 1, s2 - s1 - 1), version = rl.substr(s2 + 1);
  if (!is_token(method) || !is_visible(target)) return result;
  if (version != "HTTP/1.1" && version != "HTTP/1.0") return result;
  req.method = method, req.target = target, req.version = version;
  req.keep_alive = version == "HTTP/1.1";

  for (size_t i = 1; i < lines.size(); ++i) {
    const std::string_view line = lines[i];
    const size_t colon = line.find(':');
    if (colon == std::string_view::npos) return result;
    const std::string_view name = line.substr(0, colon);
    if (!is_token(name)) return result;  // also refuses obsolete line folding (leading space)
    const std::string_view value = trim(line.substr(colon + 1));
    for (unsigned char c : value)
      if ((c < 0x20 && c != '\t') || c == 0x7f) return result;
    req.headers.emplace_back(lower(name), std::string(value));
  }
  if (const std::string* c = req.header("connection")) {
    const std::string v = lower(*c);
    if (v.find("close") != std::string::npos) req.keep_alive = false;
    else if (v.find("keep-alive") != std::string::npos) req.keep_alive = true;
  }
  // Bodies: only under the rule's prefix, with one plain decimal Content-Length.
  const std::string* cl = nullptr;
  for (const auto& [k, v] : req.headers)
    if (k == "content-length") {
      if (cl) return result;  // repeated: which one frames the body is ambiguous (smuggling)
      cl = &v;
    }
  size_t length = 0;
  if (cl) {
    if (cl->empty() || cl->size() > 18) return result;
    for (char c : *cl) {
      if (c < '0' || c > '9') return result;
      length = length * 10 + size_t(c - '0');
    }
  }
  const bool chunked = req.header("transfer-encoding") != nullptr;
  bool body_path = false;
  if (!bodies.prefix.empty())
    if (const std::optional<std::string> p = site_path(req.target)) body_path = p->rfind(bodies.prefix, 0) == 0;
  if (!body_path) {
    if (chunked || length > 0) return result;  // this part of the server has nothing to upload to
  } else if (chunked || (!cl && (req.method == "POST" || req.method == "PUT"))) {
    result.status = ParseStatus::length_required;
    result.consumed = consumed;
    return result;
  } else if (length > bodies.max_body) {
    result.status = ParseStatus::body_too_large;
    result.consumed = consumed;
    return result;
  }
  result.status = ParseStatus::ok;
  result.consumed = consumed;
  result.content_length = length;
  return result;
}

std::optional<std::string> site_path(std::string_view target) {
  if (target.empty() || target.front() != '/') return std::nullopt;
  target = target.substr(0, std::min(target.find('?'), target.find('#')));
  std::string path;
  path.reserve(target.size());
  for (size_t i = 0; i < target.size(); ++i) {
    char c = target[i];
    if (c == '%') {
      if (i + 2 >= target.size()) return std::nullopt;
      const int hi = hex_value(target[i + 1]), lo = hex_value(target[i + 2]);
      if (hi < 0 || lo < 0) return std::nullopt;
      c = char(hi * 16 + lo);
      i += 2;
    }
    if (c == '\0' || c == '\\') return std::nullopt;
    path += c;
  }
  if (path == "/") return std::string("/index.html");
  // Every segment must be a plain name: no "", ".", "..".
  size_t start = 1;
  while (start <= path.size()) {
    const size_t slash = std::min(path.find('/', start), path.size());
    const std::string_view seg = std::string_view(path).substr(start, slash - start);
    if (seg.empty() || seg == "." || seg == "..") return std::nullopt;
    start = slash + 1;
  }
  return path;
}

std::optional<std::string> query_value(std::string_view target, std::string_view key) {
  target = target.substr(0, target.find('#'));
  const size_t q = target.find('?');
  if (q == std::string_view::npos) return std::nullopt;
  std::string_view rest = target.substr(q + 1);
  while (!rest.empty()) {
    const size_t amp = rest.find('&');
    const std::string_view pair = rest.substr(0, amp);
    rest = amp == std::string_view::npos ? std::string_view() : rest.substr(amp + 1);
    const size_t eq = pair.find('=');
    if (pair.substr(0, eq) != key) continue;
    const std::string_view raw = eq == std::string_view::npos ? std::string_view() : pair.substr(eq + 1);
    std::string out;
    for (size_t i = 0; i < raw.size(); ++i) {
      if (raw[i] == '+') {
        out += ' ';
      } else if (raw[i] == '%') {
        if (i + 2 >= raw.size()) return std::nullopt;
        const int hi = hex_value(raw[i + 1]), lo = hex_value(raw[i + 2]);
        if (hi < 0 || lo < 0) return std::nullopt;
        out += char(hi * 16 + lo);
        i += 2;
      } else {
        out += raw[i];
      }
    }
    return out;
  }
  return std::nullopt;
}

const char* content_type_for(std::string_view ext) {
  if (ext == "html") return "text/html; charset=utf-8";
  if (ext == "js" || ext == "mjs") return "text/javascript; charset=utf-8";
  if (ext == "css") return "text/css; charset=utf-8";
  if (ext == "json") return "application/json";
  if (ext == "glb") return "model/gltf-binary";
  if (ext == "gltf") return "model/gltf+json";
  if (ext == "png") return "image/png";
  if (ext == "jpg" || ext == "jpeg") return "image/jpeg";
  if (ext == "webp") return "image/webp";
  if (ext == "bmp") return "image/bmp";
  if (ext == "gif") return "image/gif";
  if (ext == "svg") return "image/svg+xml";
  return "application/octet-stream";
}

HttpResponse respond(const Site& site, const HttpRequest& request) {
  if (request.method != "GET" && request.method != "HEAD") return error_response(405);
  const std::optional<std::string> path = site_path(request.target);
  if (!path) return error_response(404);
  const auto it = site.find(*path);
  if (it == site.end()) return error_response(404);
  HttpResponse r;
  r.content_type = it->second.content_type;
  if (it->second.file.empty()) {
    r.body = it->second.bytes;
  } else {
    try {
      const std::vector<char> bytes = read_file(it->second.file);
      r.body.assign(bytes.begin(), bytes.end());
    } catch (const Error&) {
      return error_response(404);  // the file went away since the server started
    }
  }
  // Conditional and range requests (see http.hpp).
  const std::string etag = entity_tag(r.body);
  r.headers = {{"ETag", etag}, {"Accept-Ranges", "bytes"}};
  if (const std::string* inm = request.header("if-none-match"); inm && etag_matches(*inm, etag)) {
    r.status = 304;
    r.body.clear();
    return r;
  }
  const std::string* range = request.header("range");
  if (const std::string* if_range = request.header("if-range"); range && if_range && *if_range != etag) range = nullptr;
  if (range) {
    ByteRange br;
    const size_t size = r.body.size();
    const RangeStatus rs = parse_byte_range(*range, size, br);
    if (rs == RangeStatus::unsatisfiable) {
      HttpResponse e = error_response(416);
      e.headers = {{"Content-Range", "bytes */" + std::to_string(size)}, {"Accept-Ranges", "bytes"}};
      return e;
    }
    if (rs == RangeStatus::ok) {
      r.status = 206;
      r.body = r.body.substr(br.first, br.last - br.first + 1);
      r.headers.emplace_back("Content-Range", "bytes " + std::to_string(br.first) + "-" + std::to_string(br.last) + "/" +
                                                  std::to_string(size));
    }
  }
  return r;
}

std::string entity_tag(std::string_view bytes) {
  uint64_t h = 1469598103934665603ull;  // FNV-1a 64
  for (unsigned char c : bytes) h = (h ^ c) * 1099511628211ull;
  char buf[48];
  std::snprintf(buf, sizeof buf, "\"%016llx-%zx\"", static_cast<unsigned long long>(h), bytes.size());
  return buf;
}

bool etag_matches(std::string_view list, std::string_view etag) {
  const auto opaque = [](std::string_view t) {
    t = trim(t);
    if (t.size() >= 2 && t[0] == 'W' && t[1] == '/') t.remove_prefix(2);
    return t;
  };
  while (!list.empty()) {
    const size_t comma = list.find(',');
    const std::string_view item = trim(list.substr(0, comma));
    if (item == "*" || (!item.empty() && opaque(item) == opaque(etag))) return true;
    if (comma == std::string_view::npos) break;
    list.remove_prefix(comma + 1);
  }
  return false;
}

RangeStatus parse_byte_range(std::string_view header, size_t size, ByteRange& out) {
  std::string_view v = trim(header);
  if (v.size() < 6 || lower(v.substr(0, 6)) != "bytes=") return RangeStatus::none;
  v = trim(v.substr(6));
  if (v.find(',') != std::string_view::npos) return RangeStatus::none;  // several ranges: the whole file
  const size_t dash = v.find('-');
  if (dash == std::string_view::npos) return RangeStatus::none;
  const auto number = [](std::string_view s, size_t& n) {
    if (s.empty() || s.size() > 18) return false;
    n = 0;
    for (char c : s) {
      if (c < '0' || c > '9') return false;
      n = n * 10 + size_t(c - '0');
    }
    return true;
  };
  const std::string_view a = trim(v.substr(0, dash)), b = trim(v.substr(dash + 1));
  size_t first = 0, last = 0;
  if (a.empty()) {  // suffix: the last N bytes
    if (!number(b, last)) return RangeStatus::none;
    if (last == 0 || size == 0) return RangeStatus::unsatisfiable;
    out = {size - std::min(last, size), size - 1};
    return RangeStatus::ok;
  }
  if (!number(a, first)) return RangeStatus::none;
  if (b.empty()) {
    last = size == 0 ? 0 : size - 1;
  } else {
    if (!number(b, last) || last < first) return RangeStatus::none;
  }
  if (first >= size) return RangeStatus::unsatisfiable;
  out = {first, std::min(last, size - 1)};
  return RangeStatus::ok;
}

HttpResponse respond(const Site& site, const Api& api, const HttpRequest& request, std::string_view body) {
  if (api.handle && !api.prefix.empty()) {
    const std::optional<std::string> path = site_path(request.target);
    if (path && path->rfind(api.prefix, 0) == 0) {
      try {
        return api.handle(request, *path, body);
      } catch (const std::exception&) {
        return error_response(500);
      }
    }
  }
  return respond(site, request);
}

std::string response_head(const HttpResponse& r, size_t content_length, bool keep_alive) {
  std::string h = "HTTP/1.1 " + std::to_string(r.status) + " " + reason(r.status) + "\r\n";
  if (r.status != 304) {  // a 304 has no body; its length would be the 200's
    h += "Content-Type: " + r.content_type + "\r\n";
    h += "Content-Length: " + std::to_string(content_length) + "\r\n";
  }
  for (const auto& [name, value] : r.headers) h += name + ": " + value + "\r\n";
  h += "Cache-Control: no-cache\r\n";
  h += "X-Content-Type-Options: nosniff\r\n";
  if (r.status == 405) h += "Allow: GET, HEAD\r\n";
  h += keep_alive ? "Connection: keep-alive\r\n" : "Connection: close\r\n";
  h += "\r\n";
  return h;
}

// ---- sockets ----

namespace {

constexpr int poll_ms = 100;
constexpr auto head_timeout = std::chrono::seconds(10);
constexpr auto idle_timeout = std::chrono::seconds(15);
constexpr auto body_timeout = std::chrono::seconds(10);  // longest wait for the next byte of a body
constexpr auto send_timeout = std::chrono::seconds(30);
constexpr size_t max_connections = 64;

// Sends all of `data`, waiting for the socket in short polls; false on error, timeout or stop.
bool send_all(int fd, std::string_view data, const std::atomic<bool>& stop) {
  const auto deadline = std::chrono::steady_clock::now() + send_timeout;
  while (!data.empty()) {
    const ssize_t n = ::send(fd, data.data(), data.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n > 0) {
      data.remove_prefix(size_t(n));
      continue;
    }
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) return false;
    if (stop || std::chrono::steady_clock::now() > deadline) return false;
    pollfd p{fd, POLLOUT, 0};
    ::poll(&p, 1, poll_ms);
  }
  return true;
}

void send_response(int fd, const HttpResponse& r, bool head_only, bool keep_alive, const std::atomic<bool>& stop) {
  const std::string head = response_head(r, r.body.size(), keep_alive);
  if (!send_all(fd, head, stop)) return;
  if (!head_only) send_all(fd, r.body, stop);
}

// Receives what is there within one poll interval into `buffer`: > 0 bytes, 0 nothing yet, -1
// closed or failed.
ssize_t receive_some(int fd, std::string& buffer) {
  char chunk[65536];
  pollfd p{fd, POLLIN, 0};
  const int ready = ::poll(&p, 1, poll_ms);
  if (ready < 0 && errno != EINTR) return -1;
  if (ready <= 0) return 0;
  const ssize_t n = ::recv(fd, chunk, sizeof chunk, MSG_DONTWAIT);
  if (n == 0) return -1;  // peer closed (a truncated request ends here)
  if (n < 0) return errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR ? 0 : -1;
  buffer.append(chunk, size_t(n));
  return n;
}

// Reads until `buffer` holds `length` bytes; false on close, stop or no byte for body_timeout
// (then it has answered 408).
bool receive_body(int fd, std::string& buffer, size_t length, const std::atomic<bool>& stop) {
  auto last = std::chrono::steady_clock::now();
  while (buffer.size() < length) {
    if (stop) return false;
    const ssize_t n = receive_some(fd, buffer);
    if (n < 0) return false;
    const auto now = std::chrono::steady_clock::now();
    if (n > 0) last = now;
    else if (now - last > body_timeout) {
      send_response(fd, error_response(408), false, false, stop);
      return false;
    }
  }
  return true;
}

// After an error answer: stop sending, and read (and drop) what the client still sends for a short
// while, so that closing with unread bytes does not reset the connection before the client has
// read the answer (a browser uploading a refused body would show a network error, not the 413).
void linger_close(int fd) {
  ::shutdown(fd, SHUT_WR);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(500);
  size_t dropped = 0;
  char chunk[65536];
  while (std::chrono::steady_clock::now() < deadline && dropped < (size_t(4) << 20)) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 50) <= 0) continue;
    const ssize_t n = ::recv(fd, chunk, sizeof chunk, MSG_DONTWAIT);
    if (n <= 0) break;
    dropped += size_t(n);
  }
}

// One connection: read requests (keep-alive), answer each, until close, error or timeout.
void serve_connection(int fd, const Site& site, const Api& api, const std::atomic<bool>& stop) {
  std::string buffer;
  auto last_activity = std::chrono::steady_clock::now();
  const BodyRule rule{api.handle ? std::string_view(api.prefix) : std::string_view(), api.max_body};
  for (;;) {
    ParseResult pr = parse_request_head(buffer, rule);
    if (pr.status == ParseStatus::ok) {
      buffer.erase(0, pr.consumed);
      std::string body;
      if (pr.content_length > 0) {
        if (!receive_body(fd, buffer, pr.content_length, stop)) break;
        body = buffer.substr(0, pr.content_length);
        buffer.erase(0, pr.content_length);
      }
      const HttpResponse r = respond(site, api, pr.request, body);
      send_response(fd, r, pr.request.method == "HEAD", pr.request.keep_alive, stop);
      if (!pr.request.keep_alive) break;
      last_activity = std::chrono::steady_clock::now();
      continue;
    }
    if (pr.status != ParseStatus::incomplete) {
      // The connection closes: after a refused head, where its body would end is unknown.
      const int code = pr.status == ParseStatus::too_large         ? 431
                       : pr.status == ParseStatus::length_required ? 411
                       : pr.status == ParseStatus::body_too_large  ? 413
                                                                   : 400;
      send_response(fd, error_response(code), false, false, stop);
      linger_close(fd);
      break;
    }
    // Incomplete: wait for more bytes, bounded in time.
    if (stop) break;
    const auto now = std::chrono::steady_clock::now();
    if (buffer.empty() ? now - last_activity > idle_timeout : now - last_activity > head_timeout) {
      if (!buffer.empty()) send_response(fd, error_response(408), false, false, stop);
      break;
    }
    const bool was_empty = buffer.empty();
    const ssize_t n = receive_some(fd, buffer);
    if (n < 0) break;
    if (n > 0 && was_empty) last_activity = std::chrono::steady_clock::now();
  }
  ::shutdown(fd, SHUT_RDWR);
  ::close(fd);
}

struct Connection {
  std::thread thread;
  std::atomic<bool> done{false};
};

}  // namespace

HttpServer::HttpServer(const Site& site, const ServerOptions& options, Api api)
    : site_(site), api_(std::move(api)), host_(options.host) {
  if (options.port < 0 || options.port > 65535) throw Error("--port must be in 0..65535");
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE | AI_NUMERICSERV;
  addrinfo* found = nullptr;
  const std::string port = std::to_string(options.port);
  if (const int rc = ::getaddrinfo(host_.c_str(), port.c_str(), &hints, &found); rc != 0)
    throw Error("cannot use host '" + host_ + "': " + ::gai_strerror(rc));
  std::unique_ptr<addrinfo, void (*)(addrinfo*)> guard(found, ::freeaddrinfo);
  std::string last_error = "no address";
  for (addrinfo* a = found; a; a = a->ai_next) {
    const int fd = ::socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC, a->ai_protocol);
    if (fd < 0) {
      last_error = std::strerror(errno);
      continue;
    }
    const int one = 1;
    ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    if (::bind(fd, a->ai_addr, a->ai_addrlen) == 0 && ::listen(fd, 64) == 0) {
      sockaddr_storage bound{};
      socklen_t len = sizeof bound;
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&bound), &len);
      port_ = bound.ss_family == AF_INET6 ? ntohs(reinterpret_cast<sockaddr_in6*>(&bound)->sin6_port)
                                          : ntohs(reinterpret_cast<sockaddr_in*>(&bound)->sin_port);
      listen_fd_ = fd;
      if (a->ai_family == AF_INET6 && host_.find(':') != std::string::npos && host_.front() != '[') host_ = "[" + host_ + "]";
      return;
    }
    last_error = std::strerror(errno);
    ::close(fd);
  }
  throw Error("cannot listen on " + host_ + ":" + port + ": " + last_error);
}

HttpServer::~HttpServer() {
  if (listen_fd_ >= 0) ::close(listen_fd_);
}

std::string HttpServer::url() const {
  const std::string host = host_ == "0.0.0.0" ? "127.0.0.1" : host_ == "::" ? "[::1]" : host_;
  return "http://" + host + ":" + std::to_string(port_) + "/";
}

void HttpServer::run(const std::atomic<bool>& stop) {
  std::list<Connection> connections;
  auto reap = [&](bool all) {
    for (auto it = connections.begin(); it != connections.end();) {
      if (all || it->done) {
        it->thread.join();
        it = connections.erase(it);
      } else {
        ++it;
      }
    }
  };
  while (!stop) {
    pollfd p{listen_fd_, POLLIN, 0};
    const int ready = ::poll(&p, 1, poll_ms);
    reap(false);
    if (ready <= 0) continue;
    const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
    if (fd < 0) continue;
    if (connections.size() >= max_connections) {
      send_response(fd, error_response(503), false, false, stop);
      ::close(fd);
      continue;
    }
    Connection& c = connections.emplace_back();
    c.thread = std::thread([fd, &c, this, &stop] {
      serve_connection(fd, site_, api_, stop);
      c.done = true;
    });
  }
  reap(true);  // each connection sees `stop` within one poll interval
  ::close(listen_fd_);
  listen_fd_ = -1;
}

}  // namespace texforge::web

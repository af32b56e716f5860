// texforge web: a small HTTP/1.1 server for `texforge view`, serving a fixed set of files (a Site)
// and nothing else.
//
// Why our own and not a library: the server only answers GET/HEAD for a handful of known paths,
// and owning the ~300 lines lets every byte of a request be bounded and tested (malformed,
// truncated, oversized requests; traversal attempts), which is the part that matters here.
//
// Safety by construction: a request path is percent-decoded, checked (no "." or ".." segment,
// no backslash, no NUL, no "//"), then looked up in the Site's map; there is no file-system
// lookup from a request, so /../, %2e%2e and absolute paths can only ever give 404.
// Limits: request head <= 16 KiB (431 beyond), GET/HEAD only (405), no request bodies (400),
// 10 s to send a request head and 15 s idle keep-alive, at most 64 connections at once.
//
// An Api (texforge map) may claim the paths under one prefix ("/api/"): requests there go to its
// handler instead of the Site, and only there a body is accepted, bounded: Content-Length is
// required (411 without, chunked included), at most Api::max_body bytes (413 beyond), and the
// body must keep arriving (no byte for 10 s: 408). Everything else is refused as before.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace texforge::web {

// One file the server may send: bytes in memory, or a file on disk read when requested.
struct Resource {
  std::string content_type;
  std::string bytes;  // used when file is empty
  std::string file;   // a path on disk (photos: read per request so they are not all held in memory)
};

// URL path ("/index.html") -> resource. "/" is served as "/index.html".
using Site = std::map<std::string, Resource>;

struct HttpRequest {
  std::string method, target, version;
  std::vector<std::pair<std::string, std::string>> headers;  // names lower-cased
  bool keep_alive = true;                                     // HTTP/1.1 default, "Connection: close" clears it
  const std::string* header(std::string_view name) const;     // lower-case name; null if absent
};

// length_required (411) and body_too_large (413) only for targets under BodyRule::prefix.
enum class ParseStatus { incomplete, ok, bad_request, too_large, length_required, body_too_large };

struct ParseResult {
  ParseStatus status = ParseStatus::incomplete;
  HttpRequest request;      // valid when status == ok (and, for the two body statuses, the head is)
  size_t consumed = 0;      // bytes of the head (including the blank line) when ok
  size_t content_length = 0;  // bytes of body that follow the head (0 unless the rule allows one)
};

inline constexpr size_t max_request_head = 16 * 1024;
inline constexpr size_t default_max_body = size_t(256) << 20;

// Where a request may carry a body: targets whose site_path starts with `prefix` (an empty prefix:
// nowhere), at most `max_body` bytes.
struct BodyRule {
  std::string_view prefix;
  size_t max_body = default_max_body;
};

// Parses the request head at the start of `buffer` (bytes received so far). incomplete: no blank
// line yet and under max_request_head; too_large: over it; bad_request: not "METHOD TARGET HTTP/1.x"
// + "Name: value" lines, a bad or repeated Content-Length, or a body outside `bodies`' prefix.
// Under the prefix: a POST/PUT without Content-Length, or any Transfer-Encoding, is
// length_required; a Content-Length over max_body is body_too_large.
ParseResult parse_request_head(std::string_view buffer, const BodyRule& bodies = {});

// The Site key a request target names, or nullopt when it must be refused: not origin-form
// ("/..."), bad percent-encoding, a decoded NUL or backslash, an empty, "." or ".." segment.
// The query and fragment are dropped; "/" becomes "/index.html".
std::optional<std::string> site_path(std::string_view target);

// The value of `key` in the target's query string ("/api/mesh?name=a%20b.obj" -> "a b.obj"),
// percent-decoded, '+' as a space; nullopt when the key is absent or its value badly encoded.
std::optional<std::string> query_value(std::string_view target, std::string_view key);

struct HttpResponse {
  int status = 200;
  std::string content_type;
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;  // extra headers (ETag, Content-Range, ...)
};

// ---- conditional and range requests (the site's files; the Api answers for itself) ----
// Every site response carries a strong ETag (a hash of the bytes and their length) and
// "Accept-Ranges: bytes". If-None-Match naming it (or "*") -> 304 without a body. A single
// "Range: bytes=A-B" / "A-" / "-N" -> 206 with that slice and Content-Range; a range that starts
// at or past the end (or "-0") -> 416 with "Content-Range: bytes */SIZE"; a malformed or
// multi-range header is ignored (200, the whole file, as RFC 9110 allows); If-Range with another
// validator -> the whole file.
std::string entity_tag(std::string_view bytes);  // "\"<16 hex>-<size hex>\"", quotes included

struct ByteRange {
  size_t first = 0, last = 0;  // inclusive
};
enum class RangeStatus { none, ok, unsatisfiable };
RangeStatus parse_byte_range(std::string_view header, size_t size, ByteRange& out);

// True when an If-None-Match value ("a", W/"a", "*", comma-separated) matches `etag` (weak comparison).
bool etag_matches(std::string_view if_none_match, std::string_view etag);

// What the server answers to one parsed request (HEAD: the same headers, the body is not sent).
HttpResponse respond(const Site& site, const HttpRequest& request);

// A handler for the dynamic paths under `prefix` (any method; it answers 405 itself). Called from
// the connection threads, possibly at once: it must lock what it shares. An exception becomes a 500.
struct Api {
  std::string prefix = "/api/";
  size_t max_body = default_max_body;
  std::function<HttpResponse(const HttpRequest& request, const std::string& path, std::string_view body)> handle;
};

// respond(), but targets under the api's prefix go to its handler (when it has one).
HttpResponse respond(const Site& site, const Api& api, const HttpRequest& request, std::string_view body);

// The bytes of a response's status line and headers.
std::string response_head(const HttpResponse& r, size_t content_length, bool keep_alive);

const char* content_type_for(std::string_view extension);  // lower-case extension without dot

struct ServerOptions {
  std::string host = "127.0.0.1";
  int port = 0;  // 0: a free port chosen by the system
};

class HttpServer {
 public:
  // Binds and listens; throws texforge::Error when the address cannot be used.
  HttpServer(const Site& site, const ServerOptions& options, Api api = {});
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  int port() const { return port_; }
  std::string url() const;  // http://HOST:PORT/

  // Serves until `stop` becomes true (checked every 100 ms; a signal handler may set it), then
  // closes every connection and returns. One thread per connection.
  void run(const std::atomic<bool>& stop);

 private:
  const Site& site_;
  Api api_;
  std::string host_;
  int port_ = 0;
  int listen_fd_ = -1;
};

}  // namespace texforge::web

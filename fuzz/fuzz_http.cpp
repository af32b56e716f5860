// libFuzzer target for the request side of `texforge view`'s and `texforge map`'s server
// (web/http.hpp): any bytes go through parse_request_head (without and with an /api/ body rule),
// and a parsed request with its body through respond() on a small site and an echoing Api. The
// invariants checked: a parsed head is no longer than the input, a body is only ever announced
// under the API prefix and within its bound, and no request ever gets a file that is not in the
// site (only the site's bodies, the API's answer or an error page come back).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "web/http.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace texforge::web;
  static const Site site = {{"/index.html", {"text/html", "<html>index</html>", ""}},
                            {"/photos/000.png", {"image/png", "PNG", ""}}};
  static const Api api = [] {
    Api a;
    a.max_body = 64;
    a.handle = [](const HttpRequest&, const std::string& path, std::string_view body) {
      if (path.rfind("/api/", 0) != 0) std::abort();
      return HttpResponse{200, "application/json", "API" + std::string(body.substr(0, 4))};
    };
    return a;
  }();
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  for (const bool with_api : {false, true}) {
    const ParseResult r = parse_request_head(bytes, with_api ? BodyRule{api.prefix, api.max_body} : BodyRule{});
    if (r.status != ParseStatus::ok) continue;
    if (r.consumed > size || r.consumed > max_request_head) std::abort();
    if (!with_api && r.content_length != 0) std::abort();
    const std::optional<std::string> path = site_path(r.request.target);
    if (r.content_length != 0 && (!path || path->rfind("/api/", 0) != 0 || r.content_length > api.max_body)) std::abort();
    const std::string_view body = bytes.substr(r.consumed, r.content_length);  // may be short: the server waits for the rest
    const HttpResponse resp = with_api ? respond(site, api, r.request, body) : respond(site, r.request);
    if (resp.status == 200 && resp.body != "<html>index</html>" && resp.body != "PNG" &&
        !(with_api && resp.body.rfind("API", 0) == 0))
      std::abort();
    if (path && path->find("/../") != std::string::npos) std::abort();
    (void)query_value(r.request.target, "name");
    (void)response_head(resp, resp.body.size(), r.request.keep_alive);
  }
  return 0;
}

// libFuzzer target for the request side of `texforge view`'s server (web/http.hpp): any bytes
// go through parse_request_head, and a parsed request through respond() on a small site. The
// invariants checked: a parsed head is no longer than the input, and no request ever gets a
// file that is not in the site (only the site's bodies or an error page come back).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "web/http.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace texforge::web;
  static const Site site = {{"/index.html", {"text/html", "<html>index</html>", ""}},
                            {"/photos/000.png", {"image/png", "PNG", ""}}};
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  const ParseResult r = parse_request_head(bytes);
  if (r.status != ParseStatus::ok) return 0;
  if (r.consumed > size || r.consumed > max_request_head) std::abort();
  const HttpResponse resp = respond(site, r.request);
  if (resp.status == 200 && resp.body != "<html>index</html>" && resp.body != "PNG") std::abort();
  if (const auto p = site_path(r.request.target); p && p->find("/../") != std::string::npos) std::abort();
  (void)response_head(resp, resp.body.size(), r.request.keep_alive);
  return 0;
}

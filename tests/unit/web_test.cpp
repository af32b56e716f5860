// texforge web: HTTP request parsing, the path rules that keep the server inside its own files,
// responses, and the OpenCV -> three.js camera conversion behind views.json.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/base64.hpp"
#include "core/camera.hpp"
#include "core/error.hpp"
#include "io/io.hpp"
#include "web/http.hpp"
#include "web/site.hpp"

using namespace texforge;
using namespace texforge::web;

namespace {

ParseStatus status_of(std::string_view s) { return parse_request_head(s).status; }

// q * v * q^-1 for a unit quaternion (x, y, z, w).
Vec3d rotate(const std::array<double, 4>& q, Vec3d v) {
  const Vec3d u{q[0], q[1], q[2]};
  const double w = q[3];
  return u * (2.0 * dot(u, v)) + v * (w * w - dot(u, u)) + cross(u, v) * (2.0 * w);
}

// A camera at `eye` looking at `target` with world up +z, OpenCV axes (y down).
Camera look_at(Vec3d eye, Vec3d target) {
  const Vec3d z = normalized(target - eye);
  const Vec3d x = normalized(cross(z, Vec3d{0, 0, 1}));
  const Vec3d y = cross(z, x);
  Camera c;
  c.width = 640, c.height = 480, c.fx = 500, c.fy = 520, c.cx = 330, c.cy = 236;
  c.R = {x.x, x.y, x.z, y.x, y.y, y.z, z.x, z.y, z.z};
  c.t = Vec3d{-dot(x, eye), -dot(y, eye), -dot(z, eye)};
  return c;
}

Site tiny_site() {
  Site s;
  s["/index.html"] = {"text/html; charset=utf-8", "<html>hi</html>", ""};
  s["/views.json"] = {"application/json", "{}", ""};
  return s;
}

}  // namespace

TEST(WebHttp, ParsesAGetWithHeaders) {
  const ParseResult r = parse_request_head("GET /index.html?x=1 HTTP/1.1\r\nHost: a\r\nAccept:  */* \r\n\r\nGET / HTTP/1.1\r\n");
  ASSERT_EQ(r.status, ParseStatus::ok);
  EXPECT_EQ(r.request.method, "GET");
  EXPECT_EQ(r.request.target, "/index.html?x=1");
  EXPECT_TRUE(r.request.keep_alive);
  ASSERT_NE(r.request.header("accept"), nullptr);
  EXPECT_EQ(*r.request.header("accept"), "*/*");
  EXPECT_EQ(r.consumed, std::string_view("GET /index.html?x=1 HTTP/1.1\r\nHost: a\r\nAccept:  */* \r\n\r\n").size());
}

TEST(WebHttp, KeepAliveFollowsVersionAndConnection) {
  EXPECT_FALSE(parse_request_head("GET / HTTP/1.0\r\n\r\n").request.keep_alive);
  EXPECT_TRUE(parse_request_head("GET / HTTP/1.0\r\nConnection: keep-alive\r\n\r\n").request.keep_alive);
  EXPECT_FALSE(parse_request_head("GET / HTTP/1.1\r\nConnection: Close\r\n\r\n").request.keep_alive);
}

TEST(WebHttp, IncompleteTooLargeAndMalformed) {
  EXPECT_EQ(status_of(""), ParseStatus::incomplete);
  EXPECT_EQ(status_of("GET / HTTP/1.1\r\nHost: a\r\n"), ParseStatus::incomplete);
  EXPECT_EQ(status_of(std::string(max_request_head + 10, 'a')), ParseStatus::too_large);
  EXPECT_EQ(status_of("GET / HTTP/1.1\r\nX: " + std::string(max_request_head, 'b') + "\r\n\r\n"), ParseStatus::too_large);
  for (const char* bad : {"\r\n\r\n", "garbage\r\n\r\n", "GET /\r\n\r\n", "GET / HTTP/2.0\r\n\r\n", "GET  / HTTP/1.1\r\n\r\n",
                          "GET / HTTP/1.1 x\r\n\r\n", "G(T / HTTP/1.1\r\n\r\n", "GET / HTTP/1.1\r\nno colon\r\n\r\n",
                          "GET / HTTP/1.1\r\n folded: x\r\n\r\n", "GET / HTTP/1.1\r\nX: a\x01b\r\n\r\n",
                          "POST / HTTP/1.1\r\nContent-Length: 5\r\n\r\n", "GET / HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\n"})
    EXPECT_EQ(status_of(bad), ParseStatus::bad_request) << bad;
  EXPECT_EQ(status_of(std::string("GET /a\0b HTTP/1.1\r\n\r\n", 21)), ParseStatus::bad_request);
  EXPECT_EQ(status_of("GET / HTTP/1.1\n\n"), ParseStatus::ok);  // bare LF line ends
  EXPECT_EQ(status_of(std::string("\x16\x03\x01\x02\x00", 5)), ParseStatus::bad_request);  // TLS hello: no need to wait
}

TEST(WebHttp, BodiesOnlyUnderTheApiPrefixAndBounded) {
  const BodyRule api{"/api/", 1000};
  auto parse = [&](const std::string& s) { return parse_request_head(s, api); };
  const std::string head = "POST /api/mesh?name=a.obj HTTP/1.1\r\nHost: x\r\nContent-Length: 12\r\n\r\n";
  const ParseResult ok = parse(head + "v 0 0 0\nf 1");
  ASSERT_EQ(ok.status, ParseStatus::ok);
  EXPECT_EQ(ok.consumed, head.size());
  EXPECT_EQ(ok.content_length, 12u);  // the body is the caller's to read: the head parse does not wait for it
  EXPECT_EQ(parse(head).status, ParseStatus::ok);
  EXPECT_EQ(parse("GET /api/state HTTP/1.1\r\n\r\n").content_length, 0u);
  EXPECT_EQ(parse("POST /api/map HTTP/1.1\r\nContent-Length: 0\r\n\r\n").status, ParseStatus::ok);
  // Under the prefix: no length -> 411 (chunked too), over the bound -> 413.
  EXPECT_EQ(parse("POST /api/map HTTP/1.1\r\n\r\n").status, ParseStatus::length_required);
  EXPECT_EQ(parse("PUT /api/map HTTP/1.1\r\n\r\n").status, ParseStatus::length_required);
  EXPECT_EQ(parse("POST /api/map HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\n").status, ParseStatus::length_required);
  EXPECT_EQ(parse("POST /api/map HTTP/1.1\r\nContent-Length: 1000\r\n\r\n").status, ParseStatus::ok);
  EXPECT_EQ(parse("POST /api/map HTTP/1.1\r\nContent-Length: 1001\r\n\r\n").status, ParseStatus::body_too_large);
  EXPECT_EQ(parse("POST /api/map HTTP/1.1\r\nContent-Length: 99999999999999999\r\n\r\n").status, ParseStatus::body_too_large);
  // Malformed or ambiguous lengths are refused everywhere.
  for (const char* bad : {"POST /api/map HTTP/1.1\r\nContent-Length: -1\r\n\r\n", "POST /api/map HTTP/1.1\r\nContent-Length: 1e3\r\n\r\n",
                          "POST /api/map HTTP/1.1\r\nContent-Length: \r\n\r\n", "POST /api/map HTTP/1.1\r\nContent-Length: 0x10\r\n\r\n",
                          "POST /api/map HTTP/1.1\r\nContent-Length: 1234567890123456789\r\n\r\n",
                          "POST /api/map HTTP/1.1\r\nContent-Length: 5\r\nContent-Length: 5\r\n\r\n"})
    EXPECT_EQ(parse(bad).status, ParseStatus::bad_request) << bad;
  // Outside the prefix (and with no rule at all) a body stays a bad request; the prefix is matched
  // on the decoded, checked path, so traversal cannot reach it.
  for (const char* bad : {"POST / HTTP/1.1\r\nContent-Length: 5\r\n\r\n", "POST /apix HTTP/1.1\r\nContent-Length: 5\r\n\r\n",
                          "POST /index.html HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\n",
                          "POST /api/../x HTTP/1.1\r\nContent-Length: 5\r\n\r\n"})
    EXPECT_EQ(parse(bad).status, ParseStatus::bad_request) << bad;
  EXPECT_EQ(parse("POST /%61pi/map HTTP/1.1\r\nContent-Length: 5\r\n\r\n").status, ParseStatus::ok);
  EXPECT_EQ(status_of(head), ParseStatus::bad_request);  // the default rule: no bodies anywhere
}

TEST(WebHttp, QueryValueDecodes) {
  EXPECT_EQ(query_value("/api/mesh?name=face.wrl", "name"), "face.wrl");
  EXPECT_EQ(query_value("/api/mesh?x=1&name=my%20face+2.wrl#frag", "name"), "my face 2.wrl");
  EXPECT_EQ(query_value("/api/mesh?name=", "name"), "");
  EXPECT_EQ(query_value("/api/mesh?name", "name"), "");
  EXPECT_EQ(query_value("/api/mesh?name=%2e%2e%2fx", "name"), "../x");  // a name, never a path: the API only reads its extension
  for (const char* none : {"/api/mesh", "/api/mesh?names=a", "/api/mesh?x=name", "/api/mesh#?name=a"})
    EXPECT_FALSE(query_value(none, "name").has_value()) << none;
  for (const char* bad : {"/api/mesh?name=a%", "/api/mesh?name=a%2", "/api/mesh?name=%zz"})
    EXPECT_FALSE(query_value(bad, "name").has_value()) << bad;
}

TEST(WebHttp, RespondSendsApiPathsToTheHandler) {
  const Site site = tiny_site();
  Api api;
  std::string seen;
  api.handle = [&](const HttpRequest& r, const std::string& path, std::string_view body) {
    if (path == "/api/boom") throw Error("boom");
    seen = r.method + " " + path + " " + std::string(body);
    return HttpResponse{200, "application/json", "{}"};
  };
  HttpRequest r;
  r.method = "POST", r.target = "/api/echo?x=1", r.version = "HTTP/1.1";
  EXPECT_EQ(respond(site, api, r, "abc").status, 200);
  EXPECT_EQ(seen, "POST /api/echo abc");
  r.target = "/api/boom";
  EXPECT_EQ(respond(site, api, r, "").status, 500);  // an exception never leaves the handler's thread
  r.method = "GET", r.target = "/";
  EXPECT_EQ(respond(site, api, r, "").body, "<html>hi</html>");
  r.method = "POST";
  EXPECT_EQ(respond(site, api, r, "").status, 405);  // the site stays GET/HEAD
  r.method = "GET", r.target = "/api/../index.html";
  EXPECT_EQ(respond(site, api, r, "").status, 404);
  EXPECT_EQ(response_head(HttpResponse{413, "text/plain", ""}, 0, false).rfind("HTTP/1.1 413 Content Too Large\r\n", 0), 0u);
  EXPECT_EQ(response_head(HttpResponse{411, "text/plain", ""}, 0, false).rfind("HTTP/1.1 411 Length Required\r\n", 0), 0u);
}

TEST(WebHttp, SitePathRefusesEverythingButPlainNames) {
  EXPECT_EQ(site_path("/"), "/index.html");
  EXPECT_EQ(site_path("/viewer.js?v=2#x"), "/viewer.js");
  EXPECT_EQ(site_path("/photos/000.jpg"), "/photos/000.jpg");
  EXPECT_EQ(site_path("/a%20b.png"), "/a b.png");
  EXPECT_EQ(site_path("/etc/passwd"), "/etc/passwd");  // a plain name: only the site map decides (404)
  for (const char* bad : {"", "index.html", "*", "http://x/index.html", "/../etc/passwd", "/photos/../../x", "/..",
                          "/./index.html", "/%2e%2e/etc/passwd", "/%2E%2E/x", "/photos/%2e%2e%2f%2e%2e%2fx", "//etc/passwd",
                          "/a//b", "/a/", "/a%5c..%5cb", "/a\\b", "/a%00b", "/%", "/%2", "/%zz", "/a%2"})
    EXPECT_FALSE(site_path(bad).has_value()) << bad;
}

TEST(WebHttp, RespondServesOnlyTheSite) {
  const Site site = tiny_site();
  auto get = [&](const std::string& method, const std::string& target) {
    HttpRequest r;
    r.method = method, r.target = target, r.version = "HTTP/1.1";
    return respond(site, r);
  };
  EXPECT_EQ(get("GET", "/").status, 200);
  EXPECT_EQ(get("GET", "/").body, "<html>hi</html>");
  EXPECT_EQ(get("GET", "/").content_type, "text/html; charset=utf-8");
  EXPECT_EQ(get("HEAD", "/views.json").status, 200);
  EXPECT_EQ(get("POST", "/").status, 405);
  EXPECT_EQ(get("DELETE", "/index.html").status, 405);
  for (const std::string& t : std::vector<std::string>{"/../index.html", "/%2e%2e/index.html", "/etc/passwd", "/index.htm", "//index.html", "/photos/",
                        std::filesystem::current_path().string()})
    EXPECT_EQ(get("GET", t).status, 404) << t;
  const std::string head = response_head(get("GET", "/"), 15, true);
  EXPECT_EQ(head.rfind("HTTP/1.1 200 OK\r\n", 0), 0u);
  EXPECT_NE(head.find("Content-Length: 15\r\n"), std::string::npos);
  EXPECT_NE(head.find("X-Content-Type-Options: nosniff\r\n"), std::string::npos);
  EXPECT_EQ(head.substr(head.size() - 4), "\r\n\r\n");
}

TEST(WebSite, ThreeCameraMatchesOpenCvAxes) {
  const Camera c = look_at({3, -4, 1.5}, {0.2, 0.1, 0.3});
  const ThreeCamera t = three_camera(c);
  EXPECT_NEAR(t.position.x, 3, 1e-12);
  EXPECT_NEAR(t.position.y, -4, 1e-12);
  EXPECT_NEAR(t.position.z, 1.5, 1e-12);
  // three looks down -Z: that must be OpenCV's +z (viewing direction); three's +Y is OpenCV's -y.
  const Vec3d fwd = rotate(t.quaternion, {0, 0, -1}), up = rotate(t.quaternion, {0, 1, 0}), right = rotate(t.quaternion, {1, 0, 0});
  const Vec3d dir = viewing_direction(c);
  EXPECT_NEAR(fwd.x, dir.x, 1e-12); EXPECT_NEAR(fwd.y, dir.y, 1e-12); EXPECT_NEAR(fwd.z, dir.z, 1e-12);
  EXPECT_NEAR(up.x, -c.R[3], 1e-12); EXPECT_NEAR(up.y, -c.R[4], 1e-12); EXPECT_NEAR(up.z, -c.R[5], 1e-12);
  EXPECT_NEAR(right.x, c.R[0], 1e-12); EXPECT_NEAR(right.y, c.R[1], 1e-12); EXPECT_NEAR(right.z, c.R[2], 1e-12);
  EXPECT_NEAR(t.fov_degrees, 2 * std::atan(240.0 / 520.0) * 180 / M_PI, 1e-12);
  EXPECT_NEAR(t.aspect, (640.0 / 500) / (480.0 / 520), 1e-12);
  // Every branch of the matrix -> quaternion conversion: cameras looking along each axis.
  for (const Vec3d eye : {Vec3d{5, 0, 0}, Vec3d{-5, 0, 0}, Vec3d{0, 5, 0}, Vec3d{0, -5, 0}, Vec3d{0.01, -0.02, 5}}) {
    const Camera ci = look_at(eye, {0, 0, 0});
    const ThreeCamera ti = three_camera(ci);
    const Vec3d f = rotate(ti.quaternion, {0, 0, -1}), d = viewing_direction(ci);
    EXPECT_NEAR(dot(f, d), 1.0, 1e-12);
    const Vec3d u = rotate(ti.quaternion, {0, 1, 0});
    EXPECT_NEAR(u.x, -ci.R[3], 1e-12); EXPECT_NEAR(u.y, -ci.R[4], 1e-12); EXPECT_NEAR(u.z, -ci.R[5], 1e-12);
  }
}

TEST(WebSite, ViewsJsonAndExport) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("texforge_web_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path photo = dir / "a.png";
  { std::ofstream(photo) << "not really a png"; }
  io::CameraSet cams;
  for (int i = 0; i < 3; ++i) {
    const double a = i * 2 * M_PI / 3;
    cams.views.push_back({"v" + std::to_string(i), photo.string(), look_at({4 * std::cos(a), 4 * std::sin(a), 1}, {0, 0, 0})});
  }
  const ViewerPage page{"<html></html>", "console.log(1)"};
  const Site site = viewer_site(page, "glTF....", cams, {6.5});
  ASSERT_TRUE(site.count("/photos/001.png"));
  EXPECT_EQ(site.at("/photos/001.png").file, photo.string());
  const nlohmann::json j = nlohmann::json::parse(site.at("/views.json").bytes);
  EXPECT_EQ(j["snap_degrees"], 6.5);
  ASSERT_EQ(j["views"].size(), 3u);
  EXPECT_EQ(j["views"][2]["photo"], "photos/002.png");
  EXPECT_EQ(j["views"][0]["width"], 640);
  // The ring's mean up axis is world +z (cameras look slightly down at the origin).
  EXPECT_NEAR(j["up"][2].get<double>(), 1.0, 0.01);

  const fs::path out = dir / "site";
  export_site(site, out.string());
  for (const char* f : {"index.html", "viewer.js", "model.glb", "views.json", "photos/000.png", "photos/002.png"})
    EXPECT_TRUE(fs::is_regular_file(out / f)) << f;
  EXPECT_FALSE(fs::exists(dir / "site.tmp"));
  export_site(site, out.string());  // replacing a previous export is fine
  EXPECT_TRUE(fs::is_regular_file(out / "views.json"));
  const fs::path other = dir / "other";
  fs::create_directories(other);
  { std::ofstream(other / "precious.txt") << "x"; }
  EXPECT_THROW(export_site(site, other.string()), Error);
  EXPECT_TRUE(fs::is_regular_file(other / "precious.txt"));
  fs::remove_all(dir);
}

// ---- Range requests and ETag / If-None-Match (embed: the viewer's files on a slow connection) ----

namespace {

HttpResponse get_with(const Site& site, const std::string& target, std::vector<std::pair<std::string, std::string>> headers) {
  HttpRequest r;
  r.method = "GET", r.target = target, r.version = "HTTP/1.1", r.headers = std::move(headers);
  return respond(site, r);
}

std::string header_of(const HttpResponse& r, const std::string& name) {
  for (const auto& [k, v] : r.headers)
    if (k == name) return v;
  return "";
}

}  // namespace

TEST(WebHttp, ParseByteRange) {
  ByteRange b;
  EXPECT_EQ(parse_byte_range("bytes=0-4", 10, b), RangeStatus::ok);
  EXPECT_EQ(b.first, 0u); EXPECT_EQ(b.last, 4u);
  EXPECT_EQ(parse_byte_range("bytes=3-", 10, b), RangeStatus::ok);
  EXPECT_EQ(b.first, 3u); EXPECT_EQ(b.last, 9u);
  EXPECT_EQ(parse_byte_range("bytes=-4", 10, b), RangeStatus::ok);
  EXPECT_EQ(b.first, 6u); EXPECT_EQ(b.last, 9u);
  EXPECT_EQ(parse_byte_range("bytes=-40", 10, b), RangeStatus::ok);  // longer suffix: the whole file
  EXPECT_EQ(b.first, 0u); EXPECT_EQ(b.last, 9u);
  EXPECT_EQ(parse_byte_range("bytes=5-100", 10, b), RangeStatus::ok);  // clipped to the end
  EXPECT_EQ(b.first, 5u); EXPECT_EQ(b.last, 9u);
  EXPECT_EQ(parse_byte_range("bytes=10-", 10, b), RangeStatus::unsatisfiable);
  EXPECT_EQ(parse_byte_range("bytes=20-30", 10, b), RangeStatus::unsatisfiable);
  EXPECT_EQ(parse_byte_range("bytes=-0", 10, b), RangeStatus::unsatisfiable);
  EXPECT_EQ(parse_byte_range("bytes=0-", 0, b), RangeStatus::unsatisfiable);
  for (const char* bad : {"", "bytes", "bytes=", "bytes=-", "items=0-4", "bytes=4-2", "bytes=a-3", "bytes=0-4,6-8",
                          "bytes=1-2-3", "bytes=99999999999999999999-"})
    EXPECT_EQ(parse_byte_range(bad, 10, b), RangeStatus::none) << bad;
}

TEST(WebHttp, EtagMatches) {
  const std::string tag = entity_tag("hello");
  EXPECT_EQ(tag.front(), '"');
  EXPECT_EQ(tag.back(), '"');
  EXPECT_NE(tag, entity_tag("hellp"));
  EXPECT_EQ(tag, entity_tag("hello"));
  EXPECT_TRUE(etag_matches(tag, tag));
  EXPECT_TRUE(etag_matches("W/" + tag, tag));
  EXPECT_TRUE(etag_matches("\"x\", " + tag, tag));
  EXPECT_TRUE(etag_matches("*", tag));
  EXPECT_FALSE(etag_matches("\"x\"", tag));
  EXPECT_FALSE(etag_matches("", tag));
}

TEST(WebHttp, RespondRangesAndConditionals) {
  Site site;
  site["/model.glb"] = {"model/gltf-binary", "0123456789", ""};
  const HttpResponse full = get_with(site, "/model.glb", {});
  EXPECT_EQ(full.status, 200);
  const std::string tag = header_of(full, "ETag");
  EXPECT_EQ(tag, entity_tag("0123456789"));
  EXPECT_EQ(header_of(full, "Accept-Ranges"), "bytes");
  EXPECT_NE(response_head(full, full.body.size(), true).find("ETag: " + tag + "\r\n"), std::string::npos);

  const HttpResponse part = get_with(site, "/model.glb", {{"range", "bytes=2-5"}});
  EXPECT_EQ(part.status, 206);
  EXPECT_EQ(part.body, "2345");
  EXPECT_EQ(header_of(part, "Content-Range"), "bytes 2-5/10");
  const std::string head = response_head(part, part.body.size(), true);
  EXPECT_EQ(head.rfind("HTTP/1.1 206 Partial Content\r\n", 0), 0u);
  EXPECT_NE(head.find("Content-Length: 4\r\n"), std::string::npos);

  EXPECT_EQ(get_with(site, "/model.glb", {{"range", "bytes=-3"}}).body, "789");
  const HttpResponse bad = get_with(site, "/model.glb", {{"range", "bytes=10-"}});
  EXPECT_EQ(bad.status, 416);
  EXPECT_EQ(header_of(bad, "Content-Range"), "bytes */10");
  EXPECT_EQ(get_with(site, "/model.glb", {{"range", "bytes=0-1,4-5"}}).status, 200);  // several: the whole file
  EXPECT_EQ(get_with(site, "/model.glb", {{"range", "lines=1-2"}}).body, "0123456789");

  // If-Range: the slice only while the validator still matches.
  EXPECT_EQ(get_with(site, "/model.glb", {{"range", "bytes=0-1"}, {"if-range", tag}}).status, 206);
  EXPECT_EQ(get_with(site, "/model.glb", {{"range", "bytes=0-1"}, {"if-range", "\"old\""}}).status, 200);

  const HttpResponse same = get_with(site, "/model.glb", {{"if-none-match", tag}});
  EXPECT_EQ(same.status, 304);
  EXPECT_TRUE(same.body.empty());
  EXPECT_EQ(header_of(same, "ETag"), tag);
  const std::string head304 = response_head(same, 0, true);
  EXPECT_EQ(head304.rfind("HTTP/1.1 304 Not Modified\r\n", 0), 0u);
  EXPECT_EQ(head304.find("Content-Length"), std::string::npos);
  EXPECT_EQ(get_with(site, "/model.glb", {{"if-none-match", "\"other\""}}).status, 200);
  EXPECT_EQ(get_with(site, "/missing.glb", {{"range", "bytes=0-1"}}).status, 404);
}

// ---- embed: the export's data scripts and snippet ----

TEST(WebEmbed, Base64AndDataScript) {
  EXPECT_EQ(encode_base64(""), "");
  EXPECT_EQ(encode_base64("f"), "Zg==");
  EXPECT_EQ(encode_base64("fo"), "Zm8=");
  EXPECT_EQ(encode_base64("foo"), "Zm9v");
  EXPECT_EQ(encode_base64("foobar"), "Zm9vYmFy");
  EXPECT_EQ(encode_base64(std::string("\0\xff\x10", 3)), "AP8Q");
  EXPECT_EQ(data_script("glTF"), "texforgeData(document.currentScript.src,\"Z2xURg==\");\n");
}

TEST(WebEmbed, SnippetEscapesAndNamesItsOptions) {
  EmbedOptions e;
  e.alt = "a \"cow\" <b>&";
  e.azimuth = 210, e.elevation = 15, e.distance = 1.05, e.auto_rotate = true, e.poster_width = 640, e.poster_height = 480;
  const std::string s = embed_snippet(e, true);
  EXPECT_NE(s.find("alt=\"a &quot;cow&quot; &lt;b&gt;&amp;\""), std::string::npos) << s;
  EXPECT_EQ(s.find("<b>"), std::string::npos);
  EXPECT_NE(s.find("camera-orbit=\"210 15 1.05\""), std::string::npos) << s;
  EXPECT_NE(s.find(" auto-rotate"), std::string::npos);
  EXPECT_NE(s.find("presentation=\"views.json\""), std::string::npos);
  EXPECT_NE(s.find("aspect-ratio: 640 / 480"), std::string::npos);
  EXPECT_NE(s.find("<script src=\"texforge-embed.js\" defer></script>"), std::string::npos);
  EXPECT_EQ(embed_snippet(EmbedOptions{}, false).find("presentation="), std::string::npos);

  ViewerPage page{"<html></html>", "viewer", "embed"};
  e.poster_png = "png";
  const Site site = embed_site(page, "glTF0000", {}, {}, e);
  for (const char* f : {"/index.html", "/snippet.html", "/texforge-embed.js", "/model.glb", "/model.glb.js", "/poster.png",
                        "/views.json", "/views.json.js"})
    EXPECT_EQ(site.count(f), 1u) << f;
  EXPECT_EQ(site.count("/viewer.js"), 0u);
  EXPECT_EQ(site.at("/model.glb.js").bytes, data_script("glTF0000"));
  EXPECT_NE(site.at("/index.html").bytes.find(embed_snippet(e, false)), std::string::npos);
  e.poster_png.clear();
  EXPECT_THROW(embed_site(page, "glTF0000", {}, {}, e), Error);
}

// look (issue 14): views.json carries the viewer options and, only for cameras with lens
// distortion, the OpenCV coefficients the page undistorts the photo with.
TEST(WebSite, ViewsJsonLookOptionsAndDistortion) {
  io::CameraSet cams;
  cams.views.push_back({"plain", "", look_at({4, 0, 1}, {0, 0, 0})});
  cams.views.push_back({"lens", "", look_at({0, 4, 1}, {0, 0, 0})});
  cams.views[1].camera.k1 = -0.3, cams.views[1].camera.p2 = 0.01;
  SiteOptions o;
  nlohmann::json j = nlohmann::json::parse(views_json(cams.views, {"photos/000.png", "photos/001.png"}, o));
  EXPECT_EQ(j["ui"], "full");
  EXPECT_FALSE(j.contains("start_view"));
  EXPECT_FALSE(j["views"][0].contains("dist"));
  ASSERT_TRUE(j["views"][1].contains("dist"));
  EXPECT_EQ(j["views"][1]["dist"], nlohmann::json({-0.3, 0.0, 0.0, 0.01, 0.0}));
  o.ui = "minimal", o.start_view = "lens";
  j = nlohmann::json::parse(views_json(cams.views, {"photos/000.png", "photos/001.png"}, o));
  EXPECT_EQ(j["ui"], "minimal");
  EXPECT_EQ(j["start_view"], "lens");
}

// ---- Draco, matted and undistorted photos (issue 14) ----
namespace {

// A GLB whose JSON chunk is `json` and whose BIN chunk is `bin` (4-byte padded as glTF wants).
std::string fake_glb(std::string json, std::string bin = "") {
  while (json.size() % 4) json += ' ';
  while (bin.size() % 4) bin += '\0';
  const auto u32 = [](uint32_t v) { return std::string(reinterpret_cast<const char*>(&v), 4); };
  std::string g = "glTF" + u32(2) + u32(uint32_t(12 + 8 + json.size() + (bin.empty() ? 0 : 8 + bin.size())));
  g += u32(uint32_t(json.size())) + "JSON" + json;
  if (!bin.empty()) g += u32(uint32_t(bin.size())) + std::string("BIN\0", 4) + bin;
  return g;
}

Image rgb_image(int w, int h, std::array<uint8_t, 3> c) {
  Image im = make_image(w, h, 3, PixelType::u8, ColorSpace::srgb);
  for (size_t i = 0; i < im.data.size(); ++i) im.data[i] = c[i % 3];
  return im;
}

}  // namespace

TEST(WebSite, DracoDecoderOnlyForDracoGlbs) {
  const std::string draco = fake_glb(R"({"asset":{"version":"2.0"},"extensionsUsed":["KHR_draco_mesh_compression"]})");
  const std::string meshopt = fake_glb(R"({"asset":{"version":"2.0"},"extensionsUsed":["EXT_meshopt_compression"]})",
                                       "\"KHR_draco_mesh_compression\"");  // the name in the BIN chunk does not count
  EXPECT_TRUE(glb_uses_draco(draco));
  EXPECT_FALSE(glb_uses_draco(meshopt));
  EXPECT_FALSE(glb_uses_draco("glTF"));
  EXPECT_FALSE(glb_uses_draco(R"({"extensionsUsed":["KHR_draco_mesh_compression"]})"));  // not a GLB

  ViewerPage page{"<html></html>", "viewer", "embed", "wrapper", "wasm"};
  const Site plain = viewer_site(page, meshopt, {}, {});
  EXPECT_EQ(plain.count("/draco/draco_decoder.wasm"), 0u);
  const Site v = viewer_site(page, draco, {}, {});
  EXPECT_EQ(v.at("/draco/draco_wasm_wrapper.js").bytes, "wrapper");
  EXPECT_EQ(v.at("/draco/draco_decoder.wasm").bytes, "wasm");
  EXPECT_EQ(v.at("/draco/draco_decoder.wasm").content_type, "application/wasm");
  EmbedOptions e;
  e.poster_png = "png";
  const Site em = embed_site(page, draco, {}, {}, e);
  EXPECT_EQ(em.at("/draco/draco_decoder.wasm.js").bytes, data_script("wasm"));  // for file://
  EXPECT_EQ(em.at("/draco/draco_wasm_wrapper.js.js").bytes, data_script("wrapper"));
  EXPECT_EQ(embed_site(page, meshopt, {}, {}, e).count("/draco/draco_decoder.wasm.js"), 0u);
  ViewerPage without{"<html></html>", "viewer", "embed"};
  EXPECT_THROW(viewer_site(without, draco, {}, {}), Error);
}

TEST(WebSite, PresentedPhotoMattesWithTheMask) {
  Image photo = rgb_image(4, 2, {200, 10, 10});
  Image mask = make_image(4, 2, 1, PixelType::u8, ColorSpace::srgb);
  for (int y = 0; y < 2; ++y) mask.data[size_t(y) * 4] = 255, mask.data[size_t(y) * 4 + 1] = 255, mask.data[size_t(y) * 4 + 2] = 128;
  Camera cam;
  cam.width = 4, cam.height = 2, cam.fx = cam.fy = 4, cam.cx = 2, cam.cy = 1;
  const Image out = presented_photo(photo, mask, cam, {0, 0, 250}, true);  // no distortion: only matted
  ASSERT_EQ(out.channels, 3);
  const auto px = [&](int x) { const uint8_t* p = out.data.data() + size_t(x) * 3; return std::array<int, 3>{p[0], p[1], p[2]}; };
  EXPECT_EQ(px(0), (std::array<int, 3>{200, 10, 10}));
  EXPECT_EQ(px(2), (std::array<int, 3>{100, 5, 130}));  // half covered: half way
  EXPECT_EQ(px(3), (std::array<int, 3>{0, 0, 250}));
  EXPECT_THROW(presented_photo(photo, make_image(3, 2, 1, PixelType::u8, ColorSpace::srgb), cam, {0, 0, 0}, false), Error);
}

// A photo taken through a strong radial lens, undistorted: each pixel shows what the pinhole
// camera sees there (a ramp in normalized x), where the raw photo is far off at the edges.
TEST(WebSite, PresentedPhotoUndistortsIntoThePinholeImage) {
  Camera cam;
  cam.width = 160, cam.height = 120, cam.fx = cam.fy = 100, cam.cx = 80, cam.cy = 60, cam.k1 = -0.35, cam.k2 = 0.08;
  const auto ramp = [](double xn) { return 128.0 + 150.0 * xn; };  // the scene: brightness by normalized x
  Image photo = make_image(160, 120, 3, PixelType::u8, ColorSpace::srgb);
  for (int y = 0; y < 120; ++y)
    for (int x = 0; x < 160; ++x) {
      const auto u = undistort(cam, {(x + 0.5 - cam.cx) / cam.fx, (y + 0.5 - cam.cy) / cam.fy});
      ASSERT_TRUE(u);
      for (int c = 0; c < 3; ++c)
        photo.data[(size_t(y) * 160 + size_t(x)) * 3 + size_t(c)] = uint8_t(std::clamp(std::lround(ramp(u->x)), 0L, 255L));
    }
  const Image out = presented_photo(photo, {}, cam, {0, 0, 0}, true);
  double worst = 0, raw_worst = 0;
  for (int y = 10; y < 110; ++y)
    for (int x = 10; x < 150; ++x) {
      const double want = std::clamp(ramp((x + 0.5 - cam.cx) / cam.fx), 0.0, 255.0);
      if (want <= 1 || want >= 254) continue;
      const size_t o = (size_t(y) * 160 + size_t(x)) * 3;
      worst = std::max(worst, std::abs(out.data[o] - want));
      raw_worst = std::max(raw_worst, std::abs(photo.data[o] - want));
    }
  EXPECT_LT(worst, 2.5);
  EXPECT_GT(raw_worst, 15);  // the test can fail: the photo itself is not the pinhole image
}

TEST(WebSite, UniformBorderColour) {
  Image im = rgb_image(20, 10, {12, 14, 16});
  im.data[(5 * 20 + 10) * 3] = 250;  // the object, inside
  im.data[0] = 255;                   // one odd border pixel
  const auto c = uniform_border_colour(im);
  ASSERT_TRUE(c);
  EXPECT_EQ(*c, (std::array<uint8_t, 3>{12, 14, 16}));
  for (int x = 0; x < 20; ++x) im.data[size_t(x) * 3] = uint8_t(x * 12);  // a ramp along the top: not one colour
  EXPECT_FALSE(uniform_border_colour(im));
}

TEST(WebSite, EmbedServesPhotosMattedAndUndistorted) {
  const auto dir = std::filesystem::temp_directory_path() / ("texforge_web_photos_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto write = [&](const std::string& name, const Image& im) {
    const std::vector<uint8_t> png = io::encode_image(im, ".png");
    std::ofstream(dir / name, std::ios::binary).write(reinterpret_cast<const char*>(png.data()), std::streamsize(png.size()));
    return (dir / name).string();
  };
  io::CameraSet cams;
  cams.views.push_back({"a.png", write("a.png", rgb_image(64, 48, {200, 100, 50})), look_at({4, 0, 1}, {0, 0, 0})});
  cams.views.push_back({"b.png", write("b.png", rgb_image(64, 48, {200, 100, 50})), look_at({0, 4, 1}, {0, 0, 0})});
  for (auto& v : cams.views) v.camera.width = 64, v.camera.height = 48, v.camera.fx = v.camera.fy = 40, v.camera.cx = 32, v.camera.cy = 24;
  cams.views[1].camera.k1 = 0.4;  // pincushion: the pinhole image's corners lie outside the photo
  SiteOptions o;
  o.mask_paths = {write("ma.png", make_image(64, 48, 1, PixelType::u8, ColorSpace::srgb)), ""};  // a: all background
  EmbedOptions e;
  e.poster_png = "png", e.background_rgb = {1, 2, 3};
  const Site site = embed_site(ViewerPage{"<html></html>", "viewer", "embed"}, fake_glb("{}"), cams, o, e);
  const nlohmann::json j = nlohmann::json::parse(site.at("/views.json").bytes);
  EXPECT_FALSE(j["views"][1].contains("dist"));
  EXPECT_EQ(j["views"][1]["undistorted"], true);
  const Image a = io::decode_image(std::vector<uint8_t>(site.at("/photos/000.png").bytes.begin(), site.at("/photos/000.png").bytes.end()), "a.png");
  EXPECT_EQ(a.data[0], 1);  // matted: the background colour everywhere
  const Image b = io::decode_image(std::vector<uint8_t>(site.at("/photos/001.png").bytes.begin(), site.at("/photos/001.png").bytes.end()), "b.png");
  EXPECT_EQ(b.data[0], 1);                                 // a corner the lens did not see: the background
  EXPECT_EQ(b.data[(24 * 64 + 32) * 3], 200);              // the centre: the photo
  // The full viewer keeps the coefficients (it undistorts in the page) and serves the photo as it is.
  const Site viewer = viewer_site(ViewerPage{"<html></html>", "viewer"}, fake_glb("{}"), cams, {});
  EXPECT_TRUE(nlohmann::json::parse(viewer.at("/views.json").bytes)["views"][1].contains("dist"));
  EXPECT_EQ(viewer.at("/photos/001.png").file, cams.views[1].image_path);
  std::filesystem::remove_all(dir);
}

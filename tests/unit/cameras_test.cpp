#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include "core/error.hpp"
#include "io/camera_formats.hpp"
#include "io/cameras.hpp"
#include "io/io.hpp"
#include "test_util.hpp"

namespace texforge {
namespace {

namespace fs = std::filesystem;

void write_text(const fs::path& p, const std::string& s) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << s;
}

void write_png(const fs::path& p, int w, int h) {
  fs::create_directories(p.parent_path());
  io::write_image(make_image(w, h, 3, PixelType::u8, ColorSpace::srgb), p.string());
}

// A camera at distance ~5 looking at the origin from a random direction, random roll.
Camera random_camera(std::mt19937& rng, int w, int h) {
  std::normal_distribution<double> n(0, 1);
  double q[4];
  double len = 0;
  for (double& x : q) x = n(rng), len += x * x;
  len = std::sqrt(len);
  Camera c;
  c.width = w, c.height = h;
  c.R = io::detail::rotation_from_quaternion(q[0] / len, q[1] / len, q[2] / len, q[3] / len);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  c.t = {u(rng), u(rng), 5 + u(rng)};  // the origin sits in front of the camera
  c.fx = c.fy = 1.2 * std::max(w, h);
  c.cx = 0.5 * w, c.cy = 0.5 * h;
  return c;
}

std::vector<Vec3d> random_points(std::mt19937& rng, int n) {
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Vec3d> p;
  for (int i = 0; i < n; ++i) p.push_back({u(rng), u(rng), u(rng)});
  return p;
}

// Largest pixel distance between the projections of `pts` by two cameras (inf when one of them
// sees a point the other does not).
double max_projection_gap(const Camera& a, const Camera& b, const std::vector<Vec3d>& pts) {
  double worst = 0;
  for (const auto& p : pts) {
    const auto pa = project(a, p), pb = project(b, p);
    if (pa.has_value() != pb.has_value()) return INFINITY;
    if (pa) worst = std::max(worst, std::hypot(pa->x - pb->x, pa->y - pb->y));
  }
  return worst;
}

double max_set_gap(const io::CameraSet& a, const io::CameraSet& b, const std::vector<Vec3d>& pts) {
  EXPECT_EQ(a.views.size(), b.views.size());
  double worst = 0;
  for (size_t i = 0; i < std::min(a.views.size(), b.views.size()); ++i) {
    EXPECT_EQ(a.views[i].camera.width, b.views[i].camera.width);
    EXPECT_EQ(a.views[i].camera.height, b.views[i].camera.height);
    worst = std::max(worst, max_projection_gap(a.views[i].camera, b.views[i].camera, pts));
  }
  return worst;
}

// A scene of `n` views with images written under dir/images; `tweak` makes the cameras less
// regular than the ones every format can hold.
io::CameraSet synthetic_scene(const fs::path& dir, int n, const std::function<void(Camera&, int)>& tweak = {}) {
  std::mt19937 rng(7);
  io::CameraSet set;
  for (int i = 0; i < n; ++i) {
    const bool portrait = i % 3 == 2;
    const int w = portrait ? 48 : 64, h = portrait ? 64 : 48;
    io::CameraView v;
    v.name = "view_" + std::to_string(i) + ".png";
    v.image_path = (dir / "images" / v.name).string();
    write_png(v.image_path, w, h);
    v.camera = random_camera(rng, w, h);
    if (tweak) tweak(v.camera, i);
    set.views.push_back(v);
  }
  return set;
}

// ---- OpenMVS archives built byte by byte (the layout io/cameras_openmvs.cpp documents) ----
struct MvsWriter {
  std::string b;
  void u32(uint32_t v) { b.append(reinterpret_cast<const char*>(&v), 4); }
  void u64(uint64_t v) { b.append(reinterpret_cast<const char*>(&v), 8); }
  void f32(float v) { b.append(reinterpret_cast<const char*>(&v), 4); }
  void d(double v) { b.append(reinterpret_cast<const char*>(&v), 8); }
  void str(const std::string& s) { u64(s.size()); b += s; }
};

// One platform with one camera per view (posed relative to the platform by `rel`) and one pose
// per view, so that the combined camera equals the view's camera. `normalized` stores K divided
// by max(W, H) with width = height = 0. The last image is uncalibrated.
std::string mvs_bytes(const io::CameraSet& set, uint32_t version, bool normalized) {
  MvsWriter w;
  w.b = "MVSI";
  w.u32(version);
  w.u32(0);
  w.u64(1);  // platforms
  w.str("platform0");
  w.u64(set.views.size());
  // Relative camera pose: a rotation about z by 90 degrees and an offset.
  const double Rc[9] = {0, -1, 0, 1, 0, 0, 0, 0, 1};
  const double Cc[3] = {0.1, -0.2, 0.3};
  for (const auto& v : set.views) {
    const Camera& c = v.camera;
    w.str("cam");
    if (version > 3) w.str("RGB");
    const double s = normalized ? std::max(c.width, c.height) : 1;
    w.u32(normalized ? 0 : c.width);
    w.u32(normalized ? 0 : c.height);
    // Integer pixel centres; normalized as OpenMVS ScaleK(1/s): c_n = (c + 0.5) / s - 0.5.
    const double cx = c.cx - 0.5, cy = c.cy - 0.5;
    const double K[9] = {c.fx / s, 0, normalized ? (cx + 0.5) / s - 0.5 : cx, 0, c.fy / s, normalized ? (cy + 0.5) / s - 0.5 : cy, 0, 0, 1};
    for (double k : K) w.d(k);
    for (double r : Rc) w.d(r);
    for (double x : Cc) w.d(x);
  }
  w.u64(set.views.size());  // poses: Rp = Rc^T R, Cp = C - Rp^T Cc
  for (const auto& v : set.views) {
    const auto& R = v.camera.R;
    double Rp[9];
    for (int a = 0; a < 3; ++a)
      for (int b2 = 0; b2 < 3; ++b2) {
        double sum = 0;
        for (int k = 0; k < 3; ++k) sum += Rc[3 * k + a] * R[size_t(3 * k + b2)];
        Rp[3 * a + b2] = sum;
      }
    const Vec3d C = camera_center(v.camera);
    const double Cw[3] = {C.x, C.y, C.z};
    for (double r : Rp) w.d(r);
    for (int a = 0; a < 3; ++a) w.d(Cw[a] - (Rp[a] * Cc[0] + Rp[3 + a] * Cc[1] + Rp[6 + a] * Cc[2]));
  }
  w.u64(set.views.size() + 1);  // images
  for (size_t i = 0; i <= set.views.size(); ++i) {
    const bool last = i == set.views.size();
    w.str(last ? "images/missing.png" : "images/" + set.views[i].name);
    if (version > 4) w.str("");
    w.u32(0);
    w.u32(last ? 0 : uint32_t(i));
    w.u32(last ? 0xFFFFFFFFu : uint32_t(i));
    if (version > 2) w.u32(uint32_t(i));
    if (version > 6) {
      w.f32(1), w.f32(2), w.f32(3);
      w.u64(1);
      w.u32(0), w.u32(10), w.f32(1), w.f32(0.1f), w.f32(0.5f), w.f32(0.9f);
    }
  }
  w.u64(0), w.u64(0), w.u64(0);  // vertices, normals, colours (ignored by the reader)
  return w.b;
}

TEST(Cameras, EveryFormatReproducesTheSameProjections) {
  const fs::path dir = test::temp_dir("cameras-all");
  const io::CameraSet scene = synthetic_scene(dir, 6);
  std::mt19937 rng(1);
  const auto pts = random_points(rng, 200);

  io::write_cameras(scene, (dir / "colmap").string(), io::CameraFormat::colmap);
  io::write_cameras(scene, (dir / "scene_par.txt").string(), io::CameraFormat::middlebury);
  io::write_cameras(scene, (dir / "bundle.out").string(), io::CameraFormat::bundler);
  io::write_cameras(scene, (dir / "mve").string(), io::CameraFormat::mve);
  io::write_cameras(scene, (dir / "cameras.json").string(), io::CameraFormat::json);
  write_text(dir / "scene.mvs", mvs_bytes(scene, 7, false));

  const std::pair<std::string, std::string> reads[] = {
      {"colmap", ""}, {"scene_par.txt", ""}, {"bundle.out", ""}, {"mve", (dir / "images").string()},
      {"cameras.json", ""}, {"scene.mvs", ""}};
  for (const auto& [file, image_dir] : reads) {
    SCOPED_TRACE(file);
    const io::CameraSet got = io::read_cameras((dir / file).string(), image_dir);
    const double gap = max_set_gap(scene, got, pts);
    std::printf("%-14s max projection gap %.3g px\n", file.c_str(), gap);
    EXPECT_LT(gap, 1e-6) << "max projection difference (px)";
    ASSERT_EQ(got.views.size(), scene.views.size());
    for (size_t i = 0; i < got.views.size(); ++i) {
      EXPECT_EQ(fs::path(got.views[i].name).filename(), scene.views[i].name);
      EXPECT_TRUE(fs::equivalent(got.views[i].image_path, scene.views[i].image_path));
    }
  }
}

TEST(Cameras, DistortionAndOffCentrePrincipalPointRoundTrip) {
  const fs::path dir = test::temp_dir("cameras-dist");
  std::mt19937 rng(2);
  const auto pts = random_points(rng, 200);
  // k1 k2 only, off-centre principal point, fx != fy: COLMAP, MVE and JSON hold it.
  const io::CameraSet radial = synthetic_scene(dir / "a", 6, [](Camera& c, int i) {
    c.fy = c.fx * (1 + 0.01 * i);
    c.cx += 1.5 - i, c.cy -= 0.75 * i;
    c.k1 = -0.1 + 0.03 * i, c.k2 = 0.02 * i;
  });
  io::write_cameras(radial, (dir / "a" / "colmap").string(), io::CameraFormat::colmap);
  io::write_cameras(radial, (dir / "a" / "mve").string(), io::CameraFormat::mve);
  io::write_cameras(radial, (dir / "a" / "c.json").string(), io::CameraFormat::json);
  EXPECT_LT(max_set_gap(radial, io::read_cameras((dir / "a" / "colmap").string()), pts), 1e-6);
  EXPECT_LT(max_set_gap(radial, io::read_cameras((dir / "a" / "mve").string(), (dir / "a" / "images").string()), pts), 1e-6);
  EXPECT_LT(max_set_gap(radial, io::read_cameras((dir / "a" / "c.json").string()), pts), 1e-6);

  // Full Brown-Conrady: COLMAP (FULL_OPENCV / OPENCV) and JSON.
  const io::CameraSet full = synthetic_scene(dir / "b", 4, [](Camera& c, int i) {
    c.fy = c.fx * 0.98, c.cx += 0.3, c.cy -= 0.2;
    c.k1 = -0.08, c.k2 = 0.01, c.p1 = 0.001 * i, c.p2 = -0.002, c.k3 = i % 2 ? 0.003 : 0;
  });
  io::write_cameras(full, (dir / "b" / "colmap").string(), io::CameraFormat::colmap);
  io::write_cameras(full, (dir / "b" / "c.json").string(), io::CameraFormat::json);
  EXPECT_LT(max_set_gap(full, io::read_cameras((dir / "b" / "colmap").string()), pts), 1e-6);
  EXPECT_LT(max_set_gap(full, io::read_cameras((dir / "b" / "c.json").string()), pts), 1e-6);

  // Bundler with k1 k2 (centred, fx = fy).
  const io::CameraSet bundler = synthetic_scene(dir / "c", 3, [](Camera& c, int i) { c.k1 = -0.05 * i, c.k2 = 0.01; });
  io::write_cameras(bundler, (dir / "c" / "bundle.out").string(), io::CameraFormat::bundler);
  EXPECT_LT(max_set_gap(bundler, io::read_cameras((dir / "c" / "bundle.out").string()), pts), 1e-6);

  // Formats that cannot hold a camera refuse it instead of approximating.
  auto refuses = [&](const io::CameraSet& s, const std::string& file, io::CameraFormat f, const std::string& what) {
    const std::string e = test::error_of([&] { io::write_cameras(s, (dir / file).string(), f); });
    EXPECT_NE(e.find(what), std::string::npos) << e;
  };
  refuses(radial, "x_par.txt", io::CameraFormat::middlebury, "lens distortion");
  refuses(radial, "x.out", io::CameraFormat::bundler, "cannot be written as Bundler");
  refuses(full, "mvex", io::CameraFormat::mve, "p1 p2 k3");
  refuses(full, "x.mvs", io::CameraFormat::openmvs, "not supported");
}

TEST(Cameras, OpenMvsVersionsAndNormalizedIntrinsics) {
  const fs::path dir = test::temp_dir("cameras-mvs");
  const io::CameraSet scene = synthetic_scene(dir, 4, [](Camera& c, int i) { c.cx += 0.25 * i, c.fy *= 1.01; });
  std::mt19937 rng(3);
  const auto pts = random_points(rng, 100);
  for (uint32_t version = 1; version <= 7; ++version)
    for (bool normalized : {false, true}) {
      SCOPED_TRACE("version " + std::to_string(version) + (normalized ? " normalized" : ""));
      write_text(dir / "s.mvs", mvs_bytes(scene, version, normalized));
      const io::CameraSet got = io::read_cameras((dir / "s.mvs").string());
      EXPECT_LT(max_set_gap(scene, got, pts), 1e-6);
      ASSERT_EQ(got.warnings.size(), 1u);
      EXPECT_NE(got.warnings[0].find("not calibrated"), std::string::npos);
    }
  // Every truncation is an error naming a byte, never a crash or a huge allocation.
  const std::string full = mvs_bytes(scene, 7, false);
  size_t errors = 0;
  for (size_t n = 0; n < full.size() - 24; n += 7) {
    const std::string e = test::error_of([&] {
      io::detail::parse_openmvs(std::string_view(full.data(), n), "t.mvs",
                                [](const std::string& r, const std::string&, uint64_t) { return io::detail::ImageInfo{r, 64, 48}; });
    });
    if (e != "no error") ++errors;
    EXPECT_EQ(e.rfind("t.mvs", 0), 0u) << e;
  }
  EXPECT_GT(errors, 0u);
  std::string huge = full;
  const uint64_t big = uint64_t(1) << 60;
  std::memcpy(&huge[12], &big, 8);  // platform count
  EXPECT_EQ(test::error_of([&] { io::detail::parse_openmvs(huge, "t.mvs", {}); }),
            "t.mvs: byte 12: platform count 1152921504606846976 exceeds what the file size allows");
  std::string v9 = full;
  v9[4] = 9;
  EXPECT_EQ(test::error_of([&] { io::detail::parse_openmvs(v9, "t.mvs", {}); }),
            "t.mvs: byte 8: OpenMVS interface version 9 is not supported (1..7)");
}

// ---- bad input ----

io::detail::ImageInfo fixed_size(const std::string& ref, const std::string&, uint64_t) { return {ref, 640, 480}; }

std::string colmap_error(const std::string& cameras, const std::string& images) {
  return test::error_of([&] { io::detail::parse_colmap(cameras, "cameras.txt", images, "images.txt", fixed_size); });
}

TEST(Cameras, ColmapTextEdgeCasesAndErrors) {
  const std::string cam = "# c\n1 PINHOLE 640 480 500 500 320 240\n2 SIMPLE_RADIAL 640 480 500 320 240 -0.1\n";
  // Empty points lines, a points line with observations, comments and CRLF.
  const io::CameraSet s = io::detail::parse_colmap(
      cam, "c", "# i\r\n1 1 0 0 0 0 0 5 1 a.jpg\r\n\r\n2 1 0 0 0 0 0 5 2 b c.jpg\n1 2 -1 3 4 7\n3 1 0 0 0 1 0 5 1 d.jpg\n", "i",
      fixed_size);
  ASSERT_EQ(s.views.size(), 3u);
  EXPECT_EQ(s.views[1].name, "b c.jpg");
  EXPECT_DOUBLE_EQ(s.views[1].camera.k1, -0.1);
  EXPECT_DOUBLE_EQ(s.views[2].camera.t.x, 1);

  EXPECT_EQ(colmap_error("1 SIMPLE_RADIAL_FISHEYE 640 480 1 2 3 4\n", ""),
            "cameras.txt:1: camera model 'SIMPLE_RADIAL_FISHEYE' is not supported (SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV, FULL_OPENCV)");
  EXPECT_EQ(colmap_error("1 PINHOLE 640 480 500 500 320\n", ""), "cameras.txt:1: PINHOLE takes 4 parameters");
  EXPECT_EQ(colmap_error("1 PINHOLE 640 480 500 nan 320 240\n", ""), "cameras.txt:1: non-finite camera parameter");
  EXPECT_EQ(colmap_error("1 PINHOLE 0 480 500 500 320 240\n", ""), "cameras.txt:1: bad image size 0x480");
  EXPECT_EQ(colmap_error(cam + "1 PINHOLE 640 480 500 500 320 240\n", ""), "cameras.txt:4: duplicate CAMERA_ID 1");
  EXPECT_EQ(colmap_error(cam, "1 1 0 0 0 0 0 5 9 a.jpg\n\n"), "images.txt:1: CAMERA_ID 9 is not in cameras.txt");
  EXPECT_EQ(colmap_error(cam, "1 0 0 0 0 0 0 5 1 a.jpg\n\n"), "images.txt:1: quaternion is zero or not finite");
  EXPECT_EQ(colmap_error(cam, "1 1 0 0 0 0 inf 5 1 a.jpg\n\n"), "images.txt:1: translation is not finite");
  EXPECT_EQ(colmap_error(cam, "1 1 0 0 0 0 0 5 1\n\n"), "images.txt:1: expected IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME");
  // The points line of image 1 is missing: image 2's line lands there.
  EXPECT_EQ(colmap_error(cam, "1 1 0 0 0 0 0 5 1 a.jpg\n2 1 0 0 0 0 0 5 1 b.jpg\n\n"),
            "images.txt:2: POINTS2D line has 10 values, not (X, Y, POINT3D_ID) triples (is the points line of the image on line 1 missing?)");
  EXPECT_EQ(colmap_error(cam, "1 1 0 0 0 0 0 5 1 a.jpg\n\n1 1 0 0 0 0 0 5 1 b.jpg\n\n"), "images.txt:3: duplicate IMAGE_ID 1");
  // Image size must match the camera's.
  EXPECT_EQ(test::error_of([&] {
              io::detail::parse_colmap(cam, "cameras.txt", "1 1 0 0 0 0 0 5 1 a.jpg\n", "images.txt",
                                       [](const std::string& r, const std::string&, uint64_t) { return io::detail::ImageInfo{r, 320, 240}; });
            }),
            "images.txt:1: image 'a.jpg' is 320x240 but camera 1 is 640x480");
}

TEST(Cameras, TextFormatErrors) {
  auto mb = [](const std::string& t) {
    return test::error_of([&] { io::detail::parse_middlebury(t, "p_par.txt", 0.5, fixed_size); });
  };
  const std::string line = "a.png 500 0 320 0 500 240 0 0 1 1 0 0 0 1 0 0 0 1 0 0 5\n";
  EXPECT_EQ(mb("1\n" + line), "no error");
  EXPECT_EQ(mb(""), "p_par.txt: empty file: expected the number of images");
  EXPECT_EQ(mb("99999\n" + line), "p_par.txt:1: image count 99999 is impossible for a file of 62 bytes");
  EXPECT_EQ(mb("2\n" + line), "p_par.txt:2: file ends after 1 of 2 cameras");
  EXPECT_EQ(mb("1\n" + line + line), "p_par.txt:3: more camera lines than the count (1) says");
  EXPECT_EQ(mb("1\na.png 500 0 320 0 500 240 0 0 1 1 0 0 0 1 0 0 0 1 0 0\n"),
            "p_par.txt:2: expected 'name k11..k33 r11..r33 t1 t2 t3' (21 numbers)");
  EXPECT_EQ(mb("1\na.png 500 0 320 0 500 240 0 0 1 1 0 0 0 1 0 0 0 1 0 nan 5\n"), "p_par.txt:2: non-finite number");
  EXPECT_EQ(mb("1\na.png 500 3 320 0 500 240 0 0 1 1 0 0 0 1 0 0 0 1 0 0 5\n"),
            "p_par.txt:2: K has skew, which texforge cameras do not model");
  EXPECT_EQ(mb("1\na.png 500 0 320 0 500 240 0 0 1 1 0 0 0 1 0 0 0 2 0 0 5\n"), "p_par.txt:2: R is not a rotation matrix");
  EXPECT_EQ(mb("1\na.png 500 0 320 0 500 240 0 0 1 -1 0 0 0 1 0 0 0 1 0 0 5\n"), "p_par.txt:2: R is not a rotation matrix");
  const io::CameraSet ok = io::detail::parse_middlebury("1\n" + line, "p", 0.5, fixed_size);
  EXPECT_DOUBLE_EQ(ok.views[0].camera.cx, 320.5);  // integer pixel centres -> corner convention

  auto bundler = [](const std::string& t, const std::string& list) {
    return test::error_of([&] { io::detail::parse_bundler(t, "b.out", list, "list.txt", fixed_size); });
  };
  const std::string cam = "500 0 0\n1 0 0\n0 1 0\n0 0 1\n0 0 -5\n";
  EXPECT_EQ(bundler("# Bundle file v0.3\n1 0\n" + cam, "a.jpg\n"), "no error");
  EXPECT_EQ(bundler("# Bundle file v0.2\n1 0\n" + cam, "a.jpg\n"), "b.out:1: not a Bundler v0.3 file: expected '# Bundle file v0.3'");
  EXPECT_EQ(bundler("# Bundle file v0.3\n2 0\n" + cam, "a.jpg\n"), "b.out: 2 cameras but 1 images in list.txt");
  EXPECT_EQ(bundler("# Bundle file v0.3\n1 0\n500 0 0\n1 0 0\n", "a.jpg\n"), "b.out:4: file ends before a camera's rotation");
  // A record is a line: a short rotation row is an error on its line, not read on into the next.
  EXPECT_EQ(bundler("# Bundle file v0.3\n1 0\n500 0 0\n1 0\n0 1 0\n0 0 1\n0 0 -5\n0 0 0\n", "a.jpg\n"),
            "b.out:4: a camera's rotation line has 2 numbers, expected 3");
  EXPECT_EQ(bundler("# Bundle file v0.3\n1 0\n500 0 0 0\n1 0 0\n0 1 0\n0 0 1\n0 0 -5\n", "a.jpg\n"),
            "b.out:3: a camera's 'f k1 k2' line has more than 3 numbers");
  EXPECT_EQ(bundler("# Bundle file v0.3\n99999999 0\n", ""), "b.out:2: bad camera/point counts");
  EXPECT_EQ(bundler("# Bundle file v0.3\n1 0\n500 0 0\n1 0 0\n0 1 0\n0 0 1\n0 0 x\n", "a.jpg\n"), "b.out:7: bad number in a camera's translation");
  const io::CameraSet skipped = io::detail::parse_bundler("# Bundle file v0.3\n2 0\n" + cam + "0 0 0\n0 0 0\n0 0 0\n0 0 0\n0 0 0\n",
                                                          "b.out", "a.jpg 0 500\nb.jpg\n", "list.txt", fixed_size);
  ASSERT_EQ(skipped.views.size(), 1u);
  EXPECT_EQ(skipped.warnings.size(), 1u);
  // Bundler looks down -z: a point 5 units in front of this camera is at world z = 0 ... the
  // camera's P = X + (0,0,-5) has P.z = -5 < 0 for X = 0, so the origin projects to the centre.
  const auto c0 = project(skipped.views[0].camera, {0, 0, 0});
  ASSERT_TRUE(c0.has_value());
  EXPECT_DOUBLE_EQ(c0->x, 320);
  EXPECT_DOUBLE_EQ(c0->y, 240);
  const auto up = project(skipped.views[0].camera, {0, 1, 0});  // world +y is image up in Bundler
  ASSERT_TRUE(up.has_value());
  EXPECT_LT(up->y, 240);

  auto mve = [](const std::string& t) { return test::error_of([&] { io::detail::parse_mve_cam(t, "a.cam", 640, 480); }); };
  EXPECT_EQ(mve("0 0 5 1 0 0 0 1 0 0 0 1\n0.8 0 0 1 0.5 0.5\n"), "no error");
  EXPECT_EQ(mve("0 0 5 1 0 0 0 1 0 0 0 1\n"), "a.cam:1: missing the intrinsics line 'f d0 d1 paspect ppx ppy'");
  EXPECT_EQ(mve("0 0 5 1 0 0 0 1 0 0 0\n0.8\n"), "a.cam:1: expected 'tx ty tz' and the 9 rotation values on the first line");
  EXPECT_EQ(mve("0 0 5 1 0 0 0 1 0 0 0 1\n-0.8 0 0 1 0.5 0.5\n"), "a.cam:2: focal length and pixel aspect must be positive");
  EXPECT_EQ(mve("0 0 inf 1 0 0 0 1 0 0 0 1\n0.8\n"), "a.cam:1: non-finite value");
  EXPECT_EQ(mve("0 0 5 1 0 0 0 1 0 0 0 1\n0.8 0 0 1 0.5\n"), "a.cam:2: expected 'f [d0 d1 [paspect [ppx ppy]]]'");
  const Camera m = io::detail::parse_mve_cam("0 0 5 1 0 0 0 1 0 0 0 1\n0.8 0.1 0.2 1.1 0.4 0.6\n", "a.cam", 640, 480);
  EXPECT_DOUBLE_EQ(m.fx, 0.8 * 640);
  EXPECT_DOUBLE_EQ(m.fy, 0.8 * 640 * 1.1);
  EXPECT_DOUBLE_EQ(m.cx, 0.4 * 640);
  EXPECT_DOUBLE_EQ(m.cy, 0.6 * 480);
  EXPECT_DOUBLE_EQ(m.k2, 0.2);

  auto js = [](const std::string& t) { return test::error_of([&] { io::detail::parse_json(t, "c.json", fixed_size); }); };
  const std::string K = "\"K\":[[500,0,320],[0,500,240],[0,0,1]]", R = "\"R\":[1,0,0,0,1,0,0,0,1]", t = "\"t\":[0,0,5]";
  EXPECT_EQ(js("{\"width\":640,\"height\":480,\"images\":[{\"name\":\"a\"," + K + "," + R + "," + t + "}]}"), "no error");
  EXPECT_EQ(js("{\"images\":[{\"name\":\"a\"," + K + "," + R + "," + t + "}]}"), "c.json: images[0].no width/height (per image or at the top level)");
  EXPECT_EQ(js("{\"width\":640,\"height\":480,\"images\":[{\"name\":\"a\"," + R + "," + t + "}]}"), "c.json: images[0].K must be 3x3 numbers");
  EXPECT_EQ(js("{\"width\":640,\"height\":480,\"images\":[{\"name\":\"a\",\"K\":[[500,0,320],[0,500,240]]," + R + "," + t + "}]}"),
            "c.json: images[0].K must be 3x3 numbers");
  EXPECT_EQ(js("{\"width\":640,\"height\":480,\"images\":[{\"name\":\"a\"," + K + "," + R + "," + t + ",\"dist\":[1,2,3,4,5,6]}]}"),
            "c.json: images[0].dist must be up to 5 numbers [k1 k2 p1 p2 k3]");
  EXPECT_EQ(js("{\"width\":641,\"height\":480,\"images\":[{\"name\":\"a\"," + K + "," + R + "," + t + "}]}"),
            "c.json: images[0].image a is 640x480 but the camera is 641x480");
  EXPECT_EQ(js("{\"images\": [1,]}").rfind("c.json: byte 15: invalid JSON: ", 0), 0u);
  EXPECT_EQ(js("[]"), "c.json: expected an object with an \"images\" array");
  // Found by fuzz_cameras_json: nlohmann throws out_of_range (not parse_error) for this.
  EXPECT_EQ(js("{\"width\": 1e999}"), "c.json: invalid JSON: number overflow parsing '1e999'");
}

TEST(Cameras, FilesystemErrors) {
  const fs::path dir = test::temp_dir("cameras-fs");
  const io::CameraSet scene = synthetic_scene(dir, 2);
  io::write_cameras(scene, (dir / "c.json").string(), io::CameraFormat::json);
  io::write_cameras(scene, (dir / "colmap").string(), io::CameraFormat::colmap);
  // Detection.
  EXPECT_EQ(io::detect_camera_format((dir / "colmap").string()), io::CameraFormat::colmap);
  EXPECT_EQ(io::detect_camera_format((dir / "colmap" / "images.txt").string()), io::CameraFormat::colmap);
  EXPECT_EQ(io::detect_camera_format((dir / "images").string()), std::nullopt);
  EXPECT_EQ(test::error_of([&] { io::read_cameras((dir / "nothing.json").string()); }),
            (dir / "nothing.json").string() + ": no such file or folder");
  // A missing image is an error naming the camera file and where it looked.
  fs::remove(dir / "images" / "view_1.png");
  const std::string e = test::error_of([&] { io::read_cameras((dir / "c.json").string()); });
  EXPECT_NE(e.find("c.json: image 'images/view_1.png' not found (looked for "), std::string::npos) << e;
  const std::string e2 = test::error_of([&] { io::read_cameras((dir / "colmap").string()); });
  EXPECT_NE(e2.find("images.txt:7: image 'view_1.png' not found"), std::string::npos) << e2;
  // A wrong-size image (the header is what counts).
  write_png(dir / "images" / "view_1.png", 10, 10);
  const std::string e3 = test::error_of([&] { io::read_cameras((dir / "c.json").string()); });
  EXPECT_NE(e3.find("is 10x10 but the camera is 64x48"), std::string::npos) << e3;
  // image_dir overrides the lookup (by file name when the path does not exist there).
  const fs::path other = dir / "other";
  write_png(other / "view_0.png", 64, 48);
  write_png(other / "view_1.png", 64, 48);
  const io::CameraSet got = io::read_cameras((dir / "c.json").string(), other.string());
  EXPECT_TRUE(fs::equivalent(got.views[1].image_path, other / "view_1.png"));
}

// ---- shared data ----

TEST(Cameras, SpotSceneColmapMiddleburyJsonAgree) {
  TEXFORGE_REQUIRE_SHARED(scene, "mvtex/spot_A_clean");
  const io::CameraSet colmap = io::read_cameras(scene + "/sparse/0");
  const io::CameraSet colmap_root = io::read_cameras(scene);  // finds sparse/0 itself
  io::CameraReadOptions corner;
  corner.middlebury_pixel_centers = io::PixelCenters::half;  // mvtex writes par.txt in the corner convention
  const io::CameraSet par = io::read_cameras(scene + "/par.txt", "", corner);
  const io::CameraSet json = io::read_cameras(scene + "/scene.json");
  ASSERT_EQ(colmap.views.size(), 24u);
  EXPECT_EQ(colmap.views[0].camera.width, 800);
  std::mt19937 rng(4);
  const auto pts = random_points(rng, 300);  // spot fits in the unit cube around the origin
  // The files print 10-12 significant digits: agreement is to ~1e-5 px, not to the last bit.
  EXPECT_EQ(max_set_gap(colmap, colmap_root, pts), 0);
  const double colmap_json = max_set_gap(colmap, json, pts), par_json = max_set_gap(par, json, pts);
  std::printf("spot_A_clean: max projection gap COLMAP-JSON %.3g px, par.txt-JSON %.3g px\n", colmap_json, par_json);
  EXPECT_LT(colmap_json, 1e-4);
  EXPECT_LT(par_json, 1e-4);
  for (size_t i = 0; i < json.views.size(); ++i) {
    EXPECT_EQ(fs::path(json.views[i].image_path).filename(), fs::path(colmap.views[i].image_path).filename());
    EXPECT_EQ(par.views[i].name, colmap.views[i].name);
  }
  // Read with the Middlebury default (integer pixel centres) the same file is half a pixel off.
  const io::CameraSet par_int = io::read_cameras(scene + "/par.txt");
  const auto a = project(par_int.views[0].camera, {0, 0, 0}), b = project(json.views[0].camera, {0, 0, 0});
  EXPECT_NEAR(a->x - b->x, 0.5, 1e-9);
  EXPECT_NEAR(a->y - b->y, 0.5, 1e-9);
}

TEST(Cameras, MiddleburyDinoProjectsTheObjectIntoEveryImage) {
  TEXFORGE_REQUIRE_SHARED(dino, "middlebury/dinoSparseRing");
  const io::CameraSet set = io::read_cameras(dino + "/dinoSR_par.txt");
  ASSERT_EQ(set.views.size(), 16u);
  // Centre of the object's bounding box (README.txt).
  const Vec3d centre{0.5 * (-0.061897 + 0.010897), 0.5 * (-0.018874 + 0.068227), 0.5 * (-0.057845 + 0.015495)};
  for (const auto& v : set.views) {
    EXPECT_EQ(v.camera.width, 640);
    EXPECT_EQ(v.camera.height, 480);
    const auto p = project(v.camera, centre);
    ASSERT_TRUE(p.has_value()) << v.name;
    EXPECT_TRUE(p->x > 0 && p->x < 640 && p->y > 0 && p->y < 480) << v.name << " " << p->x << "," << p->y;
  }
}

// COLMAP's own 2D observations against our projection of its 3D points.
TEST(Cameras, SceauxColmapReprojectsItsPoints) {
  TEXFORGE_REQUIRE_SHARED(colmap, "photogrammetry/sceaux-castle/colmap");
  const io::CameraSet set = io::read_cameras(colmap);
  ASSERT_EQ(set.views.size(), 11u);
  EXPECT_NEAR(set.views[0].camera.k1, -0.164224, 1e-6);
  std::map<int64_t, Vec3d> points;
  {
    std::ifstream in(colmap + "/points3D.txt");
    for (std::string line; std::getline(in, line);) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream s(line);
      int64_t id;
      Vec3d p;
      s >> id >> p.x >> p.y >> p.z;
      points[id] = p;
    }
  }
  ASSERT_GT(points.size(), 7000u);
  // images.txt in file order: image line, then observations. Views come in the same order.
  std::ifstream in(colmap + "/images.txt");
  std::vector<double> errors;
  double sum_dx = 0, sum_dy = 0;
  size_t view = 0, inside = 0, total = 0;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::string obs;
    std::getline(in, obs);
    const Camera& cam = set.views.at(view++).camera;
    std::istringstream s(obs);
    double x, y;
    int64_t id;
    while (s >> x >> y >> id) {
      if (id < 0) continue;
      const auto p = project(cam, points.at(id));
      ASSERT_TRUE(p.has_value());
      ++total;
      inside += p->x >= 0 && p->x <= cam.width && p->y >= 0 && p->y <= cam.height;
      errors.push_back(std::hypot(p->x - x, p->y - y));
      sum_dx += p->x - x, sum_dy += p->y - y;
    }
  }
  ASSERT_EQ(view, 11u);
  std::sort(errors.begin(), errors.end());
  const double median = errors[errors.size() / 2], p95 = errors[errors.size() * 95 / 100];
  std::printf("sceaux COLMAP: %zu observations, reprojection median %.3f px, 95%% %.3f px, max %.3f px\n", errors.size(),
              median, p95, errors.back());
  EXPECT_EQ(inside, total);
  // No bias: a pixel-convention slip (0.5 px) would show up as a mean offset.
  const double mean_dx = sum_dx / double(total), mean_dy = sum_dy / double(total);
  std::printf("sceaux COLMAP: mean residual (%.5f, %.5f) px\n", mean_dx, mean_dy);
  EXPECT_LT(std::abs(mean_dx), 0.05);
  EXPECT_LT(std::abs(mean_dy), 0.05);
  EXPECT_LT(median, 1.0);
  EXPECT_LT(p95, 4.0);
}

TEST(Cameras, SceauxOpenMvsSeesItsMesh) {
  TEXFORGE_REQUIRE_SHARED(root, "photogrammetry/sceaux-castle");
  // scene.mvs names images/0000N.jpg = 100_71(00+N).JPG (README): a folder of links stands in.
  const fs::path dir = test::temp_dir("sceaux-mvs");
  for (int i = 0; i <= 10; ++i) {
    char a[32], b[32];
    std::snprintf(a, sizeof a, "%05d.jpg", i);
    std::snprintf(b, sizeof b, "100_71%02d.JPG", i);
    fs::create_directories(dir / "images");
    fs::create_symlink(fs::path(root) / "images" / b, dir / "images" / a);
  }
  const io::CameraSet set = io::read_cameras(root + "/openmvs/scene.mvs", dir.string());
  ASSERT_EQ(set.views.size(), 11u);
  const Camera& c0 = set.views[0].camera;
  EXPECT_EQ(c0.width, 2832);
  EXPECT_NEAR(c0.fx, 2985.32834, 1e-4);
  EXPECT_NEAR(c0.cx, 1452.13586 + 0.5, 1e-4);  // OpenMVS integer pixel centres
  const Mesh mesh = io::read_mesh(root + "/openmvs/scene_mesh.ply");
  for (const auto& v : set.views) {
    size_t in = 0;
    for (const auto& p : mesh.positions) {
      const auto q = project(v.camera, {p.x, p.y, p.z});
      in += q && q->x >= 0 && q->x <= v.camera.width && q->y >= 0 && q->y <= v.camera.height;
    }
    const double share = double(in) / double(mesh.positions.size());
    EXPECT_GT(share, 0.5) << v.name;
  }
}

}  // namespace
}  // namespace texforge

namespace texforge {
namespace {

// The committed fuzz seeds are valid inputs, so the fuzzer starts from the accepting paths.
TEST(Cameras, FuzzSeedsParse) {
  const fs::path seeds = fs::path(TEXFORGE_SOURCE_DIR) / "fuzz" / "seeds";
  auto bytes = [](const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  auto split = [](const std::string& s) {
    const size_t nul = s.find('\0');
    return std::pair<std::string, std::string>(s.substr(0, nul), s.substr(nul + 1));
  };
  size_t n = 0;
  for (const std::string f : {"colmap", "middlebury", "bundler", "mve", "openmvs", "json"}) {
    for (const auto& e : fs::directory_iterator(seeds / ("cameras_" + f))) {
      SCOPED_TRACE(e.path().string());
      const std::string b = bytes(e.path());
      io::CameraSet s;
      if (f == "colmap") s = io::detail::parse_colmap(split(b).first, "c", split(b).second, "i", fixed_size);
      if (f == "middlebury") s = io::detail::parse_middlebury(b, "p", 0.5, fixed_size);
      if (f == "bundler") s = io::detail::parse_bundler(split(b).first, "b", split(b).second, "l", fixed_size);
      if (f == "mve") s.views.push_back({"a", "", io::detail::parse_mve_cam(b, "a.cam", 640, 480)});
      if (f == "openmvs") s = io::detail::parse_openmvs(b, "s.mvs", fixed_size);
      if (f == "json") s = io::detail::parse_json(b, "s.json", fixed_size);
      EXPECT_FALSE(s.views.empty());
      ++n;
    }
  }
  EXPECT_GE(n, 9u);
}

}  // namespace
}  // namespace texforge

// OpenMVS scene (.mvs): OpenMVS's own archive of its Interface struct, little-endian:
//   "MVSI", uint32 version (1..7), uint32 reserved
//   vector<Platform>  Platform = string name, vector<Camera>, vector<Pose>
//     Camera = string name, [string bandName if version > 3], [uint32 width, height if version > 0],
//              double K[9], R[9] (relative to the platform), C[3] (row-major)
//     Pose   = double R[9] (world to platform), C[3] (centre in world)
//   vector<Image>     Image = string name, [string maskName if version > 4], uint32 platformID,
//                     cameraID, poseID, [uint32 ID if version > 2], [float min/avg/maxDepth +
//                     vector<ViewScore> (24 bytes each) if version > 6]
//   (points, lines, transform, OBB follow; not needed here)
// vector = uint64 count + items, string = uint64 length + bytes.
// Full camera: R = Rc Rp, C = Rp^T Cc + Cp, t = -R C. OpenMVS K has pixel centres at integers
// (a centred principal point is (W-1)/2), so texforge's cx = K13 + 0.5. A normalized K (camera
// width = height = 0) is scaled by s = max(W, H) of the image as OpenMVS's Camera::GetK does:
// f = f_n s, c = (c_n + 0.5) s - 0.5, or the image centre when c_n = 0 on both axes.
// poseID = 0xFFFFFFFF marks an uncalibrated image (skipped with a warning).
#include <cmath>
#include <cstring>

#include "core/error.hpp"
#include "io/camera_formats.hpp"
#include "io/text.hpp"

namespace texforge::io::detail {
namespace {

class Reader {
 public:
  Reader(std::string_view b, const std::string& name) : b_(b), name_(name) {}
  Error fail(const std::string& what) const { return Error::at_byte(name_, pos_, what); }
  size_t pos() const { return pos_; }
  size_t left() const { return b_.size() - pos_; }
  void need(size_t n, const char* what) const {
    if (left() < n) throw fail(std::string("file ends in ") + what);
  }
  uint32_t u32(const char* what) {
    need(4, what);
    uint32_t v;
    std::memcpy(&v, b_.data() + pos_, 4);  // little-endian hosts only, as the mesh readers
    pos_ += 4;
    return v;
  }
  uint64_t u64(const char* what) {
    need(8, what);
    uint64_t v;
    std::memcpy(&v, b_.data() + pos_, 8);
    pos_ += 8;
    return v;
  }
  void doubles(double* out, size_t n, const char* what) {
    need(8 * n, what);
    std::memcpy(out, b_.data() + pos_, 8 * n);
    pos_ += 8 * n;
  }
  void skip(size_t n, const char* what) {
    need(n, what);
    pos_ += n;
  }
  std::string string(const char* what) {
    const uint64_t n = u64(what);
    if (n > left()) throw fail(std::string("length of ") + what + " (" + std::to_string(n) + ") exceeds the file");
    std::string s(b_.substr(pos_, size_t(n)));
    pos_ += size_t(n);
    return s;
  }
  // A vector count, checked against the bytes left (each item at least `min_item` bytes).
  uint64_t count(size_t min_item, const char* what) {
    const size_t at = pos_;
    const uint64_t n = u64(what);
    if (n > left() / min_item) {
      throw Error::at_byte(name_, at, std::string(what) + " count " + std::to_string(n) + " exceeds what the file size allows");
    }
    return n;
  }

 private:
  std::string_view b_;
  const std::string& name_;
  size_t pos_ = 0;
};

struct MvsCamera {
  uint32_t width = 0, height = 0;
  double K[9], R[9], C[3];
  size_t at = 0;
};
struct MvsPose {
  double R[9], C[3];
};
struct MvsPlatform {
  std::vector<MvsCamera> cameras;
  std::vector<MvsPose> poses;
};

bool finite(const double* v, int n) {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}

}  // namespace

CameraSet parse_openmvs(std::string_view bytes, const std::string& name, const ImageLookup& lookup) {
  Reader r(bytes, name);
  r.need(12, "the header");
  if (bytes.substr(0, 4) != "MVSI") throw Error(name, "not an OpenMVS scene: no 'MVSI' header (headerless version-0 archives are not supported)");
  r.skip(4, "the header");
  const uint32_t version = r.u32("the header");
  if (version < 1 || version > 7) throw r.fail("OpenMVS interface version " + std::to_string(version) + " is not supported (1..7)");
  r.u32("the header");

  const size_t cam_min = 8 + (version > 3 ? 8 : 0) + 8 + 21 * 8;
  const size_t image_min = 8 + (version > 4 ? 8 : 0) + 12 + (version > 2 ? 4 : 0) + (version > 6 ? 20 : 0);
  std::vector<MvsPlatform> platforms(r.count(8 + 8 + 8, "platform"));
  for (auto& pl : platforms) {
    r.string("a platform name");
    pl.cameras.resize(r.count(cam_min, "camera"));
    for (auto& c : pl.cameras) {
      c.at = r.pos();
      r.string("a camera name");
      if (version > 3) r.string("a camera band name");
      c.width = r.u32("a camera"), c.height = r.u32("a camera");
      r.doubles(c.K, 9, "a camera");
      r.doubles(c.R, 9, "a camera");
      r.doubles(c.C, 3, "a camera");
    }
    pl.poses.resize(r.count(12 * 8, "pose"));
    for (auto& p : pl.poses) {
      r.doubles(p.R, 9, "a pose");
      r.doubles(p.C, 3, "a pose");
    }
  }

  CameraSet set;
  const uint64_t n_images = r.count(image_min, "image");
  for (uint64_t i = 0; i < n_images; ++i) {
    const size_t at = r.pos();
    CameraView view;
    view.name = r.string("an image name");
    if (version > 4) r.string("a mask name");
    const uint32_t platform = r.u32("an image"), camera = r.u32("an image"), pose = r.u32("an image");
    if (version > 2) r.u32("an image");
    if (version > 6) {
      r.skip(12, "an image");
      const uint64_t scores = r.count(24, "view score");
      r.skip(size_t(scores) * 24, "view scores");
    }
    if (pose == 0xFFFFFFFFu) {
      set.warnings.push_back(name + ": image " + std::to_string(i) + " (" + view.name + ") is not calibrated: skipped");
      continue;
    }
    auto bad = [&](const std::string& what) {
      return Error::at_byte(name, at, "image " + std::to_string(i) + " (" + view.name + "): " + what);
    };
    if (platform >= platforms.size()) throw bad("platform " + std::to_string(platform) + " does not exist");
    const MvsPlatform& pl = platforms[platform];
    if (camera >= pl.cameras.size()) throw bad("camera " + std::to_string(camera) + " does not exist");
    if (pose >= pl.poses.size()) throw bad("pose " + std::to_string(pose) + " does not exist");
    const MvsCamera& mc = pl.cameras[camera];
    const MvsPose& mp = pl.poses[pose];
    if (!finite(mc.K, 9) || !finite(mc.R, 9) || !finite(mc.C, 3) || !finite(mp.R, 9) || !finite(mp.C, 3))
      throw bad("non-finite camera or pose value");

    const ImageInfo info = lookup(view.name, name, 0);
    Camera& c = view.camera;
    c.width = info.width, c.height = info.height;
    double K[9];
    std::memcpy(K, mc.K, sizeof K);
    if (mc.width == 0 || mc.height == 0) {  // OpenMVS: no resolution = normalized K
      const double s = std::max(info.width, info.height);
      if (K[2] != 0 || K[5] != 0) {
        K[2] = (K[2] + 0.5) * s - 0.5;
        K[5] = (K[5] + 0.5) * s - 0.5;
      } else {
        K[2] = 0.5 * (info.width - 1);
        K[5] = 0.5 * (info.height - 1);
      }
      K[0] *= s, K[1] *= s, K[4] *= s;
    } else if (mc.width != uint32_t(info.width) || mc.height != uint32_t(info.height)) {
      throw bad("camera is " + std::to_string(mc.width) + "x" + std::to_string(mc.height) + " but " + info.path +
                " is " + std::to_string(info.width) + "x" + std::to_string(info.height));
    }
    if (const std::string p = intrinsics_from_K(K, 0.5, c); !p.empty()) throw bad(p);
    // R = Rc Rp; C = Rp^T Cc + Cp; t = -R C.
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) {
        double sum = 0;
        for (int k = 0; k < 3; ++k) sum += mc.R[3 * a + k] * mp.R[3 * k + b];
        c.R[size_t(3 * a + b)] = sum;
      }
    double C[3];
    for (int a = 0; a < 3; ++a) C[a] = mp.R[a] * mc.C[0] + mp.R[3 + a] * mc.C[1] + mp.R[6 + a] * mc.C[2] + mp.C[a];
    c.t = {-(c.R[0] * C[0] + c.R[1] * C[1] + c.R[2] * C[2]), -(c.R[3] * C[0] + c.R[4] * C[1] + c.R[5] * C[2]),
           -(c.R[6] * C[0] + c.R[7] * C[1] + c.R[8] * C[2])};
    if (const std::string p = camera_problem(c); !p.empty()) throw bad(p);
    view.image_path = info.path;
    set.views.push_back(std::move(view));
  }
  return set;
}

}  // namespace texforge::io::detail

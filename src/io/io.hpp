// texforge io: mesh files (OBJ+MTL, PLY, OFF, STL, VRML 2.0, glTF/GLB) and images.
//
// Every reader returns a validated Mesh (see core/mesh.hpp) or throws texforge::Error naming the
// file and, where it applies, the line or byte offset. Readers never trust counts in a header:
// they check them against the bytes actually present before allocating. Recoverable problems
// (a missing MTL or texture file, an attribute the reader drops) become warnings in ReadReport.
// Writers are atomic: the output appears complete or not at all.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/image.hpp"
#include "core/mesh.hpp"

namespace texforge::io {

enum class MeshFormat { obj, ply, off, stl, vrml, gltf, glb };

// Format from the file name's extension (.obj .ply .off .stl .wrl/.vrml .gltf .glb), or nullopt.
std::optional<MeshFormat> mesh_format_from_path(const std::string& path);
const char* format_name(MeshFormat format);

struct ReadReport {
  std::map<uint32_t, uint64_t> faces_by_arity;  // polygon size -> count, before triangulation
  std::vector<std::string> warnings;
};

// Where the bytes came from: `name` for messages, `dir` to resolve relative files (mtllib,
// textures, glTF buffers). An empty dir means "do not touch the filesystem" (fuzzing).
struct Source {
  std::string name;
  std::string dir;
  // Optional: a reader calls it once it no longer touches `bytes` but still has work to do
  // (triangulation, building attributes), so a memory-mapped file stops counting towards the
  // peak memory. The bytes stay readable after the call.
  std::function<void()> done_reading;
};

Mesh read_mesh(const std::string& path, ReadReport* report = nullptr);
// Same, from bytes already in memory, with an explicit format.
Mesh read_mesh(std::string_view bytes, MeshFormat format, const Source& source, ReadReport* report = nullptr);

struct WriteOptions {
  bool binary = true;          // PLY and STL: binary (little-endian) unless false
  bool embed_textures = true;  // glTF (.gltf): embed buffers and images as data URIs
};

struct WriteReport {
  std::vector<std::string> warnings;       // attributes the format cannot hold, textures not found
  std::vector<std::string> files_written;  // the mesh file and its companions (MTL, textures, .bin)
};

void write_mesh(const Mesh& mesh, const std::string& path, const WriteOptions& options = {},
                WriteReport* report = nullptr);

// Images through OpenCV imgcodecs: PNG (8/16-bit), JPEG, BMP, TGA, TIFF, EXR.
// Decoded images are RGB(A) ordered; 8/16-bit files are tagged sRGB, float (EXR) linear.
Image read_image(const std::string& path);
Image decode_image(const std::vector<uint8_t>& bytes, const std::string& name);
void write_image(const Image& image, const std::string& path);
std::vector<uint8_t> encode_image(const Image& image, const std::string& extension);

// --- In-memory GLB and JPEG quality (texforge optimize, issue 14) ---
// The GLB write_mesh would write for `mesh`, as bytes (no file is touched; warnings to `report`).
std::vector<uint8_t> glb_bytes(const Mesh& mesh, WriteReport* report = nullptr);
// JPEG at a quality in [1, 100] (encode_image's "jpg" uses 95); u8 images only, alpha dropped.
std::vector<uint8_t> encode_jpeg(const Image& image, int quality);
// WebP (libwebp; decode_image reads it): quality 1..100 lossy, or lossless; u8 RGB/RGBA (grey expanded).
std::vector<uint8_t> encode_webp(const Image& image, int quality, bool lossless);
// --- end optimize block ---

}  // namespace texforge::io

// Internal: one reader and one writer per mesh format, dispatched by io.cpp.
// Readers take the whole file in memory; writers write one stream (companion files, such as an
// OBJ's MTL and textures, are written by the writer itself through write_file_atomic).
#pragma once

#include <iosfwd>
#include <string>
#include <string_view>

#include "io/io.hpp"

namespace texforge::io::detail {

Mesh read_obj(std::string_view bytes, const Source& src, ReadReport& report);
Mesh read_ply(std::string_view bytes, const Source& src, ReadReport& report);
Mesh read_off(std::string_view bytes, const Source& src, ReadReport& report);
Mesh read_stl(std::string_view bytes, const Source& src, ReadReport& report);
Mesh read_vrml(std::string_view bytes, const Source& src, ReadReport& report);
Mesh read_gltf(std::string_view bytes, bool binary, const Source& src, ReadReport& report);

// MIME type of an image file from its name's extension ("image/png" for "a/B.PNG"), or "" when
// unknown. Shared by every reader that records texture references.
std::string image_mime_type(const std::string& name);

// `path` is the final output path (for naming companions and messages); the main file's bytes
// go to `out`.
void write_obj(const Mesh& m, const std::string& path, std::ostream& out, const WriteOptions& o, WriteReport& r);
void write_ply(const Mesh& m, const std::string& path, std::ostream& out, const WriteOptions& o, WriteReport& r);
void write_off(const Mesh& m, const std::string& path, std::ostream& out, const WriteOptions& o, WriteReport& r);
void write_stl(const Mesh& m, const std::string& path, std::ostream& out, const WriteOptions& o, WriteReport& r);
void write_vrml(const Mesh& m, const std::string& path, std::ostream& out, const WriteOptions& o, WriteReport& r);
void write_gltf(const Mesh& m, const std::string& path, std::ostream& out, bool binary, const WriteOptions& o,
                WriteReport& r);

}  // namespace texforge::io::detail

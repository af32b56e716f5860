// KHR_draco_mesh_compression encoding: the only optimize file that includes Draco.
#include "optimize/draco.hpp"

#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/mesh/mesh.h>

#include <algorithm>
#include <cmath>

#include "core/error.hpp"

namespace texforge::optimize::detail {

namespace {

draco::GeometryAttribute::Type draco_type(const std::string& s) {
  if (s == "POSITION") return draco::GeometryAttribute::POSITION;
  if (s == "NORMAL") return draco::GeometryAttribute::NORMAL;
  if (s.rfind("TEXCOORD_", 0) == 0) return draco::GeometryAttribute::TEX_COORD;
  if (s.rfind("COLOR_", 0) == 0) return draco::GeometryAttribute::COLOR;
  return draco::GeometryAttribute::GENERIC;
}

}  // namespace

DracoEncoded encode_draco(const std::vector<uint32_t>& indices, size_t vertices, const std::vector<DracoAttribute>& attributes,
                          int speed, const std::string& name) {
  if (indices.size() % 3 || indices.empty() || vertices == 0 || attributes.empty() || attributes[0].semantic != "POSITION") {
    throw Error(name, "Draco needs a non-empty triangle list with POSITION first");
  }
  draco::Mesh mesh;
  mesh.set_num_points(uint32_t(vertices));
  mesh.SetNumFaces(indices.size() / 3);
  for (size_t f = 0; f < indices.size() / 3; ++f) {
    draco::Mesh::Face face;
    for (int c = 0; c < 3; ++c) face[size_t(c)] = draco::PointIndex(indices[f * 3 + size_t(c)]);
    mesh.SetFace(draco::FaceIndex(uint32_t(f)), face);
  }
  draco::Encoder encoder;
  std::vector<int> att_ids;
  for (const DracoAttribute& a : attributes) {
    if (a.components < 1 || a.components > 4 || a.values.size() != vertices * size_t(a.components)) {
      throw Error(name, "Draco attribute " + a.semantic + " has the wrong number of values");
    }
    draco::GeometryAttribute ga;
    ga.Init(draco_type(a.semantic), nullptr, uint8_t(a.components), draco::DT_FLOAT32, false, int64_t(sizeof(float)) * a.components, 0);
    const int id = mesh.AddAttribute(ga, true, uint32_t(vertices));
    if (id < 0) throw Error(name, "Draco could not add attribute " + a.semantic);
    draco::PointAttribute* pa = mesh.attribute(id);
    for (size_t v = 0; v < vertices; ++v) pa->SetAttributeValue(draco::AttributeValueIndex(uint32_t(v)), &a.values[v * size_t(a.components)]);
    att_ids.push_back(id);
  }
  // Quantization is per attribute type in Draco's Encoder: the first attribute of a type sets it.
  std::vector<bool> set(draco::GeometryAttribute::NAMED_ATTRIBUTES_COUNT, false);
  for (const DracoAttribute& a : attributes) {
    const auto t = draco_type(a.semantic);
    if (a.bits > 0 && !set[size_t(t)]) encoder.SetAttributeQuantization(t, a.bits);
    set[size_t(t)] = true;
  }
  encoder.SetSpeedOptions(speed, speed);
  encoder.SetEncodingMethod(draco::MESH_EDGEBREAKER_ENCODING);
  draco::EncoderBuffer buffer;
  const draco::Status st = encoder.EncodeMeshToBuffer(mesh, &buffer);
  if (!st.ok()) throw Error(name, "Draco could not encode a primitive: " + st.error_msg_string());

  DracoEncoded out;
  out.bytes.assign(reinterpret_cast<const uint8_t*>(buffer.data()), reinterpret_cast<const uint8_t*>(buffer.data()) + buffer.size());
  for (int id : att_ids) out.ids.push_back(mesh.attribute(id)->unique_id());
  // Decode what was written: the point count and POSITION's range a reader will see.
  draco::DecoderBuffer in;
  in.Init(buffer.data(), buffer.size());
  draco::Decoder decoder;
  auto decoded = decoder.DecodeMeshFromBuffer(&in);
  if (!decoded.ok()) throw Error(name, "Draco cannot decode what it encoded: " + decoded.status().error_msg_string());
  const std::unique_ptr<draco::Mesh> back = std::move(decoded).value();
  out.points = back->num_points();
  out.faces = back->num_faces();
  const draco::PointAttribute* pos = back->GetAttributeByUniqueId(out.ids[0]);
  if (!pos) throw Error(name, "Draco lost POSITION");
  const int n = attributes[0].components;
  out.lo.assign(size_t(n), INFINITY);
  out.hi.assign(size_t(n), -INFINITY);
  float v[4];
  for (uint32_t p = 0; p < out.points; ++p) {
    pos->ConvertValue<float>(pos->mapped_index(draco::PointIndex(p)), int8_t(n), v);
    for (int k = 0; k < n; ++k) {
      out.lo[size_t(k)] = std::min(out.lo[size_t(k)], v[k]);
      out.hi[size_t(k)] = std::max(out.hi[size_t(k)], v[k]);
    }
  }
  return out;
}

}  // namespace texforge::optimize::detail

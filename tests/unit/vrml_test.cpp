#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <set>

#include "core/error.hpp"
#include "core/file.hpp"
#include "io/io.hpp"
#include "test_util.hpp"

namespace texforge {
namespace {

const std::string kHeader = "#VRML V2.0 utf8\n";

Mesh read_wrl(const std::string& text, io::ReadReport* r = nullptr, const std::string& dir = "") {
  return io::read_mesh(text, io::MeshFormat::vrml, {"t.wrl", dir}, r);
}

std::string message(const std::string& text) {
  return test::error_of([&] { read_wrl(text); });
}

bool has_warning(const io::ReadReport& r, const std::string& part) {
  for (const auto& w : r.warnings)
    if (w.find(part) != std::string::npos) return true;
  return false;
}

// A unit square in z = 0 as one IndexedFaceSet, wrapped in `before` ... `after`.
std::string square(const std::string& extra = "") {
  return "Shape { geometry IndexedFaceSet { coord Coordinate { point [0 0 0, 1 0 0, 1 1 0, 0 1 0] } "
         "coordIndex [0 1 2 3 -1] " + extra + " } }\n";
}

Vec3f face_normal(const Mesh& m, size_t f) {
  const auto& t = m.triangles[f];
  return normalized(cross(m.positions[t[1]] - m.positions[t[0]], m.positions[t[2]] - m.positions[t[0]]));
}

void expect_near(Vec3f a, Vec3f b, float eps = 1e-5f) {
  EXPECT_NEAR(a.x, b.x, eps);
  EXPECT_NEAR(a.y, b.y, eps);
  EXPECT_NEAR(a.z, b.z, eps);
}

TEST(Vrml, HeaderIsRequired) {
  EXPECT_EQ(message(""), "t.wrl: empty file: not a VRML 2.0 file");
  EXPECT_EQ(message("#VRML V1.0 ascii\nSeparator { }\n"), "t.wrl:1: VRML 1.0 is not supported (only VRML 2.0 / VRML97)");
  EXPECT_EQ(message("Shape { }\n"), "t.wrl:1: not a VRML 2.0 file: expected '#VRML V2.0 utf8', found 'Shape { }'");
  EXPECT_EQ(message("#X3D V3.0 utf8\r\n"), "t.wrl:1: not a VRML 2.0 file: expected '#VRML V2.0 utf8', found '#X3D V3.0 utf8'");
  EXPECT_EQ(read_wrl(kHeader).triangle_count(), 0u);
  EXPECT_EQ(read_wrl("\xEF\xBB\xBF" + kHeader + square()).triangle_count(), 2u);
}

TEST(Vrml, FacesWithSeparatorsAndMissingTrailingSeparator) {
  io::ReadReport r;
  const Mesh m = read_wrl(kHeader +
                              "Shape { geometry IndexedFaceSet {\n"
                              "  coord Coordinate { point [ 0 0 0, 1 0 0, 1 1 0, 0 1 0, 2 0 0 ] }\n"
                              "  coordIndex [ 0 1 2 3 -1, 1 4 2 ]  # the last face has no -1\n"
                              "  solid FALSE convex TRUE creaseAngle 0.5\n"
                              "} }\n",
                          &r);
  EXPECT_EQ(m.positions.size(), 5u);
  EXPECT_EQ(m.triangles.size(), 3u);
  EXPECT_EQ(r.faces_by_arity.at(4), 1u);
  EXPECT_EQ(r.faces_by_arity.at(3), 1u);
  for (size_t f = 0; f < m.triangles.size(); ++f) expect_near(face_normal(m, f), {0, 0, 1});
  ASSERT_EQ(m.segments.size(), 1u);
  EXPECT_EQ(m.segments[0].name, "shape 1");
  EXPECT_EQ(m.segments[0].material, -1);
  EXPECT_TRUE(r.warnings.empty());
}

TEST(Vrml, NonConvexPolygonIsTriangulatedInside) {
  const Mesh m = read_wrl(kHeader +
                          "Shape { geometry IndexedFaceSet { coord Coordinate { point [0 0 0 2 0 0 2 1 0 1 1 0 1 2 0 0 2 0] }"
                          " coordIndex [0 1 2 3 4 5 -1] } }");
  ASSERT_EQ(m.triangles.size(), 4u);
  double area = 0;
  for (size_t f = 0; f < m.triangles.size(); ++f) {
    const auto& t = m.triangles[f];
    const Vec3f a = m.positions[t[0]], b = m.positions[t[1]], c = m.positions[t[2]];
    const double signed_area = 0.5 * ((b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y));
    EXPECT_GT(signed_area, 0) << "triangle " << f;
    area += signed_area;
  }
  EXPECT_NEAR(area, 3.0, 1e-9);
}

TEST(Vrml, CcwFalseFlipsWinding) {
  const Mesh m = read_wrl(kHeader + square("ccw FALSE"));
  ASSERT_EQ(m.triangles.size(), 2u);
  for (size_t f = 0; f < 2; ++f) expect_near(face_normal(m, f), {0, 0, -1});
}

TEST(Vrml, TransformOrderMatchesTheSpec) {
  // P' = T * C * R * SR * S * -SR * -C * P, worked by hand for P = (2 1 0) and (1 0 5):
  // -C (1 1 0); -SR (rotate -90 about z) (1 -1 0); S (2 -3 0); SR (3 2 0); R (-2 3 0); C (-1 3 0);
  // T (9 23 30). The second point only sees C and T: (11 20 35).
  const Mesh m = read_wrl(kHeader +
                          "Transform {\n"
                          "  translation 10 20 30\n"
                          "  rotation 0 0 1 1.5707963267948966\n"
                          "  scale 2 3 1\n"
                          "  scaleOrientation 0 0 1 1.5707963267948966\n"
                          "  center 1 0 0\n"
                          "  children Shape { geometry IndexedFaceSet { coord Coordinate { point [2 1 0, 1 0 5, 0 0 0] }"
                          "    coordIndex [0 1 2] } }\n"
                          "}\n");
  ASSERT_EQ(m.positions.size(), 3u);
  expect_near(m.positions[0], {9, 23, 30});
  expect_near(m.positions[1], {11, 20, 35});
  // (0 0 0): -C (-1 0 0); -SR (0 1 0); S (0 3 0); SR (-3 0 0); R (0 -3 0); C (1 -3 0); T (11 17 30).
  expect_near(m.positions[2], {11, 17, 30});
}

TEST(Vrml, NestedTransformsComposeParentFirst) {
  // Child rotation (90 degrees about y) acts first: (1 0 0) -> (0 0 -1), then the parent's +5 x.
  const Mesh m = read_wrl(kHeader +
                          "Transform { translation 5 0 0 children [ Transform { rotation 0 1 0 1.5707963267948966 "
                          "children [ Shape { geometry IndexedFaceSet { coord Coordinate { point [1 0 0, 0 1 0, 0 0 1] }"
                          " coordIndex [0 1 2] } } ] } ] }");
  expect_near(m.positions[0], {5, 0, -1});
  expect_near(m.positions[1], {5, 1, 0});
  expect_near(m.positions[2], {6, 0, 0});
}

TEST(Vrml, NormalsUseTheInverseTransposeAndMirrorsKeepFacesOutward) {
  const Mesh m = read_wrl(kHeader +
                          "Transform { scale 2 1 1 children " +
                          square("normal Normal { vector [0.70710678 0.70710678 0] } normalIndex [0 0 0 0 -1]") +
                          "}\nTransform { scale -1 1 1 children " + square() + "}\n");
  ASSERT_EQ(m.triangles.size(), 4u);
  ASSERT_FALSE(m.normal.empty());
  const Vec3f n = m.normal.at(0, 0);
  expect_near(n, normalized(Vec3f{0.5f, 1.f, 0.f}));
  // The mirrored square keeps a +z facing after the winding flip.
  expect_near(face_normal(m, 2), {0, 0, 1});
  expect_near(face_normal(m, 3), {0, 0, 1});
  // The second shape had no normals: it gets flat face normals.
  expect_near(m.normal.at(2, 1), {0, 0, 1});
}

TEST(Vrml, DefUseSharesGeometryAppearanceAndSubtrees) {
  io::ReadReport r;
  const Mesh m = read_wrl(kHeader +
                              "DEF Part Transform { children [\n"
                              "  DEF Tile Shape {\n"
                              "    appearance DEF Red Appearance { material DEF RedMat Material { diffuseColor 1 0 0 transparency 0.25 } }\n"
                              "    geometry DEF Quad IndexedFaceSet { coord DEF Pts Coordinate { point [0 0 0 1 0 0 1 1 0 0 1 0] }\n"
                              "      coordIndex [0 1 2 3] }\n"
                              "  }\n"
                              "  Shape { appearance USE Red geometry USE Quad }\n"
                              "  Shape { geometry IndexedFaceSet { coord USE Pts coordIndex [0 1 2] } }\n"
                              "] }\n"
                              "Transform { translation 0 0 1 children USE Part }\n",
                          &r);
  // 3 shapes per Part, Part twice.
  EXPECT_EQ(m.segments.size(), 6u);
  EXPECT_EQ(m.triangles.size(), 2u * (2 + 2 + 1));
  // The three shapes use one Coordinate (Pts) under one transform: they share its 4 vertices.
  EXPECT_EQ(m.positions.size(), 2u * 4);
  EXPECT_EQ(m.triangles[4], (Tri{0, 1, 2}));
  EXPECT_EQ(m.segments[0].name, "Tile");
  EXPECT_EQ(m.segments[3].name, "Tile");
  ASSERT_EQ(m.materials.size(), 1u);  // one Appearance, used four times
  EXPECT_EQ(m.materials[0].name, "Red");
  EXPECT_FLOAT_EQ(m.materials[0].base_color.x, 1.f);
  EXPECT_FLOAT_EQ(m.materials[0].base_color.w, 0.75f);
  EXPECT_EQ(m.segments[1].material, 0);
  EXPECT_EQ(m.segments[2].material, -1);
  EXPECT_FLOAT_EQ(m.positions[4].z, 1.f);
  for (size_t f = 5; f < 10; ++f)
    for (uint32_t v : m.triangles[f]) EXPECT_GE(v, 4u);  // the second instance has its own vertices
  EXPECT_EQ(r.faces_by_arity.at(4), 4u);
}

TEST(Vrml, UseBeforeDefIsAWarningAndSelfUseCannotLoop) {
  io::ReadReport r;
  const Mesh m = read_wrl(kHeader + "DEF A Group { children [ USE A " + square() + "] }\nUSE A\n", &r);
  EXPECT_EQ(m.triangles.size(), 4u);  // the Group, then its USE
  EXPECT_TRUE(has_warning(r, "USE of undefined name 'A' ignored"));
}

TEST(Vrml, TexCoordIndexDefaultsToCoordIndex) {
  const Mesh m = read_wrl(kHeader + square("texCoord TextureCoordinate { point [0 0, 1 0, 1 1, 0 1] }"));
  ASSERT_FALSE(m.uv.empty());
  for (size_t f = 0; f < m.triangles.size(); ++f)
    for (int c = 0; c < 3; ++c) {
      const Vec3f p = m.positions[m.triangles[f][c]];
      EXPECT_EQ(m.uv.at(f, c), (Vec2f{p.x, p.y}));
    }
}

TEST(Vrml, TexCoordIndexKeepsSeams) {
  // Two quads sharing an edge; the right one maps to a separate uv island.
  const Mesh m = read_wrl(kHeader +
                          "Shape { geometry IndexedFaceSet { coord Coordinate { point [0 0 0 1 0 0 1 1 0 0 1 0 2 0 0 2 1 0] }\n"
                          " coordIndex [0 1 2 3 -1 1 4 5 2 -1]\n"
                          " texCoord TextureCoordinate { point [0 0 .5 0 .5 1 0 1  .6 0 1 0 1 1 .6 1] }\n"
                          " texCoordIndex [0 1 2 3 -1 4 5 6 7 -1] } }");
  ASSERT_EQ(m.triangles.size(), 4u);
  EXPECT_EQ(m.uv.values.size(), 8u);
  // Vertex 1 appears with uv (0.5 0) in the left quad and (0.6 0) in the right one.
  std::set<float> us;
  for (size_t f = 0; f < 4; ++f)
    for (int c = 0; c < 3; ++c)
      if (m.triangles[f][c] == 1) us.insert(m.uv.at(f, c).x);
  EXPECT_EQ(us, (std::set<float>{0.5f, 0.6f}));
}

TEST(Vrml, TexturedShapeWithoutTexCoordGetsTheDefaultMapping) {
  io::ReadReport r;
  const Mesh m = read_wrl(kHeader +
                              "Shape { appearance Appearance { texture ImageTexture { url \"wood.png\" } }\n"
                              "  geometry IndexedFaceSet { coord Coordinate { point [0 0 0, 4 0 0, 4 2 0, 0 2 0] } coordIndex [0 1 2 3] } }",
                          &r);
  ASSERT_FALSE(m.uv.empty());
  for (size_t f = 0; f < m.triangles.size(); ++f)
    for (int c = 0; c < 3; ++c) {
      const Vec3f p = m.positions[m.triangles[f][c]];
      EXPECT_FLOAT_EQ(m.uv.at(f, c).x, p.x / 4);
      EXPECT_FLOAT_EQ(m.uv.at(f, c).y, p.y / 4);
    }
  ASSERT_EQ(m.textures.size(), 1u);
  EXPECT_EQ(m.textures[0].uri, "wood.png");
  EXPECT_EQ(m.materials[0].base_color_texture, 0);
}

TEST(Vrml, PerFaceNormals) {
  const Mesh m = read_wrl(kHeader +
                          "Shape { geometry IndexedFaceSet { coord Coordinate { point [0 0 0 1 0 0 1 1 0 0 1 0 0 0 1] }\n"
                          " coordIndex [0 1 2 3 -1 0 4 1 -1] normalPerVertex FALSE\n"
                          " normal Normal { vector [0 0 1, 0 -1 0] } } }\n"
                          "Shape { geometry IndexedFaceSet { coord Coordinate { point [0 0 0 1 0 0 1 1 0] }\n"
                          " coordIndex [0 1 2] normalPerVertex FALSE normal Normal { vector [9 9 9, 0 0 1] } normalIndex [1] } }");
  ASSERT_EQ(m.triangles.size(), 4u);
  for (int c = 0; c < 3; ++c) {
    expect_near(m.normal.at(0, c), {0, 0, 1});
    expect_near(m.normal.at(1, c), {0, 0, 1});
    expect_near(m.normal.at(2, c), {0, -1, 0});
    expect_near(m.normal.at(3, c), {0, 0, 1});
  }
}

TEST(Vrml, PerFaceColoursBecomePerVertex) {
  io::ReadReport r;
  // Two separate triangles: per-face colours convert exactly.
  Mesh m = read_wrl(kHeader +
                        "Shape { geometry IndexedFaceSet { coord Coordinate { point [0 0 0 1 0 0 0 1 0 5 0 0 6 0 0 5 1 0] }\n"
                        " coordIndex [0 1 2 -1 3 4 5 -1] colorPerVertex FALSE color Color { color [1 0 0, 0 1 0] } } }",
                    &r);
  ASSERT_EQ(m.colors.size(), 6u);
  EXPECT_EQ(m.colors[1], (Vec4f{1, 0, 0, 1}));
  EXPECT_EQ(m.colors[4], (Vec4f{0, 1, 0, 1}));
  EXPECT_TRUE(r.warnings.empty());
  // Faces sharing vertices with different colours: the first colour wins, with a warning.
  r = {};
  m = read_wrl(kHeader +
                   "Shape { geometry IndexedFaceSet { coord Coordinate { point [0 0 0 1 0 0 1 1 0 0 1 0] }\n"
                   " coordIndex [0 1 2 -1 0 2 3 -1] colorPerVertex FALSE colorIndex [1 0] color Color { color [1 0 0, 0 1 0] } } }",
               &r);
  EXPECT_EQ(m.colors[0], (Vec4f{0, 1, 0, 1}));
  EXPECT_EQ(m.colors[3], (Vec4f{1, 0, 0, 1}));
  EXPECT_TRUE(has_warning(r, "colours differ at shared vertices"));
  // Per-vertex colours with their own index list.
  m = read_wrl(kHeader + square("color Color { color [0 0 1 1 1 0] } colorIndex [0 1 0 1 -1]"));
  EXPECT_EQ(m.colors[1], (Vec4f{1, 1, 0, 1}));
  EXPECT_EQ(m.colors[2], (Vec4f{0, 0, 1, 1}));
}

TEST(Vrml, GroupingNodesSwitchLodAndSkippedNodes) {
  io::ReadReport r;
  const Mesh m = read_wrl(kHeader +
                              "# comment with a brace { and \"quote\"\n"
                              "WorldInfo { title \"a } tricky { title # not a comment\" info [\"x\" \"y\"] }\n"
                              "Viewpoint { position 0 0 10 description \"v\" }\n"
                              "PROTO Thing [ field SFFloat size 1 ] { Group { children [ Shape { } ] } }\n"
                              "EXTERNPROTO Ext [ field SFFloat a ] [\"ext.wrl#Ext\" \"urn:x\"]\n"
                              "Thing { size 3 }\n"
                              "Anchor { url \"x.html\" children [ " + square() + " ] }\n"
                              "Collision { collide FALSE proxy Shape { } children " + square() + " }\n"
                              "Billboard { axisOfRotation 0 1 0 children [ " + square() + " ] }\n"
                              "Switch { whichChoice 2 choice [ Viewpoint { } " + square() + square() + square() + " ] }\n"
                              "Switch { choice [ " + square() + " ] }\n"
                              "LOD { range [10] level [ " + square() + square() + " ] }\n"
                              "LOD { range [10] level [ WorldInfo { } " + square() + " ] }\n"
                              "Inline { url \"other.wrl\" }\n"
                              "Shape { geometry Sphere { radius 2 } }\n"
                              "Shape { geometry Sphere { } }\n"
                              "Shape { appearance Appearance { textureTransform TextureTransform { scale 2 2 } "
                              "texture PixelTexture { image 1 1 1 0xFF } } }\n"
                              "Group { children [ Shape { geometry IndexedLineSet { coord Coordinate { point [0 0 0] } coordIndex [0 0] } } ] }\n"
                              "DEF Timer TimeSensor { } DEF Mover PositionInterpolator { key [0 1] keyValue [0 0 0 1 1 1] }\n"
                              "ROUTE Timer.fraction_changed TO Mover.set_fraction\n",
                          &r);
  // Anchor, Collision, Billboard, Switch's one choice, LOD's first level.
  EXPECT_EQ(m.triangles.size(), 5u * 2);
  EXPECT_TRUE(has_warning(r, "PROTO definitions are not supported"));
  EXPECT_TRUE(has_warning(r, "EXTERNPROTO definitions are not supported"));
  EXPECT_TRUE(has_warning(r, "unknown node 'Thing' skipped"));
  EXPECT_TRUE(has_warning(r, "Inline nodes"));
  EXPECT_TRUE(has_warning(r, "Sphere geometry is not supported"));
  EXPECT_TRUE(has_warning(r, "IndexedLineSet geometry is not supported"));
  EXPECT_TRUE(has_warning(r, "ROUTE statements"));
  EXPECT_TRUE(has_warning(r, "TextureTransform is not applied"));
  EXPECT_TRUE(has_warning(r, "PixelTexture is not supported"));
  int sphere_warnings = 0;
  for (const auto& w : r.warnings) sphere_warnings += w.find("Sphere") != std::string::npos;
  EXPECT_EQ(sphere_warnings, 1);
  EXPECT_FALSE(has_warning(r, "Viewpoint"));
}

TEST(Vrml, Box) {
  const Mesh m = read_wrl(kHeader + "Transform { translation 0 0 0 children Shape { geometry Box { size 2 4 6 } } }");
  ASSERT_EQ(m.triangles.size(), 12u);
  const Bounds b = bounds(m);
  expect_near(b.min, {-1, -2, -3});
  expect_near(b.max, {1, 2, 3});
  // Outward faces: each face normal points away from the centre.
  for (size_t f = 0; f < 12; ++f) {
    const auto& t = m.triangles[f];
    const Vec3f c = (m.positions[t[0]] + m.positions[t[1]] + m.positions[t[2]]) * (1.f / 3);
    EXPECT_GT(dot(face_normal(m, f), c), 0.f) << f;
    expect_near(m.normal.at(f, 0), face_normal(m, f));
  }
}

TEST(Vrml, ElevationGrid) {
  io::ReadReport r;
  const Mesh m = read_wrl(kHeader +
                              "Shape { geometry ElevationGrid { xDimension 3 zDimension 2 xSpacing 0.5 zSpacing 2\n"
                              "  height [ 0 0.1 0.2, 0 0.1 0.3 ] colorPerVertex FALSE color Color { color [1 0 0, 1 0 0] } } }",
                          &r);
  ASSERT_EQ(m.positions.size(), 6u);
  EXPECT_EQ(m.triangles.size(), 4u);
  EXPECT_EQ(r.faces_by_arity.at(4), 2u);
  expect_near(m.positions[5], {1.0f, 0.3f, 2.f});
  for (size_t f = 0; f < m.triangles.size(); ++f) EXPECT_GT(face_normal(m, f).y, 0.9f) << f;
  ASSERT_FALSE(m.uv.empty());  // the default grid mapping: (0,0) at the first vertex, (1,1) at the last
  for (size_t f = 0; f < m.triangles.size(); ++f)
    for (int c = 0; c < 3; ++c) {
      const Vec3f p = m.positions[m.triangles[f][c]];
      EXPECT_FLOAT_EQ(m.uv.at(f, c).x, p.x / 1.0f);
      EXPECT_FLOAT_EQ(m.uv.at(f, c).y, p.z / 2.0f);
    }
  EXPECT_EQ(m.colors.size(), 6u);
  EXPECT_TRUE(r.warnings.empty());
  EXPECT_EQ(message(kHeader + "Shape { geometry ElevationGrid { xDimension 3 zDimension 200000000 height [0 0 0] } }"),
            "t.wrl:2: ElevationGrid.height has 3 values, expected xDimension * zDimension = 600000000");
}

TEST(Vrml, TextureUrlsResolveAgainstTheFolder) {
  const auto dir = test::temp_dir("vrml-tex");
  write_file_atomic((dir / "b.jpg").string(), "x", 1);
  io::ReadReport r;
  const Mesh m = read_wrl(kHeader +
                              "Shape { appearance Appearance { texture ImageTexture { url [\"missing.png\" \"b.jpg\"] } } geometry "
                              "IndexedFaceSet { coord Coordinate { point [0 0 0 1 0 0 0 1 0] } coordIndex [0 1 2] } }\n"
                              "Shape { appearance Appearance { texture ImageTexture { url \"gone.png\" } } geometry "
                              "IndexedFaceSet { coord Coordinate { point [0 0 0 1 0 0 0 1 0] } coordIndex [0 1 2] } }\n",
                          &r, dir.string());
  ASSERT_EQ(m.textures.size(), 2u);
  EXPECT_EQ(m.textures[0].path, (dir / "b.jpg").string());
  EXPECT_EQ(m.textures[0].uri, "b.jpg");
  EXPECT_EQ(m.textures[0].mime_type, "image/jpeg");
  EXPECT_EQ(m.textures[1].path, (dir / "gone.png").string());
  EXPECT_TRUE(has_warning(r, "gone.png' not found"));
  EXPECT_FALSE(has_warning(r, "missing.png"));
}

TEST(Vrml, ErrorsNameTheLine) {
  EXPECT_EQ(message(kHeader + "Shape { geometry IndexedFaceSet {\n coord Coordinate { point [0 0 0 1 0 0 1 1 0 0 1 0 0 0 1 1 0 1 1 1 1 0 1 1] }\n"
                              " coordIndex [0 1 2 -1\n 3 17 1 -1] } }"),
            "t.wrl:5: coordIndex 17 out of range (0..7)");
  EXPECT_EQ(message(kHeader + "Shape { geometry IndexedFaceSet {\n coord Coordinate { point [0 0 0 1 0 0 1 1 0] }\n"
                              " coordIndex [0 1 -2] } }"),
            "t.wrl:4: IndexedFaceSet.coordIndex -2 is negative (only -1 separates faces)");
  EXPECT_EQ(message(kHeader + square("texCoord TextureCoordinate { point [0 0] } texCoordIndex [0 0\n 0 3 -1]")),
            "t.wrl:3: texCoordIndex 3 out of range (0..0)");
  EXPECT_EQ(message(kHeader + "Group { children [\n Shape { }\n"), "t.wrl:3: unexpected end of file: '[' opened at line 2 is not closed");
  EXPECT_EQ(message(kHeader + "Group {\n"), "t.wrl:3: unexpected end of file inside Group (opened at line 2)");
  EXPECT_EQ(message(kHeader + "Group { }\n}\n"), "t.wrl:3: unmatched '}'");
  EXPECT_EQ(message(kHeader + "Foo { bar [ 1 2 }\n"), "t.wrl:2: unbalanced brackets: '}' closes '[' opened at line 2");
  EXPECT_EQ(message(kHeader + "Foo { bar \"abc }\n"), "t.wrl:2: unterminated string");
  EXPECT_EQ(message(kHeader + "Shape { geometry IndexedFaceSet { coord Coordinate { point [0 0 1e999] } } }"),
            "t.wrl:2: number '1e999' in Coordinate.point is out of range");
  EXPECT_EQ(message(kHeader + "Shape { geometry IndexedFaceSet { coord Coordinate { point [0 0 nan] } } }"),
            "t.wrl:2: expected a number or ']' in Coordinate.point, found 'nan'");
  EXPECT_EQ(message(kHeader + "Shape { geometry IndexedFaceSet { coord Coordinate { point [0 0 1 2] } } }"),
            "t.wrl:2: Coordinate.point has 4 numbers, not a multiple of 3");
  EXPECT_EQ(message(kHeader + "Shape { geometry IndexedFaceSet { coordIndex [99999999999] } }"),
            "t.wrl:2: IndexedFaceSet.coordIndex value '99999999999' is out of range");
  EXPECT_EQ(message(kHeader + "Shape { geometry IndexedFaceSet { coordIndex [0 1 2] } }"),
            "t.wrl:2: IndexedFaceSet has coordIndex but no coord");
  EXPECT_EQ(message(kHeader + "Shape { geometry IndexedFaceSet { coord Normal { vector [0 0 1] } } }"),
            "t.wrl:2: IndexedFaceSet.coord must be a Coordinate node, not Normal");
  EXPECT_EQ(message(kHeader + "Transform { translation 1 2 }"), "t.wrl:2: expected a number in Transform.translation, found '}'");
  EXPECT_EQ(message(kHeader + "IndexedFaceSet { ccw YES }"), "t.wrl:2: expected TRUE or FALSE for IndexedFaceSet.ccw, found 'YES'");
  EXPECT_EQ(message(kHeader + "Group [ ]"), "t.wrl:2: expected '{' after 'Group', found '['");
  EXPECT_EQ(message(kHeader + "42"), "t.wrl:2: expected a node, found '42'");
}

TEST(Vrml, DeepNestingIsAnErrorNotACrash) {
  std::string deep = kHeader;
  for (int i = 0; i < 100000; ++i) deep += "Transform { children [\n";
  EXPECT_EQ(message(deep), "t.wrl:257: nodes nested deeper than 256");
  // Unknown nodes are skipped without recursion: deep nesting there is only a matter of balance.
  std::string unknown = kHeader + "Foo {";
  for (int i = 0; i < 100000; ++i) unknown += " a Bar {";
  for (int i = 0; i < 100000; ++i) unknown += " }";
  EXPECT_EQ(message(unknown + "}\n"), "no error");
}

TEST(Vrml, NumberForms) {
  const Mesh m = read_wrl(kHeader +
                          "Shape { geometry IndexedFaceSet { coord Coordinate { point [ .5 -.25 +1, 1. 2E+1 -3e-1,\n"
                          "  0 0 0 ] } coordIndex [ +0, 1, 0x2 ] } }");
  ASSERT_EQ(m.positions.size(), 3u);
  expect_near(m.positions[0], {0.5f, -0.25f, 1.f});
  expect_near(m.positions[1], {1.f, 20.f, -0.3f});
  EXPECT_EQ(m.triangles[0], (Tri{0, 1, 2}));
}

TEST(Vrml, UseChainsDeeperThanTheWalkLimitAreAnError) {
  // Each DEF nests 200 Groups around a USE of the previous one: 1400 levels once expanded.
  std::string text = kHeader + "DEF A0 " + square();
  for (int i = 1; i <= 7; ++i) {
    text += "DEF A" + std::to_string(i) + " ";
    for (int k = 0; k < 200; ++k) text += "Group { children [ ";
    text += "USE A" + std::to_string(i - 1);
    for (int k = 0; k < 200; ++k) text += " ] }";
    text += "\n";
  }
  EXPECT_EQ(message(text), "t.wrl: scene graph nested deeper than 1024 through USE");
}

TEST(Vrml, DefUseExplosionIsBounded) {
  // Each level uses the previous twice: 2^60 instances if walked naively.
  std::string text = kHeader + "DEF L0 " + square();
  for (int i = 1; i <= 60; ++i)
    text += "DEF L" + std::to_string(i) + " Group { children [ USE L" + std::to_string(i - 1) + " USE L" + std::to_string(i - 1) + " ] }\n";
  const auto start = std::chrono::steady_clock::now();
  const std::string msg = message(text);
  EXPECT_TRUE(msg.find("expands to more than") != std::string::npos) << msg;
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(20));
}

TEST(Vrml, WriteReadRoundTripKeepsUvSeamsAndNormals) {
  Mesh m = test::cube();
  // Per-corner uvs with a seam (each face its own island) and flat per-face normals.
  for (size_t f = 0; f < m.triangles.size(); ++f) {
    const uint32_t b = uint32_t(m.uv.values.size());
    m.uv.values.push_back({float(f) / 12, 0.125f});
    m.uv.values.push_back({float(f) / 12 + 0.05f, 0.125f});
    m.uv.values.push_back({float(f) / 12, 0.3333333333f});
    m.uv.index.push_back({b, b + 1, b + 2});
  }
  for (size_t f = 0; f < m.triangles.size(); ++f) {
    const auto& t = m.triangles[f];
    m.normal.values.push_back(normalized(cross(m.positions[t[1]] - m.positions[t[0]], m.positions[t[2]] - m.positions[t[0]])));
    const uint32_t i = uint32_t(f);
    m.normal.index.push_back({i, i, i});
  }
  m.colors.assign(8, Vec4f{0.25f, 0.5f, 0.123456789f, 1.f});
  m.positions[6] = {1.f, 1.f, 1.0000001f};
  const auto dir = test::temp_dir("vrml");
  const std::string path = (dir / "cube.wrl").string();
  io::write_mesh(m, path);
  io::ReadReport r;
  const Mesh back = io::read_mesh(path, &r);
  EXPECT_EQ(back.positions, m.positions);
  EXPECT_EQ(back.triangles, m.triangles);
  EXPECT_EQ(back.uv.values.size(), m.uv.values.size());
  for (size_t f = 0; f < m.triangles.size(); ++f)
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(back.uv.at(f, c), m.uv.at(f, c));
      EXPECT_EQ(back.normal.at(f, c), m.normal.at(f, c));
    }
  EXPECT_EQ(back.colors, m.colors);
  EXPECT_EQ(r.faces_by_arity.at(3), 12u);
}

TEST(Vrml, WriteReadRoundTripKeepsSegmentsMaterialsAndTextures) {
  const auto dir = test::temp_dir("vrml-seg");
  std::filesystem::create_directories(dir / "tex");
  write_file_atomic((dir / "tex" / "wood.png").string(), "png!", 4);
  Mesh m = test::cube();
  m.materials = {{"wood", {1, 0.5f, 0.25f, 1}, 0}, {"glass", {0.2f, 0.3f, 0.4f, 0.5f}, 1}};
  m.textures.resize(2);
  m.textures[0].path = (dir / "tex" / "wood.png").string();
  m.textures[0].uri = "tex/wood.png";
  m.textures[1].data = {1, 2, 3};
  m.textures[1].mime_type = "image/png";
  m.segments = {{"top part", 0}, {"USE", 1}, {"unused", -1}, {"side", 0}};
  m.face_segment.assign(12, 0);
  for (size_t f = 6; f < 10; ++f) m.face_segment[f] = 1;
  for (size_t f = 10; f < 12; ++f) m.face_segment[f] = 3;
  const std::string path = (dir / "out" / "cube.wrl").string();
  std::filesystem::create_directories(dir / "out");
  io::WriteReport w;
  io::write_mesh(m, path, {}, &w);
  ASSERT_EQ(w.files_written.size(), 2u);
  EXPECT_EQ(w.files_written[1], (dir / "out" / "cube_texture1.png").string());
  const std::vector<char> text = read_file(path);
  EXPECT_NE(std::string(text.begin(), text.end()).find("url \"../tex/wood.png\""), std::string::npos);
  io::ReadReport r;
  const Mesh back = io::read_mesh(path, &r);
  EXPECT_TRUE(r.warnings.empty()) << r.warnings[0];
  // One shared Coordinate: vertices are not split at segment borders.
  EXPECT_EQ(back.positions, m.positions);
  EXPECT_EQ(back.triangles, m.triangles);
  ASSERT_EQ(back.segments.size(), 3u);
  EXPECT_EQ(back.segments[0].name, "top_part");
  EXPECT_EQ(back.segments[1].name, "_USE");  // a keyword is not a usable DEF name
  EXPECT_EQ(back.segments[2].name, "side");
  ASSERT_EQ(back.materials.size(), 2u);  // "side" shares "wood" through DEF/USE
  EXPECT_EQ(back.materials[0].name, "wood");
  EXPECT_EQ(back.materials[1].name, "glass");
  EXPECT_EQ(back.segments[2].material, 0);
  EXPECT_EQ(back.materials[0].base_color, m.materials[0].base_color);
  EXPECT_FLOAT_EQ(back.materials[1].base_color.w, 0.5f);
  ASSERT_EQ(back.textures.size(), 2u);
  EXPECT_EQ(std::filesystem::canonical(back.textures[0].path), std::filesystem::canonical(m.textures[0].path));
  EXPECT_EQ(back.textures[1].uri, "cube_texture1.png");
  for (size_t f = 0; f < 12; ++f) EXPECT_EQ(back.face_segment[f], f < 6 ? 0 : f < 10 ? 1 : 2);
}

TEST(Vrml, SampleFile) {
  const std::string path = std::string(TEXFORGE_SOURCE_DIR) + "/tests/data/two_shapes.wrl";
  io::ReadReport r;
  const Mesh m = io::read_mesh(path, &r);
  EXPECT_TRUE(r.warnings.empty()) << r.warnings[0];
  ASSERT_EQ(m.segments.size(), 3u);
  EXPECT_EQ(m.segments[0].name, "Slab");
  EXPECT_EQ(m.segments[1].name, "shape 2");
  EXPECT_EQ(m.segments[2].name, "Slab");
  EXPECT_EQ(m.triangles.size(), 12u + 4 + 12);
  EXPECT_EQ(r.faces_by_arity.at(4), 12u);
  EXPECT_EQ(r.faces_by_arity.at(6), 1u);
  ASSERT_EQ(m.materials.size(), 1u);
  EXPECT_EQ(m.materials[0].name, "Wood");
  ASSERT_EQ(m.textures.size(), 1u);
  EXPECT_TRUE(std::filesystem::exists(m.textures[0].path));
  EXPECT_EQ(m.colors.size(), m.positions.size());
}

// Issue 17: an own index list must have coordIndex's faces (the same -1 positions). Here its
// first face runs on into the second (no -1 after 3 corners): the attribute is dropped with a
// warning instead of being read as if the faces lined up.
TEST(Vrml, IndexListsThatDoNotLineUpWithTheFacesAreDropped) {
  const std::string two = "Shape { geometry IndexedFaceSet { coord Coordinate { point [0 0 0, 1 0 0, 1 1 0, 0 1 0] } "
                          "coordIndex [0 1 2 -1 0 2 3 -1] texCoord TextureCoordinate { point [0 0, 1 0, 1 1, 0 1] } ";
  io::ReadReport r;
  const Mesh m = read_wrl(kHeader + two + "texCoordIndex [0 1 2 0 0 2 3 -1] } }\n", &r);
  EXPECT_TRUE(m.uv.empty());
  EXPECT_TRUE(has_warning(r, "texCoordIndex does not match the faces of coordIndex")) << (r.warnings.empty() ? "" : r.warnings[0]);
  io::ReadReport ok;
  const Mesh good = read_wrl(kHeader + two + "texCoordIndex [0 1 2 -1 0 2 3] } }\n", &ok);  // trailing -1 optional
  ASSERT_FALSE(good.uv.empty());
  EXPECT_EQ(good.uv.values[good.uv.index[1][2]], (Vec2f{0, 1}));
}

}  // namespace
}  // namespace texforge

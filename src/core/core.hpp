// texforge core: plain data types (Mesh, Image, Camera), errors, progress and file helpers,
// smooth normals and MikkTSpace tangents.
// The umbrella header of the module; each part is also includable on its own.
#pragma once

#include "core/camera.hpp"
#include "core/error.hpp"
#include "core/file.hpp"
#include "core/image.hpp"
#include "core/math.hpp"
#include "core/mesh.hpp"
#include "core/progress.hpp"
#include "core/tangents.hpp"

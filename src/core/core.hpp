// texforge core: plain data types (Mesh, Image, Camera), errors, progress and file helpers.
// The umbrella header of the module; each part is also includable on its own.
#pragma once

#include "core/camera.hpp"
#include "core/error.hpp"
#include "core/file.hpp"
#include "core/image.hpp"
#include "core/math.hpp"
#include "core/mesh.hpp"
#include "core/progress.hpp"

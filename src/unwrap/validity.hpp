// Is a flattened chart usable? Exact checks that the map is injective and keeps the winding, and
// the chart's stretch. Internal to unwrap/.
#pragma once

#include "unwrap/chart.hpp"
#include "unwrap/flatten.hpp"

namespace texforge::unwrap_impl {

struct ChartCheck {
  uint32_t flipped = 0;             // triangles with clockwise or zero signed UV area (exact)
  bool boundary_crosses = false;    // two boundary edges of the chart touch (exact)
  bool wrapped = false;             // UV angles around a vertex sum to more than 2*pi
  bool finite = true;               // every UV is finite
  bool injective() const { return finite && flipped == 0 && !boundary_crosses && !wrapped; }
};

// A map from a disk with every triangle counter-clockwise, interior angle sums of 2*pi, boundary
// angle sums below 2*pi and a simple boundary polygon is an embedding; these are the checks.
ChartCheck check_chart(const DiskChart& chart, const UV& uv);

// Sander et al. L2 stretch of the map after scaling the UV area to the 3D area; +inf for a map
// with zero or non-finite area, or a UV vector of the wrong size (a method that failed).
double l2_stretch(const DiskChart& chart, const UV& uv);

// RMS over the chart's corners of (UV angle - 3D angle), in degrees.
double angle_rms_deg(const DiskChart& chart, const UV& uv);

// Scales uv about the origin so that its total (absolute) area equals the chart's 3D area.
void normalize_area(const DiskChart& chart, UV& uv);

}  // namespace texforge::unwrap_impl

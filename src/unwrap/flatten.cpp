// Method names and the dispatch from FlattenOptions to one method function.
#include "unwrap/flatten.hpp"

#include <array>
#include <utility>

#include "core/error.hpp"

namespace texforge {
namespace {

constexpr std::array<std::pair<FlattenMethod, std::string_view>, 14> kNames{{
    {FlattenMethod::abf, "abf"},
    {FlattenMethod::linear_abf, "linear-abf"},
    {FlattenMethod::lscm, "lscm"},
    {FlattenMethod::dcp, "dcp"},
    {FlattenMethod::authalic, "authalic"},
    {FlattenMethod::harmonic, "harmonic"},
    {FlattenMethod::tutte, "tutte"},
    {FlattenMethod::floater, "floater"},
    {FlattenMethod::mean_value, "mean-value"},
    {FlattenMethod::stretch, "stretch"},
    {FlattenMethod::arap, "arap"},
    {FlattenMethod::slim, "slim"},
    {FlattenMethod::planar, "planar"},
    {FlattenMethod::perspective, "perspective"},
}};

}  // namespace

std::optional<FlattenMethod> parse_flatten_method(std::string_view name) {
  for (const auto& [m, n] : kNames)
    if (n == name) return m;
  return std::nullopt;
}

std::string_view flatten_method_name(FlattenMethod m) {
  for (const auto& [mm, n] : kNames)
    if (mm == m) return n;
  return "?";
}

std::vector<std::string_view> flatten_method_names() {
  std::vector<std::string_view> out;
  for (const auto& [m, n] : kNames) out.push_back(n);
  return out;
}

namespace unwrap_impl {

UV flatten(const DiskChart& chart, const FlattenOptions& o) {
  switch (o.method) {
    case FlattenMethod::abf: return abf(chart, o.iterations);
    case FlattenMethod::linear_abf: return linear_abf(chart);
    case FlattenMethod::lscm: return lscm(chart);
    case FlattenMethod::dcp: return dcp(chart);
    case FlattenMethod::authalic: return authalic(chart);
    case FlattenMethod::harmonic: return fixed_boundary(chart, BoundaryWeights::cotangent);
    case FlattenMethod::tutte: return fixed_boundary(chart, BoundaryWeights::uniform);
    case FlattenMethod::floater: return fixed_boundary(chart, BoundaryWeights::floater);
    case FlattenMethod::mean_value: return fixed_boundary(chart, BoundaryWeights::mean_value);
    case FlattenMethod::stretch: return stretch_minimizing(chart, o.iterations);
    case FlattenMethod::arap: return arap(chart, o.iterations);
    case FlattenMethod::slim: return slim(chart, o.iterations);
    case FlattenMethod::planar: return planar(chart, o.axis);
    case FlattenMethod::perspective: return perspective(chart, o.eye);
    default: break;
  }
  throw Error("flattening method '" + std::string(flatten_method_name(o.method)) + "' is not available yet");
}

}  // namespace unwrap_impl
}  // namespace texforge

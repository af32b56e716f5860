// Method names of weather/ (parse / print), one table per enum.
#include <array>
#include <utility>

#include "weather/weather.hpp"

namespace texforge {
namespace {

constexpr std::array<std::pair<std::string_view, IntrinsicMethod>, 2> kIntrinsic{{
    {"appgen", IntrinsicMethod::appgen},
    {"retinex", IntrinsicMethod::retinex},
}};
constexpr std::array<std::pair<std::string_view, SfsMethod>, 2> kSfs{{
    {"tsai-shah", SfsMethod::tsai_shah},
    {"multiscale", SfsMethod::multiscale},
}};

template <typename E, size_t N>
std::optional<E> parse(const std::array<std::pair<std::string_view, E>, N>& table, std::string_view name) {
  for (const auto& [n, e] : table)
    if (n == name) return e;
  return std::nullopt;
}
template <typename E, size_t N>
std::string_view name_of(const std::array<std::pair<std::string_view, E>, N>& table, E e) {
  for (const auto& [n, v] : table)
    if (v == e) return n;
  return "?";
}

}  // namespace

std::optional<IntrinsicMethod> parse_intrinsic_method(std::string_view name) { return parse(kIntrinsic, name); }
std::string_view intrinsic_method_name(IntrinsicMethod method) { return name_of(kIntrinsic, method); }
std::optional<SfsMethod> parse_sfs_method(std::string_view name) { return parse(kSfs, name); }
std::string_view sfs_method_name(SfsMethod method) { return name_of(kSfs, method); }

}  // namespace texforge

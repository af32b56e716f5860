#include "io/text.hpp"

#include <cstring>

namespace texforge::io::detail {

const void* LineCursor::memchr_(const char* p, const char* end) { return std::memchr(p, '\n', size_t(end - p)); }

}  // namespace texforge::io::detail

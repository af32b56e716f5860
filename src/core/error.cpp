#include "core/error.hpp"

namespace texforge {
namespace {

std::string format(const std::string& file, Error::Where where, uint64_t position, const std::string& message) {
  std::string out;
  if (!file.empty()) {
    out += file;
    if (where == Error::Where::line) out.append(":").append(std::to_string(position));
    if (where == Error::Where::byte) out.append(": byte ").append(std::to_string(position));
    out.append(": ");
  }
  out += message;
  return out;
}

}  // namespace

Error::Error(std::string file, Where where, uint64_t position, std::string message)
    : std::runtime_error(format(file, where, position, message)),
      file_(std::move(file)),
      message_(std::move(message)),
      where_(where),
      position_(position) {}

Error::Error(std::string message) : Error({}, Where::none, 0, std::move(message)) {}
Error::Error(std::string file, std::string message) : Error(std::move(file), Where::none, 0, std::move(message)) {}
Error Error::at_line(std::string file, uint64_t line, std::string message) {
  return Error(std::move(file), Where::line, line, std::move(message));
}
Error Error::at_byte(std::string file, uint64_t offset, std::string message) {
  return Error(std::move(file), Where::byte, offset, std::move(message));
}

}  // namespace texforge

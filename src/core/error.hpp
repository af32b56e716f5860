// texforge::Error: the one exception type library code throws.
// It carries where the problem is (file, and a line or byte offset when known), so the CLI can
// print `texforge: error: FILE:LINE: what is wrong` without parsing strings.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace texforge {

class Error : public std::runtime_error {
 public:
  enum class Where { none, line, byte };

  explicit Error(std::string message);
  Error(std::string file, std::string message);
  static Error at_line(std::string file, uint64_t line, std::string message);
  static Error at_byte(std::string file, uint64_t offset, std::string message);

  const std::string& file() const { return file_; }
  const std::string& message() const { return message_; }
  Where where() const { return where_; }
  uint64_t position() const { return position_; }

 private:
  Error(std::string file, Where where, uint64_t position, std::string message);
  std::string file_;
  std::string message_;
  Where where_ = Where::none;
  uint64_t position_ = 0;
};

}  // namespace texforge

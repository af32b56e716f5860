// File helpers with texforge's guarantees: reads fail with a message naming the file, writes are
// atomic (a temporary file in the same folder, renamed into place only when complete), so a failed
// command never leaves a half-written output behind.
#pragma once

#include <functional>
#include <iosfwd>
#include <string>
#include <string_view>
#include <vector>

namespace texforge {

// Whole file into memory. Throws texforge::Error if it cannot be opened or read.
std::vector<char> read_file(const std::string& path);

// A read-only view of a whole file, memory-mapped when it is a regular file (no copy, no
// zero-fill: the mesh readers' large inputs go straight from the page cache to the parser),
// read into memory otherwise. Throws texforge::Error like read_file.
class MappedFile {
 public:
  explicit MappedFile(const std::string& path);
  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  std::string_view view() const { return {data_, size_}; }
  // Drops the mapped pages from this process's memory (they are re-read from the file on any
  // later access, so the view stays valid). No effect when the file was not mapped.
  void release_pages() const;

 private:
  const char* data_ = nullptr;
  size_t size_ = 0;
  bool mapped_ = false;
  std::vector<char> fallback_;
};

// Calls `write` on a stream to a temporary file next to `path`, then renames it to `path`.
// If `write` throws or the stream fails, the temporary is removed and the error propagates.
void write_file_atomic(const std::string& path, const std::function<void(std::ostream&)>& write);

// Same for raw bytes.
void write_file_atomic(const std::string& path, const void* data, size_t size);

// Lower-case extension without the dot ("obj" for "a/B.OBJ"), empty if none.
std::string extension_of(const std::string& path);

}  // namespace texforge

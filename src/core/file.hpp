// File helpers with texforge's guarantees: reads fail with a message naming the file, writes are
// atomic (a temporary file in the same folder, renamed into place only when complete), so a failed
// command never leaves a half-written output behind.
#pragma once

#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

namespace texforge {

// Whole file into memory. Throws texforge::Error if it cannot be opened or read.
std::vector<char> read_file(const std::string& path);

// Calls `write` on a stream to a temporary file next to `path`, then renames it to `path`.
// If `write` throws or the stream fails, the temporary is removed and the error propagates.
void write_file_atomic(const std::string& path, const std::function<void(std::ostream&)>& write);

// Same for raw bytes.
void write_file_atomic(const std::string& path, const void* data, size_t size);

// Lower-case extension without the dot ("obj" for "a/B.OBJ"), empty if none.
std::string extension_of(const std::string& path);

}  // namespace texforge

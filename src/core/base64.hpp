// Base64 (RFC 4648, standard alphabet): data URIs in glTF files and the file:// data scripts of
// the web export.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace texforge {

// Padded base64 of `bytes`.
std::string encode_base64(std::string_view bytes);

// Strict decoding: the alphabet only, optional '=' padding at the end only; false on anything
// else (`out` then holds no meaningful data).
bool decode_base64(std::string_view in, std::vector<uint8_t>& out);

}  // namespace texforge

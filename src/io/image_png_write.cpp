// PNG writing without libpng: the rows are cut into strips of ~256 KB that are filtered and
// deflated in parallel (TBB), each strip a raw deflate stream ended by a sync flush (an empty
// stored block, byte-aligned) so that the strips concatenate into one valid zlib stream; the
// stream's Adler-32 is the strips' combined with adler32_combine (the technique of pigz). Every
// row is Paeth-filtered: on baked maps that is as small as choosing per row among the five filters
// by the smallest sum of absolute bytes (libpng's heuristic; bunny normal map 2048^2: 2,131,293
// bytes against 2,130,684, and 2,132,715 from libpng itself; its coverage mask 57,732 against
// 59,540; Up alone 2,468,936) at a fraction of the cost. Compression: zlib with Z_RLE at level 6,
// libpng's settings before (with Z_RLE the level only has to be non-zero: zlib's run-length
// matcher ignores it). perf on a whole bunny 2048 bake: libpng's filters 7.7% + zlib 6.6% of the
// process on one thread became Paeth 0.4% + zlib 3.9% on every core.
#include <tbb/parallel_for.h>
#include <zlib.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>

#include "core/error.hpp"
#include "io/image_codecs.hpp"

namespace texforge::io::detail {

namespace png_write {

// Paeth-filters `cur` (n bytes, `bpp` bytes per pixel) against `prev` (the row above, zeros for
// the first row) into out[0] = 4 (the filter type), out[1..n]. Branch-free: the loop vectorizes.
void paeth_row(const uint8_t* __restrict prev, const uint8_t* __restrict cur, size_t n, size_t bpp,
               uint8_t* __restrict out) {
  out[0] = 4;
  ++out;
  const size_t head = std::min(bpp, n);
  for (size_t i = 0; i < head; ++i) out[i] = uint8_t(cur[i] - prev[i]);  // a = c = 0: the predictor is b
  for (size_t i = head; i < n; ++i) {
    const int16_t a = cur[i - bpp], b = prev[i], c = prev[i - bpp];
    const int16_t pa = int16_t(std::abs(b - c)), pb = int16_t(std::abs(a - c)), pc = int16_t(std::abs(a + b - 2 * c));
    const int16_t t = pb <= pc ? b : c;
    const int16_t pred = (pa <= pb) & (pa <= pc) ? a : t;
    out[i] = uint8_t(cur[i] - pred);
  }
}

struct Strip {
  std::vector<uint8_t> deflated;
  uLong adler = 1;
  size_t raw = 0;
  bool ok = false;
};

void put32(std::vector<uint8_t>& out, uint32_t v) {
  const uint8_t b[4] = {uint8_t(v >> 24), uint8_t(v >> 16), uint8_t(v >> 8), uint8_t(v)};
  out.insert(out.end(), b, b + 4);
}

void put_chunk(std::vector<uint8_t>& out, const char type[4], const uint8_t* data, size_t n) {
  put32(out, uint32_t(n));
  const size_t at = out.size();
  out.insert(out.end(), type, type + 4);
  if (n) out.insert(out.end(), data, data + n);
  put32(out, uint32_t(crc32(0L, out.data() + at, uInt(n + 4))));
}

}  // namespace png_write

std::vector<uint8_t> encode_png(const Image& img, size_t strip_bytes) {
  using namespace png_write;
  const int ch = stored_channels(img.channels, true);
  const bool wide = img.type == PixelType::u16;
  const size_t bpp = size_t(ch) * (wide ? 2 : 1);
  const size_t n = size_t(img.width) * bpp;  // bytes per row, without the filter byte
  const int H = img.height;
  const int rows_per_strip = int(std::clamp<size_t>(strip_bytes / (n + 1), 1, size_t(H)));
  const int strips = (H + rows_per_strip - 1) / rows_per_strip;
  std::vector<Strip> out(static_cast<size_t>(strips));

  // One row as the file stores it: the stored channel layout, 16-bit big-endian.
  auto stored_row = [&](int y, uint8_t* dst) {
    convert_row(img, y, ch, dst);
    if (wide)
      for (size_t i = 0; i + 1 < n; i += 2) std::swap(dst[i], dst[i + 1]);
  };
  tbb::parallel_for(0, strips, [&](int s) {
    Strip& st = out[size_t(s)];
    const int y0 = s * rows_per_strip, y1 = std::min(H, y0 + rows_per_strip);
    std::vector<uint8_t> rows(2 * n, 0), raw(size_t(y1 - y0) * (n + 1));
    uint8_t* prev = rows.data();
    uint8_t* cur = rows.data() + n;
    if (y0 > 0) stored_row(y0 - 1, prev);
    for (int y = y0; y < y1; ++y) {
      stored_row(y, cur);
      paeth_row(prev, cur, n, bpp, raw.data() + size_t(y - y0) * (n + 1));
      std::swap(prev, cur);
    }
    st.raw = raw.size();
    st.adler = adler32(adler32(0L, nullptr, 0), raw.data(), uInt(raw.size()));
    z_stream z{};
    if (deflateInit2(&z, 6, Z_DEFLATED, -15, 8, Z_RLE) != Z_OK) return;
    st.deflated.resize(deflateBound(&z, uLong(raw.size())) + 64);
    z.next_in = raw.data();
    z.avail_in = uInt(raw.size());
    z.next_out = st.deflated.data();
    z.avail_out = uInt(st.deflated.size());
    const int rc = deflate(&z, s + 1 == strips ? Z_FINISH : Z_SYNC_FLUSH);
    st.ok = (s + 1 == strips ? rc == Z_STREAM_END : rc == Z_OK) && z.avail_in == 0;
    st.deflated.resize(st.deflated.size() - z.avail_out);
    deflateEnd(&z);
  });

  // The zlib stream: header, the strips, the combined Adler-32 (big-endian).
  std::vector<uint8_t> idat = {0x78, 0x9c};
  size_t total = 2 + 4;
  for (const Strip& st : out) {
    if (!st.ok) throw Error("cannot encode PNG: deflate failed");
    total += st.deflated.size();
  }
  idat.reserve(total);
  uLong adler = adler32(0L, nullptr, 0);
  for (Strip& st : out) {
    idat.insert(idat.end(), st.deflated.begin(), st.deflated.end());
    adler = adler32_combine(adler, st.adler, z_off_t(st.raw));
    std::vector<uint8_t>().swap(st.deflated);
  }
  put32(idat, uint32_t(adler));

  static const uint8_t color_type[] = {0, 0, 4, 2, 6};  // by channel count: grey, grey+alpha, RGB, RGBA
  std::vector<uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  png.reserve(idat.size() + 64);
  std::vector<uint8_t> ihdr;
  put32(ihdr, uint32_t(img.width));
  put32(ihdr, uint32_t(H));
  ihdr.insert(ihdr.end(), {uint8_t(wide ? 16 : 8), color_type[ch], 0, 0, 0});
  put_chunk(png, "IHDR", ihdr.data(), ihdr.size());
  for (size_t at = 0; at < idat.size(); at += size_t(1) << 30)  // chunks stay far below 2^31 bytes
    put_chunk(png, "IDAT", idat.data() + at, std::min(idat.size() - at, size_t(1) << 30));
  put_chunk(png, "IEND", nullptr, 0);
  return png;
}

}  // namespace texforge::io::detail

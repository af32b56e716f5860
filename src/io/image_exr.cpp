// OpenEXR through its C++ library, from and to memory. Read: channels R,G,B(,A) or Y(,A), or a
// single channel of any name, any pixel type, converted to float; the data window becomes the
// image. Write: 32-bit float channels Y, RGB or RGBA, ZIP compression (lossless).
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfIO.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>

#include <algorithm>
#include <cstring>
#include <exception>
#include <stdexcept>

#include "core/error.hpp"
#include "io/image_codecs.hpp"

namespace texforge::io::detail {
namespace {

class MemoryIn : public Imf::IStream {
 public:
  MemoryIn(const std::vector<uint8_t>& b) : Imf::IStream("memory"), b_(b) {}
  bool read(char c[], int n) override {
    if (n < 0 || size_t(n) > b_.size() - std::min(at_, b_.size())) throw std::runtime_error("truncated OpenEXR file");
    std::memcpy(c, b_.data() + at_, size_t(n));
    at_ += size_t(n);
    return at_ < b_.size();
  }
  uint64_t tellg() override { return at_; }
  void seekg(uint64_t pos) override { at_ = size_t(pos); }

 private:
  const std::vector<uint8_t>& b_;
  size_t at_ = 0;
};

class MemoryOut : public Imf::OStream {
 public:
  MemoryOut() : Imf::OStream("memory") {}
  void write(const char c[], int n) override {
    if (at_ + size_t(n) > bytes.size()) bytes.resize(at_ + size_t(n));
    std::memcpy(bytes.data() + at_, c, size_t(n));
    at_ += size_t(n);
  }
  uint64_t tellp() override { return at_; }
  void seekp(uint64_t pos) override { at_ = size_t(pos); }
  std::vector<uint8_t> bytes;

 private:
  size_t at_ = 0;
};

}  // namespace

Image decode_exr(const std::vector<uint8_t>& bytes, const std::string& name) {
  try {
    MemoryIn in(bytes);
    Imf::InputFile file(in);
    const Imath::Box2i dw = file.header().dataWindow();
    const int64_t w = int64_t(dw.max.x) - dw.min.x + 1, h = int64_t(dw.max.y) - dw.min.y + 1;
    if (w <= 0 || h <= 0 || w * h > (int64_t(1) << 28)) throw Error(name, "cannot decode image: bad OpenEXR data window");
    const Imf::ChannelList& list = file.header().channels();
    std::vector<std::string> names;
    if (list.findChannel("R") && list.findChannel("G") && list.findChannel("B")) names = {"R", "G", "B"};
    else if (list.findChannel("Y")) names = {"Y"};
    else if (list.begin() != list.end()) names = {list.begin().name()};
    else throw Error(name, "cannot decode image: OpenEXR file has no channels");
    if (list.findChannel("A")) names.push_back("A");
    const int ch = int(names.size());
    Image img = make_image(int(w), int(h), ch, PixelType::f32, ColorSpace::linear);
    Imf::FrameBuffer fb;
    const size_t xs = sizeof(float) * size_t(ch), ys = xs * size_t(w);
    for (int c = 0; c < ch; ++c) {
      char* base = reinterpret_cast<char*>(img.data.data()) + sizeof(float) * size_t(c);
      fb.insert(names[size_t(c)], Imf::Slice::Make(Imf::FLOAT, base, dw, xs, ys));
    }
    file.setFrameBuffer(fb);
    file.readPixels(dw.min.y, dw.max.y);
    return img;
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    std::string msg = e.what();
    std::replace(msg.begin(), msg.end(), '\n', ' ');
    throw Error(name, "cannot decode image: " + msg);
  }
}

std::vector<uint8_t> encode_exr(const Image& img) {
  const int ch = stored_channels(img.channels, true);
  static const char* rgba[] = {"R", "G", "B", "A"};
  try {
    Imf::Header header(img.width, img.height);
    header.compression() = Imf::ZIP_COMPRESSION;
    for (int c = 0; c < ch; ++c) header.channels().insert(ch == 1 ? "Y" : rgba[c], Imf::Channel(Imf::FLOAT));
    std::vector<uint8_t> pixels(size_t(img.width) * size_t(img.height) * size_t(ch) * sizeof(float));
    const size_t row = size_t(img.width) * size_t(ch) * sizeof(float);
    for (int y = 0; y < img.height; ++y) convert_row(img, y, ch, pixels.data() + row * size_t(y));
    Imf::FrameBuffer fb;
    for (int c = 0; c < ch; ++c) {
      fb.insert(ch == 1 ? "Y" : rgba[c], Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(pixels.data()) + sizeof(float) * size_t(c),
                                                     sizeof(float) * size_t(ch), row));
    }
    MemoryOut out;
    {
      Imf::OutputFile file(out, header);
      file.setFrameBuffer(fb);
      file.writePixels(img.height);
    }
    return std::move(out.bytes);
  } catch (const std::exception& e) {
    throw Error(std::string("cannot encode OpenEXR: ") + e.what());
  }
}

}  // namespace texforge::io::detail

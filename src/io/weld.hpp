// Internal: exact welding of float tuples (STL positions, PLY per-corner texcoords).
// Two tuples are the same key when their float bit patterns are equal, except that -0.0 and 0.0
// are one key. An open-addressing table (linear probing, power-of-two capacity, load <= 1/2)
// maps each key to a dense id in first-seen order; it stores the key bits in the slot so a probe
// touches one cache line, which is what makes it several times faster than std::unordered_map.
#pragma once

#include <array>
#include <cstdint>
#include <cstring>
#include <vector>

namespace texforge::io::detail {

template <int N>
class ExactWelder {
 public:
  static constexpr uint32_t kEmpty = 0xffffffffu;

  // `expected` distinct keys avoid rehashing; more are fine (the table grows).
  explicit ExactWelder(size_t expected) { resize_table(capacity_for(expected)); }

  // Returns the id of `v` (N floats); `inserted` tells whether it is new (id == previous size()).
  uint32_t insert(const float* v, bool& inserted) {
    Slot key;
    for (int k = 0; k < N; ++k) {
      uint32_t b;
      std::memcpy(&b, v + k, 4);
      key.bits[k] = b == 0x80000000u ? 0u : b;  // -0.0 == 0.0
    }
    size_t i = hash(key.bits) & mask_;
    for (;;) {
      Slot& s = slots_[i];
      if (s.id == kEmpty) {
        if ((size_ + 1) * 2 > slots_.size()) {
          grow();
          return insert(v, inserted);
        }
        key.id = size_++;
        s = key;
        inserted = true;
        return key.id;
      }
      if (s.bits == key.bits) {
        inserted = false;
        return s.id;
      }
      i = (i + 1) & mask_;
    }
  }
  uint32_t size() const { return size_; }

 private:
  struct Slot {
    std::array<uint32_t, N> bits{};
    uint32_t id = kEmpty;
  };

  static size_t capacity_for(size_t n) {
    size_t c = 64;
    while (c < n * 2 + 2) c *= 2;
    return c;
  }
  static uint64_t hash(const std::array<uint32_t, N>& b) {
    uint64_t h = 0x9e3779b97f4a7c15ull;
    for (int k = 0; k < N; ++k) {
      h ^= b[k];
      h *= 0xff51afd7ed558ccdull;
      h ^= h >> 32;
    }
    return h;
  }
  void resize_table(size_t cap) {
    slots_.assign(cap, Slot{});
    mask_ = cap - 1;
  }
  void grow() {
    std::vector<Slot> old = std::move(slots_);
    resize_table(old.size() * 2);
    for (const Slot& s : old) {
      if (s.id == kEmpty) continue;
      size_t i = hash(s.bits) & mask_;
      while (slots_[i].id != kEmpty) i = (i + 1) & mask_;
      slots_[i] = s;
    }
  }

  std::vector<Slot> slots_;
  size_t mask_ = 0;
  uint32_t size_ = 0;
};

}  // namespace texforge::io::detail

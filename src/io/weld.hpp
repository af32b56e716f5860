// Internal: exact welding of float tuples (STL positions, PLY per-corner texcoords).
// Two values are the same key when their float bit patterns are equal, except that -0.0 and 0.0
// are one key. Distinct values get dense ids in first-seen order and are kept in that order.
//
// Why it is fast (STL welding is most of an STL read): the open-addressing table (linear probing,
// power-of-two capacity, load <= 1/2) holds only 4-byte ids, so it is small enough to stay in
// cache; the key is compared against the value array, where a repeated vertex is almost always
// a recent one (meshes list neighbouring triangles close together) and new ones are appended.
// The hash is two independent multiplies. std::unordered_map is several times slower.
#pragma once

#include <cstdint>
#include <cstring>
#include <vector>

namespace texforge::io::detail {

// T is a plain struct of N floats (Vec2f, Vec3f).
template <typename T>
class ExactWelder {
  static constexpr int N = int(sizeof(T) / 4);
  static_assert(N >= 1 && N <= 4 && sizeof(T) == 4 * N);

 public:
  static constexpr uint32_t kEmpty = 0xffffffffu;

  // `expected` distinct values avoid rehashing; more are fine (the table grows).
  explicit ExactWelder(size_t expected) {
    values_.reserve(expected);
    resize_table(capacity_for(expected));
  }

  // The id of `v`; `inserted` tells whether it is new.
  uint32_t insert(const T& v, bool& inserted) {
    const Key key = make_key(v);
    const uint64_t h = hash(key);
    const auto tag = uint32_t(h);  // low bits: the slot comes from the high ones
    size_t i = size_t(h >> shift_);
    for (;;) {
      const Entry e = table_[i];
      if (e.id == kEmpty) break;
      // The tag rejects almost every other key without touching values_ (a cache miss).
      if (e.tag == tag && make_key(values_[e.id]) == key) {
        inserted = false;
        return e.id;
      }
      i = (i + 1) & mask_;
    }
    if ((values_.size() + 1) * 2 > table_.size()) {
      grow();
      i = size_t(h >> shift_);
      while (table_[i].id != kEmpty) i = (i + 1) & mask_;
    }
    const auto id = uint32_t(values_.size());
    table_[i] = {id, tag};
    values_.push_back(v);
    inserted = true;
    return id;
  }
  uint32_t insert(const T& v) {
    bool inserted;
    return insert(v, inserted);
  }

  // Hint that `v` will be looked up soon: callers go a few values ahead, so the table's cache
  // misses overlap instead of stalling one after another.
  void prefetch(const T& v) const { __builtin_prefetch(&table_[size_t(hash(make_key(v)) >> shift_)]); }

  size_t size() const { return values_.size(); }
  // The distinct values, in id order (each as first seen).
  std::vector<T> take_values() { return std::move(values_); }

 private:
  struct Key {
    uint32_t b[N];
    bool operator==(const Key& o) const {
      bool eq = true;
      for (int k = 0; k < N; ++k) eq &= b[k] == o.b[k];
      return eq;
    }
  };

  static Key make_key(const T& v) {
    Key key;
    std::memcpy(key.b, &v, sizeof(T));
    for (int k = 0; k < N; ++k)
      if (key.b[k] == 0x80000000u) key.b[k] = 0;  // -0.0 == 0.0
    return key;
  }
  static uint64_t hash(const Key& key) {
    // Multiplicative hashing: independent multiplies; the well-mixed high bits pick the slot.
    uint64_t h = 0;
    constexpr uint64_t mul[4] = {0x9e3779b97f4a7c15ull, 0xc2b2ae3d27d4eb4full, 0x165667b19e3779f9ull,
                                 0xd6e8feb86659fd93ull};
    for (int k = 0; k < N; ++k) h += (uint64_t(key.b[k]) + 0x5851f42dull * k) * mul[k];
    h ^= h >> 31;
    return h * 0x9e3779b97f4a7c15ull;
  }
  static size_t capacity_for(size_t n) {
    size_t c = 64;
    while (c < n * 2 + 2) c *= 2;
    return c;
  }
  void resize_table(size_t cap) {
    table_.assign(cap, Entry{});
    mask_ = cap - 1;
    shift_ = 64;
    for (size_t c = cap; c > 1; c >>= 1) --shift_;
  }
  void grow() {
    resize_table(table_.size() * 2);
    for (uint32_t id = 0; id < values_.size(); ++id) {
      const uint64_t h = hash(make_key(values_[id]));
      size_t i = size_t(h >> shift_);
      while (table_[i].id != kEmpty) i = (i + 1) & mask_;
      table_[i] = {id, uint32_t(h)};
    }
  }

  std::vector<T> values_;
  struct Entry {
    uint32_t id = kEmpty;
    uint32_t tag = 0;
  };
  std::vector<Entry> table_;
  size_t mask_ = 0;
  int shift_ = 64;
};

}  // namespace texforge::io::detail

#pragma once

// The one hash of semform: in-memory cache keys, change detection and
// determinism checks (never stored, never compared across builds).

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <string_view>

namespace semform::nurbs {

/// Folds a word into `h` (boost::hash_combine's step, widened to 64 bits):
/// order-dependent and cheap, for signatures built in hot loops.
inline void hashCombine(std::uint64_t& h, std::uint64_t w) {
  h ^= w + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
}

/// A hash over words, numbers and text: hashCombine then a multiply–xorshift
/// (MurmurHash3's finalising step) per word, so that nearby inputs (a B-rep
/// with one coordinate changed, a label grid with one voxel changed) spread.
/// Word by word: hashing every double of a B-rep is a few per cent of an edit
/// at most, where byte-wise FNV was more.
class Hasher {
public:
  Hasher& word(std::uint64_t w) {
    hashCombine(h_, w);
    h_ *= 0xff51afd7ed558ccdull;
    h_ ^= h_ >> 33;
    return *this;
  }
  /// The double's bits (so -0.0 and 0.0 differ, as do NaN payloads).
  Hasher& number(double x) {
    std::uint64_t w;
    std::memcpy(&w, &x, sizeof w);
    return word(w);
  }
  /// The text's length, then its bytes eight at a time.
  Hasher& text(std::string_view s) {
    word(s.size());
    for (std::size_t i = 0; i < s.size(); i += 8) {
      std::uint64_t w = 0;
      std::memcpy(&w, s.data() + i, std::min<std::size_t>(8, s.size() - i));
      word(w);
    }
    return *this;
  }
  std::uint64_t value() const { return h_; }

private:
  std::uint64_t h_ = 0x9e3779b97f4a7c15ull;
};

} // namespace semform::nurbs

#pragma once

// Internal: union-find shared by the cells sources (no OpenVDB).

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <vector>

namespace semform::cells {

/// Union-find with path halving; the smaller index wins, so each root is
/// its component's smallest element whatever the order of unions.
struct UnionFind {
  std::vector<std::uint32_t> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
  std::uint32_t find(std::uint32_t x) {
    while (parent[x] != x)
      x = parent[x] = parent[parent[x]];
    return x;
  }
  void unite(std::uint32_t a, std::uint32_t b) {
    a = find(a), b = find(b);
    if (a != b)
      parent[std::max(a, b)] = std::min(a, b);
  }
};

} // namespace semform::cells

// Linked into an executable together with jemalloc (CMake: semform_use_jemalloc).
// jemalloc reads its options from this symbol.
//
// - thp:never: no transparent huge pages. A fresh 2 MiB page is zeroed
//   whole at its first touch, however little of it a run then uses; on
//   this project's 2-core VM that zeroing was a third of a 100-rod
//   `semform cells` from nothing (0.85 s with huge pages, 0.55 s without,
//   docs/benchmarks.md). An earlier measurement had favoured them.
// - dirty_decay_ms / muzzy_decay_ms 30 s (jemalloc: 10 s and 0): a run's
//   phases free and allocate the same hundreds of MB again and again; pages
//   kept for reuse are not returned and faulted (zeroed) in anew.
extern "C" {
extern const char* malloc_conf;
const char* malloc_conf = "thp:never,dirty_decay_ms:30000,muzzy_decay_ms:30000";
}

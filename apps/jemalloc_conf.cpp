// Linked into an executable together with jemalloc (CMake: semform_use_jemalloc).
// jemalloc reads its options from this symbol: back large arrays with
// transparent huge pages (one page fault per 2 MiB instead of per 4 KiB).
extern "C" {
extern const char* malloc_conf;
const char* malloc_conf = "thp:always,metadata_thp:auto";
}

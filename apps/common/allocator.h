// The C library's allocator as the glvl tools set it, before any work.
#pragma once

namespace glvl::apps {

// glibc's malloc, for image work: blocks up to 32 MiB come from the heap rather than from mmap
// (M_MMAP_THRESHOLD), and up to 256 MiB freed at its top is kept for the next ones
// (M_TRIM_THRESHOLD; M_TOP_PAD 16 MiB), rather than given back and faulted in again page by page.
// SIFT allocates and frees a pyramid of buffers of a few MB per feature cell: on the 33 km2
// mosaic (1,504 cells, 2 cores) detection took 48 s with these, 53-56 s with glibc's defaults
// (the kernel's page faults were 9% of the build). Nothing is changed when the user set
// GLIBC_TUNABLES or a MALLOC_* variable (glibc's own way to tune it); nor off glibc. The library
// leaves the allocator alone: it is the host program's to set, as GDAL's cache is.
void TuneToolAllocator();

}  // namespace glvl::apps

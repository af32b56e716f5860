// texforge CLI entry point: the process-wide settings, then the command line (apps/cli.cpp).
#include <malloc.h>

#include "apps/commands.hpp"

int main(int argc, char** argv) {
  // Buffers of 1 MB and more (photos, maps, textures) are mapped and unmapped on their own, so
  // memory freed by one stage is returned before the next one allocates. glibc's default
  // threshold starts at 128 KB but climbs to 32 MB after the first large free, after which big
  // freed buffers stay in the heap: ~10 MB more peak memory on photo texturing.
  mallopt(M_MMAP_THRESHOLD, 1 << 20);
  return texforge::cli::run_cli(argc, argv);
}

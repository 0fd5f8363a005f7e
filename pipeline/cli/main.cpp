// build/chromasweep: registers the stages and hands over to the command line.
#include <malloc.h>

#include "pipeline/cli/commands.hpp"
#include "pipeline/registry/registry.hpp"

int main(int argc, char** argv) {
    // A sweep allocates and frees megabyte buffers (a render's framebuffers,
    // a decoded image's planes, its palette indices) thousands of times. By
    // default glibc maps each from the kernel and unmaps it on free, so every
    // one costs its page faults again (about 10 us a page on this VM: a
    // render's 2.6 MB of indices took 10 ms to build, 5 ms with this).
    // Kept in the heap instead, freed buffers are reused.
    mallopt(M_MMAP_THRESHOLD, 64 << 20);
    mallopt(M_TRIM_THRESHOLD, 256 << 20);
    chromasweep::registry::Catalogue catalogue;
    chromasweep::registry::register_stages(catalogue);
    return chromasweep::cli::run_cli(argc, argv, catalogue);
}

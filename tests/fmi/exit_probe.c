/* A probe for writes into memory freed at process exit, in two libraries built from this file.

   - The early one (loaded before the FMU; -DEARLY): its constructor registers `take` with atexit
     before the FMU's binary registers its own exit handlers, so `take` runs after them (atexit:
     last registered first). It takes the blocks those handlers freed (glibc's per-thread cache
     gives the last freed first; GLIBC_TUNABLES=glibc.malloc.tcache_count=65535 keeps them all
     there) and fills them with a pattern.
   - The late one (loaded after the FMU's binary): the C library runs the ELF destructors of
     unrelated objects in load order, so its destructor runs after the FMU binary's and checks
     the pattern: a changed byte means something wrote into a block after it was freed; it
     says so on stderr and the process exits with status 70. */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define SIZES 64   /* requests of 16, 32, ..., 1024 bytes */
#define DEPTH 64   /* blocks taken per size */
#define PATTERN 0x5a

#ifdef EARLY
static unsigned char *taken[SIZES][DEPTH];

static void take(void) {
    for (int s = 0; s < SIZES; ++s)
        for (int d = 0; d < DEPTH; ++d)
            if ((taken[s][d] = malloc(16 * (s + 1)))) memset(taken[s][d], PATTERN, 16 * (s + 1));
}

__attribute__((constructor)) static void arm(void) { atexit(take); }

/* The first changed byte as "byte i of an n-byte block", or "" if none. */
const char *probe_changed(void) {
    static char where[64];
    for (int s = 0; s < SIZES; ++s)
        for (int d = 0; d < DEPTH; ++d)
            for (size_t i = 0; taken[s][d] && i < 16 * (size_t)(s + 1); ++i)
                if (taken[s][d][i] != PATTERN) {
                    snprintf(where, sizeof where, "byte %zu of a %d-byte block", i, 16 * (s + 1));
                    return where;
                }
    return "";
}
#else
__attribute__((destructor)) static void check(void) {
    const char *(*changed)(void) = (const char *(*)(void))dlsym(RTLD_DEFAULT, "probe_changed");
    const char *where = changed ? changed() : "the early probe is not loaded";
    if (*where) {
        fprintf(stderr, "written after it was freed at exit: %s\n", where);
        _exit(70);
    }
}
#endif

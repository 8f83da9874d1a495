/* tests/fuzz/fuzz.h - what every fuzz harness in tests/fuzz/ shares.

   A harness is one file, tests/fuzz/fuzz_NAME.c, that includes this header
   and defines
       int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
   (libFuzzer's entry point), returning 0. It fails by crashing: a
   sanitizer report, a leak, or FUZZ_ASSERT(cond) on an outcome the library
   promises never to produce (an image value that is not finite, a result
   without a message...), which prints the condition and aborts.

   Two builds of the same file:
     clang -fsanitize=fuzzer,address,undefined     libFuzzer supplies main()
                                                   (make fuzz: build/fuzz/NAME)
     cc -DDVR_FUZZ_REPLAY -fsanitize=address,undefined
                                                   this header supplies main():
                                                   (make test: build/asan/fuzz_NAME)
   The replay program runs every file it is given, and every file of every
   directory it is given, through LLVMFuzzerTestOneInput, then prints
   "N passed, M failed" as the other tests do (an unreadable file is a
   failure; a path that does not exist is taken for a corpus directory
   not made yet and runs the empty input alone, so a new harness replays
   before it has seeds). Seeds live in
   tests/fuzz/corpus/NAME/, every input that ever crashed among them. */
#ifndef DVR_FUZZ_H
#define DVR_FUZZ_H

#ifndef _POSIX_C_SOURCE
#define _POSIX_C_SOURCE 200809L
#endif
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define FUZZ_ASSERT(cond)                                                           \
    do {                                                                            \
        if (!(cond)) {                                                              \
            fprintf(stderr, "%s:%d: FUZZ_ASSERT failed: %s\n", __FILE__, __LINE__, #cond); \
            abort();                                                                \
        }                                                                           \
    } while (0)

/* A failed call must say why: a non-empty message. */
#define FUZZ_ASSERT_MESSAGE(r, err)                                                 \
    FUZZ_ASSERT((r) == DVR_OK || ((err).code == (r) && (err).message[0] != '\0'))

#ifdef DVR_FUZZ_REPLAY
#include <dirent.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

static int fuzz_replay_passed, fuzz_replay_failed;

/* One input. A harness whose code prints (the CLI's --help) defines FUZZ_REPLAY_QUIET_STDOUT
   before including this header: its standard output then goes to /dev/null during the call
   (standard error, where the sanitizers report, stays). */
static void fuzz_replay_one(const uint8_t *data, size_t size)
{
#ifdef FUZZ_REPLAY_QUIET_STDOUT
    int null = open("/dev/null", O_WRONLY), saved = -1;
    fflush(stdout);
    if (null >= 0 && (saved = dup(1)) >= 0) dup2(null, 1);
    LLVMFuzzerTestOneInput(data, size);
    fflush(stdout);
    if (saved >= 0) {
        dup2(saved, 1);
        close(saved);
    }
    if (null >= 0) close(null);
#else
    LLVMFuzzerTestOneInput(data, size);
#endif
}

static void fuzz_replay_file(const char *path)
{
    FILE *f = fopen(path, "rb");
    unsigned char *data = NULL;
    size_t size = 0, cap = 0;
    if (!f) {
        fprintf(stderr, "%s: cannot open\n", path);
        fuzz_replay_failed++;
        return;
    }
    for (;;) {
        if (size == cap) {
            unsigned char *d = (unsigned char *)realloc(data, cap = cap ? 2 * cap : 4096);
            if (!d) break;
            data = d;
        }
        size_t got = fread(data + size, 1, cap - size, f);
        size += got;
        if (!got) break;
    }
    if (ferror(f) || size == cap) {
        fprintf(stderr, "%s: cannot read\n", path);
        fuzz_replay_failed++;
    } else {
        /* an exact copy in its own allocation, so ASan sees a read past the end */
        unsigned char *exact = (unsigned char *)malloc(size ? size : 1);
        if (!exact) {
            fuzz_replay_failed++;
        } else {
            memcpy(exact, data, size);
            fuzz_replay_one(exact, size);
            free(exact);
            fuzz_replay_passed++;
        }
    }
    free(data);
    fclose(f);
}

static int fuzz_replay_compare(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* Every regular file of the directory, in name order (the output is the same
   on every run). */
static void fuzz_replay_dir(const char *dir)
{
    DIR *d = opendir(dir);
    char **names = NULL;
    size_t count = 0, cap = 0;
    struct dirent *e;
    if (!d) {
        fprintf(stderr, "%s: no such directory: the empty input only\n", dir);
        fuzz_replay_one((const uint8_t *)"", 0);
        fuzz_replay_passed++;
        return;
    }
    while ((e = readdir(d))) {
        if (e->d_name[0] == '.') continue;
        if (count == cap) {
            char **n = (char **)realloc(names, (cap = cap ? 2 * cap : 64) * sizeof *names);
            if (!n) break;
            names = n;
        }
        size_t len = strlen(dir) + strlen(e->d_name) + 2;
        if (!(names[count] = (char *)malloc(len))) break;
        snprintf(names[count++], len, "%s/%s", dir, e->d_name);
    }
    closedir(d);
    if (count) qsort(names, count, sizeof *names, fuzz_replay_compare);
    for (size_t i = 0; i < count; i++) {
        struct stat st;
        if (stat(names[i], &st) == 0 && S_ISREG(st.st_mode)) fuzz_replay_file(names[i]);
        free(names[i]);
    }
    free(names);
}

int main(int argc, char **argv)
{
    for (int a = 1; a < argc; a++) {
        struct stat st;
        if (stat(argv[a], &st) != 0 || S_ISDIR(st.st_mode)) fuzz_replay_dir(argv[a]);
        else fuzz_replay_file(argv[a]);
    }
    if (argc < 2) {
        fprintf(stderr, "usage: %s FILE|DIR...: runs each input through the harness\n", argv[0]);
        fuzz_replay_failed++;
    }
    printf("%d passed, %d failed\n", fuzz_replay_passed, fuzz_replay_failed);
    return fuzz_replay_failed ? 1 : 0;
}
#endif /* DVR_FUZZ_REPLAY */

#endif

/* tests/alloc_count.h - a counting dvr_allocator for the tests, thread-safe.

   Every block carries a 16-byte header with its size, so the allocator
   itself knows how many blocks and bytes are live (no leak detector is
   needed to see a leak) and the most that was live at once. fail_at = n
   makes the n-th call (1-based, counted from the last ac_reset) return
   NULL; 0 never fails. While held (ac_hold(c, 1)) calls are neither
   counted nor refused: a test makes what a call needs with memory. max_bytes > 0 refuses (returns NULL for) any
   request above it and remembers the largest request seen. With
   AC_SITES, each call's caller chain (a few return addresses above the
   allocator, by backtrace()) is hashed: `sites` counts the distinct chains
   seen since ac_reset, `failed_site` is the chain of the failed call.
   With has_owner set (and owner = pthread_self()), other_thread_calls
   counts the calls made on any other thread. */
#ifndef DVR_ALLOC_COUNT_H
#define DVR_ALLOC_COUNT_H

#include <pthread.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#ifdef AC_SITES
#include <execinfo.h>
#endif

#define AC_MAX_SITES 512

typedef struct ac_counter {
    pthread_mutex_t lock;
    long calls;              /* since ac_reset */
    long fail_at;            /* 1-based call to refuse; 0: none */
    long refused;            /* calls that returned NULL */
    long live;               /* blocks allocated and not freed */
    size_t live_bytes, peak_bytes, largest_request, max_bytes;
    long frees_of_unknown;   /* free() of a pointer without our header */
    int held;                /* calls pass uncounted */
    pthread_t owner;         /* with has_owner: calls from other threads are counted */
    int has_owner;
    long other_thread_calls;
    int site_count;
    uint64_t sites[AC_MAX_SITES];
    uint64_t failed_site;
} ac_counter;

#define AC_MAGIC 0x5a17c0de5a17c0deULL

static inline void ac_init(ac_counter *c)
{
    memset(c, 0, sizeof *c);
    pthread_mutex_init(&c->lock, NULL);
}

static inline void ac_destroy(ac_counter *c) { pthread_mutex_destroy(&c->lock); }

static inline void ac_hold(ac_counter *c, int held)
{
    pthread_mutex_lock(&c->lock);
    c->held = held;
    pthread_mutex_unlock(&c->lock);
}

/* New counting: calls, sites and the peak start again; live blocks stay. */
static inline void ac_reset(ac_counter *c, long fail_at)
{
    pthread_mutex_lock(&c->lock);
    c->calls = 0;
    c->fail_at = fail_at;
    c->refused = 0;
    c->site_count = 0;
    c->failed_site = 0;
    c->peak_bytes = c->live_bytes;
    c->largest_request = 0;
    pthread_mutex_unlock(&c->lock);
}

#ifdef AC_SITES
static inline uint64_t ac_site_hash(void)
{
    void *frames[12];
    int n = backtrace(frames, 12);
    uint64_t h = 1469598103934665603ULL;        /* FNV-1a over the addresses */
    for (int i = 0; i < n; i++) {
        uintptr_t a = (uintptr_t)frames[i];
        for (size_t b = 0; b < sizeof a; b++) {
            h ^= (unsigned char)(a >> (8 * b));
            h *= 1099511628211ULL;
        }
    }
    return h;
}
#endif

static inline void *ac_alloc(size_t n, void *user)
{
    ac_counter *c = (ac_counter *)user;
    unsigned char *p = NULL;
    int refuse;
#ifdef AC_SITES
    uint64_t site = ac_site_hash();
#endif
    pthread_mutex_lock(&c->lock);
    if (!c->held) c->calls++;
    if (c->has_owner && !pthread_equal(c->owner, pthread_self())) c->other_thread_calls++;
    if (n > c->largest_request) c->largest_request = n;
    refuse = (!c->held && c->calls == c->fail_at) || (c->max_bytes && n > c->max_bytes) || n > SIZE_MAX - 16;
#ifdef AC_SITES
    if (!c->held) {
        int i;
        for (i = 0; i < c->site_count && c->sites[i] != site; i++) {}
        if (i == c->site_count && i < AC_MAX_SITES) c->sites[c->site_count++] = site;
        if (c->calls == c->fail_at) c->failed_site = site;
    }
#endif
    if (!refuse) p = (unsigned char *)malloc(n + 16);
    if (p) {
        uint64_t magic = AC_MAGIC;
        memcpy(p, &n, sizeof n);
        memcpy(p + 8, &magic, sizeof magic);
        c->live++;
        c->live_bytes += n;
        if (c->live_bytes > c->peak_bytes) c->peak_bytes = c->live_bytes;
    } else c->refused++;
    pthread_mutex_unlock(&c->lock);
    return p ? p + 16 : NULL;
}

static inline void ac_free(void *ptr, void *user)
{
    ac_counter *c = (ac_counter *)user;
    unsigned char *p;
    size_t n;
    uint64_t magic;
    if (!ptr) return;
    p = (unsigned char *)ptr - 16;
    memcpy(&n, p, sizeof n);
    memcpy(&magic, p + 8, sizeof magic);
    pthread_mutex_lock(&c->lock);
    if (magic != AC_MAGIC) c->frees_of_unknown++;
    else {
        c->live--;
        c->live_bytes -= n;
    }
    pthread_mutex_unlock(&c->lock);
    if (magic != AC_MAGIC) return;               /* not ours: counted, left alone */
    memset(p + 8, 0, 8);
    free(p);
}

static inline dvr_allocator ac_allocator(ac_counter *c)
{
    dvr_allocator a;
    a.alloc = ac_alloc;
    a.free = ac_free;
    a.user = c;
    return a;
}

#endif

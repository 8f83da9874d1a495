/* fuzz_tf.c - the transfer-function text parser, dvr_tf_parse, and the
   number reader under it, dvr_parse_number.

   Checks on top of the sanitizers: a failure has a message; a success
   gives the same count with capacity 0 as with room for every point, and
   points that keep the format's rules (finite, r g b tau >= 0, values
   non-decreasing). dvr_parse_number is compared with strtod in the "C"
   locale (this program never calls setlocale) on every number the bytes
   start with: strtod must read the same characters to the same value.
   FUZZ_COVERAGE: dvr.h ^(dvr_tf_parse|dvr__tf_parse_line|dvr_parse_number)$ */
#define DVR_IMPLEMENTATION
#include "dvr.h"
#include "fuzz.h"

#include <math.h>

static void fuzz_number(const uint8_t *data, size_t size)
{
    char buf[128], *end2;
    const char *end;
    size_t n = size < sizeof buf - 1 ? size : sizeof buf - 1;
    memcpy(buf, data, n);
    buf[n] = '\0';
    double v = dvr_parse_number(buf, &end);
    FUZZ_ASSERT(end >= buf && end <= buf + n);
    if (end == buf) {
        FUZZ_ASSERT(v == 0);
        return;
    }
    /* the characters it read, alone: strtod must take all of them */
    char num[128];
    memcpy(num, buf, (size_t)(end - buf));
    num[end - buf] = '\0';
    double w = strtod(num, &end2);
    FUZZ_ASSERT(*end2 == '\0');
    FUZZ_ASSERT(v == w || (v != v && w != w));
    FUZZ_ASSERT(signbit(v) == signbit(w));
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    dvr_error err;
    size_t count = 0, again = 0;
    fuzz_number(data, size);
    dvr_result r = dvr_tf_parse((const char *)data, size, NULL, 0, &count, &err);
    FUZZ_ASSERT_MESSAGE(r, err);
    if (r != DVR_OK) {
        FUZZ_ASSERT(count == 0);
        return 0;
    }
    FUZZ_ASSERT(count >= 1 && count <= size);
    dvr_tf_point *p = (dvr_tf_point *)malloc(count * sizeof *p);
    FUZZ_ASSERT(p);
    r = dvr_tf_parse((const char *)data, size, p, count, &again, &err);
    FUZZ_ASSERT(r == DVR_OK && again == count);
    for (size_t i = 0; i < count; i++) {
        FUZZ_ASSERT(isfinite(p[i].value) && isfinite(p[i].r) && isfinite(p[i].g)
                    && isfinite(p[i].b) && isfinite(p[i].tau));
        FUZZ_ASSERT(p[i].r >= 0 && p[i].g >= 0 && p[i].b >= 0 && p[i].tau >= 0);
        FUZZ_ASSERT(i == 0 || p[i].value >= p[i - 1].value);
    }
    /* room for fewer: the first ones, the same count */
    if (count > 1) {
        dvr_tf_point first;
        r = dvr_tf_parse((const char *)data, size, &first, 1, &again, &err);
        FUZZ_ASSERT(r == DVR_OK && again == count && first.value == p[0].value);
    }
    free(p);
    return 0;
}

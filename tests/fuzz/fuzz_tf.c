/* fuzz_tf.c - the transfer-function text parser, dvr_tf_parse, and the
   number reader under it, dvr_parse_number.

   Checks on top of the sanitizers: a failure has a message; a success
   gives the same count with capacity 0 as with room for every point, and
   points that keep the format's rules (finite, r g b tau >= 0, values
   non-decreasing). dvr_parse_number is compared with strtod in the "C"
   locale (this program never calls setlocale) on every number that starts
   in the bytes: strtod must read the same characters to the same value.
   FUZZ_COVERAGE: dvr.h ^(dvr_tf_parse|dvr__tf_parse_line|dvr_parse_number)$ */
#define DVR_IMPLEMENTATION
#include "dvr.h"
#include "fuzz.h"

#include <math.h>

/* Every number that starts somewhere in the input (at a character that does not continue one):
   strtod, given just the characters dvr_parse_number read, must read all of them to the same
   value, sign of zero included. */
static void fuzz_numbers(const uint8_t *data, size_t size)
{
    char *text = (char *)malloc(size + 1);
    FUZZ_ASSERT(text);
    memcpy(text, data, size);
    text[size] = '\0';
    for (size_t i = 0; i < size; i++) {
        char prev = i ? text[i - 1] : ' ';
        if ((prev >= '0' && prev <= '9') || prev == '.') continue;
        const char *end;
        char *end2;
        double v = dvr_parse_number(text + i, &end);
        FUZZ_ASSERT(end >= text + i && end <= text + size);
        if (end == text + i) {
            FUZZ_ASSERT(v == 0);
            continue;
        }
        char *e = (char *)end, keep = *e;
        *e = '\0';                        /* the characters it read, alone */
        double w = strtod(text + i, &end2);
        *e = keep;
        FUZZ_ASSERT(end2 == e);
        FUZZ_ASSERT(v == w && signbit(v) == signbit(w));
    }
    free(text);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    dvr_error err;
    size_t count = 0, again = 0;
    fuzz_numbers(data, size);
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

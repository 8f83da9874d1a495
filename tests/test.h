/* tests/test.h - the smallest harness that does the job.
   CHECK(cond), CHECK_MSG(cond, fmt, ...) and CHECK_NEAR(a, b, tol) count a
   pass or print file:line with the values and count a failure. SKIP(msg)
   counts a skip and says why. test_summary() prints one line
   "N passed, M failed, K skipped" and returns the exit status. */
#ifndef DVR_TEST_H
#define DVR_TEST_H
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

static int test_passed, test_failed, test_skipped, test_quiet_fail_limit = 20;

#define CHECK(cond)                                                                 \
    do {                                                                            \
        if (cond) test_passed++;                                                    \
        else {                                                                      \
            if (test_failed++ < test_quiet_fail_limit)                              \
                fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond); \
        }                                                                           \
    } while (0)

#define CHECK_MSG(cond, ...)                                                        \
    do {                                                                            \
        if (cond) test_passed++;                                                    \
        else {                                                                      \
            if (test_failed++ < test_quiet_fail_limit) {                            \
                fprintf(stderr, "%s:%d: CHECK failed: %s: ", __FILE__, __LINE__, #cond); \
                fprintf(stderr, __VA_ARGS__);                                       \
                fputc('\n', stderr);                                                \
            }                                                                       \
        }                                                                           \
    } while (0)

#define CHECK_NEAR(a, b, tol)                                                       \
    do {                                                                            \
        double test_a_ = (double)(a), test_b_ = (double)(b), test_t_ = (double)(tol); \
        if (fabs(test_a_ - test_b_) <= test_t_) test_passed++;                      \
        else {                                                                      \
            if (test_failed++ < test_quiet_fail_limit)                              \
                fprintf(stderr, "%s:%d: CHECK_NEAR failed: %s = %.17g, %s = %.17g, "  \
                        "|diff| = %.3g > %.3g\n", __FILE__, __LINE__, #a, test_a_, #b, \
                        test_b_, fabs(test_a_ - test_b_), test_t_);                 \
        }                                                                           \
    } while (0)

#define SKIP(msg)                                                                   \
    do {                                                                            \
        test_skipped++;                                                             \
        fprintf(stderr, "%s:%d: SKIP: %s\n", __FILE__, __LINE__, msg);              \
    } while (0)

static const char *test_data_dir(void);

static int test_summary(void)
{
    (void)test_data_dir;
    printf("%d passed, %d failed, %d skipped\n", test_passed, test_failed, test_skipped);
    return test_failed ? 1 : 0;
}

/* ../shared/data relative to the repository root, or $DVR_DATA. */
static const char *test_data_dir(void)
{
    const char *d = getenv("DVR_DATA");
    return d && *d ? d : "../shared/data";
}

#endif

/* tests/test.h - the smallest harness that does the job.
   CHECK(cond), CHECK_MSG(cond, fmt, ...) and CHECK_NEAR(a, b, tol) count a
   pass or print file:line with the values and count a failure.
   SKIP(n, why) counts n checks that cannot run here (the real data sets
   absent, no temporary file) and says why. So that n stays true, the block
   that runs those checks when it can ends with CHECKS_RAN(start, n, what),
   start = test_checks() before the block: itself a check, that the block
   ran exactly n counting this one (so passed + failed + skipped is the
   same with the data and without). test_summary() prints one line "N passed, M failed, K
   skipped" and returns the exit status. */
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

#define SKIP(n, why)                                                                \
    do {                                                                            \
        test_skipped += (n);                                                        \
        fprintf(stderr, "%s:%d: SKIP %d checks: %s\n", __FILE__, __LINE__, (int)(n), why); \
    } while (0)

static int test_checks(void) { return test_passed + test_failed; }

#define CHECKS_RAN(start, n, what)                                                  \
    do {                                                                            \
        int test_ran_ = test_checks() - (start) + 1;                                \
        CHECK_MSG(test_ran_ == (n), "%s ran %d checks, but its SKIP counts %d: "   \
                  "update the count", what, test_ran_, (int)(n));                   \
    } while (0)

static const char *test_data_dir(void);

static int test_summary(void)
{
    (void)test_data_dir;
    (void)test_checks;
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

/* check.h - a minimal test harness for unit tests. A test file defines
 * functions `static void test_xxx(void)` and lists them in main with RUN().
 * CHECK failures print file:line and the expression, and the test exits 1.
 * The closing line "N passed, N failed" is printed by REPORT(). */
#ifndef UNDERSTORY_CHECK_H
#define UNDERSTORY_CHECK_H
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int check_failures_;
static int check_passed_;
static int check_failed_;

#define CHECK(cond) do { if (!(cond)) { \
    fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond); \
    check_failures_++; } } while (0)
#define CHECK_MSG(cond, ...) do { if (!(cond)) { \
    fprintf(stderr, "%s:%d: CHECK failed: %s: ", __FILE__, __LINE__, #cond); \
    fprintf(stderr, __VA_ARGS__); fputc('\n', stderr); check_failures_++; } } while (0)
#define CHECK_NEAR(a, b, tol) do { double a_ = (double)(a), b_ = (double)(b); \
    if (!(fabs(a_ - b_) <= (tol))) { \
    fprintf(stderr, "%s:%d: CHECK_NEAR failed: %s = %.9g, %s = %.9g, tol %g\n", \
            __FILE__, __LINE__, #a, a_, #b, b_, (double)(tol)); check_failures_++; } } while (0)
#define CHECK_STR(a, b) do { const char *a_ = (a), *b_ = (b); \
    if (!a_ || !b_ || strcmp(a_, b_)) { \
    fprintf(stderr, "%s:%d: CHECK_STR failed: \"%s\" != \"%s\"\n", __FILE__, __LINE__, \
            a_ ? a_ : "(null)", b_ ? b_ : "(null)"); check_failures_++; } } while (0)

#define RUN(fn) do { int before_ = check_failures_; fn(); \
    if (check_failures_ == before_) { check_passed_++; printf("ok   %s\n", #fn); } \
    else { check_failed_++; printf("FAIL %s\n", #fn); } } while (0)
#define REPORT() (printf("%d passed, %d failed\n", check_passed_, check_failed_), \
    check_failed_ ? 1 : 0)
#endif

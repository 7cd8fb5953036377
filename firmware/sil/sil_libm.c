/* quadmpc SIL: one float libm subset for every platform of a bit-exact comparison.
 *
 * Why: the flight step's guidance calls sinf, cosf (GCC may merge the pair into sincosf)
 * and atan2f. glibc and newlib implement them differently; both are accurate to about one
 * ulp, but they disagree by one ulp on roughly 9 % of sinf/cosf arguments and 0.15 % of
 * atan2f arguments. The solver itself needs only sqrtf, which is exact everywhere. So a
 * Cortex-M4F image linked against newlib cannot reproduce, bit for bit, what a host linked
 * against glibc computes along a circle or a sine (docs/firmware.md, section 4).
 *
 * This file defines sinf, cosf, sincosf and atan2f using IEEE-754 double + - * / only: no
 * libm calls, no table lookups, no integer tricks on the bit patterns apart from one
 * conversion to an integer quadrant. Built with -ffp-contract=off (no fused multiply-add),
 * it therefore returns the same bits on x86-64 (SSE2), on the Cortex-M4F (libgcc's IEEE soft
 * double) and anywhere else with IEEE double in round-to-nearest. Linked into an executable
 * it takes precedence over the platform libm (a static link uses the first definition; a
 * dynamic executable's own symbols interpose libm.so's). Built as a shared object it can be
 * LD_PRELOADed under Python, so the cffi extension calls it as well.
 *
 * Accuracy: the polynomials are truncated Taylor series whose truncation error is below
 * 1e-19, evaluated in double and rounded once to float, so the results are correctly
 * rounded except when the exact value lies within about 1e-16 (relative) of a halfway point
 * between two floats. Range: sinf/cosf reduce |x| < 2^28 by a two-part pi/2 (33 + 53 bits)
 * and return a quiet NaN beyond (the guidance only passes angles of a few radians).
 *
 * This is test-harness code (SIL only). Firmware links its platform libm; the numbers in
 * docs/firmware.md (instructions, stack, flash) are for newlib's functions.
 */
#include <math.h>

float sinf(float x);
float cosf(float x);
void sincosf(float x, float *s, float *c);
float atan2f(float y, float x);

#define SIL_NAN (0.0f / 0.0f)

static const double PIO2_HI = 0x1.921fb544p+0;          /* pi/2 to 33 bits */
static const double PIO2_LO = 0x1.0b4611a626331p-34;    /* pi/2 - PIO2_HI */
static const double TWO_OVER_PI = 0.63661977236758138;
static const double PI_D = 3.1415926535897931;
static const double PIO2_D = 1.5707963267948966;
static const double PIO4_D = 0.78539816339744828;
static const double PIO6_D = 0.52359877559829882;
static const double SQRT3_D = 1.7320508075688772;
static const double TAN_PI12 = 0.26794919243112281;    /* 2 - sqrt(3) */

/* sin(r) and cos(r) for |r| <= pi/4 (+ rounding): Taylor series to r^19 and r^20. */
static double sin_kernel(double r)
{
    const double z = r * r;
    double p = -1.0 / 121645100408832000.0;                       /* -1/19! */
    p = p * z + 1.0 / 355687428096000.0;                          /*  1/17! */
    p = p * z - 1.0 / 1307674368000.0;                            /* -1/15! */
    p = p * z + 1.0 / 6227020800.0;                               /*  1/13! */
    p = p * z - 1.0 / 39916800.0;                                 /* -1/11! */
    p = p * z + 1.0 / 362880.0;                                   /*  1/9!  */
    p = p * z - 1.0 / 5040.0;                                     /* -1/7!  */
    p = p * z + 1.0 / 120.0;                                      /*  1/5!  */
    p = p * z - 1.0 / 6.0;                                        /* -1/3!  */
    return r + r * z * p;
}

static double cos_kernel(double r)
{
    const double z = r * r;
    double p = 1.0 / 2432902008176640000.0;                       /*  1/20! */
    p = p * z - 1.0 / 6402373705728000.0;                         /* -1/18! */
    p = p * z + 1.0 / 20922789888000.0;                           /*  1/16! */
    p = p * z - 1.0 / 87178291200.0;                              /* -1/14! */
    p = p * z + 1.0 / 479001600.0;                                /*  1/12! */
    p = p * z - 1.0 / 3628800.0;                                  /* -1/10! */
    p = p * z + 1.0 / 40320.0;                                    /*  1/8!  */
    p = p * z - 1.0 / 720.0;                                      /* -1/6!  */
    p = p * z + 1.0 / 24.0;                                       /*  1/4!  */
    return 1.0 - 0.5 * z + z * z * p;
}

/* x = n pi/2 + r, |r| <= ~pi/4; returns 0 and sets n mod 4, or -1 outside the range. */
static int reduce(float x, double *r, int *quadrant)
{
    const double xd = (double)x;
    double t, kd;
    long n;
    if (!(xd > -268435456.0 && xd < 268435456.0)) {               /* NaN, Inf, |x| >= 2^28 */
        return -1;
    }
    if (xd > -PIO4_D && xd < PIO4_D) {
        *r = xd;
        *quadrant = 0;
        return 0;
    }
    t = xd * TWO_OVER_PI;
    n = (long)(t >= 0.0 ? t + 0.5 : t - 0.5);                     /* |n| < 2^28 */
    kd = (double)n;
    *r = (xd - kd * PIO2_HI) - kd * PIO2_LO;                      /* kd * PIO2_HI is exact */
    *quadrant = (int)(n & 3);
    return 0;
}

void sincosf(float x, float *s, float *c)
{
    double r, sr, cr;
    int q;
    if (reduce(x, &r, &q) != 0) {
        *s = SIL_NAN;
        *c = SIL_NAN;
        return;
    }
    sr = sin_kernel(r);
    cr = cos_kernel(r);
    switch (q) {
    case 0:
        *s = (float)sr;
        *c = (float)cr;
        break;
    case 1:
        *s = (float)cr;
        *c = (float)-sr;
        break;
    case 2:
        *s = (float)-sr;
        *c = (float)-cr;
        break;
    default:
        *s = (float)-cr;
        *c = (float)sr;
        break;
    }
}

float sinf(float x)
{
    float s, c;
    sincosf(x, &s, &c);
    return s;
}

float cosf(float x)
{
    float s, c;
    sincosf(x, &s, &c);
    return c;
}

/* atan(u) for |u| <= 2 - sqrt(3): Taylor series to u^29 (error < 0.268^31 / 31 ~ 5e-20). */
static double atan_kernel(double u)
{
    const double z = u * u;
    double p = -1.0 / 29.0;
    p = p * z + 1.0 / 27.0;
    p = p * z - 1.0 / 25.0;
    p = p * z + 1.0 / 23.0;
    p = p * z - 1.0 / 21.0;
    p = p * z + 1.0 / 19.0;
    p = p * z - 1.0 / 17.0;
    p = p * z + 1.0 / 15.0;
    p = p * z - 1.0 / 13.0;
    p = p * z + 1.0 / 11.0;
    p = p * z - 1.0 / 9.0;
    p = p * z + 1.0 / 7.0;
    p = p * z - 1.0 / 5.0;
    p = p * z + 1.0 / 3.0;
    return u - u * z * p;
}

/* atan(t) for 0 <= t <= 1: atan(t) = pi/6 + atan((sqrt3 t - 1) / (sqrt3 + t)) above tan(pi/12). */
static double atan_unit(double t)
{
    if (t <= TAN_PI12) {
        return atan_kernel(t);
    }
    return PIO6_D + atan_kernel((SQRT3_D * t - 1.0) / (SQRT3_D + t));
}

float atan2f(float y, float x)
{
    const double yd = (double)y, xd = (double)x;
    const double ay = yd < 0.0 ? -yd : yd;
    const double ax = xd < 0.0 ? -xd : xd;
    const int y_neg = signbit(y) != 0;
    const int x_neg = signbit(x) != 0;
    double a;
    if (isnan(x) || isnan(y)) {
        return x + y;
    }
    if (ay == 0.0) {                                 /* atan2(+-0, x): +-0 or +-pi */
        a = x_neg ? PI_D : 0.0;
    } else if (ax == 0.0) {
        a = PIO2_D;
    } else if (isinf(x)) {
        if (isinf(y)) {
            a = x_neg ? 3.0 * PIO4_D : PIO4_D;
        } else {
            a = x_neg ? PI_D : 0.0;
        }
    } else if (isinf(y)) {
        a = PIO2_D;
    } else {
        /* both finite and non-zero: the ratio of two floats never over/underflows in double */
        a = ay <= ax ? atan_unit(ay / ax) : PIO2_D - atan_unit(ax / ay);
        if (x_neg) {
            a = PI_D - a;
        }
    }
    return y_neg ? (float)-a : (float)a;
}

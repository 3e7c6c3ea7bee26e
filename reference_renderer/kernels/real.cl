/* real.cl — numeric types.
 * `real` is float (the default, built with -cl-single-precision-constant so that literals stay fp32) or
 * double (-DREAL_FP64, needs cl_khr_fp64). `acc_t` is the type of the per-pixel moment sums: double
 * whenever the device has cl_khr_fp64 (-DACC_FP64), so that the moments are accumulated in float64. */
#if defined(REAL_FP64) || defined(ACC_FP64)
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
#endif

#ifdef REAL_FP64
typedef double real;
typedef double2 real2;
typedef double3 real3;
typedef double4 real4;
#define REAL_EPS DBL_EPSILON
#define REAL_INF ((double)INFINITY)
#else
typedef float real;
typedef float2 real2;
typedef float3 real3;
typedef float4 real4;
#define REAL_EPS FLT_EPSILON
#define REAL_INF INFINITY
#endif

/* PoCL 3.0 leaves OpenCL builtins as out-of-line calls in a kernel this size, and does not inline large helper
 * functions: that made the tracer ~5x slower than a single-purpose kernel. The helpers are forced inline, and the
 * hot scalar builtins go to clang's builtins, which compile to single instructions (sqrt, min/max, abs,
 * copysign are exact in IEEE arithmetic; sin/cos come from the C library, within 1 ulp). */
#define INLINE inline __attribute__((always_inline))
#undef sqrt
#undef fabs
#undef fmin
#undef fmax
#undef copysign
#undef cos
#undef sin
#undef isnan
#undef isinf
#undef dot
#undef cross
#undef length
#undef normalize
#ifdef REAL_FP64
#define sqrt(x)        __builtin_sqrt(x)
#define fabs(x)        __builtin_fabs(x)
#define fmin(a, b)     __builtin_fmin(a, b)
#define fmax(a, b)     __builtin_fmax(a, b)
#define copysign(a, b) __builtin_copysign(a, b)
#define cos(x)         __builtin_cos(x)
#define sin(x)         __builtin_sin(x)
#else
#define sqrt(x)        __builtin_sqrtf(x)
#define fabs(x)        __builtin_fabsf(x)
#define fmin(a, b)     __builtin_fminf(a, b)
#define fmax(a, b)     __builtin_fmaxf(a, b)
#define copysign(a, b) __builtin_copysignf(a, b)
#define cos(x)         __builtin_cosf(x)
#define sin(x)         __builtin_sinf(x)
#endif
#define isnan(x)       __builtin_isnan(x)
#define isinf(x)       __builtin_isinf(x)
/* three-component vector algebra, written out (real3 only) */
#define dot(a, b)      ((a).x * (b).x + (a).y * (b).y + (a).z * (b).z)
#define cross(a, b)    ((real3)((a).y * (b).z - (a).z * (b).y, (a).z * (b).x - (a).x * (b).z, (a).x * (b).y - (a).y * (b).x))
#define length(v)      sqrt(dot(v, v))
#define normalize(v)   ((v) * (1 / length(v)))

#ifdef ACC_FP64
typedef double acc_t;
#else
typedef float acc_t;
#endif

#define PI      3.14159265358979323846
#define INV_PI  0.31830988618379067154
#define INV_4PI 0.07957747154594766788

#ifdef SPECTRAL
/* Spectral radiance at the path's four wavelengths (spectrum.cl). */
typedef real4 spec;
INLINE real spec_max(spec a) { return fmax(fmax(a.x, a.y), fmax(a.z, a.w)); }
INLINE bool is_black(spec s) { return s.x == 0 && s.y == 0 && s.z == 0 && s.w == 0; }
INLINE bool spec_finite(spec s) { return !(isnan(s.x + s.y + s.z + s.w) || isinf(s.x + s.y + s.z + s.w)); }
#elif defined(GREY)
/* A grey scene (every albedo, radiance and intensity has equal channels): the three RGB channels of a path are
 * equal, so one real carries them; the film writes it to R, G and B. */
typedef real spec;
INLINE real spec_max(spec a) { return a; }
INLINE bool is_black(spec s) { return s == 0; }
INLINE bool spec_finite(spec s) { return !(isnan(s) || isinf(s)); }
#else
/* RGB radiance (linear sRGB primaries). */
typedef real3 spec;
#endif

INLINE real3 v3(real x, real y, real z) { return (real3)(x, y, z); }
INLINE real3 load3(__global const real* p) { return (real3)(p[0], p[1], p[2]); }
INLINE real max3(real3 a) { return fmax(a.x, fmax(a.y, a.z)); }
INLINE real maxabs3(real3 a) { return fmax(fabs(a.x), fmax(fabs(a.y), fabs(a.z))); }
INLINE bool real_finite(real x) { return x - x == 0; }   /* false for NaN and ±Inf alone */
#if !defined(SPECTRAL) && !defined(GREY)
INLINE real spec_max(spec a) { return max3(a); }
INLINE bool is_black(spec s) { return s.x == 0 && s.y == 0 && s.z == 0; }
INLINE bool spec_finite(spec s) {
    return !(isnan(s.x) || isnan(s.y) || isnan(s.z) || isinf(s.x) || isinf(s.y) || isinf(s.z));
}
#endif

/* Power heuristic with β = 2 (Veach 1997, eq. 9.13), for one sample from each of two strategies. */
INLINE real power_heuristic(real pa, real pb) {
    real a = pa * pa, b = pb * pb;
    return a / (a + b);
}

/* real.cl — numeric types and the vector algebra.
 * `real` is float (the default, built with -cl-single-precision-constant so that literals stay fp32) or
 * double (-DREAL_FP64, needs cl_khr_fp64). `acc_t` is the type of the per-pixel moment sums: double
 * whenever the device has cl_khr_fp64 (-DACC_FP64), so that the moments are accumulated in float64.
 *
 * Vectors are structs of scalars, not OpenCL vector types, and their algebra is functions. The tracer advances a
 * work-group's paths in lockstep (render.cl), and PoCL turns the code between two barriers into a loop over the
 * work-items, which LLVM vectorises one path per SIMD lane only when that code holds no vector-typed value (LLVM
 * 14's loop vectoriser refuses them: "instruction return type cannot be vectorized"). A struct of scalars
 * becomes scalars after inlining, with one caveat: the x86-64 calling convention passes a struct of at most
 * 16 bytes of floats in vector registers, as <2 x float>, and that vector survives inlining. The fp32 structs
 * are therefore padded past 16 bytes (REAL_PAD), which makes the convention pass them in memory, and memory
 * an inlined copy turns into scalars (docs/architecture.md, "The lockstep tracer"). */
#if defined(REAL_FP64) || defined(ACC_FP64)
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
#endif

#ifdef REAL_FP64
typedef double real;
#define REAL_EPS DBL_EPSILON
#define REAL_INF ((double)INFINITY)
#define REAL_PAD2
#define REAL_PAD3
#define REAL_PAD4
#else
typedef float real;
#define REAL_EPS FLT_EPSILON
#define REAL_INF INFINITY
#define REAL_PAD2 real pad_[3];   /* 8 + 12 bytes: passed in memory, never as <2 x float> (above) */
#define REAL_PAD3 real pad_[2];   /* 12 + 8 */
#define REAL_PAD4 real pad_[1];   /* 16 + 4 */
#endif
typedef struct { real x, y; REAL_PAD2 } real2;
typedef struct { real x, y, z; REAL_PAD3 } real3;
typedef struct { real x, y, z, w; REAL_PAD4 } real4;

/* PoCL 3.0 leaves OpenCL builtins as out-of-line calls in a kernel this size, and does not inline large helper
 * functions: that made the tracer ~5x slower than a single-purpose kernel. The helpers are forced inline, and the
 * hot scalar builtins go to clang's builtins, which compile to single instructions (sqrt, min/max, abs,
 * copysign are exact in IEEE arithmetic; sin/cos come from the C library, within 1 ulp). */
#define INLINE inline __attribute__((always_inline))
#define OVERLOAD inline __attribute__((always_inline, overloadable))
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

#ifdef ACC_FP64
typedef double acc_t;
#else
typedef float acc_t;
#endif

#define PI      3.14159265358979323846
#define INV_PI  0.31830988618379067154
#define INV_4PI 0.07957747154594766788

/* The algebra, overloaded on real, real2, real3 and real4, so that code generic in the radiance type `spec`
 * (below) reads the same whichever it is: add(a, b) = a + b, sub(a, b) = a − b, mul(a, b) componentwise or by
 * a scalar on either side, div(a, s) = a / s, neg(a) = −a; dot, cross, length, normalize on real3. */
INLINE real2 v2(real x, real y) { real2 r; r.x = x; r.y = y; return r; }
INLINE real3 v3(real x, real y, real z) { real3 r; r.x = x; r.y = y; r.z = z; return r; }
INLINE real4 v4(real x, real y, real z, real w) { real4 r; r.x = x; r.y = y; r.z = z; r.w = w; return r; }

OVERLOAD real add(real a, real b) { return a + b; }
OVERLOAD real sub(real a, real b) { return a - b; }
OVERLOAD real mul(real a, real b) { return a * b; }
OVERLOAD real div(real a, real b) { return a / b; }
OVERLOAD real neg(real a) { return -a; }

OVERLOAD real2 add(real2 a, real2 b) { return v2(a.x + b.x, a.y + b.y); }
OVERLOAD real2 sub(real2 a, real2 b) { return v2(a.x - b.x, a.y - b.y); }
OVERLOAD real2 mul(real2 a, real2 b) { return v2(a.x * b.x, a.y * b.y); }
OVERLOAD real2 mul(real2 a, real s) { return v2(a.x * s, a.y * s); }
OVERLOAD real2 mul(real s, real2 a) { return v2(s * a.x, s * a.y); }
OVERLOAD real2 div(real2 a, real s) { return v2(a.x / s, a.y / s); }
OVERLOAD real2 neg(real2 a) { return v2(-a.x, -a.y); }

OVERLOAD real3 add(real3 a, real3 b) { return v3(a.x + b.x, a.y + b.y, a.z + b.z); }
OVERLOAD real3 sub(real3 a, real3 b) { return v3(a.x - b.x, a.y - b.y, a.z - b.z); }
OVERLOAD real3 mul(real3 a, real3 b) { return v3(a.x * b.x, a.y * b.y, a.z * b.z); }
OVERLOAD real3 mul(real3 a, real s) { return v3(a.x * s, a.y * s, a.z * s); }
OVERLOAD real3 mul(real s, real3 a) { return v3(s * a.x, s * a.y, s * a.z); }
OVERLOAD real3 div(real3 a, real s) { return v3(a.x / s, a.y / s, a.z / s); }
OVERLOAD real3 neg(real3 a) { return v3(-a.x, -a.y, -a.z); }

OVERLOAD real4 add(real4 a, real4 b) { return v4(a.x + b.x, a.y + b.y, a.z + b.z, a.w + b.w); }
OVERLOAD real4 sub(real4 a, real4 b) { return v4(a.x - b.x, a.y - b.y, a.z - b.z, a.w - b.w); }
OVERLOAD real4 mul(real4 a, real4 b) { return v4(a.x * b.x, a.y * b.y, a.z * b.z, a.w * b.w); }
OVERLOAD real4 mul(real4 a, real s) { return v4(a.x * s, a.y * s, a.z * s, a.w * s); }
OVERLOAD real4 mul(real s, real4 a) { return v4(s * a.x, s * a.y, s * a.z, s * a.w); }
OVERLOAD real4 div(real4 a, real s) { return v4(a.x / s, a.y / s, a.z / s, a.w / s); }
OVERLOAD real4 neg(real4 a) { return v4(-a.x, -a.y, -a.z, -a.w); }

INLINE real dot(real3 a, real3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
INLINE real3 cross(real3 a, real3 b) {
    return v3(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}
INLINE real length(real3 v) { return sqrt(dot(v, v)); }
INLINE real3 normalize(real3 v) { return mul(v, 1 / length(v)); }

#ifdef SPECTRAL
/* Spectral radiance at the path's four wavelengths (spectrum.cl). */
typedef real4 spec;
INLINE spec spec_fill(real s) { return v4(s, s, s, s); }
INLINE real spec_max(spec a) { return fmax(fmax(a.x, a.y), fmax(a.z, a.w)); }
INLINE bool is_black(spec s) { return s.x == 0 && s.y == 0 && s.z == 0 && s.w == 0; }
INLINE bool spec_finite(spec s) { return !(isnan(s.x + s.y + s.z + s.w) || isinf(s.x + s.y + s.z + s.w)); }
#elif defined(GREY)
/* A grey scene (every albedo, radiance and intensity has equal channels): the three RGB channels of a path are
 * equal, so one real carries them; the film writes it to R, G and B. */
typedef real spec;
INLINE spec spec_fill(real s) { return s; }
INLINE real spec_max(spec a) { return a; }
INLINE bool is_black(spec s) { return s == 0; }
INLINE bool spec_finite(spec s) { return !(isnan(s) || isinf(s)); }
#else
/* RGB radiance (linear sRGB primaries). */
typedef real3 spec;
#endif

/* A record's three consecutive reals. The offsets 1 and 2 are written as ONE_ = (get_local_size(0) > 0), which
 * PoCL knows only once it builds the work-group function: its first optimisation runs LLVM's SLP vectoriser on
 * the single work-item's code, which would fuse the x and y of adjacent loads into a <2 x float> that then keeps
 * the lockstep step scalar (real.cl's header); at that stage it cannot see that the loads are adjacent, and
 * after it ONE_ folds to 1. Any implementation gives ONE_ = 1. */
#define ONE_ ((int)(get_local_size(0) > 0))
OVERLOAD real3 load3(__global const real* p) { return v3(p[0], p[ONE_], p[ONE_ + ONE_]); }
OVERLOAD real3 load3(const real* p) { return v3(p[0], p[1], p[2]); }   /* a cached record (hit.cl) */
/* The index of a record among n of its kind, folded to 0 when the scene has exactly one (n is a compile-time
 * count: N_SPHERES, N_MATERIALS, N_EMITTERS ...), so that what is computed from it is the same for every path of
 * the work-group (a primitive id, the emitter's table entries of time.cl and motion.cl). Such a record itself is
 * read from the record cache (hit.cl): per-path addresses would be gathers, which LLVM 14 does not emit for
 * CPUs without fast gathers (AMD's, or Intel's before AVX-512) and scalarises. */
#define RECORD_INDEX(n, i) ((n) == 1 ? 0 : (i))
/* integer min, max and clamp, and ilogb of a finite non-zero x (or ≤ −127 / −1023 for subnormals), inline:
 * PoCL calls its builtins for these out of line, and a call keeps the lockstep step scalar */
INLINE int imin(int a, int b) { return a < b ? a : b; }
INLINE int imax(int a, int b) { return a > b ? a : b; }
INLINE int iclamp(int x, int lo, int hi) { return imin(imax(x, lo), hi); }
#ifdef REAL_FP64
INLINE int exponent_of(real x) { return (int)((as_ulong(x) >> 52) & 0x7ff) - 1023; }
#else
INLINE int exponent_of(real x) { return (int)((as_uint(x) >> 23) & 0xff) - 127; }
#endif
INLINE real max3(real3 a) { return fmax(a.x, fmax(a.y, a.z)); }
INLINE real maxabs3(real3 a) { return fmax(fabs(a.x), fmax(fabs(a.y), fabs(a.z))); }
INLINE bool real_finite(real x) { return x - x == 0; }   /* false for NaN and ±Inf alone */
#if !defined(SPECTRAL) && !defined(GREY)
INLINE spec spec_fill(real s) { return v3(s, s, s); }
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

/* bsdf.cl — the BSDF interface (docs/architecture.md) and the dispatch to the models this scene uses (BSDF_* flags).
 * All directions are local (z = normal) and point away from the surface.
 *   bsdf_eval(b, wi, wo)   f(ω_i, ω_o)
 *   bsdf_pdf(b, wi, wo)    solid-angle density of sampling ω_i given ω_o
 *   bsdf_sample(b, wo, u)  ω_i, weight = f |cos θ_i| / pdf exactly as returned, pdf, flags (delta lobes flagged)
 * Material record (MATERIAL_STRIDE reals, reference_renderer/layout.py): type id, albedo rgb, up to 60 model
 * parameters. */
#define BSDF_FLAG_DELTA 1
#define BSDF_FLAG_TRANSMISSION 2

/* The model parameters stay in the material record (p[0..59]) and are read where a model needs them. */
typedef struct { int type; spec albedo; __global const real* p; } Bsdf;
typedef struct { real3 wi; spec weight; real pdf; int flags; } BsdfSample;

#define BSDF_ID_LAMBERT 0
#define BSDF_ID_OREN_NAYAR 1
#define BSDF_ID_PHONG 2
#define BSDF_ID_CONDUCTOR 3
#define BSDF_ID_DIELECTRIC 4
#define BSDF_ID_MIRROR 5
#define BSDF_ID_ROUGH_DIELECTRIC 6
#define BSDF_ID_COMPENSATED_CONDUCTOR 7

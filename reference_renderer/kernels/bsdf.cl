/* bsdf.cl — the BSDF interface (docs/architecture.md, docs/adding-a-bsdf.md); the dispatch to the compiled models
 * is bsdf_dispatch.cl.
 * All directions are local (z = normal) and point away from the surface.
 *   bsdf_eval(b, wi, wo)   f(ω_i, ω_o)
 *   bsdf_pdf(b, wi, wo)    solid-angle density of sampling ω_i given ω_o
 *   bsdf_sample(b, wo, u)  ω_i, weight = f |cos θ_i| / pdf exactly as returned, pdf, flags (delta lobes flagged)
 * Material record (MATERIAL_STRIDE reals, reference_renderer/layout.py): type id, albedo rgb, up to 60 model
 * parameters. */
#define BSDF_FLAG_DELTA 1
#define BSDF_FLAG_TRANSMISSION 2

/* The model parameters stay in the material record (p[0..59]) and are read where a model needs them. */
typedef struct { int type; spec albedo; MaterialRec p; } Bsdf;
typedef struct { real3 wi; spec weight; real pdf; int flags; } BsdfSample;
/* The type ids BSDF_ID_<NAME> and the list of compiled models BSDF_MODELS(X) are generated per build from the
 * BSDF registry (reference_renderer/bsdfs.py, dispatch_prelude). */

/* bsdf_dispatch.cl — route the interface of bsdf.cl to the models compiled in. BSDF_MODELS(X) expands X(name, id)
 * for each compiled model (generated per build from the registry, reference_renderer/bsdfs.py): one test of the type
 * per model, calling <name>_eval, <name>_pdf, <name>_sample of its .cl file. */

INLINE Bsdf bsdf_load(const SceneData* sc, int m) {
    MaterialRec r = MATERIAL_REC(sc, m);
    Bsdf b;
    b.type = (int)r[0];
    b.albedo = load_spec(sc, r + 1);
    b.p = r + 4;
    return b;
}

/* An if chain per lane, not a switch: the lockstep step must be if-convertible (render.cl), and a work-group's
 * paths may each be at a different model. */
#define BSDF_CASE_EVAL(name, id) if (b->type == id) return name##_eval(b, wi, wo);
#define BSDF_CASE_PDF(name, id) if (b->type == id) return name##_pdf(b, wi, wo);
#define BSDF_CASE_SAMPLE(name, id) if (b->type == id) return name##_sample(b, wo, u);

INLINE spec bsdf_eval(const Bsdf* b, real3 wi, real3 wo) {
    BSDF_MODELS(BSDF_CASE_EVAL)
    return spec_fill(0);
}

INLINE real bsdf_pdf(const Bsdf* b, real3 wi, real3 wo) {
    BSDF_MODELS(BSDF_CASE_PDF)
    return 0;
}

INLINE BsdfSample bsdf_sample(const Bsdf* b, real3 wo, real3 u) {
    BSDF_MODELS(BSDF_CASE_SAMPLE)
    BsdfSample s; s.wi = v3(0, 0, 1); s.weight = spec_fill(0); s.pdf = 0; s.flags = 0; return s;
}

/* bsdf_dispatch.cl — route the interface of bsdf.cl to the models compiled in (BSDF_* flags). */

INLINE Bsdf bsdf_load(const SceneData* sc, int m) {
    __global const real* r = sc->materials + MATERIAL_STRIDE * m;
    Bsdf b;
    b.type = (int)r[0];
    b.albedo = load_spec(sc, r + 1);
    b.p = r + 4;
    return b;
}

INLINE spec bsdf_eval(const Bsdf* b, real3 wi, real3 wo) {
    switch (b->type) {
#ifdef BSDF_LAMBERT
    case BSDF_ID_LAMBERT: return lambert_eval(b, wi, wo);
#endif
#ifdef BSDF_OREN_NAYAR
    case BSDF_ID_OREN_NAYAR: return oren_nayar_eval(b, wi, wo);
#endif
#ifdef BSDF_PHONG
    case BSDF_ID_PHONG: return phong_eval(b, wi, wo);
#endif
#ifdef BSDF_CONDUCTOR
    case BSDF_ID_CONDUCTOR: return conductor_eval(b, wi, wo);
#endif
#ifdef BSDF_DIELECTRIC
    case BSDF_ID_DIELECTRIC: return dielectric_eval(b, wi, wo);
#endif
#ifdef BSDF_MIRROR
    case BSDF_ID_MIRROR: return mirror_eval(b, wi, wo);
#endif
#ifdef BSDF_ROUGH_DIELECTRIC
    case BSDF_ID_ROUGH_DIELECTRIC: return rough_dielectric_eval(b, wi, wo);
#endif
#ifdef BSDF_COMPENSATED_CONDUCTOR
    case BSDF_ID_COMPENSATED_CONDUCTOR: return compensated_conductor_eval(b, wi, wo);
#endif
    default: return (spec)(0);
    }
}

INLINE real bsdf_pdf(const Bsdf* b, real3 wi, real3 wo) {
    switch (b->type) {
#ifdef BSDF_LAMBERT
    case BSDF_ID_LAMBERT: return lambert_pdf(b, wi, wo);
#endif
#ifdef BSDF_OREN_NAYAR
    case BSDF_ID_OREN_NAYAR: return oren_nayar_pdf(b, wi, wo);
#endif
#ifdef BSDF_PHONG
    case BSDF_ID_PHONG: return phong_pdf(b, wi, wo);
#endif
#ifdef BSDF_CONDUCTOR
    case BSDF_ID_CONDUCTOR: return conductor_pdf(b, wi, wo);
#endif
#ifdef BSDF_DIELECTRIC
    case BSDF_ID_DIELECTRIC: return dielectric_pdf(b, wi, wo);
#endif
#ifdef BSDF_MIRROR
    case BSDF_ID_MIRROR: return mirror_pdf(b, wi, wo);
#endif
#ifdef BSDF_ROUGH_DIELECTRIC
    case BSDF_ID_ROUGH_DIELECTRIC: return rough_dielectric_pdf(b, wi, wo);
#endif
#ifdef BSDF_COMPENSATED_CONDUCTOR
    case BSDF_ID_COMPENSATED_CONDUCTOR: return compensated_conductor_pdf(b, wi, wo);
#endif
    default: return 0;
    }
}

INLINE BsdfSample bsdf_sample(const Bsdf* b, real3 wo, real3 u) {
    switch (b->type) {
#ifdef BSDF_LAMBERT
    case BSDF_ID_LAMBERT: return lambert_sample(b, wo, u);
#endif
#ifdef BSDF_OREN_NAYAR
    case BSDF_ID_OREN_NAYAR: return oren_nayar_sample(b, wo, u);
#endif
#ifdef BSDF_PHONG
    case BSDF_ID_PHONG: return phong_sample(b, wo, u);
#endif
#ifdef BSDF_CONDUCTOR
    case BSDF_ID_CONDUCTOR: return conductor_sample(b, wo, u);
#endif
#ifdef BSDF_DIELECTRIC
    case BSDF_ID_DIELECTRIC: return dielectric_sample(b, wo, u);
#endif
#ifdef BSDF_MIRROR
    case BSDF_ID_MIRROR: return mirror_sample(b, wo, u);
#endif
#ifdef BSDF_ROUGH_DIELECTRIC
    case BSDF_ID_ROUGH_DIELECTRIC: return rough_dielectric_sample(b, wo, u);
#endif
#ifdef BSDF_COMPENSATED_CONDUCTOR
    case BSDF_ID_COMPENSATED_CONDUCTOR: return compensated_conductor_sample(b, wo, u);
#endif
    default: { BsdfSample s; s.wi = (real3)(0, 0, 1); s.weight = (spec)(0); s.pdf = 0; s.flags = 0; return s; }
    }
}

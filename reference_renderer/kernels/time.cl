/* time.cl — the shutter and time-varying emission (-DTIME; the modulation under -DEMIT_TIME).
 *
 * Each camera sample carries one time t, uniform over the shutter: t = t0 + (t1 − t0) u, pdf 1/(t1 − t0), so
 * the pixel estimates the shutter average (1/(t1 − t0)) ∫ L(t) dt (a box shutter); t = t0 when t1 = t0. u comes
 * from a block of the counter-based generator that no bounce reaches (TIME_BLOCK), so the path's other numbers
 * are those of the same sample without time, and t depends only on (seed, pixel, sample index).
 * tdata[0], tdata[1] = t0, t1; tmap (see reference_renderer/motion.py) maps a primitive or an emitter to its
 * time record in tdata, or −1. */
#define TIME_BLOCK 0xFFFFFFFFu
/* TMAP_EMITTERS (reference_renderer/layout.py): the slot of the emitter table in tmap's header. */

INLINE real shutter_time(__global const real* tdata, uint pixel, uint sample, uint seed) {
    Sampler s; sampler_init(&s, pixel, sample, seed); s.block = TIME_BLOCK;
    real u = next4(&s).a;
    return tdata[0] + (tdata[1] - tdata[0]) * u;
}

/* The time record of primitive (kind, index) or emitter (TMAP_EMITTERS, index), −1 if it has none. */
INLINE int time_record(const SceneData* sc, int table, int index) { return sc->tmap[sc->tmap[table] + index]; }

#ifdef EMIT_TIME
/* L_e(t) = L_e · (1 + a sin(2π t / P + φ)), record (a, P, φ). */
INLINE real emission_modulation(const SceneData* sc, int e) {
    int m = time_record(sc, TMAP_EMITTERS, e);
    if (m < 0) return 1;
    __global const real* r = sc->tdata + m;
    return 1 + r[0] * sin((real)(2 * PI) * sc->time / r[1] + r[2]);
}
#endif

/* integrator.cl — unidirectional path tracing of
 *     L_o(x, ω_o) = L_e(x, ω_o) + ∫ f(x, ω_i, ω_o) L_i(x, ω_i) |cos θ_i| dω_i,
 * the Neumann series of the Fredholm equation sampled one path at a time (Kajiya 1986).
 *
 * depth counts scattering events; emission found after `depth` of them belongs to the depth-th term, and the
 * path stops once depth == max_depth (0: emission seen directly only). With NEE (-DNEE) each non-delta vertex
 * also picks one emitter uniformly and a point on it; its contribution and that of BSDF-sampled rays which hit
 * an emitter are weighted by the power heuristic (Veach & Guibas 1995), so every path length is counted once.
 * Point lights can only be reached by NEE and are always connected, with weight 1. Russian roulette (-DRR):
 * from rr_start scattering events on, the path survives with q = min(1, max channel of β) and β /= q.
 *
 * The irradiance probe starts at a virtual white Lambertian vertex (depth −1): E = π L_o there.
 *
 * A non-finite quantity met on a path (a ray, a shading direction, a light point or pdf, a BSDF sample's pdf or
 * direction) ends the path with L = NaN: the sample is counted as NaN by the film (render.cl) and the gate fails
 * on it. Such a quantity must never end a path as if it had merely found nothing, which would hide it as a
 * darker image. Each test is one comparison on a sum of squares (a NaN or Inf anywhere in a vector makes it
 * NaN or Inf; reference_renderer/limits.py keeps finite coordinates' squares representable), since a test per
 * component cost a quarter of the tracer's speed. */

/* The state of a path between vertices: everything path_step reads and writes. */
typedef struct {
    Ray ray; Hit hit;
    spec L, beta;
    real pdf_prev;        /* solid-angle pdf of the BSDF sample that produced `ray` */
    int depth;            /* scattering events so far (−1: the irradiance probe's virtual vertex is next) */
    bool prev_delta;      /* camera rays and delta lobes take no MIS weight */
    bool have_hit;        /* `hit` is already known (the virtual vertex): no ray to trace first */
    bool done;
} PathState;

/* End the path because a quantity on it is not finite: the sample is counted as NaN, never as zero. */
INLINE void path_fail(PathState* ps) { ps->L = spec_fill(NAN); ps->done = true; }

INLINE void path_start(PathState* ps, Ray ray, bool start_virtual, Hit hit) {
    ps->ray = ray; ps->hit = hit;
    ps->L = spec_fill(0); ps->beta = spec_fill(1);
    ps->pdf_prev = 0; ps->prev_delta = true;
    ps->depth = start_virtual ? -1 : 0;
    ps->have_hit = start_virtual;
    ps->done = false;
}

/* One vertex: trace the ray (emission found there, MIS-weighted), then at the hit NEE and the BSDF sample that
 * makes the next ray, and roulette. Sets ps->done when the path ends; a path is `while (!done) path_step`. */
INLINE void path_step(const SceneData* sc, Sampler* rng, PathState* ps, int max_depth, int rr_start,
                      uint* vertices) {
    if (!ps->have_hit) {
        if (!real_finite(dot(ps->ray.o, ps->ray.o) + dot(ps->ray.d, ps->ray.d))) { path_fail(ps); return; }
        if (!scene_intersect(sc, &ps->ray, &ps->hit)) {
#ifdef HAS_ENV
            real w = 1;
#ifdef NEE
            if (!ps->prev_delta) w = power_heuristic(ps->pdf_prev, sc->env_pdf_select * (real)INV_4PI);
#endif
            ps->L = add(ps->L, mul(mul(ps->beta, w), load_spec(sc, emitter_rec(sc, sc->env_emitter))));
#endif
            ps->done = true; return;
        }
        *vertices += 1;
#ifdef HAS_AREA_EMITTERS
        if (ps->hit.emitter >= 0) {
            spec Le = emitted_radiance(sc, ps->hit.emitter, ps->hit.p, ps->hit.n, neg(ps->ray.d));
            if (!is_black(Le)) {
                real w = 1;
#ifdef NEE
                if (!ps->prev_delta)
                    w = power_heuristic(ps->pdf_prev, emitter_pdf_solid_angle(sc, ps->hit.emitter, ps->hit.t,
                                                                              dot(ps->hit.n, ps->ray.d)));
#endif
                ps->L = add(ps->L, mul(mul(ps->beta, w), Le));
            }
        }
#endif
    }
    ps->have_hit = false;
    if (ps->depth == max_depth) { ps->done = true; return; }

    Bsdf b;
    if (ps->depth < 0) { b.type = BSDF_ID_LAMBERT; b.albedo = spec_fill(1); b.p = MATERIAL_REC(sc, 0); }
    else b = bsdf_load(sc, ps->hit.material);
    Frame fr = frame_from_normal(ps->hit.n);
    real3 wo = ps->depth < 0 ? v3(0, 0, 1) : to_local(&fr, neg(ps->ray.d));
    if (!real_finite(dot(wo, wo))) { path_fail(ps); return; }   /* a singular shading frame or normal */

#ifdef NEE
    {   /* next-event estimation: one emitter, uniformly chosen */
        U4 un = next4(rng);
        real us = un.a; real2 u = v2(un.b, un.c); real u3 = un.d;
        int e = (int)(us * sc->n_emitters);
        e = RECORD_INDEX(N_EMITTERS, imin(e, sc->n_emitters - 1));
        real3 wi; real dist, pdf_l = 0; int target = NO_PRIM; spec Le = spec_fill(0);
        Ray sr;
        if (EMITTER_INFO_OF(sc, e)[0] == EMIT_ENV) {
            wi = square_to_sphere(u);
            sr = spawn_ray(sc, &ps->hit, wi);
            dist = REAL_INF; pdf_l = sc->env_pdf_select * (real)INV_4PI;
            Le = load_spec(sc, emitter_rec(sc, e));
        } else {
            AreaSample a = emitter_sample_area(sc, e, u, u3);
            if (!real_finite(a.pdf_area + dot(a.p, a.p))) { path_fail(ps); return; }
            if (a.pdf_area > 0 && connect_to(sc, &ps->hit, a.p, &sr, &dist)) {
                wi = sr.d;
                real cos_l = -dot(a.n, wi);
                if (cos_l != 0) {   /* edge-on (a planar emitter from its own plane): no light, pdf_l = ∞ */
                    Le = emitted_radiance(sc, e, a.p, a.n, neg(wi));
                    pdf_l = sc->env_pdf_select * a.pdf_area * dist * dist / fabs(cos_l);
                    target = a.prim;
                }
            }
        }
        if (!real_finite(pdf_l)) { path_fail(ps); return; }
        if (pdf_l > 0 && !is_black(Le)) {
            real3 wil = to_local(&fr, wi);
            spec f = bsdf_eval(&b, wil, wo);
            if (!is_black(f) && !scene_occluded(sc, sr.o, wi, dist, ps->hit.prim, target)) {
                real w = power_heuristic(pdf_l, bsdf_pdf(&b, wil, wo));
                ps->L = add(ps->L, mul(mul(mul(mul(ps->beta, f), fabs(wil.z)), Le), w / pdf_l));
            }
        }
    }
#endif
#ifdef POINT_LIGHTS
    for (int i = 0; i < sc->n_points; ++i) {   /* E = I cos θ / d² from each point light */
        PointRec pl = POINT_REC(sc, i);
        Ray sr; real dist;
        if (!connect_to(sc, &ps->hit, load3(pl), &sr, &dist)) continue;
        real3 wil = to_local(&fr, sr.d);
        spec f = bsdf_eval(&b, wil, wo);
        if (!is_black(f) && !scene_occluded(sc, sr.o, sr.d, dist, ps->hit.prim, NO_PRIM))
            ps->L = add(ps->L, div(mul(mul(mul(ps->beta, f), fabs(wil.z)), load_spec(sc, pl + 3)), dist * dist));
    }
#endif
    U4 ub = next4(rng);   /* BSDF sample 3 + roulette 1 */
    BsdfSample bs = bsdf_sample(&b, wo, v3(ub.a, ub.b, ub.c));
    if (!real_finite(bs.pdf > 0 ? bs.pdf + dot(bs.wi, bs.wi) : bs.pdf)) { path_fail(ps); return; }
    if (!(bs.pdf > 0) || is_black(bs.weight)) { ps->done = true; return; }
    ps->beta = mul(ps->beta, bs.weight);
    ps->depth++;
    /* A NaN or Inf throughput would defeat roulette (fmin/fmax drop NaN) and never end the path: end it
     * here and hand the non-finite value on, so that the sample is counted as NaN/Inf, not lost. */
    if (!spec_finite(ps->beta)) {
        ps->L = add(ps->L, ps->beta);
        ps->done = true; return;
    }
    ps->pdf_prev = bs.pdf;
    ps->prev_delta = (bs.flags & BSDF_FLAG_DELTA) != 0;
    ps->ray = spawn_ray(sc, &ps->hit, to_world(&fr, bs.wi));
#ifdef RR
    if (ps->depth >= rr_start) {
        real q = fmin((real)1, spec_max(ps->beta));
        if (ub.d >= q) { ps->done = true; return; }
        ps->beta = mul(ps->beta, 1 / q);   /* one division, not one per channel */
    }
#endif
}

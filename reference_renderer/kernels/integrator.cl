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
 * The irradiance probe starts at a virtual white Lambertian vertex (depth −1): E = π L_o there. */

INLINE spec path_trace(const SceneData* sc, Sampler* rng, Ray ray, bool start_virtual, Hit hit,
                       int max_depth, int rr_start, uint* vertices) {
    spec L = (spec)(0), beta = (spec)(1);
    real pdf_prev = 0;            /* solid-angle pdf of the BSDF sample that produced `ray` */
    bool prev_delta = true;       /* camera rays and delta lobes take no MIS weight */
    int depth = start_virtual ? -1 : 0;
    bool have_hit = start_virtual;
    for (;;) {
        if (!have_hit) {
            if (!scene_intersect(sc, &ray, &hit)) {
#ifdef HAS_ENV
                real w = 1;
#ifdef NEE
                if (!prev_delta) w = power_heuristic(pdf_prev, sc->env_pdf_select * (real)INV_4PI);
#endif
                L += beta * w * load_spec(sc, emitter_rec(sc, sc->env_emitter));
#endif
                break;
            }
            *vertices += 1;
#ifdef HAS_AREA_EMITTERS
            if (hit.emitter >= 0) {
                spec Le = emitted_radiance(sc, hit.emitter, hit.p, hit.n, -ray.d);
                if (!is_black(Le)) {
                    real w = 1;
#ifdef NEE
                    if (!prev_delta)
                        w = power_heuristic(pdf_prev,
                                            emitter_pdf_solid_angle(sc, hit.emitter, hit.t, dot(hit.n, ray.d)));
#endif
                    L += beta * w * Le;
                }
            }
#endif
        }
        have_hit = false;
        if (depth == max_depth) break;

        Bsdf b;
        if (depth < 0) { b.type = BSDF_ID_LAMBERT; b.albedo = (spec)(1); b.p = sc->materials; }
        else b = bsdf_load(sc, hit.material);
        Frame fr = frame_from_normal(hit.n);
        real3 wo = depth < 0 ? v3(0, 0, 1) : to_local(&fr, -ray.d);

#ifdef NEE
        {   /* next-event estimation: one emitter, uniformly chosen */
            U4 un = next4(rng);
            real us = un.a; real2 u = (real2)(un.b, un.c); real u3 = un.d;
            int e = min((int)(us * sc->n_emitters), sc->n_emitters - 1);
            real3 wi; real dist, pdf_l = 0; int target = NO_PRIM; spec Le = (spec)(0);
            Ray sr;
            if (sc->emitter_info[4 * e] == EMIT_ENV) {
                wi = square_to_sphere(u);
                sr = spawn_ray(sc, &hit, wi);
                dist = REAL_INF; pdf_l = sc->env_pdf_select * (real)INV_4PI; Le = load_spec(sc, emitter_rec(sc, e));
            } else {
                AreaSample a = emitter_sample_area(sc, e, u, u3);
                if (a.pdf_area > 0 && connect_to(sc, &hit, a.p, &sr, &dist)) {
                    wi = sr.d;
                    real cos_l = dot(a.n, -wi);
                    Le = emitted_radiance(sc, e, a.p, a.n, -wi);
                    pdf_l = sc->env_pdf_select * a.pdf_area * dist * dist / fabs(cos_l);
                    target = a.prim;
                }
            }
            if (pdf_l > 0 && !is_black(Le)) {
                real3 wil = to_local(&fr, wi);
                spec f = bsdf_eval(&b, wil, wo);
                if (!is_black(f) && !scene_occluded(sc, sr.o, wi, dist, hit.prim, target)) {
                    real w = power_heuristic(pdf_l, bsdf_pdf(&b, wil, wo));
                    L += beta * f * fabs(wil.z) * Le * (w / pdf_l);
                }
            }
        }
#endif
#ifdef POINT_LIGHTS
        for (int i = 0; i < sc->n_points; ++i) {   /* E = I cos θ / d² from each point light */
            __global const real* pl = sc->points + 6 * i;
            Ray sr; real dist;
            if (!connect_to(sc, &hit, load3(pl), &sr, &dist)) continue;
            real3 wil = to_local(&fr, sr.d);
            spec f = bsdf_eval(&b, wil, wo);
            if (!is_black(f) && !scene_occluded(sc, sr.o, sr.d, dist, hit.prim, NO_PRIM))
                L += beta * f * fabs(wil.z) * load_spec(sc, pl + 3) / (dist * dist);
        }
#endif
        U4 ub = next4(rng);   /* BSDF sample 3 + roulette 1 */
        BsdfSample bs = bsdf_sample(&b, wo, v3(ub.a, ub.b, ub.c));
        if (!(bs.pdf > 0) || is_black(bs.weight)) break;
        beta *= bs.weight;
        depth++;
        /* A NaN or Inf throughput would defeat roulette (fmin/fmax drop NaN) and never end the path: end it
         * here and hand the non-finite value on, so that the sample is counted as NaN/Inf, not lost. */
        if (!spec_finite(beta)) {
            L += beta;
            break;
        }
        pdf_prev = bs.pdf;
        prev_delta = (bs.flags & BSDF_FLAG_DELTA) != 0;
        ray = spawn_ray(sc, &hit, to_world(&fr, bs.wi));
#ifdef RR
        if (depth >= rr_start) {
            real q = fmin((real)1, spec_max(beta));
            if (ub.d >= q) break;
            beta *= 1 / q;   /* one division, not one per channel */
        }
#endif
    }
    return L;
}

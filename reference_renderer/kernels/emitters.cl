/* emitters.cl — area emitters (uniform or a spherical cap), the constant environment, and their sampling
 * for next-event estimation. An area emitter emits on its front side (the side of its oriented normal), or
 * on both when two-sided; its NEE samples are uniform over the emitting area A (pdf_A = 1/A), and the solid-
 * angle density at a shading point x is pdf_ω = pdf_A · |x − q|² / |cos θ_q| (Veach 1997, eq. 8.10). */
/* Records (reference_renderer/layout.py): EMITTER_STRIDE reals per emitter (radiance rgb, axis xyz, cos cap, area,
 * centre xyz, -, two-sided, ...), kinds EMIT_AREA / EMIT_ENV, profiles PROFILE_UNIFORM / PROFILE_CAP, and
 * EMIT_TRI_STRIDE reals per emitting triangle (v0, e1, e2, triangle id in the BVH order). */

INLINE EmitterRec emitter_rec(const SceneData* sc, int e) { return EMITTER_REC(sc, e); }

/* Radiance leaving emitter e at point p (normal n) in the unit direction w. */
INLINE spec emitted_radiance(const SceneData* sc, int e, real3 p, real3 n, real3 w) {
    e = RECORD_INDEX(N_EMITTERS, e);
    EmitterRec er = emitter_rec(sc, e);
    real c = dot(n, w);
    if (!(c > 0 || (er[12] != 0 && c < 0))) return spec_fill(0);
#ifdef EMIT_CAP
    /* cap profile: emits where the direction from the centre is within the cap around the axis */
    if (EMITTER_INFO_OF(sc, e)[2] == PROFILE_CAP && dot(normalize(sub(p, load3(er + 8))), load3(er + 3)) < er[6])
        return spec_fill(0);
#endif
#ifdef EMIT_TIME
    return mul(load_spec(sc, er), emission_modulation(sc, e));   /* L_e(t), time.cl */
#else
    return load_spec(sc, er);
#endif
}

typedef struct { real3 p, n; int prim; real pdf_area; } AreaSample;

INLINE AreaSample emitter_sample_area(const SceneData* sc, int e, real2 u, real u3) {
    e = RECORD_INDEX(N_EMITTERS, e);
    EmitterRec er = emitter_rec(sc, e);
    int prim = EMITTER_INFO_OF(sc, e)[1];
    AreaSample a;
    a.pdf_area = 1 / er[7];
    a.prim = prim;
    /* by the kind of the emitting primitive (an if/else chain, not a switch: LLVM 14 cannot if-convert a switch) */
    int kind = PRIM_KIND(prim);
#ifdef HAS_SPHERES
    if (kind == PRIM_SPHERE) {
        SphereRec s = SPHERE_REC(sc, PRIM_INDEX(prim));
        real3 dir = square_to_sphere(u);
#ifdef EMIT_CAP
        if (EMITTER_INFO_OF(sc, e)[2] == PROFILE_CAP) {
            Frame f = frame_from_normal(load3(er + 3));
            dir = to_world(&f, square_to_cap(u, er[6]));
        }
#endif
        a.p = add(load3(s), mul(s[3], dir)); a.n = mul(s[4], dir);
    } else
#endif
#ifdef HAS_DISKS
    if (kind == PRIM_DISK) {
        DiskRec s = DISK_REC(sc, PRIM_INDEX(prim));
        Frame f = frame_from_normal(load3(s + 3));
        real2 d = mul(s[6], square_to_disk(u));
        a.p = add(add(load3(s), mul(d.x, f.t)), mul(d.y, f.b)); a.n = f.n;
    } else
#endif
#ifdef HAS_RECTS
    if (kind == PRIM_RECT) {
        RectRec s = RECT_REC(sc, PRIM_INDEX(prim));
        a.p = add(add(load3(s), mul(u.x, load3(s + 3))), mul(u.y, load3(s + 6))); a.n = load3(s + 9);
    } else
#endif
#ifdef HAS_MESHES
    if (kind == PRIM_TRI) {
        /* a triangle by area (binary search of the emitter's CDF), then a uniform point on it */
        int lo = PRIM_INDEX(prim), hi = lo + EMITTER_INFO_OF(sc, e)[3] - 1;
        while (lo < hi) { int mid = (lo + hi) / 2; if (sc->emit_cdf[mid] <= u3) lo = mid + 1; else hi = mid; }
        __global const real* tr = sc->emit_tris + EMIT_TRI_STRIDE * lo;
        real2 b = square_to_triangle(u);
        real3 e1 = load3(tr + 3), e2 = load3(tr + 6);
        a.p = add(add(load3(tr), mul(b.x, e1)), mul(b.y, e2)); a.n = normalize(cross(e1, e2));
        a.prim = PRIM_ID(PRIM_TRI, (int)tr[9]);
    } else
#endif
    { a.pdf_area = 0; a.p = v3(0, 0, 0); a.n = v3(0, 0, 1); }
#ifdef MOTION
    {   /* a moving emitter is sampled in object space and placed at the path's time (motion.cl) */
        int m = PRIM_KIND(prim) == PRIM_TRI ? tri_motion_record(sc, PRIM_INDEX(a.prim))
                                            : time_record(sc, PRIM_KIND(prim), PRIM_INDEX(prim));
        if (m >= 0) {
            Pose ps = motion_at(sc->tdata + m, sc->time);
            a.p = point_to_world(&ps, a.p); a.n = vector_to_world(&ps, a.n);
        }
    }
#endif
    return a;
}

/* Solid-angle density with which NEE picks the direction that hit emitter e at distance t, cosine cos_l. */
INLINE real emitter_pdf_solid_angle(const SceneData* sc, int e, real t, real cos_l) {
    return sc->env_pdf_select * t * t / (emitter_rec(sc, e)[7] * fabs(cos_l));
}

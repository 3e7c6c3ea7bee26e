/* shape_sphere.cl — spheres, either orientation (an inward sphere's normal points to its centre).
 *
 * Intersection with |d| = 1: f = o − c, b = f·d. The discriminant is formed as Δ = r² − |f − b d|²
 * (Haines, Günther & Akenine-Möller, "Precision Improvements for Ray/Sphere Intersection", Ray Tracing Gems,
 * 2019, ch. 7), accurate when r ≪ |f|, and the roots as q = −b − sign(b)√Δ, t₀ = (|f|² − r²)/q, t₁ = q.
 * A ray leaving a point of this sphere has one root at t = 0 and the other at exactly t = −2 f·d. */

INLINE bool sphere_roots(real3 f, real3 d, real r, real* t0, real* t1) {
    real b = dot(f, d);
    real3 h = sub(f, mul(b, d));
    real disc = r * r - dot(h, h);
    if (disc < 0) return false;
    real q = -b - copysign(sqrt(disc), b);
    real c = dot(f, f) - r * r;
    real a0 = (q != 0) ? c / q : 0, a1 = q;
    *t0 = fmin(a0, a1); *t1 = fmax(a0, a1);
    return true;
}

INLINE bool sphere_intersect(SphereRec s, int id, const Ray* ray, real tmax, real* t) {
    real3 c = load3(s); real r = s[3];
    real3 f = sub(ray->o, c);
    if (ray->skip == id) {                     /* leaving this sphere: the other root, in closed form */
        real t1 = -2 * dot(f, ray->d);
        if (t1 > 0 && t1 < tmax) { *t = t1; return true; }
        return false;
    }
    real t0, t1;
    if (!sphere_roots(f, ray->d, r, &t0, &t1)) return false;
    if (t0 > 0 && t0 < tmax) { *t = t0; return true; }
    if (t1 > 0 && t1 < tmax) { *t = t1; return true; }
    return false;
}

/* The hit point is projected back onto the sphere, so that a ray leaving it starts on the surface. */
INLINE void sphere_fill_hit(SphereRec s, int id, const Ray* ray, real t, Hit* h) {
    real3 c = load3(s); real r = s[3];
    real3 n = normalize(sub(add(ray->o, mul(t, ray->d)), c));
    h->t = t; h->p = add(c, mul(r, n)); h->n = mul(s[4], n); h->prim = id;
    h->material = (int)s[5]; h->emitter = (int)s[6];
#ifdef SPHERE_CAPS
    /* a second material on the cap (x − c)/R · axis ≥ cos (a port) */
    if (s[7] >= 0 && dot(n, load3(s + 8)) >= s[11]) h->material = (int)s[7];
#endif
}

/* Does the sphere block the open segment between o (on primitive skip_o) and o + tmax d (on skip_q)? */
INLINE bool sphere_blocks(SphereRec s, int id, real3 o, real3 d, real tmax, int skip_o, int skip_q) {
    real3 c = load3(s); real r = s[3];
    if (id == skip_o && id == skip_q) return false;            /* a chord of one sphere: convex */
    if (id == skip_o) { real t1 = -2 * dot(sub(o, c), d); return t1 > 0 && t1 < tmax; }
    if (id == skip_q) {                                        /* from the far end, looking back */
        real3 q = add(o, mul(tmax, d));
        real t1 = -2 * dot(sub(q, c), neg(d));
        return t1 > 0 && t1 < tmax;
    }
    real t0, t1;
    if (!sphere_roots(sub(o, c), d, r, &t0, &t1)) return false;
    return (t0 > 0 && t0 < tmax) || (t1 > 0 && t1 < tmax);
}

/* shape_rect.cl — parallelograms p = corner + a u + b v, a, b ∈ [0, 1], normal n = u × v / |u × v|.
 * (a, b) = ((p − corner)·ũ, (p − corner)·ṽ) with the dual basis ũ = (v × n)/(u·(v × n)),
 * ṽ = (n × u)/(v·(n × u)), precomputed on the host, so non-square and skew rectangles work alike. */

INLINE bool rect_intersect(RectRec s, int id, const Ray* ray, real tmax, real* t) {
    if (ray->skip == id) return false;
    real3 c = load3(s), n = load3(s + 9);
    real dn = dot(ray->d, n);
    if (dn == 0) return false;
    real tt = dot(sub(c, ray->o), n) / dn;
    if (!(tt > 0 && tt < tmax)) return false;
    real3 q = sub(add(ray->o, mul(tt, ray->d)), c);
    real a = dot(q, load3(s + 12)), b = dot(q, load3(s + 15));
    if (a < 0 || a > 1 || b < 0 || b > 1) return false;
    *t = tt;
    return true;
}

INLINE void rect_fill_hit(RectRec s, int id, const Ray* ray, real t, Hit* h) {
    h->t = t; h->p = add(ray->o, mul(t, ray->d)); h->n = load3(s + 9); h->prim = id;
    h->material = (int)s[19]; h->emitter = (int)s[20];
}

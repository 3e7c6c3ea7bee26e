/* frame.cl — the local shading frame: z is the normal (docs/architecture.md).
 * Orthonormal basis from a unit normal without a branch on the axis, Duff et al., "Building an Orthonormal
 * Basis, Revisited", JCGT 6(1), 2017, Listing 3. */
typedef struct { real3 t, b, n; } Frame;

INLINE Frame frame_from_normal(real3 n) {
    real sgn = copysign((real)1, n.z);
    real a = -1 / (sgn + n.z);
    real bb = n.x * n.y * a;
    Frame f;
    f.t = v3(1 + sgn * n.x * n.x * a, sgn * bb, -sgn * n.x);
    f.b = v3(bb, sgn + n.y * n.y * a, -n.y);
    f.n = n;
    return f;
}
INLINE real3 to_local(const Frame* f, real3 v) { return v3(dot(v, f->t), dot(v, f->b), dot(v, f->n)); }
INLINE real3 to_world(const Frame* f, real3 v) { return add(add(mul(v.x, f->t), mul(v.y, f->b)), mul(v.z, f->n)); }

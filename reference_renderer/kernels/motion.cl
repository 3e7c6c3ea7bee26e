/* motion.cl — keyframed rigid motion (-DMOTION): x_world = R(t)(x − pivot) + pivot + T(t).
 *
 * Keys (t_k, T_k, q_k), q a unit quaternion (x, y, z, w); between keys T is linear and q follows
 * slerp(q_a, q_b; s) = [sin((1 − s)Ω) q_a + sin(sΩ) q_b] / sin Ω, cos Ω = q_a·q_b ≥ 0 (Shoemake 1985); before
 * the first key and after the last the pose holds. Record: n, pivot xyz, n × (t, T xyz, q xyzw). A moving
 * shape is intersected by carrying the ray into its object space, o' = R^T(o − pivot − T) + pivot, d' = R^T d;
 * the map is rigid, so hit distances are the same in both spaces. */
/* MOTION_KEY (reference_renderer/layout.py): reals per keyframe. */

typedef struct { real3 q; real w; real3 T, pivot; } Pose;

/* v' = q v q* = v + 2w (u × v) + 2 u × (u × v), u the vector part of q. */
INLINE real3 quat_rotate(real3 u, real w, real3 v) {
    real3 c = cross(u, v);
    return add(v, mul(2, add(mul(w, c), cross(u, c))));
}

INLINE Pose motion_at(__global const real* m, real time) {
    int n = (int)m[0];
    __global const real* k = m + 4;
    Pose p; p.pivot = load3(m + 1);
    int j = 0; real s = 0;
    if (time >= k[MOTION_KEY * (n - 1)]) j = n - 1;             /* after the last key (or a single key) */
    else if (time > k[0]) {
        while (k[MOTION_KEY * (j + 1)] <= time) ++j;
        s = (time - k[MOTION_KEY * j]) / (k[MOTION_KEY * (j + 1)] - k[MOTION_KEY * j]);
    }
    __global const real* a = k + MOTION_KEY * j;
    p.T = load3(a + 1); p.q = load3(a + 4); p.w = a[7];
    if (s > 0) {
        __global const real* b = a + MOTION_KEY;
        p.T = add(p.T, mul(s, sub(load3(b + 1), p.T)));
        real3 qb = load3(b + 4); real wb = b[7];
        real c = fmin((real)1, dot(p.q, qb) + p.w * wb);
        real om = acos(c), wa = 1 - s, wbb = s;
        if (om > (real)1e-3) { real is = 1 / sin(om); wa = sin((1 - s) * om) * is; wbb = sin(s * om) * is; }
        p.q = add(mul(wa, p.q), mul(wbb, qb)); p.w = wa * p.w + wbb * wb;
        real l = 1 / sqrt(dot(p.q, p.q) + p.w * p.w);             /* renormalize (exact slerp is unit) */
        p.q = mul(p.q, l); p.w *= l;
    }
    return p;
}

INLINE Pose pose_of(const SceneData* sc, int m) { return motion_at(sc->tdata + m, sc->time); }

/* World → object: R^T = the conjugate quaternion (−u, w). */
INLINE Ray ray_to_object(const Pose* p, const Ray* r) {
    Ray o; o.skip = r->skip;
    o.o = add(quat_rotate(neg(p->q), p->w, sub(sub(r->o, p->pivot), p->T)), p->pivot);
    o.d = quat_rotate(neg(p->q), p->w, r->d);
    return o;
}

INLINE real3 point_to_world(const Pose* p, real3 x) {
    return add(add(quat_rotate(p->q, p->w, sub(x, p->pivot)), p->pivot), p->T);
}
INLINE real3 vector_to_world(const Pose* p, real3 v) { return quat_rotate(p->q, p->w, v); }

/* The ray in the object space of primitive (kind, i) at the path's time; the ray itself if it does not move. */
INLINE const Ray* object_ray(const SceneData* sc, int kind, int i, const Ray* r, Ray* tmp) {
    int m = time_record(sc, kind, i);
    if (m < 0) return r;
    Pose p = pose_of(sc, m);
    *tmp = ray_to_object(&p, r);
    return tmp;
}

/* A hit found in object space, carried to the world. */
INLINE void hit_to_world(const SceneData* sc, int kind, int i, Hit* h) {
    int m = time_record(sc, kind, i);
    if (m < 0) return;
    Pose p = pose_of(sc, m);
    h->p = point_to_world(&p, h->p); h->n = vector_to_world(&p, h->n);
}

/* Moving meshes: tmap table PRIM_TRI = M, then M × (motion record, BVH root, first triangle, triangle count). */
INLINE __global const int* moving_mesh(const SceneData* sc, int j) { return sc->tmap + sc->tmap[PRIM_TRI] + 1 + 4 * j; }
INLINE int moving_mesh_count(const SceneData* sc) { return sc->tmap[sc->tmap[PRIM_TRI]]; }

/* The motion record of the moving mesh that owns triangle `tri`, or −1 (a still mesh). */
INLINE int tri_motion_record(const SceneData* sc, int tri) {
    for (int j = 0; j < moving_mesh_count(sc); ++j) {
        __global const int* mm = moving_mesh(sc, j);
        if (tri >= mm[2] && tri < mm[2] + mm[3]) return mm[0];
    }
    return -1;
}

/* scene.cl — closest hit and visibility over the shape kinds this scene has (HAS_* flags). */

/* `oray`: the ray in the object space of a moving primitive (motion.cl), the ray itself otherwise. */
#ifdef MOTION
#define OBJECT_RAY(kind, i, r) Ray tmp_; const Ray* oray = object_ray(sc, kind, i, r, &tmp_)
#else
#define OBJECT_RAY(kind, i, r) const Ray* oray = r
#endif

INLINE bool scene_intersect(const SceneData* sc, const Ray* ray, Hit* hit) {
    real tmax = REAL_INF, t;
    int kind = -1, index = -1;
#ifdef HAS_SPHERES
    for (int i = 0; i < sc->n_spheres; ++i) {
        OBJECT_RAY(PRIM_SPHERE, i, ray);
        if (sphere_intersect(SPHERE_REC(sc, i), PRIM_ID(PRIM_SPHERE, i), oray, tmax, &t)) {
            tmax = t; kind = PRIM_SPHERE; index = i;
        }
    }
#endif
#ifdef HAS_DISKS
    for (int i = 0; i < sc->n_disks; ++i) {
        OBJECT_RAY(PRIM_DISK, i, ray);
        if (disk_intersect(DISK_REC(sc, i), PRIM_ID(PRIM_DISK, i), oray, tmax, &t)) {
            tmax = t; kind = PRIM_DISK; index = i;
        }
    }
#endif
#ifdef HAS_RECTS
    for (int i = 0; i < sc->n_rects; ++i) {
        OBJECT_RAY(PRIM_RECT, i, ray);
        if (rect_intersect(RECT_REC(sc, i), PRIM_ID(PRIM_RECT, i), oray, tmax, &t)) {
            tmax = t; kind = PRIM_RECT; index = i;
        }
    }
#endif
#ifdef HAS_MESHES
    {
        int tri = bvh_traverse(sc, ray, &tmax, false);
        if (tri >= 0) { kind = PRIM_TRI; index = tri; }
    }
#ifdef MOTION
    int mesh = moving_meshes_intersect(sc, ray, &tmax, &index);   /* motion_mesh.cl */
    if (mesh >= 0) kind = PRIM_TRI;
#endif
#endif
    /* an if chain, not a switch: the lockstep step must be if-convertible (render.cl) */
#ifdef HAS_MESHES
    if (kind == PRIM_TRI) {
#ifdef MOTION
        if (mesh >= 0) { moving_mesh_fill_hit(sc, mesh, index, ray, tmax, hit); return true; }
#endif
        tri_fill_hit(sc, index, ray, tmax, hit); return true;
    }
#endif
    if (kind < 0) return false;
#ifdef HAS_SPHERES
    if (kind == PRIM_SPHERE) {
        index = RECORD_INDEX(N_SPHERES, index);
        OBJECT_RAY(PRIM_SPHERE, index, ray);
        sphere_fill_hit(SPHERE_REC(sc, index), PRIM_ID(PRIM_SPHERE, index), oray, tmax, hit);
    }
#endif
#ifdef HAS_DISKS
    if (kind == PRIM_DISK) {
        index = RECORD_INDEX(N_DISKS, index);
        OBJECT_RAY(PRIM_DISK, index, ray);
        disk_fill_hit(DISK_REC(sc, index), PRIM_ID(PRIM_DISK, index), oray, tmax, hit);
    }
#endif
#ifdef HAS_RECTS
    if (kind == PRIM_RECT) {
        index = RECORD_INDEX(N_RECTS, index);
        OBJECT_RAY(PRIM_RECT, index, ray);
        rect_fill_hit(RECT_REC(sc, index), PRIM_ID(PRIM_RECT, index), oray, tmax, hit);
    }
#endif
#ifdef MOTION
    hit_to_world(sc, kind, index, hit);   /* the analytic shapes were hit in object space (motion.cl) */
#endif
    return true;
}

/* Is the open segment from o (on primitive skip_o) to o + dist·d (on skip_q, or at infinity) blocked? */
INLINE bool scene_occluded(const SceneData* sc, real3 o, real3 d, real dist, int skip_o, int skip_q) {
    Ray r; r.o = o; r.d = d; r.skip = skip_o;
    real t;
#ifdef HAS_SPHERES
    for (int i = 0; i < sc->n_spheres; ++i) {
        OBJECT_RAY(PRIM_SPHERE, i, &r);
        if (sphere_blocks(SPHERE_REC(sc, i), PRIM_ID(PRIM_SPHERE, i), oray->o, oray->d, dist, skip_o,
                          skip_q))
            return true;
    }
#endif
#ifdef HAS_DISKS
    for (int i = 0; i < sc->n_disks; ++i) {
        int id = PRIM_ID(PRIM_DISK, i);
        OBJECT_RAY(PRIM_DISK, i, &r);
        if (id != skip_q && disk_intersect(DISK_REC(sc, i), id, oray, dist, &t)) return true;
    }
#endif
#ifdef HAS_RECTS
    for (int i = 0; i < sc->n_rects; ++i) {
        int id = PRIM_ID(PRIM_RECT, i);
        OBJECT_RAY(PRIM_RECT, i, &r);
        if (id != skip_q && rect_intersect(RECT_REC(sc, i), id, oray, dist, &t)) return true;
    }
#endif
#ifdef HAS_MESHES
    {
        /* A target on a triangle: stop short of it by the same relative offset the origins use. */
        real tm = dist;
        if (PRIM_KIND(skip_q) == PRIM_TRI && skip_q != NO_PRIM)
            tm = dist - sc->offset_rel * maxabs3(add(o, mul(dist, d)));
        if (tm > 0 && bvh_traverse(sc, &r, &tm, true) >= 0) return true;
#ifdef MOTION
        if (tm > 0 && moving_meshes_occluded(sc, &r, tm)) return true;
#endif
    }
#endif
    return false;
}

/* Start a ray at a hit towards w: skip the primitive; for triangles also step off the plane. */
INLINE Ray spawn_ray(const SceneData* sc, const Hit* h, real3 w) {
    Ray r; r.o = h->p; r.d = w; r.skip = h->prim;
#ifdef HAS_MESHES
    if (h->prim != NO_PRIM && PRIM_KIND(h->prim) == PRIM_TRI)
        r.o = add(r.o, mul(copysign(sc->offset_rel * maxabs3(h->p), dot(w, h->n)), h->n));
#endif
    return r;
}

/* A shadow ray from the hit towards the point q: spawned as spawn_ray does, then aimed at q from its actual
 * origin; *dist is the distance to q. False when q is the origin itself (measure zero: nothing to connect). */
INLINE bool connect_to(const SceneData* sc, const Hit* h, real3 q, Ray* r, real* dist) {
    real3 dv = sub(q, h->p);
    real d2 = dot(dv, dv);
    if (!(d2 > 0)) return false;
    *r = spawn_ray(sc, h, mul(dv, 1 / sqrt(d2)));
    dv = sub(q, r->o);
    *dist = length(dv);
    r->d = mul(dv, 1 / *dist);
    return true;
}

/* shape_mesh.cl — triangle meshes in one bounding volume hierarchy built on the host (binned SAH).
 * Ray–triangle test: Möller & Trumbore, "Fast, Minimum Storage Ray/Triangle Intersection", JGT 2(1), 1997.
 * Nodes are visited near child first with an explicit stack; the slab test uses 1/d (Kay & Kajiya 1986).
 * Face normal = e1 × e2 (counter-clockwise winding is the front). A ray leaving a triangle skips it, and its
 * origin is pushed off the plane by offset_rel · max|p| so that neighbours across an edge are not re-hit. */

#define BVH_STACK 64

INLINE bool tri_intersect(__global const real* tr, const Ray* ray, real tmax, real* t) {
    real3 v0 = load3(tr), e1 = load3(tr + 3), e2 = load3(tr + 6);
    real3 pv = cross(ray->d, e2);
    real det = dot(e1, pv);
    if (det == 0) return false;
    real inv = 1 / det;
    real3 tv = sub(ray->o, v0);
    real u = dot(tv, pv) * inv;
    if (u < 0 || u > 1) return false;
    real3 qv = cross(tv, e1);
    real v = dot(ray->d, qv) * inv;
    if (v < 0 || u + v > 1) return false;
    real tt = dot(e2, qv) * inv;
    if (!(tt > 0 && tt < tmax)) return false;
    *t = tt;
    return true;
}

INLINE bool box_hit(__global const real* b, real3 o, real3 inv_d, real tmax) {
    real3 t0 = mul(sub(load3(b), o), inv_d), t1 = mul(sub(load3(b + 3), o), inv_d);
    real tn = fmax(fmax(fmin(t0.x, t1.x), fmin(t0.y, t1.y)), fmax(fmin(t0.z, t1.z), (real)0));
    real tf = fmin(fmin(fmax(t0.x, t1.x), fmax(t0.y, t1.y)), fmin(fmax(t0.z, t1.z), tmax));
    return tn <= tf * (1 + 4 * REAL_EPS);   /* a hair of slack so rounding never drops a grazing box */
}

/* Closest hit below *tmax (any == false) or any hit (any == true) in the BVH rooted at node `root`; returns the
 * triangle index or −1. */
INLINE int bvh_traverse_from(const SceneData* sc, const Ray* ray, real* tmax, bool any, int root) {
    real3 inv_d = v3(1 / ray->d.x, 1 / ray->d.y, 1 / ray->d.z);
    int stack[BVH_STACK];
    int sp = 0, node = root, best = -1;
    for (;;) {
        int first = sc->node_info[2 * node], count = sc->node_info[2 * node + 1];
        if (count > 0) {
            for (int i = first; i < first + count; ++i) {
                if (ray->skip == PRIM_ID(PRIM_TRI, i)) continue;
                real t;
                if (tri_intersect(sc->tris + TRI_STRIDE * i, ray, *tmax, &t)) {
                    *tmax = t; best = i;
                    if (any) return best;
                }
            }
        } else {
            int l = first, r = first + 1;
            bool hl = box_hit(sc->nodes + NODE_STRIDE * l, ray->o, inv_d, *tmax);
            bool hr = box_hit(sc->nodes + NODE_STRIDE * r, ray->o, inv_d, *tmax);
            if (hl && hr) {
                /* near child first: compare the entry distance along the dominant axis of d */
                __global const real* bl = sc->nodes + NODE_STRIDE * l;
                __global const real* br = sc->nodes + NODE_STRIDE * r;
                real dl = dot(sub(add(load3(bl), load3(bl + 3)), mul(2, ray->o)), ray->d);
                real dr = dot(sub(add(load3(br), load3(br + 3)), mul(2, ray->o)), ray->d);
                int nearc = dl <= dr ? l : r, farc = dl <= dr ? r : l;
                if (sp < BVH_STACK) stack[sp++] = farc;
                node = nearc;
                continue;
            }
            if (hl) { node = l; continue; }
            if (hr) { node = r; continue; }
        }
        if (sp == 0) break;
        node = stack[--sp];
    }
    return best;
}

/* The BVH of the still meshes (root 0; moving meshes have BVHs of their own, motion_mesh.cl). */
INLINE int bvh_traverse(const SceneData* sc, const Ray* ray, real* tmax, bool any) {
    if (sc->n_nodes == 0) return -1;
    return bvh_traverse_from(sc, ray, tmax, any, 0);
}

INLINE void tri_fill_hit(const SceneData* sc, int i, const Ray* ray, real t, Hit* h) {
    __global const real* tr = sc->tris + TRI_STRIDE * i;
    h->t = t; h->p = add(ray->o, mul(t, ray->d));
    h->n = normalize(cross(load3(tr + 3), load3(tr + 6)));
    h->prim = PRIM_ID(PRIM_TRI, i);
    h->material = sc->tri_info[2 * i]; h->emitter = sc->tri_info[2 * i + 1];
}

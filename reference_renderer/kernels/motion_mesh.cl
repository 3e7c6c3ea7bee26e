/* motion_mesh.cl — moving triangle meshes (-DMOTION with meshes): each has a BVH of its own over its object-space
 * triangles (built on the host); the ray is carried into the mesh's object space at the path's time, traversed
 * there, and the hit carried back (motion.cl). Triangle indices are global, so `skip` works across spaces. */

/* Closest hit among the moving meshes below *tmax: the moving mesh index (−1: none), *tri its triangle. */
INLINE int moving_meshes_intersect(const SceneData* sc, const Ray* ray, real* tmax, int* tri) {
    int hit_mesh = -1;
    for (int j = 0; j < moving_mesh_count(sc); ++j) {
        __global const int* mm = moving_mesh(sc, j);
        Pose p = pose_of(sc, mm[0]);
        Ray o = ray_to_object(&p, ray);
        int t = bvh_traverse_from(sc, &o, tmax, false, mm[1]);
        if (t >= 0) { *tri = t; hit_mesh = j; }
    }
    return hit_mesh;
}

INLINE void moving_mesh_fill_hit(const SceneData* sc, int j, int tri, const Ray* ray, real t, Hit* h) {
    Pose p = pose_of(sc, moving_mesh(sc, j)[0]);
    Ray o = ray_to_object(&p, ray);
    tri_fill_hit(sc, tri, &o, t, h);
    h->p = point_to_world(&p, h->p); h->n = vector_to_world(&p, h->n);
}

INLINE bool moving_meshes_occluded(const SceneData* sc, const Ray* ray, real tmax) {
    for (int j = 0; j < moving_mesh_count(sc); ++j) {
        __global const int* mm = moving_mesh(sc, j);
        Pose p = pose_of(sc, mm[0]);
        Ray o = ray_to_object(&p, ray);
        real tm = tmax;
        if (bvh_traverse_from(sc, &o, &tm, true, mm[1]) >= 0) return true;
    }
    return false;
}

/* camera.cl — sensors. A pixel is the mean radiance over its square footprint (box filter): the sample
 * position is uniform in the pixel. Perspective: pinhole at `position`, vertical field of view fov, so the
 * image plane at distance 1 spans ±tan(fov/2) vertically and ±aspect·tan(fov/2) horizontally. Orthographic:
 * parallel rays along the view direction through a window view_width wide. Probe: one output per probe. */
/* Records (reference_renderer/layout.py): CAMERA_STRIDE reals (type CAMERA_PERSPECTIVE_ID or
 * CAMERA_ORTHOGRAPHIC_ID, position, forward, right, up, half extents x y, 2 h_x / W, 2 h_y / H); PROBE_STRIDE
 * reals per probe (kind: 0 radiance ray, 1 irradiance in free space, 2 + primitive kind irradiance on that
 * primitive; origin/point, direction/normal, primitive index). */

INLINE Ray camera_ray(__global const real* cam, int px, int py, int width, int height, real2 u) {
    /* x = (2(px + u)/W − 1) h_x with the factor 2h_x/W precomputed (cam[15], cam[16]): no division */
    real x = (px + u.x) * cam[15] - cam[13];
    real y = cam[14] - (py + u.y) * cam[16];
    real3 pos = load3(cam + 1), fwd = load3(cam + 4), right = load3(cam + 7), up = load3(cam + 10);
    Ray r; r.skip = NO_PRIM;
#ifdef CAMERA_ORTHOGRAPHIC
    r.o = add(add(pos, mul(x, right)), mul(y, up)); r.d = fwd;
#else
    r.o = pos; r.d = normalize(add(add(fwd, mul(x, right)), mul(y, up)));
#endif
    return r;
}

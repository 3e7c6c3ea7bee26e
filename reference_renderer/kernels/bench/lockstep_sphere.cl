/* lockstep_sphere.cl — the yardstick's scene (plain_sphere.cl) traced by a work-group in lockstep: the paths of
 * the group advance one vertex at a time together, with a barrier after every vertex. PoCL turns the code between
 * two barriers into a loop over the work-items, and since that code has no loop, no library call and no
 * vector-typed value left in it, LLVM vectorises it: one path per SIMD lane. A work-item whose path ends records it
 * and starts its next sample at its next step; every 16 steps the group checks whether any work-item has samples
 * left. Each sample draws the random numbers plain_sphere.cl draws for it, and the estimator is the same.
 * `fredholm bench` reports it beside the plain yardstick and beside the general tracer on the same scene: what
 * vectorising across paths is worth on this CPU, and the bound the general tracer (itself in lockstep, render.cl)
 * is measured against. */

__kernel void lockstep_sphere(int width, int height, uint spp, uint seed, float rho, float Le,
                              __global float* out_sum, __global float* out_sum2, __global float* out_check) {
    int pix = get_global_id(0);
    bool in_image = pix < width * height;
    __local int busy;
    float sum = 0, sum2 = 0, check = 0, L = 0, beta = 1;
    float ox = 0, oy = 0, oz = 0, dx = 0, dy = 0, dz = 0;   /* the path's ray, as scalars across the barriers */
    uint s = 0, end = in_image ? spp : 0, st = 0;
    int alive = 0;
    for (;;) {
        for (int k = 0; k < 16; ++k) {
            int act = s < end;
            /* a new camera ray where the previous path has ended (computed always, kept where needed) */
            uint st0 = hash_u(seed ^ hash_u((uint)pix * 9781u + s * 6271u));
            float cx, cy, cz;
            centre_camera_dir(pix, width, height, &st0, &cx, &cy, &cz);   /* common.cl */
            int fresh = !alive;
            st = fresh ? st0 : st;
            ox = fresh ? 0.0f : ox; oy = fresh ? 0.0f : oy; oz = fresh ? 0.0f : oz;
            dx = fresh ? cx : dx; dy = fresh ? cy : dy; dz = fresh ? cz : dz;
            L = fresh ? 0.0f : L; beta = fresh ? 1.0f : beta;
            /* one vertex, as in plain_sphere.cl */
            float od = ox * dx + oy * dy + oz * dz, oo = ox * ox + oy * oy + oz * oz;
            float t = -od + sqrt(od * od - oo + 1.0f);
            float qx = ox + t * dx, qy = oy + t * dy, qz = oz + t * dz;
            float ip = 1 / sqrt(qx * qx + qy * qy + qz * qz);
            qx *= ip; qy *= ip; qz *= ip;
            L += beta * Le;
            check += act ? qz : 0.0f;
            float nx = -qx, ny = -qy, nz = -qz;
            float u1 = rnd(&st);
            float u2 = rnd(&st);
            cosine_about(nx, ny, nz, u1, u2, &dx, &dy, &dz);   /* common.cl */
            ox = qx; oy = qy; oz = qz;
            int die = roulette(&beta, rho, &st);   /* common.cl */
            alive = !die;
            record_path(act && die, L, &sum, &sum2, &s);
            barrier(CLK_LOCAL_MEM_FENCE);
        }
        if (!group_busy(&busy, s < end)) break;   /* common.cl */
    }
    if (in_image) { out_sum[pix] = sum; out_sum2[pix] = sum2; out_check[pix] = check; }
}

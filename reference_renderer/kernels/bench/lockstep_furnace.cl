/* lockstep_furnace.cl — the convex furnace (analytic_cases/convex_furnace.py: a Lambertian sphere of radius R and
 * albedo ρ at the origin in a constant environment L_env, an orthographic camera at z = 3R looking down −z over a
 * square of width `view`) traced by a single-purpose kernel with the general tracer's estimator: next-event
 * estimation of the environment (one uniformly sampled direction, pdf 1/4π) and a cosine-sampled BSDF ray, both
 * weighted by the power heuristic (Veach & Guibas 1995), throughput Russian roulette from the first bounce.
 * The work-group's paths advance one vertex per barrier, as in lockstep_sphere.cl, so PoCL vectorises the step
 * across paths. `fredholm bench --against` runs it beside the general tracer and the other renderer: it is what
 * this CPU gives for this estimator when nothing general is left in the kernel, an upper bound for the tracer.
 * Every vertex test is a real one (the shadow ray meets the sphere's intersection test like any other ray), so
 * the work per vertex is that of a renderer which does not know the sphere is convex. */

/* Distance along the unit direction (dx, dy, dz) from (ox, oy, oz) to the sphere |p| = R, or INFINITY:
 * t² + 2bt + c = 0 with b = o·d, c = |o|² − R²; the near root when it is ahead, else the far one. */
inline float sphere_t(float ox, float oy, float oz, float dx, float dy, float dz, float R) {
    float b = ox * dx + oy * dy + oz * dz, c = ox * ox + oy * oy + oz * oz - R * R;
    float disc = b * b - c, s = sqrt(fmax(disc, 0.0f));
    float t0 = -b - s, t1 = -b + s, eps = 1e-4f * R;
    float t = t0 > eps ? t0 : (t1 > eps ? t1 : INFINITY);
    return disc >= 0.0f ? t : INFINITY;
}

__kernel void lockstep_furnace(uint spp, uint seed, int width, float rho, float Lenv, float R, float view,
                               __global float* out_sum, __global float* out_sum2) {
    int pix = get_global_id(0);
    bool in_image = pix < width * width;
    __local int busy;
    const float PDF_ENV = (float)INV_4PI;   /* real.cl's 1/4π; INV_PI is 1/π */
    float sum = 0, sum2 = 0, L = 0, beta = 1, pdf_prev = 0;
    float ox = 0, oy = 0, oz = 0, dx = 0, dy = 0, dz = 0;
    uint s = 0, end = in_image ? spp : 0, st = 0;
    int alive = 0, delta = 1;
    for (;;) {
        for (int k = 0; k < 16; ++k) {
            int act = s < end;
            /* a new camera ray where the previous path has ended: a box-filtered point of the pixel */
            uint st0 = hash_u(seed ^ hash_u((uint)pix * 9781u + s * 6271u));
            float cx = (((pix % width) + rnd(&st0)) / width - 0.5f) * view;
            float cy = (0.5f - ((pix / width) + rnd(&st0)) / width) * view;
            int fresh = !alive;
            st = fresh ? st0 : st;
            ox = fresh ? cx : ox; oy = fresh ? cy : oy; oz = fresh ? 3.0f * R : oz;
            dx = fresh ? 0.0f : dx; dy = fresh ? 0.0f : dy; dz = fresh ? -1.0f : dz;
            L = fresh ? 0.0f : L; beta = fresh ? 1.0f : beta;
            delta = fresh ? 1 : delta; pdf_prev = fresh ? 0.0f : pdf_prev;
            /* trace; a miss sees the environment, MIS-weighted against NEE unless the ray is the camera's */
            float t = sphere_t(ox, oy, oz, dx, dy, dz, R);
            int hit = t < INFINITY;
            float wb = delta ? 1.0f : pdf_prev * pdf_prev / (pdf_prev * pdf_prev + PDF_ENV * PDF_ENV);
            L += hit ? 0.0f : beta * wb * Lenv;
            float px = ox + t * dx, py = oy + t * dy, pz = oz + t * dz;
            float nx = px / R, ny = py / R, nz = pz / R;
            /* NEE: wi uniform on the sphere of directions, z = 1 − 2u, φ = 2πu' */
            float wz = 1.0f - 2.0f * rnd(&st), wr = sqrt(fmax(0.0f, 1.0f - wz * wz));
            real2 cs = sincos_turn(rnd(&st));   /* warp.cl */
            float wx = wr * cs.x, wy = wr * cs.y;
            float cosl = wx * nx + wy * ny + wz * nz;
            float e = 1e-4f * R;
            float ts = sphere_t(px + e * nx, py + e * ny, pz + e * nz, wx, wy, wz, R);
            float pb = cosl * INV_PI;
            float wl = PDF_ENV * PDF_ENV / (PDF_ENV * PDF_ENV + pb * pb);
            L += (hit && cosl > 0.0f && ts == INFINITY) ? beta * rho * INV_PI * cosl * Lenv * wl / PDF_ENV : 0.0f;
            /* the BSDF ray, cosine-weighted about n */
            float u1 = rnd(&st);
            float u2 = rnd(&st);
            float z = cosine_about(nx, ny, nz, u1, u2, &dx, &dy, &dz);   /* common.cl */
            ox = px + e * nx; oy = py + e * ny; oz = pz + e * nz;
            pdf_prev = z * INV_PI; delta = 0;
            int die = roulette(&beta, rho, &st) | !hit;   /* common.cl; a miss ends the path */
            alive = !die;
            record_path(act && die, L, &sum, &sum2, &s);
            barrier(CLK_LOCAL_MEM_FENCE);
        }
        if (!group_busy(&busy, s < end)) break;   /* common.cl */
    }
    if (in_image) { out_sum[pix] = sum; out_sum2[pix] = sum2; }
}

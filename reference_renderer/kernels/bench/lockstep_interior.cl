/* lockstep_interior.cl — the interior sphere (analytic_cases/interior_sphere.py: a unit sphere emitting L_e and
 * reflecting with Lambertian albedo ρ, seen from its centre by a 90° perspective camera) traced by a single-
 * purpose kernel with the general tracer's NEE estimator: at every vertex one point drawn uniformly on the sphere
 * (pdf 1/4πR² in area, A → ω by d²/|cos θ_l|) and one cosine-sampled BSDF ray, the emission each finds weighted by
 * the power heuristic (Veach & Guibas 1995); the camera ray's first hit takes weight 1; throughput Russian roulette
 * from the first bounce. The work-group's paths advance one vertex per barrier (lockstep_sphere.cl), so PoCL
 * vectorises the step across paths: `fredholm bench --against` runs it as an upper bound for the tracer on this
 * estimator. The shadow ray is tested against the sphere like any other ray (its far root must reach the sampled
 * point), so no knowledge of the scene's convexity is used. */

/* the far root of t² + 2bt + c = 0 (b = o·d, c = |o|² − R²): the exit distance from inside the sphere */
inline float sphere_exit(float ox, float oy, float oz, float dx, float dy, float dz, float R) {
    float b = ox * dx + oy * dy + oz * dz, c = ox * ox + oy * oy + oz * oz - R * R;
    return -b + sqrt(fmax(b * b - c, 0.0f));
}

__kernel void lockstep_interior(uint spp, uint seed, int width, int height, float rho, float Le,
                                __global float* out_sum, __global float* out_sum2) {
    int pix = get_global_id(0);
    bool in_image = pix < width * height;
    __local int busy;
    const float R = 1.0f, PDF_AREA = (float)INV_4PI;   /* 1/4πR² with R = 1 */
    float sum = 0, sum2 = 0, L = 0, beta = 1, pdf_prev = 0;
    float ox = 0, oy = 0, oz = 0, dx = 0, dy = 0, dz = 0;
    uint s = 0, end = in_image ? spp : 0, st = 0;
    int alive = 0, delta = 1;
    for (;;) {
        for (int k = 0; k < 16; ++k) {
            int act = s < end;
            uint st0 = hash_u(seed ^ hash_u((uint)pix * 9781u + s * 6271u));
            float cx, cy, cz;
            centre_camera_dir(pix, width, height, &st0, &cx, &cy, &cz);   /* common.cl */
            int fresh = !alive;
            st = fresh ? st0 : st;
            ox = fresh ? 0.0f : ox; oy = fresh ? 0.0f : oy; oz = fresh ? 0.0f : oz;
            dx = fresh ? cx : dx; dy = fresh ? cy : dy; dz = fresh ? cz : dz;
            L = fresh ? 0.0f : L; beta = fresh ? 1.0f : beta;
            delta = fresh ? 1 : delta; pdf_prev = fresh ? 0.0f : pdf_prev;
            /* trace to the wall; its emission, MIS-weighted against NEE's pdf of the same point */
            float t = sphere_exit(ox, oy, oz, dx, dy, dz, R);
            float qx = ox + t * dx, qy = oy + t * dy, qz = oz + t * dz;
            float ip = 1 / sqrt(qx * qx + qy * qy + qz * qz);
            qx *= ip; qy *= ip; qz *= ip;
            float nx = -qx, ny = -qy, nz = -qz;                              /* inward normal */
            float cos_hit = fabs(nx * dx + ny * dy + nz * dz);
            float pl_hit = PDF_AREA * t * t / cos_hit;
            float wb = delta ? 1.0f : pdf_prev * pdf_prev / (pdf_prev * pdf_prev + pl_hit * pl_hit);
            L += beta * wb * Le;
            /* NEE: a point y uniform on the sphere, z = 1 − 2u, φ = 2πu' */
            float yz = 1.0f - 2.0f * rnd(&st), yr = sqrt(fmax(0.0f, 1.0f - yz * yz));
            real2 cs = sincos_turn(rnd(&st));   /* warp.cl */
            float yx = R * yr * cs.x, yy = R * yr * cs.y;
            yz *= R;
            float lx = yx - qx, ly = yy - qy, lz = yz - qz;
            float d2 = lx * lx + ly * ly + lz * lz, id = 1 / sqrt(d2), dist = d2 * id;
            lx *= id; ly *= id; lz *= id;
            float cos_i = lx * nx + ly * ny + lz * nz, cos_l = (lx * yx + ly * yy + lz * yz) / R;   /* at y: n_y = −y/R */
            float e = 1e-4f;
            float ts = sphere_exit(qx + e * nx, qy + e * ny, qz + e * nz, lx, ly, lz, R);
            int visible = cos_i > 0.0f && cos_l > 0.0f && ts >= dist * (1.0f - 1e-3f);
            float pl = PDF_AREA * d2 / fmax(cos_l, 1e-12f), pb = cos_i * (float)INV_PI;
            float wl = pl * pl / (pl * pl + pb * pb);
            L += visible ? beta * rho * (float)INV_PI * cos_i * Le * wl / pl : 0.0f;
            /* the BSDF ray, cosine-weighted about n */
            float u1 = rnd(&st);
            float u2 = rnd(&st);
            float z = cosine_about(nx, ny, nz, u1, u2, &dx, &dy, &dz);   /* common.cl */
            ox = qx + e * nx; oy = qy + e * ny; oz = qz + e * nz;
            pdf_prev = z * (float)INV_PI; delta = 0;
            int die = roulette(&beta, rho, &st);   /* common.cl */
            alive = !die;
            record_path(act && die, L, &sum, &sum2, &s);
            barrier(CLK_LOCAL_MEM_FENCE);
        }
        if (!group_busy(&busy, s < end)) break;   /* common.cl */
    }
    if (in_image) { out_sum[pix] = sum; out_sum2[pix] = sum2; }
}

/* plain_sphere.cl — the benchmark's yardstick: a single-purpose path tracer for the interior of a uniformly
 * emitting Lambertian unit sphere (camera at the centre, 90° field of view, throughput Russian roulette from
 * the first bounce, NEE off), with nothing general in it: no scene records, no dispatch, a float sum per pixel.
 * `fredholm bench` runs it side by side with the general tracer on the same scene. In this scene the radiance
 * does not depend on the directions, so the kernel also sums the z of every hit point into out_check: without it
 * the compiler would drop the geometry and time only the roulette. */

__kernel void plain_sphere(int width, int height, uint spp, uint seed, float rho, float Le,
                           __global float* out_sum, __global float* out_sum2,
                           __global float* out_check) {
    int pix = get_global_id(0);
    if (pix >= width * height) return;
    float sum = 0.0f, sum2 = 0.0f, check = 0.0f;
    for (uint s = 0; s < spp; ++s) {
        uint st = hash_u(seed ^ hash_u((uint)pix * 9781u + s * 6271u));
        float px = (2.0f * ((pix % width) + rnd(&st)) / width - 1.0f);
        float py = (1.0f - 2.0f * ((pix / width) + rnd(&st)) / height);
        real3 o = v3(0.0f, 0.0f, 0.0f), d = normalize(v3(px, py, -1.0f));
        float L = 0.0f, beta = 1.0f;
        for (;;) {
            float t = -dot(o, d) + sqrt(dot(o, d) * dot(o, d) - dot(o, o) + 1.0f);   /* from inside */
            real3 p = normalize(add(o, mul(t, d)));
            L += beta * Le;
            check += p.z;
            real3 n = neg(p);                                /* inward normal */
            float r = sqrt(rnd(&st)), phi = 6.2831853f * rnd(&st);
            real3 a = fabs(n.x) > 0.9f ? v3(0, 1, 0) : v3(1, 0, 0);
            real3 tt = normalize(cross(a, n)), bb = cross(n, tt);
            d = add(add(mul(r * cos(phi), tt), mul(r * sin(phi), bb)), mul(sqrt(fmax(0.0f, 1.0f - r * r)), n));
            o = p;
            beta *= rho;
            float q = fmin(1.0f, beta);
            if (rnd(&st) >= q) break;
            beta /= q;
        }
        sum += L; sum2 += L * L;
    }
    out_sum[pix] = sum; out_sum2[pix] = sum2; out_check[pix] = check;
}

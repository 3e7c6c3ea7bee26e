/* probe.cl — run one BSDF's eval, pdf and sample on arrays, for the property suite (probe.py).
 * The program is real.cl, frame.cl, warp.cl, hit.cl, bsdf.cl, the model's .cl files (the tracer's own), and,
 * for a registered model, bsdf_dispatch.cl: then the calls go through the tracer's switch (PROBE_DISPATCH).
 * For a user's source, -DPROBE_NAME=<name> calls <name>_eval/_pdf/_sample directly.
 * `mat` is one material record (MATERIAL_STRIDE reals: type, albedo rgb, parameters). Arrays are flat xyz. */

#define PCAT_(a, b) a##b
#define PCAT(a, b) PCAT_(a, b)
#ifdef PROBE_DISPATCH
#define P_EVAL bsdf_eval
#define P_PDF bsdf_pdf
#define P_SAMPLE bsdf_sample
#else
#define P_EVAL PCAT(PROBE_NAME, _eval)
#define P_PDF PCAT(PROBE_NAME, _pdf)
#define P_SAMPLE PCAT(PROBE_NAME, _sample)
#endif

INLINE Bsdf probe_bsdf(__global const real* mat) {
    Bsdf b; b.type = (int)mat[0]; b.albedo = load3(mat + 1); b.p = mat + 4;
    return b;
}

__kernel void probe_eval(__global const real* mat, __global const real* wi, __global const real* wo,
                         __global real* f, int n) {
    int i = get_global_id(0);
    if (i >= n) return;
    Bsdf b = probe_bsdf(mat);
    spec v = P_EVAL(&b, load3(wi + 3 * i), load3(wo + 3 * i));
    f[3 * i] = v.x; f[3 * i + 1] = v.y; f[3 * i + 2] = v.z;
}

__kernel void probe_pdf(__global const real* mat, __global const real* wi, __global const real* wo,
                        __global real* pdf, int n) {
    int i = get_global_id(0);
    if (i >= n) return;
    Bsdf b = probe_bsdf(mat);
    pdf[i] = P_PDF(&b, load3(wi + 3 * i), load3(wo + 3 * i));
}

__kernel void probe_sample(__global const real* mat, __global const real* wo, __global const real* u,
                           __global real* wi, __global real* weight, __global real* pdf, __global int* flags,
                           int n) {
    int i = get_global_id(0);
    if (i >= n) return;
    Bsdf b = probe_bsdf(mat);
    BsdfSample s = P_SAMPLE(&b, load3(wo + 3 * i), load3(u + 3 * i));
    wi[3 * i] = s.wi.x; wi[3 * i + 1] = s.wi.y; wi[3 * i + 2] = s.wi.z;
    weight[3 * i] = s.weight.x; weight[3 * i + 1] = s.weight.y; weight[3 * i + 2] = s.weight.z;
    pdf[i] = s.pdf; flags[i] = s.flags;
}

#ifdef PROBE_MICROFACET
/* The microfacet pieces of microfacet.cl on their own: D(m), G₁(w) for the identities. */
__kernel void probe_microfacet(int dist, real alpha, __global const real* m, __global const real* w,
                               __global real* d, __global real* g1, int n) {
    int i = get_global_id(0);
    if (i >= n) return;
    d[i] = mf_D(dist, alpha, load3(m + 3 * i));
    g1[i] = mf_G1(dist, alpha, load3(w + 3 * i));
}
#endif

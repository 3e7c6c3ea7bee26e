/* shape_disk.cl — disks: centre c, unit normal n, radius R. t = (c − o)·n / (d·n); inside when |p − c| ≤ R. */

INLINE bool disk_intersect(DiskRec s, int id, const Ray* ray, real tmax, real* t) {
    if (ray->skip == id) return false;          /* a plane cannot be hit again from itself */
    real3 c = load3(s), n = load3(s + 3);
    real dn = dot(ray->d, n);
    if (dn == 0) return false;
    real tt = dot(sub(c, ray->o), n) / dn;
    if (!(tt > 0 && tt < tmax)) return false;
    real3 q = sub(add(ray->o, mul(tt, ray->d)), c);
    if (dot(q, q) > s[6] * s[6]) return false;
    *t = tt;
    return true;
}

INLINE void disk_fill_hit(DiskRec s, int id, const Ray* ray, real t, Hit* h) {
    h->t = t; h->p = add(ray->o, mul(t, ray->d)); h->n = load3(s + 3); h->prim = id;
    h->material = (int)s[7]; h->emitter = (int)s[8];
}

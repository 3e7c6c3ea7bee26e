# ---- the render: Mitsuba 3 (pip install mitsuba) on the dict scene of scene.py ----


def render():
    """Each sensor of scene.py rendered at the row's samples and its seed; the `moment` integrator's AOVs give
    each pixel's per-sample variance: s² = W² n/(n − 1)·(m₂ − m₁²), W = π for an irradiancemeter (its pixel is
    π times the mean radiance the nested integrator returns), 1 for the cameras and the radiancemeter."""
    import mitsuba as mi

    sys.path.insert(0, str(HERE))
    sys.dont_write_bytecode = True   # no __pycache__ left in the folder
    import scene

    mi.set_variant(scene.VARIANT)
    spp = int(CONFIG["spp_per_render"])
    n = float(spp)
    rgbs, vars_ = [], []
    j = 0
    for part, ids in scene.SCENES:
        ms = mi.load_dict(scene.to_mitsuba(mi, part))
        index = {s.id(): i for i, s in enumerate(ms.sensors())}
        for sid in ids:
            si = index[sid]
            w = math.pi if ms.sensors()[si].class_name() == "IrradianceMeter" else 1.0
            np.asarray(mi.render(ms, seed=int(CONFIG["seeds"][j]), spp=spp, sensor=si))
            bm = dict(ms.sensors()[si].film().bitmap().split())
            rgbs.append(np.asarray(bm["<root>"], np.float64)[..., :3])
            m1 = np.asarray(bm["nested"], np.float64)[..., :3]
            m2 = np.asarray(bm["m2_nested"], np.float64)[..., :3]
            vars_.append(w ** 2 * np.maximum(m2 - m1 * m1, 0.0) * n / max(n - 1, 1))
            j += 1
    rgb, var = np.concatenate(rgbs, axis=1), np.concatenate(vars_, axis=1)
    if scene.FORMAT != "xyz":   # an RGB film of a grey scene: the three channels share Y's variance
        var = np.repeat(var[..., 1:2], 3, -1)
    return rgb, var / n, np.full(rgb.shape, n)


if __name__ == "__main__":
    sys.exit(main(render))

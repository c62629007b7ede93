#!/usr/bin/env python3
"""Cross-check of the reference path tracer's leaf against Mitsuba 3 (issue 23 item 2; docs/picture.md).

    python3 -m venv /tmp/mi && /tmp/mi/bin/pip install -r ctest/mitsuba/requirements.txt
    /tmp/mi/bin/python ctest/mitsuba/cross_check.py [--samples N]

Mitsuba 3 (scalar_rgb: no LLVM needed) renders the scenes of test_path_tracer's slab tests, which the
reference path tracer (ctest/reference/path_tracer.h) matches against the adding solution of
one-dimensional diffuse transport:
  * a stack of n = 1, 2, 5 wide leaf layers, 0.2 apart, each reflecting R and transmitting T
    diffusely (R = (0.45, 0.50, 0.30), T = (0.40, 0.45, 0.20): bright, so that most light scatters
    many times), under an oblique sun of irradiance E: radiance above the stack E cos R_n / pi, under
    it E cos T_n / pi;
  * the ground (albedo 0.35) under one such layer, sun and sky: its irradiance E T_1 / (1 - R_1 g).
Mitsuba has no diffuse transmitter of this kind (`principledthin` ties R + T to one base colour and adds
specular and Disney-diffuse lobes), so the leaf is a small BSDF written here in Python: reflection R / pi
on the side the light comes from, transmission T / pi to the other, whichever side, sampled by the
cosine on the chosen side with the lobe picked by luminance. Prints one line per case:

    mitsuba case=C channel=K mitsuba=X stderr=X analytic=X z=X

(z: the difference in standard errors). Exit 1 when any |z| > 4.
"""
import argparse
import math
import sys

import mitsuba as mi

mi.set_variant("scalar_rgb")

R = (0.45, 0.50, 0.30)
T = (0.40, 0.45, 0.20)
GROUND = 0.35
SUN_TRAVELS = (-0.45, -0.35, -1.0)  # the way the sun's light travels, z up
SUN_E = (math.pi * 1.0, math.pi * 0.96, math.pi * 0.9)
SKY = (0.22, 0.25, 0.30)
SPACING = 0.2
WIDE = 1e5


def luminance(c):
    return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]


class ThinLeaf(mi.BSDF):
    """Diffuse reflection R and diffuse transmission T, the same from both sides."""

    def __init__(self, props):
        mi.BSDF.__init__(self, props)
        self.r = mi.Color3f(props["r"])
        self.t = mi.Color3f(props["t"])
        lr, lt = luminance(props["r"]), luminance(props["t"])
        self.p_reflect = lr / (lr + lt)
        self.m_flags = mi.BSDFFlags.DiffuseReflection | mi.BSDFFlags.DiffuseTransmission | mi.BSDFFlags.FrontSide | mi.BSDFFlags.BackSide
        self.m_components = [self.m_flags]

    def sample(self, ctx, si, sample1, sample2, active=True):
        bs = mi.BSDFSample3f()
        wo = mi.warp.square_to_cosine_hemisphere(sample2)
        reflect = sample1 < self.p_reflect
        side = 1.0 if si.wi.z >= 0 else -1.0
        wo = mi.Vector3f(wo.x, wo.y, wo.z * (side if reflect else -side))
        bs.wo = wo
        bs.pdf = (self.p_reflect if reflect else 1.0 - self.p_reflect) * abs(wo.z) / math.pi
        bs.eta = 1.0
        bs.sampled_type = int(mi.BSDFFlags.DiffuseReflection if reflect else mi.BSDFFlags.DiffuseTransmission)
        bs.sampled_component = 0
        weight = self.r / self.p_reflect if reflect else self.t / (1.0 - self.p_reflect)
        return bs, weight

    def eval(self, ctx, si, wo, active=True):
        same_side = si.wi.z * wo.z > 0
        return (self.r if same_side else self.t) * abs(wo.z) / math.pi

    def pdf(self, ctx, si, wo, active=True):
        same_side = si.wi.z * wo.z > 0
        return (self.p_reflect if same_side else 1.0 - self.p_reflect) * abs(wo.z) / math.pi

    def eval_pdf(self, ctx, si, wo, active=True):
        return self.eval(ctx, si, wo, active), self.pdf(ctx, si, wo, active)

    def traverse(self, callback):
        pass

    def to_string(self):
        return "ThinLeaf"


mi.register_bsdf("thin_leaf", lambda props: ThinLeaf(props))


def plane(z, bsdf):
    return {"type": "rectangle", "to_world": mi.ScalarTransform4f.translate([0, 0, z]) @ mi.ScalarTransform4f.scale([WIDE, WIDE, 1]),
            "bsdf": bsdf}


def leaf_bsdf():
    return {"type": "thin_leaf", "r": mi.ScalarColor3f(R), "t": mi.ScalarColor3f(T)}


def meter(origin, direction, samples):
    return {"type": "radiancemeter", "origin": origin, "direction": direction,
            "film": {"type": "hdrfilm", "width": 1, "height": 1, "rfilter": {"type": "box"}, "pixel_format": "rgb"},
            "sampler": {"type": "independent", "sample_count": samples}}


def measure(shapes, emitter, origin, direction, samples, seeds):
    """Mean and standard error per channel over `seeds` independent renders of `samples` each."""
    values = []
    for seed in range(seeds):
        scene = {"type": "scene", "integrator": {"type": "path", "max_depth": -1, "rr_depth": 5}, "emitter": emitter,
                 "sensor": meter(origin, direction, samples)}
        scene.update(shapes)
        image = mi.TensorXf(mi.render(mi.load_dict(scene), seed=seed))
        values.append([float(x) for x in image.array][:3])
    mean = [sum(v[c] for v in values) / seeds for c in range(3)]
    error = [math.sqrt(sum((v[c] - mean[c]) ** 2 for v in values) / (seeds - 1) / seeds) for c in range(3)]
    return mean, error


def add_layers(r, t, n):
    rn, tn = 0.0, 1.0
    for _ in range(n):
        bounce = 1.0 / (1.0 - rn * r)
        rn, tn = rn + tn * tn * r * bounce, tn * t * bounce
    return rn, tn


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--samples", type=int, default=4096, help="samples per render (16 renders per case)")
    args = parser.parse_args()
    if args.samples < 16:
        print("cross_check.py: error: --samples must be at least 16", file=sys.stderr)
        return 2
    length = math.sqrt(sum(x * x for x in SUN_TRAVELS))
    travels = [x / length for x in SUN_TRAVELS]
    cosine = -travels[2]
    sun = {"type": "directional", "direction": travels, "irradiance": {"type": "rgb", "value": list(SUN_E)}}
    sky = {"type": "constant", "radiance": {"type": "rgb", "value": list(SKY)}}
    worst = 0.0
    cases = []
    for n in (1, 2, 5):
        shapes = {f"layer{i}": plane(1.0 + SPACING * i, leaf_bsdf()) for i in range(n)}
        top = 1.0 + SPACING * (n - 1)
        rt = [add_layers(R[c], T[c], n) for c in range(3)]
        cases.append((f"stack{n}_above_sun", shapes, sun, [0.1, 0.2, top + 1.0], [0.05, -0.1, -1.0],
                      [SUN_E[c] * cosine * rt[c][0] / math.pi for c in range(3)]))
        cases.append((f"stack{n}_below_sun", shapes, sun, [0.1, 0.2, 0.0], [0.05, -0.1, 1.0],
                      [SUN_E[c] * cosine * rt[c][1] / math.pi for c in range(3)]))
    # The ground under one layer: its radiance g E' / pi with E' = E T_1 / (1 - R_1 g) (the light bounced
    # between the ground and the layer included); for the sky E = pi L_sky.
    shapes = {"layer0": plane(1.0, leaf_bsdf()), "ground": plane(0.0, {"type": "diffuse", "reflectance": {"type": "rgb", "value": [GROUND] * 3}})}
    for name, emitter, irradiance in (("ground_under_1_sun", sun, [SUN_E[c] * cosine for c in range(3)]),
                                      ("ground_under_1_sky", sky, [math.pi * SKY[c] for c in range(3)])):
        exact = [GROUND * irradiance[c] * T[c] / (1.0 - R[c] * GROUND) / math.pi for c in range(3)]
        cases.append((name, shapes, emitter, [0.1, 0.2, 0.5], [0.05, -0.1, -1.0], exact))
    for name, shapes, emitter, origin, direction, exact in cases:
        mean, error = measure(shapes, emitter, origin, direction, args.samples, 16)
        for c in range(3):
            # A single layer has no noise at all (every path's weight is exact): its error is Mitsuba's float
            # precision (1e-5 relative seen), so the z of a noiseless case is taken against 1e-4 of the value.
            z = (mean[c] - exact[c]) / max(error[c], 1e-4 * exact[c])
            worst = max(worst, abs(z))
            print(f"mitsuba case={name} channel={'RGB'[c]} mitsuba={mean[c]:.5f} stderr={error[c]:.5f} analytic={exact[c]:.5f} "
                  f"relative={mean[c] / exact[c] - 1.0:+.4f} z={z:+.2f}")
    print(f"mitsuba worst_z={worst:.2f} version={mi.__version__}")
    return 1 if worst > 4.0 else 0


if __name__ == "__main__":
    sys.exit(main())

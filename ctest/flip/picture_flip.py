#!/usr/bin/env python3
"""Mean FLIP per class of the pictures `canopy_picture --flip-dir DIR` wrote (docs/picture.md).

    ctest/flip/venv/bin/python ctest/flip/picture_flip.py DIR

LDR-FLIP (NVIDIA's flip-evaluator, pinned in requirements.txt) on copies tone-mapped as `canopy
render`'s PNG is (clamp to [0, 1], then the sRGB curve): that is the picture a user looks at, and
Canopy has no exposure or tone map of its own for HDR-FLIP to stand for (HDR-FLIP would average over
exposures it picks itself). Pixels outside every class (the background, where the renderer shows its
clear colour and the path tracer the sky, and the few unmatched pixels) are given the reference's
colour in the rendered copy, so that FLIP's filters do not carry their difference onto the classes.
Prints, per rendered picture and class:

    picture_flip shading=S terms=T class=C pixels=N mean_flip=X

and the reference's own: FLIP between its two independent halves (shading=reference_halves
terms=complete), each of half the samples, so about what the whole reference's noise alone costs
and somewhat more.

Bad input (a missing folder or picture, pictures of other sizes) ends with a message naming the file
and exit status 2; nothing is written.
"""
import os
import sys

CLASSES = ["foliage", "foliage_dark", "wood", "ground_under_crown", "ground_shadowed", "open_ground"]  # bit i = class i
SHADINGS = ["canopy", "baseline"]
TERMS = ["complete", "ambient", "direct"]


def fail(message):
    print(f"picture_flip: error: {message}", file=sys.stderr)
    sys.exit(2)


def load(flip, path):
    if not os.path.isfile(path):
        fail(f"{path}: no such file (canopy_picture --flip-dir writes it)")
    return flip.load(path)


def tone_map(np, linear):
    c = np.clip(linear, 0.0, 1.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1.0 / 2.4) - 0.055).astype(np.float32)


def main(argv):
    if len(argv) != 2:
        fail("usage: picture_flip.py DIR")
    folder = argv[1]
    if not os.path.isdir(folder):
        fail(f"{folder}: no such folder")
    import flip_evaluator as flip
    import numpy as np

    classes = np.rint(load(flip, os.path.join(folder, "class.exr"))[:, :, 0]).astype(np.int64)
    classified = classes != 0

    def per_class(shading, terms, reference, reference_path, path):
        test = tone_map(np, load(flip, path))
        if test.shape != reference.shape or test.shape[:2] != classes.shape:
            fail(f"{path}: {test.shape[1]}x{test.shape[0]}, {reference_path} is {reference.shape[1]}x{reference.shape[0]}, "
                 f"class.exr {classes.shape[1]}x{classes.shape[0]}")
        test[~classified] = reference[~classified]
        error, _, _ = flip.evaluate(reference, test, "LDR", inputsRGB=True, applyMagma=False)
        error = error[:, :, 0]
        for bit, name in enumerate(CLASSES):
            mask = (classes >> bit) & 1 == 1
            pixels = int(mask.sum())
            mean = float(error[mask].mean()) if pixels else 0.0
            print(f"picture_flip shading={shading} terms={terms} class={name} pixels={pixels} mean_flip={mean:.4f}")

    half_a = os.path.join(folder, "reference_half_a.exr")
    per_class("reference_halves", "complete", tone_map(np, load(flip, half_a)), half_a, os.path.join(folder, "reference_half_b.exr"))
    for terms in TERMS:
        reference_path = os.path.join(folder, f"reference_{terms}.exr")
        reference = tone_map(np, load(flip, reference_path))
        # canopy_picture --peers adds the peers' pictures: peer_METHOD_TERMS.exr and exact_v_TERMS.exr.
        extra = sorted(name[:-len(f"_{terms}.exr")] for name in os.listdir(folder)
                       if name.endswith(f"_{terms}.exr") and (name.startswith("peer_") or name.startswith("exact_v_")))
        for shading in SHADINGS + extra:
            path = os.path.join(folder, f"{shading}_{terms}.exr")
            if os.path.isfile(path) or terms == "complete":  # the splits only with --splits
                per_class(shading, terms, reference, reference_path, path)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))

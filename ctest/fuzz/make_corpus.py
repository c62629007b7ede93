#!/usr/bin/env python3
"""Writes the fuzz seed corpus (small valid inputs) into corpus/gltf and corpus/exr.

Run from anywhere: python3 ctest/fuzz/make_corpus.py. Every file is built here from the format
specifications (glTF 2.0 / GLB, OpenEXR scan-line NO_COMPRESSION), so the corpus is reproducible.
"""
import base64
import json
import os
import struct
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))


def write(kind, name, data):
    path = os.path.join(HERE, "corpus", kind, name)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "wb") as f:
        f.write(data)


def png_rgba(w, h, pixel):
    rows = []
    for y in range(h):
        row = bytearray([0])
        for x in range(w):
            row += bytes(pixel(x, y))
        rows.append(bytes(row))
    raw = b"".join(rows)

    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)

    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 6, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


class Gltf:
    def __init__(self):
        self.bin = bytearray()
        self.doc = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": []}], "nodes": [], "meshes": [],
                    "accessors": [], "bufferViews": [], "materials": []}

    def view(self, data, target=None, stride=None):
        while len(self.bin) % 4:
            self.bin.append(0)
        v = {"buffer": 0, "byteOffset": len(self.bin), "byteLength": len(data)}
        if target:
            v["target"] = target
        if stride:
            v["byteStride"] = stride
        self.bin += data
        self.doc["bufferViews"].append(v)
        return len(self.doc["bufferViews"]) - 1

    def accessor(self, data, ctype, count, typ, **extra):
        a = {"bufferView": self.view(data), "componentType": ctype, "count": count, "type": typ}
        a.update(extra)
        self.doc["accessors"].append(a)
        return len(self.doc["accessors"]) - 1

    def floats(self, values, typ, n):
        extra = {}
        if typ == "VEC3":
            extra = {"min": [min(values[k::3]) for k in range(3)], "max": [max(values[k::3]) for k in range(3)]}
        return self.accessor(struct.pack("<%df" % len(values), *values), 5126, len(values) // n, typ, **extra)

    def mesh(self, name, attributes, indices=None, material=None):
        prim = {"attributes": attributes}
        if indices is not None:
            prim["indices"] = indices
        if material is not None:
            prim["material"] = material
        self.doc["meshes"].append({"name": name, "primitives": [prim]})
        return len(self.doc["meshes"]) - 1

    def node(self, n, root=True):
        self.doc["nodes"].append(n)
        if root:
            self.doc["scenes"][0]["nodes"].append(len(self.doc["nodes"]) - 1)
        return len(self.doc["nodes"]) - 1

    def gltf(self):
        d = dict(self.doc)
        if not d["materials"]:
            del d["materials"]
        d["buffers"] = [{"byteLength": len(self.bin),
                         "uri": "data:application/octet-stream;base64," + base64.b64encode(bytes(self.bin)).decode()}]
        return json.dumps(d, separators=(",", ":")).encode()

    def glb(self):
        d = dict(self.doc)
        if not d["materials"]:
            del d["materials"]
        d["buffers"] = [{"byteLength": len(self.bin)}]
        js = json.dumps(d, separators=(",", ":")).encode()
        js += b" " * (-len(js) % 4)
        b = bytes(self.bin) + b"\x00" * (-len(self.bin) % 4)
        return (b"glTF" + struct.pack("<II", 2, 12 + 8 + len(js) + 8 + len(b)) + struct.pack("<I", len(js)) + b"JSON" + js +
                struct.pack("<I", len(b)) + b"BIN\x00" + b)


QUAD_POS = [0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0]
QUAD_UV = [0, 1, 1, 1, 1, 0, 0, 0]
QUAD_IDX = [0, 1, 2, 0, 2, 3]


def leaf_quad(g, name="leaves", material=None, leaf_ids=False):
    attrs = {"POSITION": g.floats(QUAD_POS, "VEC3", 3), "NORMAL": g.floats([0, 0, 1] * 4, "VEC3", 3),
             "TEXCOORD_0": g.floats(QUAD_UV, "VEC2", 2)}
    if leaf_ids:
        attrs["_LEAF_ID"] = g.accessor(struct.pack("<4H", 1, 1, 1, 1), 5123, 4, "SCALAR")
    idx = g.accessor(struct.pack("<6H", *QUAD_IDX), 5123, 6, "SCALAR")
    return g.mesh(name, attrs, idx, material)


def gltf_seeds():
    # 1. one leaf quad, .gltf with a data-URI buffer
    g = Gltf()
    g.node({"mesh": leaf_quad(g)})
    write("gltf", "quad.gltf", g.gltf())
    # 2. the same as GLB, with _LEAF_ID, a material with transmission and a hierarchy with TRS
    g = Gltf()
    mat = len(g.doc["materials"])
    g.doc["materials"].append({"name": "leaf", "alphaMode": "MASK", "alphaCutoff": 0.4, "doubleSided": True,
                               "extensions": {"KHR_materials_diffuse_transmission": {"diffuseTransmissionFactor": 0.25}}})
    m = leaf_quad(g, "leaves", mat, leaf_ids=True)
    child = g.node({"mesh": m, "translation": [0, 1, 0], "rotation": [0, 0.7071068, 0, 0.7071068], "scale": [1, 2, 1]}, root=False)
    g.node({"name": "tree", "children": [child], "matrix": [1, 0, 0, 0, 0, 0, -1, 0, 0, 1, 0, 0, 0, 0, 0, 1]})
    write("gltf", "hierarchy_leafid.glb", g.glb())
    # 3. bark (occluder) + leaves with a base colour PNG texture embedded in the GLB
    g = Gltf()
    png = png_rgba(4, 4, lambda x, y: (40 * x, 40 * y, 90, 255 if (x + y) % 2 else 0))
    g.doc["images"] = [{"bufferView": g.view(png), "mimeType": "image/png"}]
    g.doc["textures"] = [{"source": 0}]
    g.doc["materials"].append({"name": "bark"})
    g.doc["materials"].append({"name": "leaf", "alphaMode": "MASK", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}})
    g.node({"mesh": leaf_quad(g, "trunk", 0)})
    g.node({"mesh": leaf_quad(g, "leaves", 1)})
    write("gltf", "textured_two_meshes.glb", g.glb())
    # 4. non-indexed primitive with 8-bit indices elsewhere, baked attributes as written by saveScene
    g = Gltf()
    pos = g.floats([0, 0, 0, 1, 0, 0, 0, 1, 0], "VEC3", 3)
    attrs = {"POSITION": pos, "COLOR_0": g.floats([0.5] * 9, "VEC3", 3), "_CANOPY_AO_BACK": g.floats([0.25] * 9, "VEC3", 3),
             "_CANOPY_VISIBILITY": g.floats([10, 3] * 3, "VEC2", 2)}
    g.mesh("foliage", attrs)
    g.node({"mesh": 0})
    idx8 = g.accessor(bytes([0, 1, 2]), 5121, 3, "SCALAR")
    g.mesh("leaf_b", {"POSITION": pos}, idx8)
    g.node({"mesh": 1, "translation": [2, 0, 0]})
    write("gltf", "baked_nonindexed.gltf", g.gltf())
    # 5. minimal: no scene, one node, positions only, interleaved (byteStride) view
    g = Gltf()
    del g.doc["scene"], g.doc["scenes"]
    inter = struct.pack("<12f", 0, 0, 0, 9, 1, 0, 0, 9, 0, 1, 0, 9)
    g.doc["accessors"].append({"bufferView": g.view(inter, 34962, 16), "componentType": 5126, "count": 3, "type": "VEC3",
                               "min": [0, 0, 0], "max": [1, 1, 0]})
    g.mesh("leaf", {"POSITION": 0})
    g.doc["nodes"].append({"mesh": 0})
    write("gltf", "strided_noscene.gltf", g.gltf())


# ---- OpenEXR, scan-line, NO_COMPRESSION ----
def attr(name, typ, data):
    return name.encode() + b"\0" + typ.encode() + b"\0" + struct.pack("<i", len(data)) + data


def exr(width, height, channels, pixel_type=2):
    """channels: list of names; pixel_type 2 = FLOAT, 1 = HALF. Pixel values from a gradient."""
    channels = sorted(channels)
    chlist = b"".join(c.encode() + b"\0" + struct.pack("<iB3xii", pixel_type, 0, 1, 1) for c in channels) + b"\0"
    header = (attr("channels", "chlist", chlist) + attr("compression", "compression", b"\0") +
              attr("dataWindow", "box2i", struct.pack("<4i", 0, 0, width - 1, height - 1)) +
              attr("displayWindow", "box2i", struct.pack("<4i", 0, 0, width - 1, height - 1)) +
              attr("lineOrder", "lineOrder", b"\0") + attr("pixelAspectRatio", "float", struct.pack("<f", 1)) +
              attr("screenWindowCenter", "v2f", struct.pack("<2f", 0, 0)) + attr("screenWindowWidth", "float", struct.pack("<f", 1)) +
              b"\0")
    prefix = struct.pack("<iI", 20000630, 2) + header
    lines = []
    for y in range(height):
        data = b""
        for ci, _ in enumerate(channels):
            for x in range(width):
                v = (x + 2 * y + ci) / 8.0
                data += struct.pack("<f", v) if pixel_type == 2 else struct.pack("<e", v)
        lines.append(struct.pack("<ii", y, len(data)) + data)
    offsets, at = [], len(prefix) + 8 * height
    for line in lines:
        offsets.append(at)
        at += len(line)
    return prefix + struct.pack("<%dQ" % height, *offsets) + b"".join(lines)


def exr_seeds():
    write("exr", "rgba_float_4x3.exr", exr(4, 3, ["R", "G", "B", "A"]))
    write("exr", "y_half_5x2.exr", exr(5, 2, ["Y"], pixel_type=1))
    write("exr", "rg_float_2x2.exr", exr(2, 2, ["R", "G"]))
    write("exr", "named_channels_3x1.exr", exr(3, 1, ["front", "back", "count"]))


if __name__ == "__main__":
    gltf_seeds()
    exr_seeds()

#!/usr/bin/env python3
"""Writes the glTF files tests/import_ply_gltf.rs loads, one per case, with
their buffers as base64 data URIs. Run from this folder: python3 make_gltf.py"""
import base64
import json
import math
import struct

BYTE, UNSIGNED_BYTE, SHORT, UNSIGNED_SHORT, UNSIGNED_INT, FLOAT = 5120, 5121, 5122, 5123, 5125, 5126
CODES = {BYTE: "b", UNSIGNED_BYTE: "B", SHORT: "h", UNSIGNED_SHORT: "H", UNSIGNED_INT: "I", FLOAT: "f"}
SIZES = {"b": 1, "B": 1, "h": 2, "H": 2, "I": 4, "f": 4}
TYPES = {1: "SCALAR", 2: "VEC2", 3: "VEC3", 4: "VEC4", 16: "MAT4"}
TRIANGLE = [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)]


class Builder:
    """One buffer of views and accessors, each accessor in its own view."""

    def __init__(self):
        self.data = bytearray()
        self.views = []
        self.accessors = []

    def accessor(self, component, elements, normalized=False, minmax=False):
        code = CODES[component]
        width = len(elements[0])
        size = SIZES[code] * width
        # Vertex attributes are 4-byte aligned: short elements are padded
        stride = (size + 3) // 4 * 4
        blob = bytearray()
        for e in elements:
            blob += struct.pack("<" + code * width, *e)
            blob += bytes(stride - size)
        while len(self.data) % 4:
            self.data.append(0)
        view = {"buffer": 0, "byteOffset": len(self.data), "byteLength": len(blob)}
        if stride != size:
            view["byteStride"] = stride
        self.data += blob
        self.views.append(view)
        accessor = {"bufferView": len(self.views) - 1, "componentType": component, "count": len(elements),
                    "type": TYPES[width]}
        if normalized:
            accessor["normalized"] = True
        if minmax:
            accessor["min"] = [min(e[k] for e in elements) for k in range(width)]
            accessor["max"] = [max(e[k] for e in elements) for k in range(width)]
        self.accessors.append(accessor)
        return len(self.accessors) - 1

    def positions(self, points, component=FLOAT, normalized=False):
        return self.accessor(component, points, normalized, minmax=True)

    def document(self, **rest):
        uri = "data:application/octet-stream;base64," + base64.b64encode(bytes(self.data)).decode()
        doc = {"asset": {"version": "2.0", "generator": "make_gltf.py"}}
        doc.update(rest)
        doc.update({"buffers": [{"byteLength": len(self.data), "uri": uri}], "bufferViews": self.views,
                    "accessors": self.accessors})
        return doc


def write(name, doc):
    open(name, "w").write(json.dumps(doc, indent=1) + "\n")


def quantization():
    # The four integer component types for POSITION, normalized and not, as
    # gltfpack and others write them; the node's scale and offset map them back
    b = Builder()
    p0 = {"POSITION": b.positions([(0, 0, 0), (1000, 0, 0), (0, 1000, 0)], UNSIGNED_SHORT),
          "NORMAL": b.accessor(BYTE, [(0, 0, 127), (0, -128, 127), (0, 0, 127)], normalized=True),
          "TEXCOORD_0": b.accessor(UNSIGNED_SHORT, [(0, 0), (65535, 0), (0, 32768)], normalized=True)}
    p1 = {"POSITION": b.positions([(-32768, 0, 0), (32767, 0, 0), (0, 32767, 0)], SHORT, normalized=True),
          "NORMAL": b.accessor(SHORT, [(0, 0, 32767)] * 3, normalized=True),
          "TEXCOORD_0": b.accessor(UNSIGNED_BYTE, [(0, 0), (2, 0), (0, 3)])}
    p2 = {"POSITION": b.positions([(-5, 0, 0), (5, 0, 0), (0, 5, 1)], BYTE),
          "NORMAL": b.accessor(FLOAT, [(0.0, 0.0, 1.0)] * 3),
          "TEXCOORD_0": b.accessor(BYTE, [(-128, 0), (127, 0), (0, 64)], normalized=True)}
    p3 = {"POSITION": b.positions([(0, 0, 0), (255, 0, 0), (0, 51, 0)], UNSIGNED_BYTE, normalized=True),
          "NORMAL": b.accessor(FLOAT, [(0.0, 0.0, 1.0)] * 3),
          "TEXCOORD_0": b.accessor(SHORT, [(-2, 0), (7, 0), (0, 300)])}
    doc = b.document(
        extensionsUsed=["KHR_mesh_quantization"], extensionsRequired=["KHR_mesh_quantization"],
        scene=0, scenes=[{"nodes": [0]}],
        nodes=[{"mesh": 0, "translation": [1, 2, 3], "scale": [0.5, 0.5, 0.5]}],
        meshes=[{"primitives": [{"attributes": p} for p in (p0, p1, p2, p3)]}])
    write("quantization.gltf", doc)


def color_0():
    b = Builder()
    tri = lambda: b.positions(TRIANGLE)
    mesh0 = [
        {"attributes": {"POSITION": tri(), "COLOR_0": b.accessor(
            UNSIGNED_BYTE, [(255, 0, 0, 255), (0, 255, 0, 128), (0, 0, 255, 0)], normalized=True)}, "material": 0},
        {"attributes": {"POSITION": tri()}},
    ]
    mesh1 = [
        {"attributes": {"POSITION": tri(), "COLOR_0": b.accessor(
            FLOAT, [(0.25, 0.5, 0.75), (1.0, 1.0, 1.0), (0.0, 0.0, 0.0)])}, "material": 0},
        {"attributes": {"POSITION": tri(), "COLOR_0": b.accessor(
            UNSIGNED_SHORT, [(65535, 0, 0), (0, 65535, 0), (0, 0, 65535)], normalized=True)}, "material": 0},
    ]
    doc = b.document(
        scene=0, scenes=[{"nodes": [0, 1]}],
        nodes=[{"mesh": 0}, {"mesh": 1, "translation": [0, 0, 1]}],
        meshes=[{"primitives": mesh0}, {"primitives": mesh1}],
        materials=[{"name": "tint", "pbrMetallicRoughness": {"baseColorFactor": [1.0, 0.5, 0.25, 1.0]}}])
    write("color_0.gltf", doc)


def emissive():
    b = Builder()
    doc = b.document(
        extensionsUsed=["KHR_materials_emissive_strength"],
        scene=0, scenes=[{"nodes": [0]}], nodes=[{"mesh": 0}],
        meshes=[{"primitives": [{"attributes": {"POSITION": b.positions(TRIANGLE)}, "material": m}
                                for m in range(3)]}],
        materials=[
            {"name": "plain"},
            {"name": "lamp", "emissiveFactor": [1.0, 0.5, 0.0],
             "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 4.0}}},
            {"name": "glow", "emissiveFactor": [0.0, 0.0, 0.25]},
        ])
    write("emissive.gltf", doc)


def scenes():
    # Three scenes over four nodes of one triangle, each node moved along x
    b = Builder()
    mesh = {"primitives": [{"attributes": {"POSITION": b.positions(TRIANGLE)}}]}
    nodes = [{"name": "n%d" % i, "mesh": 0, "translation": [10.0 * i, 0, 0]} for i in range(4)]
    scene_list = [{"name": "first", "nodes": [0]}, {"name": "second", "nodes": [1]}, {"name": "third", "nodes": [2, 3]}]
    write("scenes.gltf", b.document(scene=0, scenes=scene_list, nodes=nodes, meshes=[mesh]))
    write("scenes_without_default.gltf", b.document(scenes=scene_list, nodes=nodes, meshes=[mesh]))


def skin_and_morph():
    # A triangle with a morph target (weight 1) and a skin whose joint is
    # rotated: neither is applied, so the base triangle shows, moved by its node
    b = Builder()
    attributes = {"POSITION": b.positions(TRIANGLE),
                  "JOINTS_0": b.accessor(UNSIGNED_BYTE, [(0, 0, 0, 0)] * 3),
                  "WEIGHTS_0": b.accessor(FLOAT, [(1.0, 0.0, 0.0, 0.0)] * 3)}
    target = {"POSITION": b.positions([(0.0, 0.0, 5.0)] * 3)}
    identity = (1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0)
    inverse_bind = b.accessor(FLOAT, [identity])
    s = math.sqrt(0.5)
    doc = b.document(
        scene=0, scenes=[{"nodes": [0, 1, 2]}],
        nodes=[
            {"name": "skinned", "mesh": 0, "skin": 0, "translation": [0, 0, -2]},
            {"name": "joint", "rotation": [s, 0, 0, s]},
            {"name": "again", "mesh": 0, "skin": 0, "translation": [3, 0, 0]},
        ],
        skins=[{"joints": [1], "inverseBindMatrices": inverse_bind}],
        meshes=[{"primitives": [{"attributes": attributes, "targets": [target]}], "weights": [1.0]}])
    write("skin_and_morph.gltf", doc)


def compression():
    # Draco without a fallback: the accessors have no buffer view
    b = Builder()
    b.data += bytes(16)
    b.views.append({"buffer": 0, "byteOffset": 0, "byteLength": 16})
    position = {"componentType": FLOAT, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}
    draco = {"bufferView": 0, "attributes": {"POSITION": 0}}
    b.accessors.append(position)
    doc = b.document(
        extensionsUsed=["KHR_draco_mesh_compression"], extensionsRequired=["KHR_draco_mesh_compression"],
        scene=0, scenes=[{"nodes": [0]}], nodes=[{"mesh": 0}],
        meshes=[{"primitives": [{"attributes": {"POSITION": 0},
                                 "extensions": {"KHR_draco_mesh_compression": draco}}]}])
    write("draco.gltf", doc)

    # Draco with an uncompressed fallback, not required
    b = Builder()
    primitive = {"attributes": {"POSITION": b.positions(TRIANGLE)},
                 "extensions": {"KHR_draco_mesh_compression": {"bufferView": 0, "attributes": {"POSITION": 0}}}}
    doc = b.document(extensionsUsed=["KHR_draco_mesh_compression"], scene=0, scenes=[{"nodes": [0]}],
                     nodes=[{"mesh": 0}], meshes=[{"primitives": [primitive]}])
    write("draco_with_fallback.gltf", doc)

    # Meshopt: a compressed buffer view over a fallback buffer without data
    b = Builder()
    b.positions(TRIANGLE)
    meshopt = {"buffer": 0, "byteOffset": 0, "byteLength": 36, "byteStride": 12, "count": 3,
               "mode": "ATTRIBUTES"}
    b.views[0]["extensions"] = {"EXT_meshopt_compression": meshopt}
    doc = b.document(
        extensionsUsed=["EXT_meshopt_compression"], extensionsRequired=["EXT_meshopt_compression"],
        scene=0, scenes=[{"nodes": [0]}], nodes=[{"mesh": 0}],
        meshes=[{"primitives": [{"attributes": {"POSITION": 0}}]}])
    write("meshopt.gltf", doc)


def gltf_1():
    # glTF 1.0 keeps its collections as dictionaries keyed by name
    doc = {
        "asset": {"version": "1.0"},
        "scene": "defaultScene",
        "scenes": {"defaultScene": {"nodes": ["node_1"]}},
        "nodes": {"node_1": {"meshes": ["mesh_1"]}},
        "meshes": {"mesh_1": {"primitives": [{"attributes": {"POSITION": "accessor_1"}, "mode": 4}]}},
        "accessors": {"accessor_1": {"bufferView": "view_1", "byteOffset": 0, "componentType": FLOAT,
                                     "count": 3, "type": "VEC3"}},
        "bufferViews": {"view_1": {"buffer": "buffer_1", "byteOffset": 0, "byteLength": 36}},
        "buffers": {"buffer_1": {"byteLength": 36, "uri": "data:application/octet-stream;base64,"
                                 + base64.b64encode(struct.pack("<9f", *sum(TRIANGLE, ()))).decode()}},
    }
    write("version_1.gltf", doc)
    # Some 1.0 exporters wrote no asset at all
    no_asset = {k: v for k, v in doc.items() if k != "asset"}
    write("version_1_without_asset.gltf", no_asset)
    # Binary glTF 1.0 (KHR_binary_glTF): magic, version 1, length, content length, content format 0
    content = json.dumps(doc).encode()
    while len(content) % 4:
        content += b" "
    header = struct.pack("<4sIIII", b"glTF", 1, 20 + len(content), len(content), 0)
    open("version_1.glb", "wb").write(header + content)


def cameras_and_lights():
    # A rig (moved to z = 10) holding a perspective camera turned 90 degrees
    # about y and an orthographic one above it looking down; three lights;
    # a second scene with only the point light
    b = Builder()
    s = math.sqrt(0.5)
    # The spot light's node: a matrix turning -z to +y (90 degrees about x), at (0, -3, 0)
    spot_matrix = [1, 0, 0, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, -3, 0, 1]
    doc = b.document(
        extensionsUsed=["KHR_lights_punctual"], extensionsRequired=["KHR_lights_punctual"],
        extensions={"KHR_lights_punctual": {"lights": [
            {"name": "bulb", "type": "point", "color": [1.0, 0.5, 0.25], "intensity": 20.0, "range": 10.0},
            {"type": "spot", "intensity": 5.0, "spot": {"innerConeAngle": 0.25, "outerConeAngle": 0.5}},
            {"name": "sun", "type": "directional", "intensity": 3.0},
        ]}},
        cameras=[
            {"name": "main", "type": "perspective",
             "perspective": {"yfov": 0.75, "aspectRatio": 1.5, "znear": 0.1, "zfar": 100.0}},
            {"type": "orthographic", "orthographic": {"xmag": 2.0, "ymag": 1.5, "znear": 0.1, "zfar": 50.0}},
        ],
        scene=0,
        scenes=[{"nodes": [0, 3, 4, 5, 6]}, {"nodes": [3]}],
        nodes=[
            {"name": "rig", "translation": [0, 0, 10], "children": [1, 2]},
            {"name": "front", "camera": 0, "rotation": [0, s, 0, s]},
            {"name": "top view", "camera": 1, "translation": [0, 5, 0], "rotation": [-s, 0, 0, s]},
            {"name": "bulb node", "translation": [1, 2, 3], "extensions": {"KHR_lights_punctual": {"light": 0}}},
            {"name": "spot node", "matrix": spot_matrix, "extensions": {"KHR_lights_punctual": {"light": 1}}},
            {"name": "sun node", "rotation": [-0.5, 0, 0, math.sqrt(0.75)], "scale": [2, 2, 2],
             "extensions": {"KHR_lights_punctual": {"light": 2}}},
            {"name": "model", "mesh": 0},
        ],
        meshes=[{"primitives": [{"attributes": {"POSITION": b.positions(TRIANGLE)}}]}])
    write("cameras_and_lights.gltf", doc)


quantization()
color_0()
emissive()
scenes()
skin_and_morph()
compression()
gltf_1()
cameras_and_lights()

#!/usr/bin/env python3
"""Writes the small mesh files tests/import.rs loads. Run from this folder."""
import json
import math
import struct
import zlib

# Cube corners, and its six faces as counter-clockwise quads seen from outside
CORNERS = [(x, y, z) for z in (-1, 1) for y in (-1, 1) for x in (-1, 1)]
QUADS = [
    (0, 2, 3, 1),  # z = -1
    (4, 5, 7, 6),  # z = +1
    (0, 1, 5, 4),  # y = -1
    (2, 6, 7, 3),  # y = +1
    (0, 4, 6, 2),  # x = -1
    (1, 3, 7, 5),  # x = +1
]


def write_obj_cube():
    lines = ["# unit cube, one material per half", "mtllib cube.mtl", "o cube"]
    for c in CORNERS:
        lines.append("v %g %g %g" % c)
    lines += ["vt 0 0", "vt 1 0", "vt 1 1", "vt 0 1"]
    normals = []
    for quad in QUADS:
        centre = [sum(CORNERS[i][k] for i in quad) / 4 for k in range(3)]
        normals.append(centre)
        lines.append("vn %g %g %g" % tuple(centre))
    for f, quad in enumerate(QUADS):
        if f == 0:
            lines.append("usemtl red")
        if f == 3:
            lines.append("usemtl glass")
        corners = " ".join("%d/%d/%d" % (v + 1, k + 1, f + 1) for k, v in enumerate(quad))
        lines.append("f " + corners)
    open("cube.obj", "w").write("\n".join(lines) + "\n")
    open("cube.mtl", "w").write(
        "# two materials\n"
        "newmtl red\nKd 0.8 0.1 0.1\nKs 0.5 0.6 0.4\nNs 80\nillum 3\nmap_Kd red.png\n\n"
        "newmtl glass\nKd 1 1 1\nKs 0.2 0.2 0.2\nNs 200\nd 0.25\nNi 1.45\nillum 2\n"
    )


def write_obj_misc():
    # A pentagon (fan-triangulated), a degenerate triangle, a missing MTL file
    lines = ["mtllib missing.mtl", "usemtl nothing"]
    for k in range(5):
        a = 2 * math.pi * k / 5
        lines.append("v %.6f %.6f 0" % (math.cos(a), math.sin(a)))
    lines += ["f 1 2 3 4 5", "f 1 1 2", "f -5 -3 -1"]
    open("pentagon.obj", "w").write("\n".join(lines) + "\n")


def ply_cube(fmt):
    """The cube with corner normals, extra vertex properties, an extra
    element between vertex and face, per-face extras and a trailing element."""
    header = [
        "ply",
        "format %s 1.0" % fmt,
        "comment cube for glint's importer tests",
        "obj_info made by make_meshes.py",
        "element vertex 8",
        "property float x",
        "property float y",
        "property double z",
        "property uchar red",
        "property list uchar int neighbours",
        "property float nx",
        "property float ny",
        "property float nz",
        "property float confidence",
        "property float u",
        "property float v",
        "element edge 2",
        "property int vertex1",
        "property int vertex2",
        "element face 6",
        "property list uchar float weights",
        "property list uchar int vertex_indices",
        "property int face_indices",
        "element material 1",
        "property list uint8 uint8 name",
        "end_header",
    ]
    vertices = []
    for i, (x, y, z) in enumerate(CORNERS):
        s = 1 / math.sqrt(3)
        vertices.append((x, y, z, 10 * i, [i, (i + 1) % 8], x * s, y * s, z * s, 0.5, (x + 1) / 2, (y + 1) / 2))
    edges = [(0, 1), (2, 3)]
    faces = [([0.5] * f, quad, f) for f, quad in enumerate(QUADS)]
    name = [ord(c) for c in "plastic"]
    head = ("\n".join(header) + "\n").encode()
    if fmt == "ascii":
        body = []
        for v in vertices:
            x, y, z, red, nb, nx, ny, nz, conf, u, w = v
            body.append("%g %g %g %d %d %s %.9g %.9g %.9g %g %g %g" % (
                x, y, z, red, len(nb), " ".join(map(str, nb)), nx, ny, nz, conf, u, w))
        for e in edges:
            body.append("%d %d" % e)
        for weights, quad, f in faces:
            body.append("%d %s %d %s %d" % (len(weights), " ".join("%g" % w for w in weights), len(quad),
                                            " ".join(map(str, quad)), f))
        body.append("%d %s" % (len(name), " ".join(map(str, name))))
        return head + ("\n".join(body) + "\n").encode()
    e = "<" if fmt == "binary_little_endian" else ">"
    out = bytearray(head)
    for v in vertices:
        x, y, z, red, nb, nx, ny, nz, conf, u, w = v
        out += struct.pack(e + "ffdBB", x, y, z, red, len(nb))
        out += struct.pack(e + "%di" % len(nb), *nb)
        out += struct.pack(e + "6f", nx, ny, nz, conf, u, w)
    for a, b in edges:
        out += struct.pack(e + "ii", a, b)
    for weights, quad, f in faces:
        out += struct.pack(e + "B%df" % len(weights), len(weights), *weights)
        out += struct.pack(e + "B%di" % len(quad), len(quad), *quad)
        out += struct.pack(e + "i", f)
    out += struct.pack(e + "B%dB" % len(name), len(name), *name)
    return bytes(out)


def write_plys():
    for fmt, name in [("ascii", "cube_ascii.ply"), ("binary_little_endian", "cube_le.ply"),
                      ("binary_big_endian", "cube_be.ply")]:
        open(name, "wb").write(ply_cube(fmt))


def gltf_document(buffer_uri, byte_length):
    """A triangle mesh placed twice: under a scaled, translated parent with a
    rotated child, and under a mirroring matrix."""
    return {
        "asset": {"version": "2.0", "generator": "make_meshes.py"},
        "extensionsUsed": ["KHR_materials_transmission", "KHR_materials_ior"],
        "scene": 0,
        "scenes": [{"nodes": [0, 2]}, {"nodes": [3]}],
        "nodes": [
            {"translation": [10, 0, 0], "scale": [2, 2, 2], "children": [1]},
            # 90 degrees about z
            {"rotation": [0, 0, math.sin(math.pi / 4), math.cos(math.pi / 4)], "mesh": 0},
            # Mirror in x, then move 5 along z (column-major)
            {"matrix": [-1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 5, 1], "mesh": 0},
            # Only in the second scene, which is not the default one
            {"translation": [100, 100, 100], "mesh": 0},
        ],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2},
                                    "indices": 3, "material": 0}]}],
        "materials": [{
            "name": "blue glass",
            "pbrMetallicRoughness": {"baseColorFactor": [0.2, 0.4, 0.6, 1.0], "metallicFactor": 1.0,
                                     "roughnessFactor": 0.0, "baseColorTexture": {"index": 0}},
            "extensions": {"KHR_materials_transmission": {"transmissionFactor": 0.9},
                           "KHR_materials_ior": {"ior": 1.33}},
        }],
        "textures": [{"source": 0}],
        "images": [{"uri": "blue.png"}],
        "buffers": [{"byteLength": byte_length} if buffer_uri is None else
                    {"uri": buffer_uri, "byteLength": byte_length}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 36},
            {"buffer": 0, "byteOffset": 36, "byteLength": 36},
            {"buffer": 0, "byteOffset": 72, "byteLength": 24},
            {"buffer": 0, "byteOffset": 96, "byteLength": 6},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
             "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5126, "count": 3, "type": "VEC2"},
            {"bufferView": 3, "componentType": 5123, "count": 3, "type": "SCALAR"},
        ],
    }


def gltf_buffer():
    data = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0)
    data += struct.pack("<9f", 0, 0, 1, 0, 0, 1, 0, 0, 1)
    data += struct.pack("<6f", 0, 0, 1, 0, 0, 1)
    data += struct.pack("<3H", 0, 1, 2)
    return data + b"\0\0"  # pad to 4 bytes


def write_gltfs():
    data = gltf_buffer()
    open("hierarchy.bin", "wb").write(data)
    open("hierarchy.gltf", "w").write(json.dumps(gltf_document("hierarchy.bin", len(data)), indent=1))
    open("missing_bin.gltf", "w").write(json.dumps(gltf_document("absent.bin", len(data)), indent=1))
    text = json.dumps(gltf_document(None, len(data))).encode()
    text += b" " * (-len(text) % 4)
    glb = struct.pack("<II", len(text), 0x4E4F534A) + text + struct.pack("<II", len(data), 0x004E4942) + data
    open("hierarchy.glb", "wb").write(struct.pack("<III", 0x46546C67, 2, 12 + len(glb)) + glb)


# The texels of textured_quad.glb's 4 x 4 image, rows from the top
QUAD_TEXELS = [[(40 + 60 * x, 30 + 70 * y, 200 - 45 * x) for x in range(4)] for y in range(4)]


def png(rows):
    """An 8-bit RGB PNG of `rows` (lists of (r, g, b)), unfiltered."""
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
    raw = b"".join(b"\0" + bytes(c for texel in row for c in texel) for row in rows)
    header = struct.pack(">IIBBBBB", len(rows[0]), len(rows), 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b"")


def write_textured_quad():
    """A 2 x 2 quad facing +z whose texture coordinates run down the image,
    as glTF's do; its 4 x 4 image in the GLB's binary chunk, read nearest,
    with KHR_texture_transform's offset [0.25, 0] and scale [2, 2]."""
    positions = [(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)]
    uvs = [(0, 1), (1, 1), (1, 0), (0, 0)]
    data = b"".join(struct.pack("<3f", *p) for p in positions)
    data += b"".join(struct.pack("<3f", 0, 0, 1) for _ in positions)
    data += b"".join(struct.pack("<2f", *t) for t in uvs)
    data += struct.pack("<6H", 0, 1, 2, 0, 2, 3) + b"\0\0"
    image = png(QUAD_TEXELS)
    views = [(0, 48), (48, 48), (96, 32), (128, 12), (len(data), len(image))]
    data += image + b"\0" * (-len(image) % 4)
    doc = {
        "asset": {"version": "2.0"},
        "extensionsUsed": ["KHR_texture_transform"],
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}, "indices": 3, "material": 0}]}],
        "materials": [{
            "name": "textured",
            "pbrMetallicRoughness": {
                "baseColorTexture": {"index": 0, "extensions": {"KHR_texture_transform": {"offset": [0.25, 0], "scale": [2, 2]}}},
                "metallicFactor": 0,
                "roughnessFactor": 1,
            },
        }],
        "textures": [{"source": 0, "sampler": 0}],
        "samplers": [{"magFilter": 9728}],
        "images": [{"bufferView": 4, "mimeType": "image/png"}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, -1, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"},
            {"bufferView": 3, "componentType": 5123, "count": 6, "type": "SCALAR"},
        ],
        "bufferViews": [{"buffer": 0, "byteOffset": o, "byteLength": n} for o, n in views],
        "buffers": [{"byteLength": len(data)}],
    }
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    glb = struct.pack("<II", len(text), 0x4E4F534A) + text + struct.pack("<II", len(data), 0x004E4942) + data
    open("textured_quad.glb", "wb").write(struct.pack("<III", 0x46546C67, 2, 12 + len(glb)) + glb)


def write_textured_obj():
    """The quad of textured_quad.glb as OBJ, its coordinates up the image as
    OBJ's are, the same image beside it as its map_Kd."""
    lines = ["# a 2 x 2 quad facing +z, textured", "mtllib quad.mtl"]
    lines += ["v -1 -1 0", "v 1 -1 0", "v 1 1 0", "v -1 1 0"]
    lines += ["vt 0 0", "vt 1 0", "vt 1 1", "vt 0 1", "usemtl textured", "f 1/1 2/2 3/3 4/4"]
    open("quad.obj", "w").write("\n".join(lines) + "\n")
    open("quad.mtl", "w").write("newmtl textured\nKd 1 1 1\nmap_Kd quad.png\n")
    open("quad.png", "wb").write(png(QUAD_TEXELS))


write_obj_cube()
write_obj_misc()
write_plys()
write_gltfs()
write_textured_quad()
write_textured_obj()

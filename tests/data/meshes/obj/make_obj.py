#!/usr/bin/env python3
"""Writes the small OBJ and MTL files tests/import_obj.rs loads, one (or a
few) per case the OBJ parser accepts. Run from this folder. Written as bytes
so that the Latin-1 names, CRLF endings and tabs are exactly as listed."""
import math


def write(name, text):
    data = text if isinstance(text, bytes) else text.encode("ascii")
    with open(name, "wb") as f:
        f.write(data)


# A unit square in z = 0 as four positions, for files that need a few faces
SQUARE = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"

# Latin-1 names: two materials whose names differ only in a non-UTF-8 byte,
# and a texture file name in Latin-1
write(
    "latin1.obj",
    b"# Latin-1 names (caf\xe9, caf\xe8, gr\xfcn)\nmtllib latin1.mtl\ng gr\xfcn\n"
    + SQUARE.encode()
    + b"usemtl caf\xe9\nf 1 2 3\nusemtl caf\xe8\nf 1 3 4\n",
)
write("latin1.mtl", b"newmtl caf\xe9\nKd 1 0 0\nmap_Kd t\xe9xture.png\n\nnewmtl caf\xe8\nKd 0 0 1\n")

# `usemtl` with an empty name, with blanks only, and alone: the default material
write("usemtl_empty.obj", "mtllib usemtl_empty.mtl\n" + SQUARE + "usemtl red\nf 1 2 3\nusemtl \nf 1 3 4\nusemtl\nf 2 3 4\n")
write("usemtl_empty.mtl", "newmtl red\nKd 1 0 0\n")

# `mtllib` after the faces that use its materials
write("mtllib_after_faces.obj", SQUARE + "usemtl late\nf 1 2 3\nf 1 3 4\nmtllib mtllib_after_faces.mtl\n")
write("mtllib_after_faces.mtl", "newmtl late\nKd 0 1 0\nNs 10\n")

# Several libraries: two names on one line, a name with a space, a second
# line; `twice` is defined in a.mtl and b.mtl (the first wins); `ghost` is
# defined nowhere and used twice
write(
    "several_mtllibs.obj",
    "mtllib several_a.mtl several_b.mtl\nmtllib several materials.mtl\n"
    + SQUARE
    + "v 2 0 0\nv 2 1 0\n"
    + "usemtl from_a\nf 1 2 3\nusemtl from_b\nf 1 3 4\nusemtl spaced\nf 2 5 6\nusemtl twice\nf 2 6 3\n"
    + "usemtl ghost\nf 1 2 4\nusemtl from_c\nf 2 3 4\nusemtl ghost\nf 1 2 3\nmtllib several_c.mtl\n",
)
write("several_a.mtl", "newmtl from_a\nKd 1 0 0\nnewmtl twice\nKd 0.25 0.25 0.25\n")
write("several_b.mtl", "newmtl from_b\nKd 0 1 0\nnewmtl twice\nKd 0.75 0.75 0.75\n")
write("several materials.mtl", "newmtl spaced\nKd 0 0 1\n")
write("several_c.mtl", "newmtl from_c\nKd 1 1 0\n")

# Number forms: exponents, signs, a point without digits on one side
write(
    "numbers.obj",
    "v 1e+2 +2.e1 -.5\n"
    "v 2. 1E-3 -0\n"
    "v +0.25 -1.5e-1 3E2\n"
    "v 123456.789 1e-10 -7.000000\n"
    "f 1 2 3\nf 1 3 4\n",
)

# Line and point elements among the faces
write("lines_points.obj", SQUARE + "l 1 2 3\np 1\nf 1 2 3\nl 3 4\nf 1 3 4\n")

# A five-pointed star (10 corners, outer radius 1, inner 0.4) on a tilted
# plane through (1, 2, 3), counter-clockwise about the plane's normal,
# starting at an inner (reflex) corner so that a fan would fold over
u = (1.0, 0.0, 0.0)
v = (0.0, math.cos(math.radians(30)), math.sin(math.radians(30)))
lines = ["# a concave star polygon, normal (0, -0.5, 0.866)"]
for k in range(10):
    r = 0.4 if k % 2 == 0 else 1.0
    a = math.radians(36 * k + 18)
    x, y = r * math.cos(a), r * math.sin(a)
    p = [c + x * du + y * dv for c, du, dv in zip((1.0, 2.0, 3.0), u, v)]
    lines.append("v %.9f %.9f %.9f" % tuple(p))
lines.append("f " + " ".join(str(i + 1) for i in range(10)))
write("concave.obj", "\n".join(lines) + "\n")

# Vertex colours (sRGB), with and without alpha; `painted` has a Kd, `plain`
# has none; the last face has no material
write(
    "vertex_colours.obj",
    "mtllib vertex_colours.mtl\n"
    "v 0 0 0 1 0.5 0\n"
    "v 1 0 0 0 1 0.04045\n"
    "v 1 1 0 0.2 0.2 0.2 0.5\n"
    "v 0 1 0 1 1 1\n"
    "usemtl painted\nf 1 2 3\nusemtl plain\nf 1 3 4\nusemtl\nf 2 3 4\n",
)
write("vertex_colours.mtl", "newmtl painted\nKd 0.1 0.2 0.3\nnewmtl plain\nNs 20\n")

# Colours on some vertices only
write("partial_colours.obj", "v 0 0 0\nv 1 0 0 1 0 0\nv 1 1 0\nv 0 1 0 0 0 1\nf 1 2 3\nf 1 3 4\n")

# Homogeneous w: divided into x y z, except w = 0
write("homogeneous.obj", "v 2 4 6 2\nv 1 1 1 0\nv 0 3 0 1\nv -1 -1 -1 0.5\nf 1 2 3\nf 1 3 4\n")

# Negative (relative) indices in all three slots
write(
    "negative_indices.obj",
    SQUARE
    + "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n"
    + "f -4/-4/-1 -3/-3/-1 -2/-2/-1\nf 1/1/1 -2/-2/-1 -1/-1/1\n",
)

# The corner forms v//vn, v/vt and v, one file each
write("corners_normals.obj", SQUARE + "vn 0 0 1\nvn 0 0 -1\nf 1//1 2//1 3//1\nf 1//2 3//2 4//2\n")
write("corners_uvs.obj", SQUARE + "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3\nf 1/1 3/3 4/4\n")
write("corners_plain.obj", SQUARE + "vt 0 0\nvn 0 0 1\nf 1 2 3\nf 1 3 4\n")

# Line continuations, with \n and with \r\n endings, in a vertex, a face
# and a usemtl name
write(
    "continuations.obj",
    b"mtllib continuations.mtl\n"
    b"v 0 0 0\nv 1 \\\n 0 0\nv 1 1 \\\r\n 0\r\nv 0 1 0\n"
    b"usemtl two \\\nwords\n"
    b"f 1 2 \\\n3 \\\r\n 4\n",
)
write("continuations.mtl", "newmtl two words\nKd 0 0.5 1\n")

# CRLF endings, tabs, leading whitespace, trailing comments, blank lines
write(
    "crlf_tabs_comments.obj",
    b"# a comment\r\n\r\n   \t\r\n"
    b"\tv\t0 0 0 # trailing comment\r\n"
    b"  v 1\t0\t0\r\n"
    b"v 1 1 0 #no blank after the hash\r\n"
    b"v 0 1 0\r\n"
    b"   # indented comment\r\n"
    b"f\t1 2 3\t# first\r\n"
    b"\t\tf 1 3 4\r\n"
    b"\r\n",
)

# Keywords glint ignores, and free-form geometry it skips with one warning
write(
    "unknown_keywords.obj",
    "o thing\ng group one\ns 1\nmg 1\nusemap none\nmaplib a.tga\n"
    + SQUARE
    + "vp 0.5 0.5\ncstype bspline\ndeg 3\ncurv 0 1 1 2 3 4\nparm u 0 0 0 0 1 1 1 1\nend\n"
    + "surf 0 1 0 1 1 2 3 4\nend\n"
    + "s off\nf 1 2 3\nbevel off\nc_interp on\nlod 1\nf 1 3 4\n",
)

# Uvs on some corners only: dropped, the normals kept
write(
    "mixed_uvs.obj",
    SQUARE + "vt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 1\nf 1/1/1 2/2/1 3/3/1\nf 1//1 3//1 4//1\n",
)

# Vertex welding: a square whose two triangles share positions, uvs and
# normals, and a position used with two normals
write(
    "welding.obj",
    SQUARE + "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\nvn 0 0 -1\n"
    "f 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\nf 3/3/2 2/2/2 1/1/2\n",
)

# map_Kd options before a file name with spaces, and backslashes
write("mtl_textures.obj", "mtllib mtl_textures.mtl\n" + SQUARE + "usemtl options\nf 1 2 3\nusemtl windows\nf 1 3 4\n")
write(
    "mtl_textures.mtl",
    "newmtl options\nmap_Kd -s 1 1 1 -o 0 0 0 -bm 1 file name.png\n"
    "newmtl windows\nmap_Kd -clamp on -o 0.5 textures\\wood grain.png\n",
)

# MTL values: one-value colours, spectral and xyz colours (ignored with one
# warning), Tr, d -halo, Ka/Ke, and case-insensitive keywords
write("mtl_values.obj", "mtllib mtl_values.mtl\n" + SQUARE + "usemtl grey\nf 1 2 3\nusemtl spectral\nf 1 3 4\n")
write(
    "mtl_values.mtl",
    "newmtl grey\nKd 0.5\nKs 0.3\nKa 0.1\nKe 0 0 0\nTr 0.25\nNi 1.5\nillum 5\n"
    "newmtl spectral\nKd spectral ident.rfl 1.0\nKs xyz 0.5 0.5 0.5\nD -halo 0.6\nns 12\n",
)

# A library that is missing, and one that is a folder (unreadable: `.`)
write("missing_mtl.obj", "mtllib absent.mtl\n" + SQUARE + "usemtl nowhere\nf 1 2 3\nf 1 3 4\n")
write("folder_mtl.obj", "mtllib .\n" + SQUARE + "usemtl nowhere\nf 1 2 3\n")

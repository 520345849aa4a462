# Writes sky.hdr, the procedural sky of scenes/materials.toml: a blue gradient above
# the horizon, a warm sun, a grey-green ground below (run from this folder).
import math, struct
W, H = 256, 128
def rgbe(r, g, b):
    m = max(r, g, b)
    if m < 1e-32:
        return bytes([0, 0, 0, 0])
    e = math.frexp(m)[1]
    s = math.ldexp(1.0, -e) * 256.0
    return bytes([int(r * s), int(g * s), int(b * s), e + 128])
sun = (math.radians(60), math.radians(25))  # longitude from -z towards +x, latitude
sd = (math.cos(sun[1]) * math.sin(sun[0]), math.sin(sun[1]), -math.cos(sun[1]) * math.cos(sun[0]))
out = bytearray(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y %d +X %d\n" % (H, W))
for y in range(H):
    lat = math.pi * (0.5 - (y + 0.5) / H)
    for x in range(W):
        lon = 2 * math.pi * ((x + 0.5) / W - 0.5)
        d = (math.cos(lat) * math.sin(lon), math.sin(lat), -math.cos(lat) * math.cos(lon))
        if lat > 0:
            t = math.sin(lat)
            r, g, b = 0.55 + 0.45 * (1 - t) ** 3, 0.7 + 0.25 * (1 - t) ** 3, 1.1
            r, g, b = r * (0.35 + 0.65 * (1 - t)), g * (0.45 + 0.55 * (1 - t)), b * (0.7 + 0.3 * (1 - t))
        else:
            r, g, b = 0.22, 0.24, 0.2
        c = max(0.0, sum(p * q for p, q in zip(d, sd)))
        glow = 40.0 * c ** 800 + 0.6 * c ** 8
        out += rgbe(r + glow, g + 0.9 * glow, b + 0.7 * glow)
open("sky.hdr", "wb").write(bytes(out))

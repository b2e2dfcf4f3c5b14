#!/usr/bin/env python3
"""A tiny renderer that streams samples to hdrfilter: a disc light over a
gradient, 16 random samples per pixel, binary records.

    python3 docs/examples/tiny_renderer.py | hdrfilter --filter mitchell -o disc.exr
"""
import random
import struct
import sys

W, H, SPP = 320, 200, 16
out = sys.stdout.buffer
out.write(f"HDRSAMPLES 1\nresolution {W} {H}\nchannels R G B\n"
          "colorspace lin_rec709\nformat binary\nend\n".encode())
rec = struct.Struct("<5f")  # x y R G B, little-endian float32
random.seed(1)
for j in range(H):
    row = bytearray()
    for i in range(W):
        for _ in range(SPP):
            x, y = i + random.random(), j + random.random()
            inside = (x - 160) ** 2 + (y - 100) ** 2 < 40 ** 2
            L = 50.0 if inside else 0.2 * y / H
            row += rec.pack(x, y, L, L * 0.8, L * 0.6)
    out.write(row)  # the film accumulates while the renderer runs

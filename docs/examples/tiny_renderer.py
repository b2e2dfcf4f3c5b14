#!/usr/bin/env python3
"""A tiny renderer that streams samples to hdrfilter: a disc light over a
gradient, 16 random samples per pixel, binary records; two frames, the disc
moving between them (give another count as the argument).

    python3 docs/examples/tiny_renderer.py | hdrfilter --filter mitchell > frames.exr
    python3 docs/examples/tiny_renderer.py 1 | hdrfilter --filter mitchell -o disc.exr

Each frame's header says how many records follow (`samples N`), so that
hdrfilter knows where the frame ends and writes it then.
"""
import random
import struct
import sys

W, H, SPP = 320, 200, 16
FRAMES = int(sys.argv[1]) if len(sys.argv) > 1 else 2
out = sys.stdout.buffer
rec = struct.Struct("<5f")  # x y R G B, little-endian float32
random.seed(1)
for frame in range(1, FRAMES + 1):
    cx, cy = 120 + 40 * frame, 100  # the disc moves right, 40 pixels a frame
    out.write(f"HDRSAMPLES 1\nframe {frame}\nresolution {W} {H}\nchannels R G B\n"
              f"colorspace lin_rec709\nformat binary\nsamples {W * H * SPP}\nend\n".encode())
    for j in range(H):
        row = bytearray()
        for i in range(W):
            for _ in range(SPP):
                x, y = i + random.random(), j + random.random()
                inside = (x - cx) ** 2 + (y - cy) ** 2 < 40 ** 2
                L = 50.0 if inside else 0.2 * y / H
                row += rec.pack(x, y, L, L * 0.8, L * 0.6)
        out.write(row)  # the film accumulates while the renderer runs
    out.flush()  # the frame is complete: hdrfilter writes it now

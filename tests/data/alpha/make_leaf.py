#!/usr/bin/env python3
# make_leaf.py OUT SIZE: the alpha-tested test texture tests/cli/mkmip.sh uses
# (python3 make_leaf.py leaf.png 64).
# Writes an RGBA PNG, straight alpha: colour (51,153,26) wherever alpha > 0,
# black where 0; alpha = soft blobs (a smoothed random field), deterministic.
import struct, zlib, sys, random
w = h = int(sys.argv[2]); random.seed(7)
g = [[random.random() for _ in range(w)] for _ in range(h)]
def blur(f):
    return [[sum(f[(y+dy) % h][(x+dx) % w] for dy in (-2,-1,0,1,2) for dx in (-2,-1,0,1,2)) / 25 for x in range(w)] for y in range(h)]
g = blur(blur(g))
rows = b''
for y in range(h):
    rows += b'\0'
    for x in range(w):
        a = min(255, max(0, int(round(((g[y][x] - 0.53) * 12 + 0.5) * 255))))
        rows += bytes((51, 153, 26, a) if a else (0, 0, 0, 0))
def chunk(t, d): return struct.pack('>I', len(d)) + t + d + struct.pack('>I', zlib.crc32(t + d) & 0xffffffff)
open(sys.argv[1], 'wb').write(b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', struct.pack('>IIBBBBB', w, h, 8, 6, 0, 0, 0)) + chunk(b'IDAT', zlib.compress(rows)) + chunk(b'IEND', b''))

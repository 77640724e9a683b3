#!/usr/bin/env python3
# Writes the hostile DDS and KTX2 files the tests feed every tool (each a
# reproduction of a crash, hang or over-allocation in OpenImageIO 2.4's DDS
# reader, or a header texkit's own reader must refuse). Run from this folder;
# the files are committed, this script says how they were made.
import struct

def dds(name, w, h, mips, pf_flags, fourcc=0, bits=0, masks=(0, 0, 0, 0), caps2=0,
        flags=0x1007, payload=b'', dx10=None):
    hdr = struct.pack('<4sIIIIIII', b'DDS ', 124, flags, h, w, 0, 0, mips)
    hdr += b'\0' * 44
    hdr += struct.pack('<II4sI4I', 32, pf_flags, fourcc if isinstance(fourcc, bytes) else
                       struct.pack('<I', fourcc), bits, *masks)
    hdr += struct.pack('<IIIII', 0x1000, caps2, 0, 0, 0)
    if dx10 is not None:
        hdr += struct.pack('<5I', *dx10)
    with open(name, 'wb') as f:
        f.write(hdr + payload)

def ktx2(name, vk, w, h, faces, levels, index, payload=b''):
    ident = b'\xabKTX 20\xbb\r\n\x1a\n'
    hdr = ident + struct.pack('<9I', vk, 1, w, h, 0, 0, faces, levels, 0)
    hdr += struct.pack('<4I2Q', 0, 0, 0, 0, 0, 0)
    for at, n in index:
        hdr += struct.pack('<3Q', at, n, n)
    with open(name, 'wb') as f:
        f.write(hdr + payload)

# A BC1 colour half (white and black ends) and an alpha of zero.
colour = struct.pack('<HHI', 0xFFFF, 0x0000, 0x55555555)
# DXT2 (BC2, premultiplied) with every alpha 0: un-premultiplying divides by it.
dds('dxt2-alpha0.dds', 4, 4, 1, 0x4, b'DXT2', payload=b'\0' * 8 + colour)
# DXT4 (BC3, premultiplied) with alpha 0.
dds('dxt4-alpha0.dds', 4, 4, 1, 0x4, b'DXT4', payload=b'\0\0' + b'\0' * 6 + colour)
# A 64-bit alpha layout: OpenImageIO overflows a buffer.
dds('alpha-64bit.dds', 4, 4, 1, 0x2, bits=64, masks=(0, 0, 0, 0xFFFFFFFF), payload=b'\0' * 128)
# Luminance with a zero mask: OpenImageIO's bit_range_convert loops forever.
dds('luminance-zero-mask.dds', 4, 4, 1, 0x20000, bits=8, payload=b'\0' * 16)
# R8G8 with a zero green mask.
dds('rg8-zero-mask.dds', 4, 4, 1, 0x40, bits=16, masks=(0xFF, 0, 0, 0), payload=b'\0' * 32)
# A 4x4 cube claiming 2^31 MIP levels: minutes of spinning.
dds('cube-2g-levels.dds', 4, 4, 0x80000000, 0x4, b'DXT1', caps2=0xFE00, flags=0x21007,
    payload=b'\0' * 48)
# A mask past the texel's bits.
dds('mask-past-texel.dds', 4, 4, 1, 0x40, bits=16, masks=(0xFF0000, 0xFF, 0xFF00, 0),
    payload=b'\0' * 32)
# 65536x65536 DXT1 in 256 bytes.
dds('dxt1-cut-short.dds', 65536, 65536, 1, 0x4, b'DXT1', payload=b'\0' * 128)
# A DX10 header cut off.
dds('dx10-cut-short.dds', 4, 4, 1, 0x4, b'DX10')
# KTX2: level 0 past the end; 2^31 levels; a level of the wrong length.
ktx2('ktx2-level-past-end.ktx2', 131, 4, 4, 1, 1, [(1 << 40, 8)])
ktx2('ktx2-2g-levels.ktx2', 131, 4, 4, 1, 0x80000000, [(104, 8)], b'\0' * 8)
ktx2('ktx2-wrong-length.ktx2', 131, 64, 64, 1, 1, [(104, 8)], b'\0' * 8)

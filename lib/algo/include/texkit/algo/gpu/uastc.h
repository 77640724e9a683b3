// UASTC LDR 4x4, Basis Universal's transcodable block format (Binomial's
// UASTC texture specification): 128 bits a 4x4 block, one of 19 modes
// over a subset of ASTC 4x4 (RGB, RGBA and luminance-alpha ends, one to
// three subsets on the partitions ASTC and BC7 share, dual planes), with
// hints for the transcoders to BC1 and ETC1/ETC2 EAC. A device's
// transcoder turns it into ASTC, BC7, ETC2 ... (the `KHR_texture_basisu`
// payload of a glTF for the web).
#pragma once

#include <cstdint>

namespace texkit {

// Encodes 16 texels (row by row, RGBA code values 0 to 255). `effort`
// 0 (fast), 1 (normal) or 2 (best): how many of the modes and partitions
// that may serve the block are fitted and compared. Every candidate is
// judged by the error of its texels as decode_uastc_block gives them; at
// normal and best the chosen block is then polished by that error plus
// the error of its BC7 transcode (decode_uastc_block_as_bc7).
// `normal_map`: texels of Basis's normal-map mode (X in R, G and B, Y in
// A): luminance-alpha modes only, X and Y weighted alike.
void encode_uastc_block(const uint8_t rgba[64], int effort, uint8_t out[16],
                        bool normal_map = false);

// The same in one given mode (0 to 18): false when that mode cannot hold
// the block's channels (an RGB mode for texels with alpha, a luminance
// mode for colour, mode 8 for a block of more than one colour); then
// `out` is untouched. For tests of every mode.
bool encode_uastc_block_in_mode(const uint8_t rgba[64], int mode, uint8_t out[16]);

// Decodes a block to 16 RGBA code values as the specification does (ASTC
// interpolation of the unquantised ends, 8-bit result); `srgb`: the ends
// widened as ASTC's sRGB decode does. False (and zeros) for the reserved
// mode code or a partition number the format does not have.
bool decode_uastc_block(const uint8_t block[16], bool srgb, uint8_t rgba[64]);

// The texels Basis Universal's transcoder to BC7 makes of a block, as a
// linear BC7 decoder reads them (the transcode keeps the weights and
// requantises the ends to the BC7 mode's bits and p-bits; the encoder
// weighs this error too, so that desktop GPUs get close to the UASTC
// texels). False (and zeros) as decode_uastc_block.
bool decode_uastc_block_as_bc7(const uint8_t block[16], uint8_t rgba[64]);

// Rate-distortion for an LZ coder (KTX2's zstd): rewrites `down` rows of
// `across` encoded blocks (as they lie in the level, top down; `rgba`
// their source texels, 64 bytes a block), block by block, so that a run
// of a block's weight bytes, or the whole block, repeats one of the
// `window` (at most 64) blocks before it on its row or the three above,
// where the error this adds (UASTC's and its BC7 transcode's, counted
// more on smooth blocks, up to 10 times) costs less than the bits the
// repeat saves as zstd would code them (13 a literal byte): at `lambda`
// 1 a bit is worth 0.2 x 48 of a detailed block's squared error. Ends are
// then refitted to the new weights. A level's rows may be done in slabs,
// each on its own.
void uastc_rdo_rows(uint8_t* blocks, const uint8_t* rgba, int across, int down, float lambda,
                    bool normal_map, int window = 32);

// The mode a block is in (0 to 18), or -1 for the reserved code.
int uastc_block_mode(const uint8_t block[16]);

} // namespace texkit

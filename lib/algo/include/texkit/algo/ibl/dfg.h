// The split-sum approximation's second factor (Karis 2013): the GGX
// specular BRDF's directional albedo, split by Schlick's Fresnel
// F = f0 (1 - Fc) + f90 Fc, Fc = (1 - v.h)^5, into two terms per (n.v,
// roughness), stored as a two-channel table that real-time shaders read
// (the "DFG" or environment-BRDF lookup table).
//
//   karis                  Karis 2013, "Real Shading in Unreal Engine 4":
//                          Schlick-Smith G with k = alpha/2;
//                          (scale, bias) = integral of D G/(4 n.v) times
//                          (1 - Fc, Fc) over the hemisphere of l.
//   filament               Filament's (libs/ibl/src/CubemapIBL.cpp, DFV):
//                          the height-correlated Smith visibility V (Heitz
//                          2014); integral of D V n.l times (1 - Fc, Fc).
//   filament-multiscatter  Filament's DFV_Multiscatter: integral of
//                          D V n.l times (Fc, 1), for f0-mixing with the
//                          multiple-scattering energy compensation.
//
// alpha = roughness^2 in all three. No sampling noise: at 128^2 and 256^2
// within 1.3e-5 of the same integral done with finer rules (dfg.cpp says
// how it is computed).
#pragma once

#include <array>

#include "texkit/core/image.h"
#include "texkit/core/names.h"

namespace texkit::env {

enum class DfgModel { karis, filament, filament_multiscatter };
inline constexpr Named<DfgModel> dfg_model_names[] = {
    { "karis", DfgModel::karis },
    { "filament", DfgModel::filament },
    { "filament-multiscatter", DfgModel::filament_multiscatter },
};

// The two terms at n.v in (0, 1] and alpha in [0, 1].
std::array<double, 2> dfg_terms(DfgModel model, double nov, double alpha);

// The size x size table, two channels (R, G), as the consumer samples it:
// column x at n.v = (x + 0.5) / size; rows from the top at decreasing
// roughness. Filament's row y is its own: roughness min(1, (size - y +
// 0.5) / size) (cmgen's --ibl-dfg); karis's is (size - y - 0.5) / size,
// the bottom row smoothest as in a texture with its origin at the bottom.
Image dfg_table(DfgModel model, int size);

} // namespace texkit::env

// Upper limits on what a DMP may allocate, checked before anything is
// allocated: in the API, the command line and the model loader alike.
#pragma once

#include <cstdint>

namespace qdmp {

constexpr int kMaxKernels = 2000;                    // kernels of a forcing term: a ridge fit of 2000 takes about 1 s
constexpr long kMaxDimensions = 1000;                // components of a position DMP
constexpr int kMaxDemos = 10000;                     // demonstrations of one fit
constexpr long kMaxRolloutSamples = 10000000;        // samples of one rollout (2.8 h at 1 kHz)
constexpr std::int64_t kMaxModelFileBytes = 64 << 20;  // a model file (JSON)
constexpr int kMaxModelNesting = 8;                  // depth of arrays and objects in a model file

}  // namespace qdmp

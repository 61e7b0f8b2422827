// rig.cpp — see rig.hpp.
#include "core/rig.hpp"

namespace axcam {

std::vector<CameraPair> ring_neighbours(int cameras)
{
    std::vector<CameraPair> pairs;
    if (cameras == 2) pairs.push_back({0, 1});
    if (cameras >= 3)
        for (int k = 0; k < cameras; ++k) pairs.push_back({k, (k + 1) % cameras});
    return pairs;
}

}  // namespace axcam

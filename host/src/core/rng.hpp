// rng.hpp — random numbers that are the same on every platform: the
// engine (std::mt19937_64) is specified bit for bit by the standard, the
// std:: distributions are not, so uniform and normal are our own.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

namespace axcam {

class Rng {
public:
    explicit Rng(uint64_t seed) : engine_(seed) {}
    double uniform() { return double(engine_() >> 11) * 0x1p-53; }  // [0, 1)
    double uniform(double a, double b) { return a + (b - a) * uniform(); }
    double normal()  // Box-Muller, both outputs used
    {
        if (has_spare_) {
            has_spare_ = false;
            return spare_;
        }
        const double r = std::sqrt(-2 * std::log(1 - uniform())), a = 2 * 3.14159265358979323846 * uniform();
        spare_ = r * std::sin(a);
        has_spare_ = true;
        return r * std::cos(a);
    }

private:
    std::mt19937_64 engine_;
    double spare_ = 0;
    bool has_spare_ = false;
};

}  // namespace axcam

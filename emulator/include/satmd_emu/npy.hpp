// satmd emulator: write a float64 2-D array in NumPy .npy format (v1.0).
#ifndef SATMD_EMU_NPY_HPP
#define SATMD_EMU_NPY_HPP

#include <cstddef>
#include <string>

namespace satmd::emu {

// Row-major rows x cols doubles. Throws std::runtime_error naming the path.
void write_npy(const std::string &path, const double *data, size_t rows, size_t cols);

} // namespace satmd::emu

#endif

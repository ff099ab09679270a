// satmd emulator: .npy writer (format version 1.0, little-endian float64).
#include "satmd_emu/npy.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace satmd::emu {

void write_npy(const std::string &path, const double *data, size_t rows, size_t cols) {
    std::string header = "{'descr': '<f8', 'fortran_order': False, 'shape': (" + std::to_string(rows) +
                         ", " + std::to_string(cols) + "), }";
    // magic (6) + version (2) + header length (2) + header, padded with
    // spaces to a multiple of 64 and terminated by a newline
    const size_t total = 10 + header.size() + 1;
    header.append((64 - total % 64) % 64, ' ');
    header.push_back('\n');
    std::FILE *f = std::fopen(path.c_str(), "wb");
    if (!f) throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
    const unsigned char pre[10] = {0x93, 'N', 'U', 'M', 'P', 'Y', 1, 0,
                                   static_cast<unsigned char>(header.size() & 0xff),
                                   static_cast<unsigned char>(header.size() >> 8)};
    bool ok = std::fwrite(pre, 1, sizeof pre, f) == sizeof pre &&
              std::fwrite(header.data(), 1, header.size(), f) == header.size() &&
              std::fwrite(data, sizeof(double), rows * cols, f) == rows * cols;
    ok = (std::fclose(f) == 0) && ok;
    if (!ok) throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
}

} // namespace satmd::emu

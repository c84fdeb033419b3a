// libFuzzer target: the grain CSV reader (io/grain_sources.hpp) on arbitrary bytes, through a
// temporary file (the reader takes a path). Success or kdem::InputError only.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

#include "contact/material.hpp"
#include "core/error.hpp"
#include "io/grain_sources.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = "/tmp/kdem-fuzz-grains-" + std::to_string(::getpid()) + ".csv";
  if (std::FILE* f = std::fopen(path.c_str(), "wb")) {
    std::fwrite(data, 1, size, f);
    std::fclose(f);
  } else {
    return 0;
  }
  kdem::MaterialList materials(2);
  materials[0].name = "glass";
  materials[1].name = "steel";
  try {
    (void)kdem::read_grain_csv(path, materials, 0);
  } catch (const kdem::InputError&) {
  }
  return 0;
}

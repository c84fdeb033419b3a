// libFuzzer target: the scene parser on arbitrary text (scripts/fuzz.sh). Built without
// -fsanitize=fuzzer, replay_main.cpp runs saved inputs through the same entry point (ctest).
// Every input must end in success or kdem::InputError: any other exception, a crash or a
// sanitizer report is a bug.
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/error.hpp"
#include "io/scene_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    (void)kdem::read_scene_text(text, "/tmp/kdem-fuzz/scene.toml");
  } catch (const kdem::InputError&) {
  }
  return 0;
}

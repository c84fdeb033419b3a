// Runs every file named on the command line (or every file in the directories named) through
// LLVMFuzzerTestOneInput: the regression test for inputs the fuzzer found (fuzz_regressions/).
// Exit 0 when every input ends in success or InputError (the target catches InputError; any
// other exception escapes and fails the run; a crash fails it too).
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

int main(int argc, char** argv) {
  std::vector<std::filesystem::path> files;
  for (int a = 1; a < argc; ++a) {
    const std::filesystem::path p(argv[a]);
    if (std::filesystem::is_directory(p)) {
      for (const auto& e : std::filesystem::directory_iterator(p))
        if (e.is_regular_file()) files.push_back(e.path());
    } else {
      files.push_back(p);
    }
  }
  int n = 0;
  for (const auto& f : files) {
    std::ifstream in(f, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    try {
      LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "FAIL: %s: uncaught %s\n", f.string().c_str(), e.what());
      return 1;
    }
    ++n;
  }
  std::printf("%d inputs, all ended in success or InputError\n", n);
  return 0;
}

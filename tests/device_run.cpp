// kdem_device_run: the launcher of every test of a GPU (CUDA) build (tests/CMakeLists.txt).
//
//   kdem_device_run --probe            exit 0 and name the devices, or exit 4: no CUDA device
//   kdem_device_run COMMAND [ARGS...]  run COMMAND (exec) where a CUDA device is present;
//                                      exit 4 without running it where none is
//
// 4 is the tests' SKIP_RETURN_CODE (Catch2's own exit code for skipped tests, which
// catch_discover_tests sets on every discovered test, so one code serves both): without a GPU,
// ctest reports every test of a CUDA build
// that needs one as "Skipped", never as passed (Kokkos::initialize aborts without a device, so
// no such test could run). Catch2's test discovery (--list-tests, --list-reporters), which
// does not initialise Kokkos, still runs the program; where no CUDA driver is installed at all
// (the build machines), it runs against the toolkit's driver stub (cuda-stub/ beside this
// program holds a libcuda.so.1 link to it), so that the test lists exist before any GPU is seen.
//
// Plain C++ (no CUDA headers, no Kokkos): the driver is looked up with dlopen, so this program
// also runs where libcuda.so.1 is missing.
#include <dlfcn.h>
#include <limits.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

namespace {

constexpr int kSkip = 4;  // Catch2's "all tests skipped" exit code

// Number of CUDA devices the driver sees (0: no driver, the stub, or no device); why in `why`.
int cuda_devices(std::string& why, bool& have_driver) {
  have_driver = false;
  void* lib = dlopen("libcuda.so.1", RTLD_NOW | RTLD_LOCAL);
  if (lib == nullptr) {
    why = "no CUDA driver (libcuda.so.1 not found)";
    return 0;
  }
  using InitFn = int (*)(unsigned);
  using CountFn = int (*)(int*);
  using NameFn = int (*)(char*, int, int);
  auto init = reinterpret_cast<InitFn>(dlsym(lib, "cuInit"));
  auto count = reinterpret_cast<CountFn>(dlsym(lib, "cuDeviceGetCount"));
  auto name = reinterpret_cast<NameFn>(dlsym(lib, "cuDeviceGetName"));
  if (init == nullptr || count == nullptr) {
    why = "libcuda.so.1 has no cuInit/cuDeviceGetCount";
    return 0;
  }
  const int rc = init(0);
  if (rc != 0) {
    // 34 = CUDA_ERROR_STUB_LIBRARY, 100 = CUDA_ERROR_NO_DEVICE, 35 = driver too old.
    why = "cuInit failed (CUresult " + std::to_string(rc) +
          (rc == 34    ? ": the driver stub, no driver"
           : rc == 100 ? ": no CUDA device"
                       : "") +
          ")";
    have_driver = rc != 34;
    return 0;
  }
  have_driver = true;
  int n = 0;
  if (count(&n) != 0 || n <= 0) {
    why = "no CUDA device";
    return 0;
  }
  why.clear();
  for (int d = 0; d < n && name != nullptr; ++d) {
    char buf[256] = {0};
    if (name(buf, static_cast<int>(sizeof buf) - 1, d) == 0) why += std::string(d ? ", " : "") + buf;
  }
  return n;
}

// cuda-stub/ beside this program (tests/CMakeLists.txt makes it), or "" when there is none.
std::string stub_dir() {
  char buf[PATH_MAX] = {0};
  const ssize_t len = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (len <= 0) return "";
  std::string dir(buf, static_cast<std::size_t>(len));
  dir = dir.substr(0, dir.rfind('/')) + "/cuda-stub";
  return access((dir + "/libcuda.so.1").c_str(), R_OK) == 0 ? dir : "";
}

bool listing_only(int argc, char** argv) {
  for (int i = 2; i < argc; ++i) {
    if (std::strncmp(argv[i], "--list-", 7) == 0 || std::strcmp(argv[i], "--help") == 0 ||
        std::strcmp(argv[i], "-h") == 0)
      return true;
  }
  return false;
}

int exec(char** argv) {
  execvp(argv[0], argv);
  std::fprintf(stderr, "kdem_device_run: cannot run %s: %s\n", argv[0], std::strerror(errno));
  return 127;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: kdem_device_run --probe | COMMAND [ARGS...]\n");
    return 2;
  }
  std::string why;
  bool have_driver = false;
  const int n = cuda_devices(why, have_driver);
  if (std::strcmp(argv[1], "--probe") == 0) {
    if (n > 0) {
      std::printf("kdem_device_run: %d CUDA device(s): %s\n", n, why.c_str());
      return 0;
    }
    std::printf("kdem_device_run: %s\n", why.c_str());
    return kSkip;
  }
  if (n > 0) return exec(argv + 1);
  if (listing_only(argc, argv)) {
    // Test discovery: the program only lists its tests. Without any driver it would not even
    // load (it links libcuda.so.1): give it the toolkit's stub.
    if (const std::string stub = stub_dir(); !have_driver && !stub.empty()) {
      std::string path = stub;
      if (const char* old = std::getenv("LD_LIBRARY_PATH"); old != nullptr && *old != '\0')
        path += std::string(":") + old;
      setenv("LD_LIBRARY_PATH", path.c_str(), 1);
    }
    return exec(argv + 1);
  }
  std::printf("kdem_device_run: %s: test skipped (this is a GPU build; it needs a CUDA device): %s\n", why.c_str(),
              argv[1]);
  return kSkip;
}

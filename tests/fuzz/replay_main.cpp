// Replays a fuzz target's corpus (seeds and every crash the fuzzer ever found, kept as
// regression inputs) through its entry function, so the normal gcc build and CI exercise every
// target without clang: `fuzz_replay_TARGET DIR...` runs each file of each DIR once and exits
// 0, or dies the way the target dies on a bad input. scripts/fuzz.sh does the real fuzzing.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s CORPUS_DIR...\n", argv[0]);
    return 2;
  }
  size_t inputs = 0;
  for (int a = 1; a < argc; ++a) {
    if (!fs::is_directory(argv[a])) {
      std::fprintf(stderr, "%s: corpus folder %s does not exist\n", argv[0], argv[a]);
      return 2;
    }
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(argv[a]))
      if (e.is_regular_file()) files.push_back(e.path());
    for (const fs::path& f : files) {
      std::ifstream in(f, std::ios::binary);
      const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      LLVMFuzzerTestOneInput(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
      ++inputs;
    }
  }
  if (inputs == 0) {
    std::fprintf(stderr, "%s: no inputs in the corpus\n", argv[0]);
    return 2;
  }
  std::printf("replayed %zu inputs\n", inputs);
  return 0;
}

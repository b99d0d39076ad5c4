#include "fuzz_util.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>

namespace ngf::fuzz {

std::vector<std::string_view> SplitFrames(const uint8_t* data, size_t size, size_t max_parts) {
  std::vector<std::string_view> parts;
  size_t pos = 0;
  while (parts.size() < max_parts && size - pos >= 4) {
    uint32_t n;
    std::memcpy(&n, data + pos, 4);
    pos += 4;
    const size_t take = std::min<size_t>(n, size - pos);
    parts.emplace_back(reinterpret_cast<const char*>(data + pos), take);
    pos += take;
  }
  return parts;
}

std::string Frame(const std::vector<std::string>& parts) {
  std::string out;
  for (const std::string& p : parts) {
    const uint32_t n = static_cast<uint32_t>(p.size());
    out.append(reinterpret_cast<const char*>(&n), 4);
    out += p;
  }
  return out;
}

const std::string& ScratchDir() {
  static const std::string dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    std::string d = std::string(tmp != nullptr && *tmp ? tmp : "/tmp") + "/ngf_fuzz_" +
                    std::to_string(::getpid());
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

void WriteScratchFile(const std::string& path, std::string_view bytes) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr || std::fwrite(bytes.data(), 1, bytes.size(), f) != bytes.size() ||
      std::fclose(f) != 0) {
    std::perror(path.c_str());
    std::abort();
  }
}

}  // namespace ngf::fuzz

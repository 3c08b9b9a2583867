// libFuzzer target: the qlog reader (hal/log) on arbitrary files. A log either opens, with every
// record's payload inside the file, or is refused with a LogError naming the file; nothing else
// (no other exception, no read outside the mapping, no hang).
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <string>

#include "hal/log/log_format.hpp"

namespace {
void require(bool ok) {
  if (!ok) __builtin_trap();
}
const std::string& path() {
  static const std::string p = "/tmp/quadpips_log_fuzz_" + std::to_string(::getpid()) + ".qlog";
  return p;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quadpips::hal::log;
  try {
    (void)decode_header(reinterpret_cast<const std::byte*>(data), size, "fuzz");
  } catch (const LogError&) {
  }
  std::FILE* f = std::fopen(path().c_str(), "wb");
  require(f != nullptr);
  require(std::fwrite(data, 1, size, f) == size);
  std::fclose(f);
  try {
    const LogReader r(path());
    std::uint32_t sum = 0;
    for (const RecordRef& rec : r.records()) {
      require(rec.offset + sizeof(RecordHeader) + rec.payload_size <= r.file_size());
      if (rec.payload_size > 0) sum += static_cast<std::uint32_t>(rec.payload[0]) + static_cast<std::uint32_t>(rec.payload[rec.payload_size - 1]);
    }
    (void)sum;
  } catch (const LogError& e) {
    require(std::string(e.what()).find(path()) == 0);
  }
  return 0;
}

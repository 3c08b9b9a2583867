#include "hal/log/log_format.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <bit>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <sstream>

namespace quadpips::hal::log {

static_assert(std::endian::native == std::endian::little, "the .qlog format is little-endian");
static_assert(std::is_standard_layout_v<msg::SensorSnapshot> && std::is_standard_layout_v<msg::DepthImage> &&
              std::is_standard_layout_v<msg::GroundTruth> && std::is_standard_layout_v<msg::JointCommand>);

namespace {

// Fixed part of the header (README.md, "Header").
constexpr std::size_t kOffVersion = 8, kOffEndian = 12, kOffHeaderSize = 16, kOffSizes = 20, kOffHeaderCrc = 44,
                      kOffFingerprint = 48, kOffSeed = 56, kOffConfigHash = 64, kFixedHeader = 72;

// Slicing-by-8 tables of the reflected CRC-32C.
struct Crc32cTables {
  std::array<std::array<std::uint32_t, 256>, 8> t{};
  constexpr Crc32cTables() {
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1u) != 0 ? (c >> 1) ^ 0x82F63B78u : c >> 1;
      t[0][i] = c;
    }
    for (std::size_t s = 1; s < 8; ++s) {
      for (std::size_t i = 0; i < 256; ++i) t[s][i] = (t[s - 1][i] >> 8) ^ t[0][t[s - 1][i] & 0xffu];
    }
  }
};
constexpr Crc32cTables kCrc32c{};

std::string hex32(std::uint32_t v) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%08x", v);
  return b;
}
constexpr std::array<const char*, 6> kSizeNames{"sizeof(msg::SensorSnapshot)", "sizeof(msg::DepthImage)",
                                                "offsetof(msg::DepthImage, depth)", "sizeof(msg::GroundTruth)",
                                                "sizeof(msg::JointCommand)", "sizeof(log::EndRecord)"};

std::array<std::uint32_t, 6> sizes_of(const Layout& l) {
  return {l.sensor_snapshot, l.depth_image, l.depth_prefix, l.ground_truth, l.joint_command, l.end_record};
}

}  // namespace

std::uint32_t crc32c(const void* data, std::size_t size, std::uint32_t crc) noexcept {
  const auto* p = static_cast<const unsigned char*>(data);
  const auto& t = kCrc32c.t;
  std::uint32_t c = ~crc;
  for (; size >= 8; size -= 8, p += 8) {
    std::uint32_t lo, hi;
    std::memcpy(&lo, p, 4);
    std::memcpy(&hi, p + 4, 4);
    lo ^= c;
    c = t[7][lo & 0xffu] ^ t[6][(lo >> 8) & 0xffu] ^ t[5][(lo >> 16) & 0xffu] ^ t[4][lo >> 24] ^ t[3][hi & 0xffu] ^
        t[2][(hi >> 8) & 0xffu] ^ t[1][(hi >> 16) & 0xffu] ^ t[0][hi >> 24];
  }
  for (; size > 0; --size, ++p) c = (c >> 8) ^ t[0][(c ^ *p) & 0xffu];
  return ~c;
}

namespace {

std::uint64_t mix(std::uint64_t h, std::size_t v) {
  for (int i = 0; i < 8; ++i) {
    h ^= static_cast<std::uint64_t>(v >> (8 * i)) & 0xffu;
    h *= 0x100000001b3ull;
  }
  return h;
}

template <typename T>
void put(std::vector<std::byte>& b, std::size_t at, T v) {
  std::memcpy(b.data() + at, &v, sizeof v);
}
template <typename T>
T get(const std::byte* d, std::size_t at) {
  T v;
  std::memcpy(&v, d + at, sizeof v);
  return v;
}

std::string quoted_bytes(const std::byte* d, std::size_t n) {
  std::string s = "\"";
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = static_cast<unsigned char>(d[i]);
    if (c >= 0x20 && c < 0x7f) {
      s += static_cast<char>(c);
    } else {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02x", c);
      s += hex;
    }
  }
  return s + "\"";
}

std::string expected_found(const std::string& what, const std::string& expected, const std::string& found) {
  return what + ": expected " + expected + ", found " + found;
}

// Payload size a record of this type must have (depth: checked against its width x height).
bool payload_ok(RecordType t, const std::byte* p, std::uint32_t size, std::string& expected) {
  switch (t) {
    case RecordType::kSync:
      expected = std::to_string(0);  // not = "0": GCC 12 -O3 false -Wrestrict in string assignment
      return size == 0;
    case RecordType::kSensors:
      expected = std::to_string(sizeof(msg::SensorSnapshot));
      return size == sizeof(msg::SensorSnapshot);
    case RecordType::kGroundTruth:
      expected = std::to_string(sizeof(msg::GroundTruth));
      return size == sizeof(msg::GroundTruth);
    case RecordType::kCommand:
      expected = std::to_string(sizeof(msg::JointCommand));
      return size == sizeof(msg::JointCommand);
    case RecordType::kEnd:
      expected = std::to_string(sizeof(EndRecord));
      return size == sizeof(EndRecord);
    case RecordType::kDepth: {
      if (size < kDepthPrefix) {
        expected = "at least " + std::to_string(kDepthPrefix);
        return false;
      }
      msg::DepthImage head;  // only the prefix is read; the pixel array is not touched
      std::memcpy(static_cast<void*>(&head), p, kDepthPrefix);
      const std::size_t want = depth_payload_size(head);
      if (want == 0) {
        expected = "width 1.." + std::to_string(msg::kDepthMaxWidth) + " x height 1.." +
                   std::to_string(msg::kDepthMaxHeight) + " (found " + std::to_string(head.width) + " x " +
                   std::to_string(head.height) + ")";
        return false;
      }
      expected = std::to_string(want) + " (" + std::to_string(head.width) + " x " + std::to_string(head.height) +
                 " pixels)";
      return size == want;
    }
  }
  return false;
}

}  // namespace

const char* record_type_name(RecordType t) {
  switch (t) {
    case RecordType::kSync: return "sync";
    case RecordType::kSensors: return "sensors";
    case RecordType::kDepth: return "depth";
    case RecordType::kGroundTruth: return "ground_truth";
    case RecordType::kCommand: return "command";
    case RecordType::kEnd: return "end";
  }
  return "?";
}

std::size_t depth_payload_size(const msg::DepthImage& img) {
  if (img.width <= 0 || img.height <= 0 || img.width > msg::kDepthMaxWidth || img.height > msg::kDepthMaxHeight) return 0;
  return kDepthPrefix + static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height) * sizeof(float);
}

std::uint64_t fnv1a64(std::string_view bytes, std::uint64_t h) {
  for (const char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ull;
  }
  return h;
}

Layout this_build_layout() {
  using msg::DepthImage, msg::GroundTruth, msg::JointCommand, msg::SensorSnapshot, msg::ImuSample, msg::PoseData;
  Layout l;
  l.sensor_snapshot = static_cast<std::uint32_t>(sizeof(SensorSnapshot));
  l.depth_image = static_cast<std::uint32_t>(sizeof(DepthImage));
  l.depth_prefix = static_cast<std::uint32_t>(kDepthPrefix);
  l.ground_truth = static_cast<std::uint32_t>(sizeof(GroundTruth));
  l.joint_command = static_cast<std::uint32_t>(sizeof(JointCommand));
  l.end_record = static_cast<std::uint32_t>(sizeof(EndRecord));
  // Offsets and sizes of every field: a reorder or a retyped field changes it even where the
  // struct size stays the same.
  std::uint64_t h = 0xcbf29ce484222325ull;
#define QP_FIELD(T, f) h = mix(mix(h, offsetof(T, f)), sizeof(T::f))
  QP_FIELD(ImuSample, orientation); QP_FIELD(ImuSample, gyro); QP_FIELD(ImuSample, accel);
  QP_FIELD(PoseData, rotation); QP_FIELD(PoseData, translation);
  QP_FIELD(SensorSnapshot, t_sample); QP_FIELD(SensorSnapshot, seq); QP_FIELD(SensorSnapshot, q);
  QP_FIELD(SensorSnapshot, dq); QP_FIELD(SensorSnapshot, tau); QP_FIELD(SensorSnapshot, imu);
  QP_FIELD(SensorSnapshot, foot_force); QP_FIELD(SensorSnapshot, fault_flags);
  QP_FIELD(DepthImage, t_sample); QP_FIELD(DepthImage, width); QP_FIELD(DepthImage, height);
  QP_FIELD(DepthImage, fx); QP_FIELD(DepthImage, fy); QP_FIELD(DepthImage, cx); QP_FIELD(DepthImage, cy);
  QP_FIELD(DepthImage, world_T_camera); QP_FIELD(DepthImage, depth);
  QP_FIELD(GroundTruth, t_sample); QP_FIELD(GroundTruth, world_T_base); QP_FIELD(GroundTruth, linear_velocity);
  QP_FIELD(GroundTruth, angular_velocity); QP_FIELD(GroundTruth, foot_contact); QP_FIELD(GroundTruth, foot_position);
  QP_FIELD(JointCommand, t_sample); QP_FIELD(JointCommand, mode); QP_FIELD(JointCommand, q);
  QP_FIELD(JointCommand, dq); QP_FIELD(JointCommand, kp); QP_FIELD(JointCommand, kd); QP_FIELD(JointCommand, tau_ff);
  QP_FIELD(EndRecord, inner); QP_FIELD(EndRecord, recorded); QP_FIELD(EndRecord, dropped);
  QP_FIELD(EndRecord, write_errors);
#undef QP_FIELD
  h = mix(h, sizeof(HalCounters));
  l.fingerprint = h;
  return l;
}

LogError::LogError(const std::string& file, std::uint64_t offset, const std::string& what)
    : std::runtime_error(file + ": byte offset " + std::to_string(offset) + ": " + what), file_(file), offset_(offset) {}

std::vector<std::byte> encode_header(const LogMeta& meta) {
  std::size_t n = kFixedHeader + 16 + meta.robot.size() + meta.backend.size() + meta.config_path.size() +
                  meta.config_text.size();
  n = (n + 7) / 8 * 8;  // records start 8-aligned
  std::vector<std::byte> b(n, std::byte{0});
  std::memcpy(b.data(), kMagic.data(), kMagic.size());
  put<std::uint32_t>(b, kOffVersion, kFormatVersion);
  put<std::uint32_t>(b, kOffEndian, kEndianMark);
  put<std::uint32_t>(b, kOffHeaderSize, static_cast<std::uint32_t>(n));
  const Layout l = this_build_layout();
  const auto sizes = sizes_of(l);
  for (std::size_t i = 0; i < sizes.size(); ++i) put<std::uint32_t>(b, kOffSizes + 4 * i, sizes[i]);
  put<std::uint64_t>(b, kOffFingerprint, l.fingerprint);
  put<std::uint64_t>(b, kOffSeed, meta.seed);
  put<std::uint64_t>(b, kOffConfigHash, fnv1a64(meta.config_text));
  std::size_t at = kFixedHeader;
  for (const std::string* s : {&meta.robot, &meta.backend, &meta.config_path, &meta.config_text}) {
    put<std::uint32_t>(b, at, static_cast<std::uint32_t>(s->size()));
    if (!s->empty()) std::memcpy(b.data() + at + 4, s->data(), s->size());
    at += 4 + s->size();
  }
  put<std::uint32_t>(b, kOffHeaderCrc, crc32c(b.data(), b.size()));  // over the header with this field 0
  return b;
}

LogHeader decode_header(const std::byte* d, std::size_t size, const std::string& file) {
  if (size < kMagic.size()) {
    throw LogError(file, 0, expected_found("file too short for a log header", "at least " +
                                           std::to_string(kFixedHeader) + " bytes", std::to_string(size) + " bytes"));
  }
  if (std::memcmp(d, kMagic.data(), kMagic.size()) != 0) {
    throw LogError(file, 0, expected_found("bad magic", "\"QPIPSLOG\" (a QuadPiPS .qlog log)", quoted_bytes(d, kMagic.size())));
  }
  if (size < kFixedHeader) {
    throw LogError(file, size, expected_found("truncated header", std::to_string(kFixedHeader) + " bytes",
                                              std::to_string(size) + " bytes"));
  }
  LogHeader h;
  h.version = get<std::uint32_t>(d, kOffVersion);
  if (h.version != kFormatVersion) {
    throw LogError(file, kOffVersion, expected_found("format version", std::to_string(kFormatVersion) +
                                                     " (this build)", std::to_string(h.version)));
  }
  const auto endian = get<std::uint32_t>(d, kOffEndian);
  if (endian != kEndianMark) {
    throw LogError(file, kOffEndian, expected_found("byte-order mark", "0x01020304 (little-endian)", std::to_string(endian)));
  }
  const auto hsize = get<std::uint32_t>(d, kOffHeaderSize);
  if (hsize >= kFixedHeader + 16 && hsize > size) {
    throw LogError(file, size, expected_found("truncated header", std::to_string(hsize) + " bytes",
                                              std::to_string(size) + " bytes (end of file)"));
  }
  if (hsize < kFixedHeader + 16) {
    throw LogError(file, kOffHeaderSize, expected_found("header size", std::to_string(kFixedHeader + 16) + ".." +
                                                        std::to_string(size) + " bytes (the file size)", std::to_string(hsize)));
  }
  h.size = hsize;
  const Layout mine = this_build_layout();
  const auto my_sizes = sizes_of(mine);
  std::array<std::uint32_t, 6> theirs{};
  for (std::size_t i = 0; i < theirs.size(); ++i) {
    theirs[i] = get<std::uint32_t>(d, kOffSizes + 4 * i);
    if (theirs[i] != my_sizes[i]) {
      throw LogError(file, kOffSizes + 4 * i,
                     expected_found(std::string(kSizeNames[i]), std::to_string(my_sizes[i]) + " (this build)",
                                    std::to_string(theirs[i]) + " (the recording build): the message layout changed; "
                                                                "replay with the build that recorded it"));
    }
  }
  h.layout = mine;
  h.layout.fingerprint = get<std::uint64_t>(d, kOffFingerprint);
  if (h.layout.fingerprint != mine.fingerprint) {
    std::ostringstream e, f;
    e << std::hex << "0x" << mine.fingerprint << " (this build)";
    f << std::hex << "0x" << h.layout.fingerprint << " (the recording build): a message's fields moved; replay with "
      << "the build that recorded it";
    throw LogError(file, kOffFingerprint, expected_found("message layout fingerprint", e.str(), f.str()));
  }
  h.meta.seed = get<std::uint64_t>(d, kOffSeed);
  h.config_hash = get<std::uint64_t>(d, kOffConfigHash);
  std::size_t at = kFixedHeader;
  const std::array<std::pair<const char*, std::string*>, 4> strings{{{"robot name", &h.meta.robot},
                                                                      {"backend name", &h.meta.backend},
                                                                      {"config path", &h.meta.config_path},
                                                                      {"config text", &h.meta.config_text}}};
  for (const auto& [name, s] : strings) {
    if (at + 4 > hsize) {
      throw LogError(file, at, expected_found(std::string(name) + " length", "4 bytes inside the header",
                                              std::to_string(hsize - at) + " bytes left"));
    }
    const auto len = get<std::uint32_t>(d, at);
    if (len > hsize - at - 4) {
      throw LogError(file, at, expected_found(std::string(name) + " length", "at most " + std::to_string(hsize - at - 4) +
                                              " bytes (the rest of the header)", std::to_string(len)));
    }
    s->assign(reinterpret_cast<const char*>(d + at + 4), len);
    at += 4 + len;
  }
  if (fnv1a64(h.meta.config_text) != h.config_hash) {
    throw LogError(file, kOffConfigHash, "config hash: expected fnv1a64 of the config text in the header, found a different value");
  }
  // Last, so that the checks above name what they find; this one catches the rest (a changed
  // character of a name, the padding).
  const auto stored = get<std::uint32_t>(d, kOffHeaderCrc);
  std::uint32_t crc = crc32c(d, kOffHeaderCrc);
  const std::uint32_t zero = 0;
  crc = crc32c(&zero, 4, crc);
  crc = crc32c(d + kOffHeaderCrc + 4, hsize - kOffHeaderCrc - 4, crc);
  if (crc != stored) {
    throw LogError(file, kOffHeaderCrc, expected_found("header checksum (CRC-32C)", hex32(crc) + " (of the header bytes)", hex32(stored)));
  }
  return h;
}

// ---------------------------------------------------------------- LogWriter

LogWriter::~LogWriter() { close(); }

void LogWriter::open(const std::string& path, const LogMeta& meta, std::size_t buffer_bytes) {
  close();
  path_ = path;
  const std::filesystem::path p(path);
  if (p.has_parent_path()) {
    std::error_code ec;
    std::filesystem::create_directories(p.parent_path(), ec);
  }
  file_ = std::fopen(path.c_str(), "wb");
  if (file_ == nullptr) {
    throw std::runtime_error(path + ": cannot create the log: " + std::strerror(errno));
  }
  buffer_ = std::make_unique<char[]>(buffer_bytes);
  std::setvbuf(file_, buffer_.get(), _IOFBF, buffer_bytes);  // no allocation in later writes
  bytes_ = 0;
  errors_ = 0;
  const std::vector<std::byte> h = encode_header(meta);
  if (std::fwrite(h.data(), 1, h.size(), file_) != h.size()) {
    throw std::runtime_error(path + ": cannot write the log header: " + std::strerror(errno));
  }
  bytes_ = h.size();
}

bool LogWriter::write(RecordType type, TimeNs time, std::uint64_t index, const void* payload, std::size_t size) noexcept {
  if (file_ == nullptr) {
    ++errors_;
    return false;
  }
  RecordHeader r;
  r.type = static_cast<std::uint32_t>(type);
  r.payload_size = static_cast<std::uint32_t>(size);
  r.time = time;
  r.index = index;
  r.header_crc = crc32c(&r, kRecordHeaderCrcBytes);
  r.payload_crc = size > 0 ? crc32c(payload, size) : 0;
  bool ok = std::fwrite(&r, sizeof r, 1, file_) == 1;
  if (ok && size > 0) ok = std::fwrite(payload, 1, size, file_) == size;
  if (!ok) {
    ++errors_;
    return false;
  }
  bytes_ += sizeof r + size;
  return true;
}

bool LogWriter::flush() noexcept { return file_ != nullptr && std::fflush(file_) == 0; }

void LogWriter::close() {
  if (file_ == nullptr) return;
  if (std::fclose(file_) != 0) ++errors_;
  file_ = nullptr;
  buffer_.reset();
}

// ---------------------------------------------------------------- LogReader

LogReader::LogReader(const std::string& path) : path_(path) {
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) throw LogError(path, 0, std::string("cannot open the log: ") + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd_, &st) != 0) {
    const int e = errno;
    ::close(fd_);
    throw LogError(path, 0, std::string("cannot stat the log: ") + std::strerror(e));
  }
  size_ = static_cast<std::uint64_t>(st.st_size);
  if (size_ == 0) {
    ::close(fd_);
    throw LogError(path, 0, expected_found("empty file", "a QuadPiPS log header", "0 bytes"));
  }
  void* m = ::mmap(nullptr, static_cast<std::size_t>(size_), PROT_READ, MAP_PRIVATE, fd_, 0);
  if (m == MAP_FAILED) {
    const int e = errno;
    ::close(fd_);
    throw LogError(path, 0, std::string("cannot map the log: ") + std::strerror(e));
  }
  data_ = static_cast<const std::byte*>(m);
  try {
    header_ = decode_header(data_, static_cast<std::size_t>(size_), path);
    std::uint64_t at = header_.size;
    std::array<bool, kStreams> seen{};
    std::array<std::uint64_t, kStreams> last_index{};
    std::array<TimeNs, kStreams> last_time{};
    while (at < size_) {
      const std::uint64_t left = size_ - at;
      if (left < sizeof(RecordHeader)) {
        truncation_ = LogError(path, at, expected_found("truncated record", std::to_string(sizeof(RecordHeader)) +
                                                        "-byte record header", std::to_string(left) + " bytes (end of file)"))
                          .what();
        break;
      }
      RecordHeader r;
      std::memcpy(&r, data_ + at, sizeof r);
      const std::uint32_t header_crc = crc32c(data_ + at, kRecordHeaderCrcBytes);
      if (header_crc != r.header_crc) {
        throw LogError(path, at, expected_found("record header checksum (CRC-32C)", hex32(header_crc) + " (of its type, size, time and index)",
                                                hex32(r.header_crc)));
      }
      if (r.type < kMinRecordType || r.type > kMaxRecordType) {
        throw LogError(path, at, expected_found("record type", std::to_string(kMinRecordType) + ".." +
                                                std::to_string(kMaxRecordType), std::to_string(r.type)));
      }
      const auto type = static_cast<RecordType>(r.type);
      const std::uint64_t body = left - sizeof r;
      if (r.payload_size > body) {
        // A partial last record; whether its size is plausible cannot be told from a depth prefix
        // that may itself be cut, so only the bytes are reported.
        truncation_ = LogError(path, at, expected_found(std::string("truncated ") + record_type_name(type) + " record",
                                                        std::to_string(r.payload_size) + "-byte payload",
                                                        std::to_string(body) + " bytes (end of file)"))
                          .what();
        break;
      }
      const std::byte* p = data_ + at + sizeof r;
      std::string expected;
      if (!payload_ok(type, p, r.payload_size, expected)) {
        throw LogError(path, at, expected_found(std::string(record_type_name(type)) + " record payload size",
                                                expected, std::to_string(r.payload_size)));
      }
      const std::uint32_t payload_crc = r.payload_size > 0 ? crc32c(p, r.payload_size) : 0;
      if (payload_crc != r.payload_crc) {
        throw LogError(path, at, expected_found(std::string(record_type_name(type)) + " record payload checksum (CRC-32C)",
                                                hex32(payload_crc) + " (of its " + std::to_string(r.payload_size) + " bytes)",
                                                hex32(r.payload_crc)));
      }
      if (have_end_) {
        throw LogError(path, at, expected_found("record after the end record", "end of file",
                                                std::string("a ") + record_type_name(type) + " record"));
      }
      if (type != RecordType::kEnd) {  // per stream: the index increases, the time does not go back
        const std::size_t si = static_cast<std::size_t>(r.type) - 1;
        if (seen[si] && r.index <= last_index[si]) {
          throw LogError(path, at, expected_found(std::string(record_type_name(type)) + " record index",
                                                  "more than " + std::to_string(last_index[si]) + " (the stream's previous)",
                                                  std::to_string(r.index)));
        }
        if (seen[si] && r.time < last_time[si]) {
          throw LogError(path, at, expected_found(std::string(record_type_name(type)) + " record time",
                                                  "at least " + std::to_string(last_time[si]) + " ns (the stream's previous)",
                                                  std::to_string(r.time) + " ns"));
        }
        seen[si] = true;
        last_index[si] = r.index;
        last_time[si] = r.time;
      }
      if (type == RecordType::kEnd) {
        std::memcpy(&end_, p, sizeof end_);
        have_end_ = true;
      } else {
        records_.push_back(RecordRef{type, r.time, r.index, at, p, r.payload_size});
      }
      at += sizeof r + r.payload_size;
    }
  } catch (...) {
    ::munmap(const_cast<std::byte*>(data_), static_cast<std::size_t>(size_));
    ::close(fd_);
    throw;
  }
}

LogReader::~LogReader() {
  if (data_ != nullptr) ::munmap(const_cast<std::byte*>(data_), static_cast<std::size_t>(size_));
  if (fd_ >= 0) ::close(fd_);
}

}  // namespace quadpips::hal::log

#pragma once
// The QuadPiPS binary log (.qlog): what a RecordingHal writes and a ReplayHal serves. Layout in
// hal/log/README.md. Records carry the plain message structs byte for byte (they are trivially
// copyable), so the header pins the struct sizes and a fingerprint of their field layout: a log
// only replays on a build whose messages have the same layout, and anything else is refused with
// a message naming the file, the byte offset and what was expected.
//
// Start-up / shutdown only: LogWriter::open and LogReader allocate. LogWriter::write does not
// (its stdio buffer is preallocated at open) but it is blocking I/O: RecordingHal calls it from
// its writer thread, or from the control thread only in the synchronous (deterministic) mode.
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "common/clock.hpp"
#include "common/msg/messages.hpp"
#include "hal/hal.hpp"

namespace quadpips::hal::log {

inline constexpr std::array<char, 8> kMagic{'Q', 'P', 'I', 'P', 'S', 'L', 'O', 'G'};
inline constexpr std::uint32_t kFormatVersion = 2;  // 2: CRC-32C of the header and of every record
inline constexpr std::uint32_t kEndianMark = 0x01020304u;  // written in host order; little-endian expected
// Record time of what was handed out before the first sync().
inline constexpr TimeNs kBeforeFirstSync = INT64_MIN;

enum class RecordType : std::uint32_t {
  kSync = 1,         // sync(t): no payload; time = t
  kSensors = 2,      // msg::SensorSnapshot handed out by read_sensors
  kDepth = 3,        // msg::DepthImage handed out by read_depth: its prefix up to width x height pixels
  kGroundTruth = 4,  // msg::GroundTruth handed out by ground_truth
  kCommand = 5,      // msg::JointCommand passed to write_command
  kEnd = 6,          // EndRecord: the recording closed cleanly (last record)
};
inline constexpr std::uint32_t kMinRecordType = 1, kMaxRecordType = 6;
const char* record_type_name(RecordType t);

// Every record: this header, then payload_size bytes.
struct RecordHeader {
  std::uint32_t type = 0;          // RecordType
  std::uint32_t payload_size = 0;  // bytes
  TimeNs time = 0;                 // logical time of the sync() in effect when it was handed out
  std::uint64_t index = 0;         // per-stream sequence number (gaps: records the recorder dropped)
  // CRC-32C of the 24 bytes above: a damaged size, time or index is corruption, not a cut tail.
  std::uint32_t header_crc = 0;
  std::uint32_t payload_crc = 0;   // CRC-32C of the payload (0 bytes: 0)
};
static_assert(sizeof(RecordHeader) == 32 && std::is_trivially_copyable_v<RecordHeader>);
inline constexpr std::size_t kRecordHeaderCrcBytes = 24;

// CRC-32C (Castagnoli, reflected polynomial 0x82F63B78, initial and final XOR 0xFFFFFFFF), the
// checksum of iSCSI and ext4; crc32c("123456789") = 0xE3069283. `crc` chains calls over pieces.
std::uint32_t crc32c(const void* data, std::size_t size, std::uint32_t crc = 0) noexcept;

// Streams that carry a payload, in the order of EndRecord's arrays.
enum class Stream : std::uint8_t { kSync = 0, kSensors, kDepth, kGroundTruth, kCommand };
inline constexpr std::size_t kStreams = 5;
inline constexpr std::array<const char*, kStreams> kStreamNames{"sync", "sensors", "depth", "ground_truth", "command"};

// The last record of a complete log.
struct EndRecord {
  HalCounters inner{};                             // the wrapped backend's counters at the end
  std::array<std::uint64_t, kStreams> recorded{};  // records written per stream
  std::array<std::uint64_t, kStreams> dropped{};   // records lost to a full ring per stream
  std::uint64_t write_errors = 0;                  // failed writes (disk full, ...)
};
static_assert(std::is_trivially_copyable_v<EndRecord>);

// Bytes of a depth record: the DepthImage up to (not including) its pixel array, then
// width x height pixels (row-major). Replay zero-fills the rest of the array.
inline constexpr std::size_t kDepthPrefix = offsetof(msg::DepthImage, depth);
std::size_t depth_payload_size(const msg::DepthImage& img);  // 0 if width/height are out of range

// Sizes of the recorded structs and a fingerprint of their fields' offsets and sizes.
struct Layout {
  std::uint32_t sensor_snapshot = 0;
  std::uint32_t depth_image = 0;
  std::uint32_t depth_prefix = 0;
  std::uint32_t ground_truth = 0;
  std::uint32_t joint_command = 0;
  std::uint32_t end_record = 0;
  std::uint64_t fingerprint = 0;
  bool operator==(const Layout&) const = default;
};
Layout this_build_layout();

// What a log says about the run that made it.
struct LogMeta {
  std::string robot;        // robot name (RobotDescription::name)
  std::string backend;      // backend that was recorded ("sim", "go2", "can")
  std::string config_path;  // the stack YAML it came from, absolute ("" if none)
  std::string config_text;  // that file's text ("" if none)
  std::uint64_t seed = 0;   // trial seed
};
struct LogHeader {
  std::uint32_t version = 0;
  Layout layout{};
  LogMeta meta{};
  std::uint64_t config_hash = 0;  // fnv1a64(config_text)
  std::size_t size = 0;           // header bytes; records start here
};

std::uint64_t fnv1a64(std::string_view bytes, std::uint64_t h = 0xcbf29ce484222325ull);

// A log that cannot be read: what() is "<file>: byte offset <n>: <what>: expected <x>, found <y>".
class LogError : public std::runtime_error {
 public:
  LogError(const std::string& file, std::uint64_t offset, const std::string& what);
  const std::string& file() const { return file_; }
  std::uint64_t offset() const { return offset_; }

 private:
  std::string file_;
  std::uint64_t offset_;
};

// Header bytes for `meta` with this build's layout.
std::vector<std::byte> encode_header(const LogMeta& meta);
// Parses and validates a header at the start of data[0, size). Throws LogError.
LogHeader decode_header(const std::byte* data, std::size_t size, const std::string& file);

// ---------------------------------------------------------------- writing

class LogWriter {
 public:
  LogWriter() = default;
  ~LogWriter();
  LogWriter(const LogWriter&) = delete;
  LogWriter& operator=(const LogWriter&) = delete;

  // Creates (truncates) `path`, creating its parent directories, and writes the header. Throws
  // std::runtime_error naming the file when it cannot be created.
  void open(const std::string& path, const LogMeta& meta, std::size_t buffer_bytes = std::size_t{1} << 20);
  bool is_open() const { return file_ != nullptr; }
  const std::string& path() const { return path_; }

  // One record; false (and counted) on a failed write. No allocation.
  bool write(RecordType type, TimeNs time, std::uint64_t index, const void* payload, std::size_t size) noexcept;
  bool flush() noexcept;
  void close();  // flushes and closes (idempotent)

  std::uint64_t bytes() const { return bytes_; }
  std::uint64_t errors() const { return errors_; }

 private:
  std::FILE* file_ = nullptr;
  std::string path_;
  std::unique_ptr<char[]> buffer_;
  std::uint64_t bytes_ = 0;
  std::uint64_t errors_ = 0;
};

// ---------------------------------------------------------------- reading

// One record in a mapped log.
struct RecordRef {
  RecordType type = RecordType::kSync;
  TimeNs time = 0;
  std::uint64_t index = 0;
  std::uint64_t offset = 0;  // of the record header
  const std::byte* payload = nullptr;
  std::uint32_t payload_size = 0;
};

// Maps a log read-only and indexes its records (each validated: its checksums, a known type, a
// payload size that fits its struct, per stream an index that increases and a time that does not
// go back). A bad header or a corrupt record throws LogError; a truncated last record (the
// recorder died mid-write: an intact record header whose payload the file ends inside) is not an
// error: the records before it are kept and truncation() says where and what was expected.
class LogReader {
 public:
  explicit LogReader(const std::string& path);
  ~LogReader();
  LogReader(const LogReader&) = delete;
  LogReader& operator=(const LogReader&) = delete;

  const std::string& path() const { return path_; }
  const LogHeader& header() const { return header_; }
  const std::vector<RecordRef>& records() const { return records_; }
  std::uint64_t file_size() const { return size_; }
  // "" for a log that ends on a whole record; else the LogError text of the truncated tail.
  const std::string& truncation() const { return truncation_; }
  // The EndRecord, where the log has one (a clean close).
  bool complete() const { return have_end_; }
  const EndRecord& end() const { return end_; }

 private:
  std::string path_;
  int fd_ = -1;
  const std::byte* data_ = nullptr;
  std::uint64_t size_ = 0;
  LogHeader header_{};
  std::vector<RecordRef> records_;
  std::string truncation_;
  EndRecord end_{};
  bool have_end_ = false;
};

}  // namespace quadpips::hal::log

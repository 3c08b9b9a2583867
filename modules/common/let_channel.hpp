#pragma once
// Latest-value channel with logical-execution-time labels (docs/architecture.md section 3).
//
// A writer task released at t publishes its output labelled t + period, whatever its compute time;
// a reader released at t sees the newest value whose label is <= t. Values labelled in the future
// are invisible, so what a reader gets depends on logical time only, never on thread timing: the
// same inputs give bit-identical outputs in the single-thread and the multi-thread executive.
//
// One writer, up to kMaxReaders concurrent readers, lock-free: a reader pins the slot it copies
// from (an atomic count); the writer never overwrites a pinned slot or one of the two newest
// versions, it picks the oldest free one. Storage is inline: no allocation after construction.
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <type_traits>

namespace quadpips {

using Label = std::int64_t;  // logical time in ticks (executive base tick)
inline constexpr Label kNoLabel = std::numeric_limits<Label>::min();

template <typename T, std::size_t Slots = 8>
class LetChannel {
  static_assert(std::is_trivially_copyable_v<T>, "channel payloads must be trivially copyable");
  static_assert(Slots >= 4, "need the two newest versions plus free slots");

 public:
  static constexpr std::size_t kMaxReaders = Slots - 3;

  // Writer: publish `v` as of logical time `label` (labels must not decrease).
  void write(const T& v, Label label) noexcept {
    std::size_t best = Slots;
    for (;;) {
      Label oldest = std::numeric_limits<Label>::max();
      best = Slots;
      for (std::size_t i = 0; i < Slots; ++i) {
        if (i == newest_ || i == second_) continue;
        const Label l = slots_[i].label.load(std::memory_order_relaxed);
        if (slots_[i].readers.load(std::memory_order_acquire) == 0 && l < oldest) {
          oldest = l;
          best = i;
        }
      }
      if (best == Slots) continue;  // cannot happen with <= kMaxReaders readers; retry defensively
      Slot& s = slots_[best];
      const Label previous = s.label.load(std::memory_order_relaxed);
      // Dekker handshake with a reader that is pinning this slot right now: retire the label first,
      // then check for readers; a reader pins, then re-checks the label. One of us sees the other.
      s.label.store(kRetired, std::memory_order_seq_cst);
      if (s.readers.load(std::memory_order_seq_cst) != 0) {
        s.label.store(previous, std::memory_order_release);
        continue;
      }
      s.value = v;
      s.label.store(label, std::memory_order_release);
      break;
    }
    second_ = newest_;
    newest_ = best;
    writes_.fetch_add(1, std::memory_order_relaxed);
  }

  // Reader: copies the newest value labelled <= t into `out`; returns its label, or kNoLabel when
  // nothing has been published by t (out untouched).
  Label read(Label t, T& out) const noexcept {
    for (;;) {
      std::size_t pick = Slots;
      Label best = kNoLabel;
      for (std::size_t i = 0; i < Slots; ++i) {
        const Label l = slots_[i].label.load(std::memory_order_acquire);
        if (l != kRetired && l <= t && l > best) {
          best = l;
          pick = i;
        }
      }
      if (pick == Slots) return kNoLabel;
      const Slot& s = slots_[pick];
      s.readers.fetch_add(1, std::memory_order_seq_cst);
      if (s.label.load(std::memory_order_seq_cst) != best) {
        s.readers.fetch_sub(1, std::memory_order_release);
        continue;  // the writer took this slot meanwhile; rescan
      }
      out = s.value;
      s.readers.fetch_sub(1, std::memory_order_release);
      return best;
    }
  }

  std::uint64_t writes() const noexcept { return writes_.load(std::memory_order_relaxed); }

 private:
  static constexpr Label kRetired = kNoLabel + 1;
  struct alignas(64) Slot {
    std::atomic<Label> label{kNoLabel};
    mutable std::atomic<std::uint32_t> readers{0};
    T value{};
  };
  std::array<Slot, Slots> slots_{};
  std::size_t newest_ = Slots;  // writer-private
  std::size_t second_ = Slots;  // writer-private
  std::atomic<std::uint64_t> writes_{0};
};

}  // namespace quadpips

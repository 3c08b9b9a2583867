// Logical execution time: what a task reads depends on logical time only. A filter task whose
// compute time is varied randomly (0..6 ms in a 20 ms period) must produce, downstream, outputs
// bit-identical to a run with constant compute time, in the multi-threaded real-time executive
// as well as in the deterministic one.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <random>
#include <vector>

#include "common/let_channel.hpp"
#include "executive/executive.hpp"

namespace quadpips::exec {
namespace {

constexpr TimeNs kUs = 1000;

struct Sample {
  std::uint64_t value = 0;
  std::int64_t produced_at = 0;
};

// source (1 ms, chained publish) -> filter (10 ms, LET) -> sink (1 ms, same group as source).
struct Pipeline {
  LetChannel<Sample> a, b;

  struct Source final : Task {
    Pipeline* p;
    void step(const TaskContext& c) override {
      // A deterministic function of logical time (stands in for a sensor).
      p->a.write(Sample{static_cast<std::uint64_t>(c.release) * 2654435761u + 17u, c.release}, c.publish_now);
    }
  } source;

  struct Filter final : Task {
    Pipeline* p;
    bool random_compute = false;
    std::mt19937_64 rng{42};
    std::uint64_t state = 0;
    void step(const TaskContext& c) override {
      Sample in{};
      p->a.read(c.read, in);  // written by another rate group
      const TimeNs spin = random_compute ? static_cast<TimeNs>(rng() % 6000) * kUs : 3000 * kUs;
      const TimeNs t0 = monotonic_now();
      while (monotonic_now() - t0 < spin) {
      }
      state = state * 6364136223846793005ull + in.value;
      p->b.write(Sample{state, in.produced_at}, c.publish);
    }
  } filter;

  struct Sink final : Task {
    Pipeline* p;
    std::vector<std::array<std::int64_t, 4>> seen;
    void step(const TaskContext& c) override {
      Sample s{}, same_tick{};
      const Label l = p->b.read(c.read, s);
      p->a.read(c.read_same_group, same_tick);  // chained: the source ran earlier this tick
      seen.push_back({c.release, l, static_cast<std::int64_t>(s.value), same_tick.produced_at});
    }
  } sink;

  Pipeline() {
    source.p = filter.p = sink.p = this;
    sink.seen.reserve(4096);
  }
};

constexpr std::array kTable{
    TaskSpec{"source", 1, 30, 200 * kUs, "", "a"},
    TaskSpec{"sink", 1, 29, 200 * kUs, "b", ""},
    TaskSpec{"filter", 10, 20, 9 * kNsPerMs, "a", "b"},
};

struct Outcome {
  std::vector<std::array<std::int64_t, 4>> seen;
  bool clean = false;  // no slips: the schedule itself was kept
};

// The base tick: 2 ms (the filter's period 20 ms holds its 0..6 ms compute with room to spare);
// 5 ms under the sanitizers, whose instrumentation slows every task several times over.
#if defined(__SANITIZE_THREAD__) || defined(__SANITIZE_ADDRESS__)
constexpr TimeNs kTick = 5 * kNsPerMs;
#else
constexpr TimeNs kTick = 2 * kNsPerMs;
#endif

Outcome run_once(Mode mode, bool random_compute, std::int64_t ticks) {
  Pipeline p;
  p.filter.random_compute = random_compute;
  Executive ex(kTable, kTick);
  ex.bind("source", &p.source);
  ex.bind("filter", &p.filter);
  ex.bind("sink", &p.sink);
  ex.run(mode, ticks);
  std::uint64_t slips = 0;
  for (const auto& r : ex.reports()) slips += r.stats.slips();
  const bool filter_in_time = ex.report("filter")->stats.max_ns() < 10 * kTick;
  return Outcome{p.sink.seen, slips == 0 && filter_in_time};
}

TEST(LogicalExecutionTime, RandomComputeTimeGivesBitIdenticalOutputs) {
  constexpr std::int64_t kTicks = 400;
  const Outcome reference = run_once(Mode::kDeterministic, false, kTicks);
  ASSERT_EQ(reference.seen.size(), static_cast<std::size_t>(kTicks));
  // The first filter output becomes visible at tick 10 (released 0, published 10).
  EXPECT_EQ(reference.seen[9][1], kNoLabel);
  EXPECT_EQ(reference.seen[10][1], tick_label(10));
  for (std::int64_t k = 0; k < kTicks; ++k) {
    ASSERT_EQ(reference.seen[static_cast<std::size_t>(k)][3], k) << "same-tick chaining inside a rate group";
  }

  const Outcome det_random = run_once(Mode::kDeterministic, true, kTicks);
  EXPECT_EQ(det_random.seen, reference.seen);

  // Real time: threads and wall-clock releases. A loaded machine can make a run miss releases
  // (counted as slips); such a run is not a test of LET, so it is repeated (bounded: under
  // qemu-aarch64, the Jetson stage, 1 of 10 runs once came out clean).
  int clean_runs = 0;
  for (int attempt = 0; attempt < 25 && clean_runs < 2; ++attempt) {
    const bool random = clean_runs == 0;
    const Outcome rt = run_once(Mode::kRealTime, random, kTicks);
    if (!rt.clean) continue;
    ++clean_runs;
    EXPECT_EQ(rt.seen, reference.seen) << (random ? "random" : "constant") << " compute time";
  }
  EXPECT_EQ(clean_runs, 2) << "the machine was too loaded to keep the schedule";
}

}  // namespace
}  // namespace quadpips::exec

// app/stack/tracking_trace: record() allocates nothing and drops (counting) beyond its capacity;
// the CSV has one header line and one line per sample with the tracking error; a file that cannot
// be written is an error that names it.
#include "stack/tracking_trace.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "common/testing/alloc_counter.hpp"

namespace quadpips::app {
namespace {

TrackingSample sample(double t, bool on_reference) {
  TrackingSample s;
  s.t = t;
  s.base = {1.0 + t, -0.25, 0.6};
  s.rpy = {0.01, -0.02, 0.1};
  s.on_reference = on_reference;
  if (on_reference) s.reference = {1.1 + t, -0.2, 0.62};
  s.contact = {true, false, false, true};
  s.violation = 0.5;
  return s;
}

TEST(TrackingTrace, RecordsWithoutAllocatingAndDropsBeyondCapacity) {
  TrackingTrace trace(3);
  {
    testing::AllocationCounter alloc;
    for (int i = 0; i < 5; ++i) trace.record(sample(0.02 * i, i % 2 == 0));
    if (testing::counts_malloc()) {
      EXPECT_EQ(alloc.count(), 0u);
    }
  }
  EXPECT_EQ(trace.size(), 3u);
  EXPECT_EQ(trace.dropped(), 2u);
  EXPECT_DOUBLE_EQ(trace[2].t, 0.04);
}

TEST(TrackingTrace, CsvHasTheTrackingError) {
  TrackingTrace trace(4);
  trace.record(sample(0.0, true));
  trace.record(sample(0.02, false));
  const std::string path = ::testing::TempDir() + "trace_test.csv";
  trace.write_csv(path);
  std::ifstream f(path);
  std::string header, on, off, extra;
  std::getline(f, header);
  std::getline(f, on);
  std::getline(f, off);
  EXPECT_FALSE(std::getline(f, extra));
  EXPECT_EQ(header.rfind("t,x,y,z,roll,pitch,yaw,on_reference,ref_x,ref_y,ref_z,err_x,err_y,err_z,", 0), 0u) << header;
  // On a reference: base - reference; off one: no reference and no error.
  EXPECT_EQ(on, "0.000,1.0000,-0.2500,0.6000,0.0100,-0.0200,0.1000,1,1.1000,-0.2000,0.6200,-0.1000,-0.0500,-0.0200,1,0,0,1,0.5");
  EXPECT_EQ(off, "0.020,1.0200,-0.2500,0.6000,0.0100,-0.0200,0.1000,0,0.0000,0.0000,0.0000,0.0000,0.0000,0.0000,1,0,0,1,0.5");
}

TEST(TrackingTrace, UnwritableFileIsNamed) {
  TrackingTrace trace(1);
  const std::string path = "/nonexistent-dir/trace.csv";
  try {
    trace.write_csv(path);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace quadpips::app

// app/stack/tracking_trace: record() allocates nothing and drops (counting) beyond its capacity;
// the CSV has one header line and one line per sample with the tracking error; a file that cannot
// be written is an error that names it.
#include "stack/tracking_trace.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/testing/alloc_counter.hpp"
#include "common/testing/csv.hpp"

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
  s.plan_ahead = {1.05 + t, -0.24, 0.59};
  if (on_reference) s.reference_ahead = {1.15 + t, -0.2, 0.62};
  s.force_z = {120.5, 0.0, 0.0, 130.25};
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
  TrackingSample s = sample(0.0, true);
  s.com = {1.0, -0.25, 0.55};
  s.feet[2] = {0.7, 0.1, 0.02};
  s.com_full = {1.01, -0.25, 0.54};
  s.reference_com = {1.1, -0.2, 0.57};
  s.reference_feet[3] = {0.75, -0.4, 0.03};
  s.reference_vcom = {0.3, 0.0, -0.05};
  s.step = 0.5;
  s.dq[5] = -9.3;         // RF knee
  s.mpc_dq[5] = -14.125;
  s.reference_dq[11] = 6.0;  // RH knee
  s.q[11] = 0.0125;          // RH knee nearly straight
  s.reference_q[11] = 0.8;
  trace.record(s);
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
  EXPECT_EQ(on.rfind("0.000,1.0000,-0.2500,0.6000,0.0100,-0.0200,0.1000,1,1.1000,-0.2000,0.6200,-0.1000,-0.0500,-0.0200,1,0,0,1,0.5,", 0), 0u) << on;
  EXPECT_EQ(off.rfind("0.020,1.0200,-0.2500,0.6000,0.0100,-0.0200,0.1000,0,0.0000,0.0000,0.0000,0.0000,0.0000,0.0000,1,0,0,1,0.5,", 0), 0u) << off;
  const std::vector<std::string> names = testing::split_csv_line(header), a = testing::split_csv_line(on), b = testing::split_csv_line(off);
  ASSERT_EQ(a.size(), names.size());
  ASSERT_EQ(b.size(), names.size());
  std::map<std::string, std::string> row;
  for (std::size_t i = 0; i < names.size(); ++i) row[names[i]] = a[i];
  EXPECT_EQ(row["plan_x"], "1.0500");
  EXPECT_EQ(row["ref_ahead_x"], "1.1500");
  EXPECT_EQ(row["fz_lf"], "120.5");
  EXPECT_EQ(row["fz_rh"], "130.2");
  EXPECT_EQ(row["com_z"], "0.5500");
  EXPECT_EQ(row["foot_lh_x"], "0.7000");
  EXPECT_EQ(row["com_full_x"], "1.0100");
  EXPECT_EQ(row["ref_com_z"], "0.5700");
  EXPECT_EQ(row["ref_foot_rh_y"], "-0.4000");
  EXPECT_EQ(row["ref_vcom_x"], "0.3000");
  EXPECT_EQ(row["step"], "0.5");
  EXPECT_EQ(row["dq_rf_kfe"], "-9.300");
  EXPECT_EQ(row["mpc_dq_rf_kfe"], "-14.125");
  EXPECT_EQ(row["ref_dq_rh_kfe"], "6.000");
  EXPECT_EQ(row["dq_lf_haa"], "0.000");
  EXPECT_EQ(row["q_rh_kfe"], "0.0125");
  EXPECT_EQ(row["ref_q_rh_kfe"], "0.8000");
  EXPECT_EQ(row["q_lf_haa"], "0.0000");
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

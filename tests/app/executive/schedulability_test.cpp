// app/executive/schedulability: the response-time analysis on task sets with known answers.
#include "executive/schedulability.hpp"

#include <gtest/gtest.h>

#include <array>
#include <stdexcept>
#include <string>

#include "executive/task_table.hpp"

namespace quadpips::exec {
namespace {

// tick_ns = 1: periods and execution times in the same unit, as in the textbooks.
TaskSpec row(const char* name, std::uint32_t period, std::uint8_t prio) { return TaskSpec{name, period, prio, 1, "", ""}; }

// Burns and Wellings' classic set (T, C) = (7, 3), (12, 3), (20, 5): R = 3, 6, 20 on one core,
// the last with no slack at all (utilisation 0.88, above the Liu-Layland bound 0.78 for three).
TEST(Schedulability, OneCoreResponseTimesOfTheTextbookSet) {
  const std::array table{row("a", 7, 3), row("b", 12, 2), row("c", 20, 1)};
  const std::array<TimeNs, 3> c{3, 3, 5};
  const Schedulability s = analyse(table, c, 1, 1);
  ASSERT_EQ(s.groups.size(), 3u);
  EXPECT_TRUE(s.exact);
  EXPECT_TRUE(s.schedulable);
  EXPECT_EQ(s.groups[0].response_ns, 3);
  EXPECT_EQ(s.groups[1].response_ns, 6);
  EXPECT_EQ(s.groups[2].response_ns, 20);
  EXPECT_EQ(s.bottleneck, 2u);
  EXPECT_NEAR(s.utilisation, 3.0 / 7 + 3.0 / 12 + 5.0 / 20, 1e-12);
  // One more unit on the lowest group misses its deadline.
  const std::array<TimeNs, 3> c2{3, 3, 6};
  const Schedulability miss = analyse(table, c2, 1, 1);
  EXPECT_FALSE(miss.schedulable);
  EXPECT_FALSE(miss.groups[2].meets_deadline);
  EXPECT_TRUE(miss.groups[1].meets_deadline);
  EXPECT_NE(miss.format().find("a deadline is missed"), std::string::npos) << miss.format();
}

// Utilisation 1 with non-harmonic periods: (4, 2) and (6, 3) miss on one core (R_2 = 7 > 6), and
// fit on two, each group on a core of its own.
TEST(Schedulability, FullUtilisationMissesOnOneCoreFitsOnTwo) {
  const std::array table{row("a", 4, 2), row("b", 6, 1)};
  const std::array<TimeNs, 2> c{2, 3};
  EXPECT_FALSE(analyse(table, c, 1, 1).schedulable);
  const Schedulability two = analyse(table, c, 1, 2);
  EXPECT_FALSE(two.exact);
  EXPECT_TRUE(two.schedulable);
  EXPECT_EQ(two.groups[1].response_ns, 3);  // no interference: a core of its own
}

// Three (4, 3) groups need 2.25 cores: two cannot hold them, three can.
TEST(Schedulability, MoreWorkThanCoresIsNeverSchedulable) {
  const std::array table{row("a", 4, 3), row("b", 8, 2), row("c", 16, 1)};
  const std::array<TimeNs, 3> c{3, 6, 12};
  const Schedulability two = analyse(table, c, 1, 2);
  EXPECT_NEAR(two.utilisation, 2.25, 1e-12);
  EXPECT_FALSE(two.schedulable);
  EXPECT_TRUE(analyse(table, c, 1, 3).schedulable);
}

// Tasks of one period are one group (one thread): their execution times add up.
TEST(Schedulability, TasksOfOnePeriodFormOneGroup) {
  const std::array table{row("x", 10, 3), row("y", 10, 2), row("z", 50, 1)};
  const std::array<TimeNs, 3> c{4, 5, 10};
  const Schedulability s = analyse(table, c, 1000, 1);
  ASSERT_EQ(s.groups.size(), 2u);
  EXPECT_EQ(s.groups[0].execution_ns, 9);
  EXPECT_EQ(s.groups[0].period_ns, 10000);
  EXPECT_EQ(s.groups[0].tasks.size(), 2u);
  EXPECT_THROW(analyse(table, c, 1, 0), std::invalid_argument);
  EXPECT_THROW(analyse(table, std::span<const TimeNs>(c).first(2), 1, 1), std::invalid_argument);
}

// The stack's own table with every task at its budget: the design-time check `quadpips timing
// --table` prints. On one core the budgets (3.6 ms per 5 ms, 25 ms per 20 ms, ...) cannot all fit.
TEST(Schedulability, StackTableAtItsBudgets) {
  const auto table = stack_task_table();
  std::vector<TimeNs> budgets;
  for (const auto& t : table) budgets.push_back(t.budget_ns);
  const Schedulability one = analyse(table, budgets, kNsPerMs, 1);
  EXPECT_EQ(one.groups.size(), 6u);  // 1, 5, 20, 50, 100, 200 ms
  EXPECT_GT(one.utilisation, 1.0);
  EXPECT_FALSE(one.schedulable);
  EXPECT_NE(one.format().find("bottleneck"), std::string::npos);
}

}  // namespace
}  // namespace quadpips::exec

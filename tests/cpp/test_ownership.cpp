// One owner at a time: a DMP (or chain) in use by one thread throws
// ConcurrentUse in a second thread, and works again once released; the owner
// may nest calls.
#include <gtest/gtest.h>

#include <atomic>
#include <future>
#include <thread>

#include "qdmp/dmp/cartesian_dmp.hpp"
#include "qdmp/paper/kinesthetic_demo.hpp"

using namespace qdmp;

namespace {

template <class F>
bool throws_concurrent_use_in_another_thread(F&& call) {
  return std::async(std::launch::async, [&] {
           try {
             call();
           } catch (const ConcurrentUse&) {
             return true;
           }
           return false;
         }).get();
}

}  // namespace

TEST(Ownership, ASecondThreadIsRefusedWhileTheFirstHoldsTheDmp) {
  const Demo demo = kinesthetic_demo();
  OrientationDMP dmp(20);
  dmp.fit(demo.t, demo.q);
  {
    const Hold hold(dmp.owner(), "dmp");  // as a control loop holds it for a run
    dmp.step(1e-3);                       // the owner's own calls pass
    EXPECT_TRUE(throws_concurrent_use_in_another_thread([&] { dmp.step(1e-3); }));
    EXPECT_TRUE(throws_concurrent_use_in_another_thread([&] { dmp.rollout(1e-2); }));
    EXPECT_TRUE(throws_concurrent_use_in_another_thread([&] { dmp.reset(); }));
    EXPECT_TRUE(throws_concurrent_use_in_another_thread([&] { dmp.fit(demo.t, demo.q); }));
  }
  EXPECT_FALSE(throws_concurrent_use_in_another_thread([&] { dmp.step(1e-3); }));
}

TEST(Ownership, TwoThreadsRollingOutOneDmpNeverRaceSilently) {
  const Demo demo = kinesthetic_demo();
  CartesianDMP dmp(20);
  dmp.fit(demo.t, demo.y, demo.q);
  const CartesianTrajectory reference = dmp.rollout(1e-4);
  std::atomic<int> refused{0}, done{0};
  auto worker = [&] {
    for (int i = 0; i < 20; ++i) {
      try {
        const CartesianTrajectory tr = dmp.rollout(1e-4);
        // A rollout that ran is the right one: nobody stepped the DMP under it.
        if ((tr.q - reference.q).cwiseAbs().maxCoeff() == 0.0) ++done;
      } catch (const ConcurrentUse&) {
        ++refused;
      }
    }
  };
  std::thread a(worker), b(worker);
  a.join();
  b.join();
  EXPECT_EQ(done + refused, 40);
  EXPECT_GT(done, 0);
}

TEST(Ownership, CopiesHaveTheirOwnOwner) {
  const Demo demo = kinesthetic_demo();
  OrientationDMP dmp(20);
  dmp.fit(demo.t, demo.q);
  const Hold hold(dmp.owner(), "dmp");
  OrientationDMP copy = dmp;
  EXPECT_FALSE(throws_concurrent_use_in_another_thread([&] { copy.step(1e-3); }));
}

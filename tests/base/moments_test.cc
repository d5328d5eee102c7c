// Chan et al.'s merge against moments computed in one pass by hand, and its inverse.

#include "base/moments.h"

#include <gtest/gtest.h>

#include <vector>

namespace vp::io {
namespace {

TEST(MomentsTest, BatchMomentsByHand) {
  const Moments m = BatchMoments({1, 2, 3, 10});
  EXPECT_DOUBLE_EQ(m.mean, 4.0);
  EXPECT_DOUBLE_EQ(m.var, (9.0 + 4.0 + 1.0 + 36.0) / 4.0);  // population variance
  EXPECT_EQ(m.count, 4.0);
  EXPECT_EQ(BatchMoments({}).count, 0.0);
}

TEST(MomentsTest, MergedBatchesEqualOneBatch) {
  const Moments split = MergeMoments(BatchMoments({1, 2, 3}), BatchMoments({10, 20}));
  const Moments whole = BatchMoments({1, 2, 3, 10, 20});
  EXPECT_NEAR(split.mean, whole.mean, 1e-12);
  EXPECT_NEAR(split.var, whole.var, 1e-12);
  EXPECT_EQ(split.count, 5.0);
}

TEST(MomentsTest, AnEmptySideLeavesTheOther) {
  const Moments a = BatchMoments({4, 6});
  const Moments left = MergeMoments(a, Moments{});
  const Moments right = MergeMoments(Moments{}, a);
  EXPECT_EQ(left.mean, a.mean);
  EXPECT_EQ(right.var, a.var);
}

TEST(MomentsTest, RemoveUndoesMerge) {
  const Moments p = BatchMoments({1, 5}), q = BatchMoments({2, 2, 9});
  const Moments back = RemoveMoments(MergeMoments(p, q), p);
  EXPECT_EQ(back.count, 3.0);
  EXPECT_NEAR(back.mean, q.mean, 1e-12);
  EXPECT_NEAR(back.var, q.var, 1e-12);
  // Removing everything leaves nothing; a zero variance stays at zero, never below.
  EXPECT_EQ(RemoveMoments(p, p).count, 0.0);
  EXPECT_GE(RemoveMoments(MergeMoments(BatchMoments({3, 3}), BatchMoments({3})), BatchMoments({3, 3})).var, 0.0);
}

}  // namespace
}  // namespace vp::io

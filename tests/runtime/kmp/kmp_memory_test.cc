// Issue 5: what a loaded model holds. The C allocator of this executable is replaced by wrappers around glibc's
// __libc_* functions that keep the live heap bytes (malloc_usable_size of each block: what the process really
// holds); a model and its per-swing workspace (what the planner keeps of the KMP) are measured by the live bytes
// they leave allocated after construction, the temporaries of the construction freed.
#include <malloc.h>

#include <cstddef>
#include <cstdio>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "gaitsynth/kmp/kmp.h"
#include "gaitsynth/kmp/swing_trajectory.h"
#include "runtime/kmp/kmp_test_models.h"

extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t n, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void __libc_free(void* p);
}

namespace {
long g_live_bytes = 0;  // single-threaded test
}

extern "C" {
void* malloc(std::size_t size) {
  void* p = __libc_malloc(size);
  if (p != nullptr) g_live_bytes += static_cast<long>(malloc_usable_size(p));
  return p;
}
void* calloc(std::size_t n, std::size_t size) {
  void* p = __libc_calloc(n, size);
  if (p != nullptr) g_live_bytes += static_cast<long>(malloc_usable_size(p));
  return p;
}
void* realloc(void* p, std::size_t size) {
  if (p != nullptr) g_live_bytes -= static_cast<long>(malloc_usable_size(p));
  void* q = __libc_realloc(p, size);
  if (q != nullptr) g_live_bytes += static_cast<long>(malloc_usable_size(q));
  return q;
}
void free(void* p) {
  if (p != nullptr) g_live_bytes -= static_cast<long>(malloc_usable_size(p));
  __libc_free(p);
}
}

namespace gaitsynth {
namespace {

struct Held {
  std::unique_ptr<Kmp> kmp;
  std::unique_ptr<SwingTrajectory> swing;
};

// live bytes held by a model (built from an artifact struct that is then dropped) and its swing workspace
long HeldBytes(const testing::SyntheticOptions& o, Held* held) {
  const long before = g_live_bytes;
  {
    const KmpModel model = testing::MakeSyntheticModel(o);
    held->kmp = std::make_unique<Kmp>(model);
  }
  held->swing = std::make_unique<SwingTrajectory>(*held->kmp);
  return g_live_bytes - before;
}

TEST(KmpMemory, CounterSeesLiveBytes) {
  // negative control: a 1 MB block is counted while alive and released when freed
  const long before = g_live_bytes;
  std::vector<double>* v = new std::vector<double>(131072);
  EXPECT_GE(g_live_bytes - before, 1048576);
  delete v;
  EXPECT_LT(g_live_bytes - before, 1024);
}

TEST(KmpMemory, LoadedModelWithTwoHundredPointsHoldsUnderTwoMegabytes) {
  // the trained model's layout (l = 100) at N = 200: P^-1 and a packed factor, (3r)^2 and (3r)^2 / 2 doubles, instead
  // of two (6N)^2 factors (23 MB); measured 0.75 MB
  testing::SyntheticOptions o;
  o.points = 200;
  o.length_scale = 100.0;
  Held held;
  const long bytes = HeldBytes(o, &held);
  std::printf("N = 200, l = 100 (rank %d): model + swing workspace hold %.3f MB\n", held.kmp->rank(), bytes / 1048576.0);
  EXPECT_LE(bytes, 2 * 1048576);
  EXPECT_GT(bytes, 0);
  // the workspace works after the measurement
  Eigen::Vector3d p, v;
  SwingTargets targets;
  targets.end_position = {0.1, 0.0, 0.0};
  ASSERT_EQ(held.swing->Start(0.56, {-0.1, 0.0, 0.0}, Eigen::Vector3d::Zero(), targets), KmpStatus::kOk);
  ASSERT_EQ(held.swing->Evaluate(0.56, &p, &v), KmpStatus::kOk);
  EXPECT_LT((p - targets.end_position).norm(), 1e-4);
}

TEST(KmpMemory, SyntheticKernelModelWithTwoHundredPointsHoldsUnderTwoMegabytes) {
  // l = 500 (narrower kernel, rank 121): measured 1.98 MB, the target bound as well
  testing::SyntheticOptions o;
  o.points = 200;
  Held held;
  const long bytes = HeldBytes(o, &held);
  std::printf("N = 200, l = 500 (rank %d): model + swing workspace hold %.3f MB\n", held.kmp->rank(), bytes / 1048576.0);
  EXPECT_LE(bytes, 2 * 1048576);
}

}  // namespace
}  // namespace gaitsynth

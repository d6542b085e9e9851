#include "envs/render/egl_context.h"

#include <EGL/egl.h>
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <latch>
#include <string>
#include <thread>

namespace surgym::render {
namespace {

TEST(EglContextTest, MakesAContextCurrentOnThisThread) {
  ASSERT_NO_THROW(ensure_gl_context());
  EXPECT_NE(eglGetCurrentContext(), EGL_NO_CONTEXT);
  EXPECT_EQ(eglQueryAPI(), static_cast<EGLenum>(EGL_OPENGL_API));
}

TEST(EglContextTest, KeepsLlvmpipeOnTheCallingThread) {
  // Set (to 0) unless the user chose a value: llvmpipe's own threads fight our workers.
  ensure_gl_context();
  EXPECT_NE(std::getenv("LP_NUM_THREADS"), nullptr);
}

TEST(EglContextTest, ReusesTheThreadsContext) {
  ensure_gl_context();
  EGLContext first = eglGetCurrentContext();
  ensure_gl_context();
  EXPECT_EQ(eglGetCurrentContext(), first);
}

TEST(EglContextTest, MakesItsContextCurrentAgainAfterSomethingElseReleasedIt) {
  ensure_gl_context();
  EGLContext ours = eglGetCurrentContext();
  EGLDisplay display = eglGetCurrentDisplay();
  ASSERT_TRUE(eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT));
  ASSERT_EQ(eglGetCurrentContext(), EGL_NO_CONTEXT);
  ensure_gl_context();
  EXPECT_EQ(eglGetCurrentContext(), ours);
}

TEST(EglContextTest, DescriptionNamesVendorRendererAndPlatform) {
  const std::string description = gl_description();
  // "vendor | renderer | platform", each part non-empty.
  const size_t first = description.find(" | ");
  ASSERT_NE(first, std::string::npos) << description;
  const size_t second = description.find(" | ", first + 3);
  ASSERT_NE(second, std::string::npos) << description;
  EXPECT_GT(first, 0u) << description;
  EXPECT_GT(second, first + 3) << description;
  EXPECT_GT(description.size(), second + 3) << description;
}

TEST(EglContextTest, EachThreadGetsItsOwnContextConcurrently) {
  EGLContext contexts[2] = {EGL_NO_CONTEXT, EGL_NO_CONTEXT};
  std::string descriptions[2];
  std::string errors[2];
  std::latch start(2), created(2);
  auto work = [&](int i) {
    start.arrive_and_wait();
    try {
      ensure_gl_context();
      contexts[i] = eglGetCurrentContext();
      descriptions[i] = gl_description();
    } catch (const std::exception& e) {
      errors[i] = e.what();
    }
    // Both contexts alive at once, so they cannot be the same recycled handle.
    created.arrive_and_wait();
  };
  std::thread a(work, 0), b(work, 1);
  a.join();
  b.join();
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(errors[i], "");
    EXPECT_NE(contexts[i], EGL_NO_CONTEXT);
    EXPECT_NE(descriptions[i].find('|'), std::string::npos);
  }
  EXPECT_NE(contexts[0], contexts[1]);
  // And neither is this thread's.
  ensure_gl_context();
  EXPECT_NE(eglGetCurrentContext(), contexts[0]);
  EXPECT_NE(eglGetCurrentContext(), contexts[1]);
}

TEST(EglContextTest, SerialisesDrawingOnMesaSoftwareRenderers) {
  const std::string description = gl_description();
  const bool software = description.find("llvmpipe") != std::string::npos ||
                        description.find("softpipe") != std::string::npos;
  EXPECT_EQ(gl_serialised(), software) << description;
  if (!software) return;
  // While this thread holds the lock, another thread's draw must wait for it.
  std::atomic<bool> other_drew{false};
  auto held = gl_lock();
  ASSERT_TRUE(held.owns_lock());
  std::thread other([&] {
    ensure_gl_context();
    const auto lock = gl_lock();
    other_drew = true;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_FALSE(other_drew);
  held.unlock();
  other.join();
  EXPECT_TRUE(other_drew);
}

}  // namespace
}  // namespace surgym::render

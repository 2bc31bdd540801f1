#include "render/egl_context.h"

#include <gtest/gtest.h>

#include <cstdlib>

namespace canopy::render {
namespace {

TEST(EglContextTest, ForceUnavailableGivesDisabledStatus) {
  EglOptions options;
  options.force_unavailable = true;
  const EglContext::Result result = EglContext::Create(options);
  EXPECT_EQ(result.status, RenderStatus::kDisabled);
  EXPECT_EQ(result.context, nullptr);
  EXPECT_STREQ(ToString(result.status), "disabled");
}

// Restores CANOPY_DISABLE_EGL on scope exit.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    const char* old = std::getenv(name);
    had_ = old != nullptr;
    if (had_) old_ = old;
    setenv(name, value, 1);
  }
  ~ScopedEnv() {
    if (had_) {
      setenv(name_, old_.c_str(), 1);
    } else {
      unsetenv(name_);
    }
  }

 private:
  const char* name_;
  bool had_ = false;
  std::string old_;
};

TEST(EglContextTest, EnvironmentVariableDisablesEgl) {
  const ScopedEnv env("CANOPY_DISABLE_EGL", "1");
  const EglContext::Result result = EglContext::Create(EglOptions{});
  EXPECT_EQ(result.status, RenderStatus::kDisabled);
  EXPECT_NE(result.message.find("CANOPY_DISABLE_EGL"), std::string::npos);
}

TEST(EglContextTest, CreatesACoreContextOrSaysWhyNot) {
  for (EglPlatform platform : {EglPlatform::kAuto, EglPlatform::kSurfaceless}) {
    EglOptions options;
    options.platform = platform;
    const EglContext::Result result = EglContext::Create(options);
    if (result.status != RenderStatus::kOk) {
      EXPECT_EQ(result.context, nullptr);
      EXPECT_FALSE(result.message.empty());
      GTEST_SKIP() << "EGL unavailable here: " << ToString(result.status) << ": " << result.message;
    }
    ASSERT_NE(result.context, nullptr);
    EXPECT_TRUE(result.context->platform() == "device" ||
                result.context->platform() == "surfaceless");
    if (platform == EglPlatform::kSurfaceless) {
      EXPECT_EQ(result.context->platform(), "surfaceless");
    }
    EXPECT_NE(result.context->description().find("Core Profile"), std::string::npos)
        << result.context->description();
    result.context->MakeCurrent();
  }
}

TEST(EglContextTest, BadDeviceIndexThrows) {
  EglOptions options;
  options.device_index = -2;
  EXPECT_THROW(EglContext::Create(options), std::invalid_argument);
}

TEST(EglContextTest, MissingDeviceIsAStatus) {
  EglOptions options;
  options.platform = EglPlatform::kDevice;
  options.device_index = 15;  // No machine here has 16 EGL devices.
  const EglContext::Result result = EglContext::Create(options);
  // kDisabled when the suite runs under CANOPY_DISABLE_EGL=1.
  EXPECT_TRUE(result.status == RenderStatus::kNoEgl || result.status == RenderStatus::kDisabled)
      << ToString(result.status);
  EXPECT_EQ(result.context, nullptr);
  EXPECT_FALSE(result.message.empty());
}

}  // namespace
}  // namespace canopy::render

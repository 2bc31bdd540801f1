#pragma once

#include <memory>
#include <string>

namespace canopy::render {

/// Outcome of setting up rendering. Anything but kOk means "no rendering here"; the rest of
/// Canopy keeps working.
enum class RenderStatus {
  kOk,          ///< Ready.
  kDisabled,    ///< Forced off (EglOptions::force_unavailable or CANOPY_DISABLE_EGL=1).
  kNoEgl,       ///< No usable EGL display (no platform extension, no device, init failed).
  kNoContext,   ///< EGL works but no OpenGL 3.3 core context could be created or made current.
  kGlError,     ///< A GL object (shader, framebuffer) could not be built.
};

/// Name of a status ("ok", "disabled", "no_egl", "no_context", "gl_error").
const char* ToString(RenderStatus status);

/// Which EGL platform to open.
enum class EglPlatform {
  kAuto,         ///< The device platform (NVIDIA, EGL_EXT_device_enumeration) first, then Mesa's
                 ///< surfaceless platform (llvmpipe on CPU-only machines).
  kDevice,       ///< EGL_PLATFORM_DEVICE_EXT only.
  kSurfaceless,  ///< EGL_PLATFORM_SURFACELESS_MESA only.
};

/// Options of the headless EGL context.
struct EglOptions {
  EglPlatform platform = EglPlatform::kAuto;  ///< Platform choice, see EglPlatform.
  int device_index = -1;   ///< Device platform: which enumerated device, -1 = first that works.
  /// Pretend EGL is missing (tests, machines where the driver misbehaves). The environment
  /// variable CANOPY_DISABLE_EGL=1 has the same effect.
  bool force_unavailable = false;
  /// Throws std::invalid_argument naming the bad field.
  void Validate() const;
};

/// A headless OpenGL 3.3 core context (no window, no surface; draw into framebuffer objects).
/// GL functions are linked from GLVND's libOpenGL, which dispatches to the vendor library the
/// EGL display belongs to, so no function loader is needed. Not copyable; one thread at a time.
/// The EGL display is shared by all contexts of a process and is never terminated.
class EglContext {
 public:
  struct Result {
    RenderStatus status = RenderStatus::kNoEgl;  ///< kOk when `context` is set.
    std::string message;                         ///< What failed, or what was opened.
    std::unique_ptr<EglContext> context;         ///< Null unless status == kOk.
  };

  /// Opens a display, creates a 3.3 core context and makes it current on this thread. Every EGL
  /// call is checked; failures come back as a status with the EGL error, never a crash.
  static Result Create(const EglOptions& options);

  ~EglContext();
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;

  /// Makes the context current on the calling thread. Throws canopy::InternalError when EGL
  /// refuses (context lost).
  void MakeCurrent() const;
  /// As MakeCurrent, but reports failure instead of throwing (for destructors).
  bool TryMakeCurrent() const noexcept;

  /// "device" or "surfaceless".
  const std::string& platform() const { return platform_; }
  /// GL_VENDOR, GL_RENDERER and GL_VERSION strings, e.g. "Mesa / llvmpipe (LLVM 15.0.6) / 3.3".
  const std::string& description() const { return description_; }

 private:
  struct Handles;
  explicit EglContext(std::unique_ptr<Handles> handles);
  std::unique_ptr<Handles> handles_;
  std::string platform_;
  std::string description_;
};

}  // namespace canopy::render

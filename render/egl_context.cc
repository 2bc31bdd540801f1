#include "render/egl_context.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#define GL_GLEXT_PROTOTYPES 1
#include <GL/glcorearb.h>

#include <cstdlib>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "common/check.h"

namespace canopy::render {

const char* ToString(RenderStatus status) {
  switch (status) {
    case RenderStatus::kOk: return "ok";
    case RenderStatus::kDisabled: return "disabled";
    case RenderStatus::kNoEgl: return "no_egl";
    case RenderStatus::kNoContext: return "no_context";
    case RenderStatus::kGlError: return "gl_error";
  }
  return "unknown";
}

void EglOptions::Validate() const {
  if (device_index < -1) {
    throw std::invalid_argument("EglOptions::Validate: device_index = " +
                                std::to_string(device_index) + " must be >= -1");
  }
}

struct EglContext::Handles {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
};

namespace {

std::string EglErrorString(EGLint error) {
  switch (error) {
    case EGL_SUCCESS: return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS: return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
    case EGL_BAD_SURFACE: return "EGL_BAD_SURFACE";
    default: {
      std::ostringstream s;
      s << "EGL error 0x" << std::hex << error;
      return s.str();
    }
  }
}

std::string Failure(const char* call) { return std::string(call) + " failed: " + EglErrorString(eglGetError()); }

bool HasExtension(const char* list, const char* name) {
  if (list == nullptr) return false;
  const size_t n = std::strlen(name);
  for (const char* p = list; (p = std::strstr(p, name)) != nullptr; p += n) {
    const bool starts = p == list || p[-1] == ' ';
    const bool ends = p[n] == ' ' || p[n] == '\0';
    if (starts && ends) return true;
  }
  return false;
}

// Initialises `display`; on failure terminates nothing (not initialised) and says why.
bool Initialise(EGLDisplay display, std::string* why) {
  EGLint major = 0;
  EGLint minor = 0;
  if (eglInitialize(display, &major, &minor) != EGL_TRUE) {
    *why = Failure("eglInitialize");
    return false;
  }
  return true;
}

struct OpenedDisplay {
  EGLDisplay display = EGL_NO_DISPLAY;
  std::string platform;
};

OpenedDisplay OpenDevice(PFNEGLGETPLATFORMDISPLAYEXTPROC get_platform_display,
                         const char* client_extensions, int device_index, std::string* why) {
  if (!HasExtension(client_extensions, "EGL_EXT_device_enumeration") &&
      !HasExtension(client_extensions, "EGL_EXT_device_base")) {
    *why += "device platform: no EGL_EXT_device_enumeration; ";
    return {};
  }
  if (!HasExtension(client_extensions, "EGL_EXT_platform_device")) {
    *why += "device platform: no EGL_EXT_platform_device; ";
    return {};
  }
  auto query_devices =
      reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
  if (query_devices == nullptr) {
    *why += "device platform: eglQueryDevicesEXT missing; ";
    return {};
  }
  constexpr EGLint kMaxDevices = 16;
  EGLDeviceEXT devices[kMaxDevices];
  EGLint num_devices = 0;
  if (query_devices(kMaxDevices, devices, &num_devices) != EGL_TRUE || num_devices <= 0) {
    *why += "device platform: " + Failure("eglQueryDevicesEXT") + " (" +
            std::to_string(num_devices) + " devices); ";
    return {};
  }
  for (EGLint i = 0; i < num_devices; ++i) {
    if (device_index >= 0 && i != device_index) continue;
    EGLDisplay display = get_platform_display(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr);
    if (display == EGL_NO_DISPLAY) {
      *why += "device " + std::to_string(i) + ": " + Failure("eglGetPlatformDisplayEXT") + "; ";
      continue;
    }
    std::string init_why;
    if (!Initialise(display, &init_why)) {
      *why += "device " + std::to_string(i) + ": " + init_why + "; ";
      continue;
    }
    return {display, "device"};
  }
  if (device_index >= num_devices) {
    *why += "device platform: device_index " + std::to_string(device_index) + " >= " +
            std::to_string(num_devices) + " devices; ";
  }
  return {};
}

OpenedDisplay OpenSurfaceless(PFNEGLGETPLATFORMDISPLAYEXTPROC get_platform_display,
                              const char* client_extensions, std::string* why) {
  if (!HasExtension(client_extensions, "EGL_MESA_platform_surfaceless")) {
    *why += "surfaceless platform: no EGL_MESA_platform_surfaceless; ";
    return {};
  }
  EGLDisplay display =
      get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  if (display == EGL_NO_DISPLAY) {
    *why += "surfaceless platform: " + Failure("eglGetPlatformDisplayEXT") + "; ";
    return {};
  }
  std::string init_why;
  if (!Initialise(display, &init_why)) {
    *why += "surfaceless platform: " + init_why + "; ";
    return {};
  }
  return {display, "surfaceless"};
}

}  // namespace

EglContext::EglContext(std::unique_ptr<Handles> handles) : handles_(std::move(handles)) {}

EglContext::~EglContext() {
  if (handles_ == nullptr || handles_->display == EGL_NO_DISPLAY) return;
  // The display is not terminated: eglGetPlatformDisplayEXT returns the same handle to every
  // caller in the process, so eglTerminate here would pull it from under other contexts.
  // Teardown failures cannot be acted on, so their results are not checked.
  if (eglGetCurrentContext() == handles_->context) {
    eglMakeCurrent(handles_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  }
  if (handles_->context != EGL_NO_CONTEXT) eglDestroyContext(handles_->display, handles_->context);
}

bool EglContext::TryMakeCurrent() const noexcept {
  if (eglGetCurrentContext() == handles_->context) return true;
  return eglMakeCurrent(handles_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, handles_->context) ==
         EGL_TRUE;
}

void EglContext::MakeCurrent() const {
  if (eglGetCurrentContext() == handles_->context) return;
  CANOPY_CHECK_MSG(eglMakeCurrent(handles_->display, EGL_NO_SURFACE, EGL_NO_SURFACE,
                                  handles_->context) == EGL_TRUE,
                   Failure("eglMakeCurrent"));
}

EglContext::Result EglContext::Create(const EglOptions& options) {
  options.Validate();
  Result result;
  const char* env = std::getenv("CANOPY_DISABLE_EGL");
  if (options.force_unavailable || (env != nullptr && std::strcmp(env, "") != 0 &&
                                    std::strcmp(env, "0") != 0)) {
    result.status = RenderStatus::kDisabled;
    result.message = options.force_unavailable
                         ? "EGL disabled by EglOptions::force_unavailable"
                         : "EGL disabled by CANOPY_DISABLE_EGL=" + std::string(env);
    return result;
  }

  const char* client_extensions = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (client_extensions == nullptr) {
    result.status = RenderStatus::kNoEgl;
    result.message = "no EGL client extensions: " + Failure("eglQueryString");
    return result;
  }
  auto get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
      eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (get_platform_display == nullptr ||
      !HasExtension(client_extensions, "EGL_EXT_platform_base")) {
    result.status = RenderStatus::kNoEgl;
    result.message = "EGL lacks EGL_EXT_platform_base / eglGetPlatformDisplayEXT";
    return result;
  }

  std::string why;
  OpenedDisplay opened;
  if (options.platform != EglPlatform::kSurfaceless) {
    opened = OpenDevice(get_platform_display, client_extensions, options.device_index, &why);
  }
  if (opened.display == EGL_NO_DISPLAY && options.platform != EglPlatform::kDevice) {
    opened = OpenSurfaceless(get_platform_display, client_extensions, &why);
  }
  if (opened.display == EGL_NO_DISPLAY) {
    result.status = RenderStatus::kNoEgl;
    result.message = "no EGL display: " + why;
    return result;
  }
  auto handles = std::make_unique<Handles>();
  handles->display = opened.display;
  // From here on the destructor of `context` tears down what was made.
  std::unique_ptr<EglContext> context(new EglContext(std::move(handles)));
  context->platform_ = opened.platform;
  EGLDisplay display = opened.display;
  auto fail = [&](RenderStatus status, const std::string& message) {
    result.status = status;
    result.message = opened.platform + " platform: " + message;
    return std::move(result);
  };

  if (eglBindAPI(EGL_OPENGL_API) != EGL_TRUE) {
    return fail(RenderStatus::kNoContext, Failure("eglBindAPI(EGL_OPENGL_API)"));
  }
  const char* display_extensions = eglQueryString(display, EGL_EXTENSIONS);
  if (display_extensions == nullptr) return fail(RenderStatus::kNoContext, Failure("eglQueryString"));
  if (!HasExtension(display_extensions, "EGL_KHR_surfaceless_context")) {
    return fail(RenderStatus::kNoContext, "display lacks EGL_KHR_surfaceless_context");
  }
  // Any config that can render desktop GL; we never draw to its (absent) surface.
  const EGLint config_attributes[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
  EGLConfig config = nullptr;
  EGLint num_configs = 0;
  if (eglChooseConfig(display, config_attributes, &config, 1, &num_configs) != EGL_TRUE) {
    return fail(RenderStatus::kNoContext, Failure("eglChooseConfig"));
  }
  if (num_configs < 1) {
    if (!HasExtension(display_extensions, "EGL_KHR_no_config_context")) {
      return fail(RenderStatus::kNoContext, "no EGL config renders OpenGL");
    }
    config = EGL_NO_CONFIG_KHR;
  }
  const EGLint context_attributes[] = {EGL_CONTEXT_MAJOR_VERSION, 3,
                                       EGL_CONTEXT_MINOR_VERSION, 3,
                                       EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                       EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                       EGL_NONE};
  context->handles_->context = eglCreateContext(display, config, EGL_NO_CONTEXT, context_attributes);
  if (context->handles_->context == EGL_NO_CONTEXT) {
    return fail(RenderStatus::kNoContext, Failure("eglCreateContext(OpenGL 3.3 core)"));
  }
  if (eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context->handles_->context) !=
      EGL_TRUE) {
    return fail(RenderStatus::kNoContext, Failure("eglMakeCurrent"));
  }
  const auto* vendor = reinterpret_cast<const char*>(glGetString(GL_VENDOR));
  const auto* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  const auto* version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
  if (vendor == nullptr || renderer == nullptr || version == nullptr) {
    return fail(RenderStatus::kNoContext,
                "glGetString returned null (GL error 0x" + std::to_string(glGetError()) + ")");
  }
  context->description_ = std::string(vendor) + " / " + renderer + " / " + version;
  result.status = RenderStatus::kOk;
  result.message = opened.platform + " platform: " + context->description_;
  result.context = std::move(context);
  return result;
}

}  // namespace canopy::render

#pragma once

// Internal helpers of the renderer (render/*.cc only). No GL types: GLuint is unsigned int.

#include <stdexcept>
#include <string>

namespace canopy::render::internal {

/// A GL object that could not be built (shader compile/link, incomplete framebuffer). The
/// renderer turns it into RenderStatus::kGlError.
class GlSetupError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Drains glGetError; throws canopy::InternalError naming `what` and the errors when any.
void CheckGl(const char* what);

/// Compiles and links a program from GLSL 330 core sources (`geometry` may be null). Throws
/// GlSetupError with the info log.
unsigned CompileProgram(const std::string& name, const char* vertex, const char* geometry,
                        const char* fragment);

/// Uniform location of `uniform` in `program`; throws GlSetupError when it is absent.
int UniformLocation(unsigned program, const char* uniform);

/// Shader sources.
extern const char* const kMeshVertexShader;
extern const char* const kMeshFragmentShader;
extern const char* const kGroundVertexShader;
extern const char* const kGroundFragmentShader;
extern const char* const kFlatVertexShader;
extern const char* const kFlatFragmentShader;
extern const char* const kLineVertexShader;
extern const char* const kLineGeometryShader;

}  // namespace canopy::render::internal

#include "render/gl_util.h"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/glcorearb.h>

#include <sstream>
#include <vector>

#include "common/check.h"

namespace canopy::render::internal {

void CheckGl(const char* what) {
  GLenum error = glGetError();
  if (error == GL_NO_ERROR) return;
  std::ostringstream out;
  out << "OpenGL error during " << what << ":";
  for (int i = 0; error != GL_NO_ERROR && i < 8; ++i, error = glGetError()) {
    out << " 0x" << std::hex << error;
  }
  CANOPY_CHECK_MSG(false, out.str());
}

namespace {

GLuint CompileShader(const std::string& name, GLenum type, const char* source) {
  const GLuint shader = glCreateShader(type);
  if (shader == 0) throw GlSetupError(name + ": glCreateShader failed");
  glShaderSource(shader, 1, &source, nullptr);
  glCompileShader(shader);
  GLint ok = GL_FALSE;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    GLint length = 0;
    glGetShaderiv(shader, GL_INFO_LOG_LENGTH, &length);
    std::vector<char> log(static_cast<size_t>(std::max(length, 1)));
    glGetShaderInfoLog(shader, length, nullptr, log.data());
    glDeleteShader(shader);
    throw GlSetupError(name + ": shader compile failed: " + std::string(log.data()));
  }
  CheckGl("CompileShader");
  return shader;
}

}  // namespace

unsigned CompileProgram(const std::string& name, const char* vertex, const char* geometry,
                        const char* fragment) {
  const GLuint program = glCreateProgram();
  if (program == 0) throw GlSetupError(name + ": glCreateProgram failed");
  std::vector<GLuint> shaders;
  shaders.push_back(CompileShader(name, GL_VERTEX_SHADER, vertex));
  if (geometry != nullptr) shaders.push_back(CompileShader(name, GL_GEOMETRY_SHADER, geometry));
  shaders.push_back(CompileShader(name, GL_FRAGMENT_SHADER, fragment));
  for (GLuint s : shaders) glAttachShader(program, s);
  glLinkProgram(program);
  for (GLuint s : shaders) glDeleteShader(s);
  GLint ok = GL_FALSE;
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (ok != GL_TRUE) {
    GLint length = 0;
    glGetProgramiv(program, GL_INFO_LOG_LENGTH, &length);
    std::vector<char> log(static_cast<size_t>(std::max(length, 1)));
    glGetProgramInfoLog(program, length, nullptr, log.data());
    glDeleteProgram(program);
    throw GlSetupError(name + ": program link failed: " + std::string(log.data()));
  }
  CheckGl("CompileProgram");
  return program;
}

int UniformLocation(unsigned program, const char* uniform) {
  const GLint location = glGetUniformLocation(program, uniform);
  CheckGl("glGetUniformLocation");
  if (location < 0) throw GlSetupError(std::string("uniform '") + uniform + "' not found");
  return location;
}

const char* const kMeshVertexShader = R"(#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in mat4 i_model;
layout(location = 6) in vec4 i_colour;
uniform mat4 u_view_projection;
out vec3 v_normal;
out vec4 v_colour;
void main() {
  vec4 p = i_model * vec4(a_position, 1.0);
  v_normal = transpose(inverse(mat3(i_model))) * a_normal;
  v_colour = i_colour;
  gl_Position = u_view_projection * p;
}
)";

const char* const kMeshFragmentShader = R"(#version 330 core
in vec3 v_normal;
in vec4 v_colour;
uniform vec3 u_light_direction;
out vec4 frag_colour;
void main() {
  vec3 n = normalize(v_normal);
  if (!gl_FrontFacing) n = -n;
  float diffuse = max(dot(n, u_light_direction), 0.0);
  float ambient = 0.42 + 0.12 * n.z;
  frag_colour = vec4(v_colour.rgb * (ambient + 0.62 * diffuse), v_colour.a);
}
)";

const char* const kGroundVertexShader = R"(#version 330 core
layout(location = 0) in vec3 a_position;
uniform mat4 u_view_projection;
out vec2 v_xy;
void main() {
  v_xy = a_position.xy;
  gl_Position = u_view_projection * vec4(a_position, 1.0);
}
)";

const char* const kGroundFragmentShader = R"(#version 330 core
in vec2 v_xy;
uniform vec3 u_ground_colour;
uniform vec3 u_grid_colour;
uniform float u_grid_spacing;
out vec4 frag_colour;
float GridLine(vec2 xy, float spacing) {
  vec2 g = xy / spacing;
  vec2 d = abs(fract(g - 0.5) - 0.5) / max(fwidth(g), vec2(1e-6));
  return 1.0 - min(min(d.x, d.y), 1.0);
}
void main() {
  float minor = GridLine(v_xy, u_grid_spacing);
  float major = GridLine(v_xy, 5.0 * u_grid_spacing);
  float a = max(0.45 * minor, 0.9 * major);
  frag_colour = vec4(mix(u_ground_colour, u_grid_colour, a), 1.0);
}
)";

const char* const kFlatVertexShader = R"(#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec4 a_colour;
uniform mat4 u_view_projection;
out vec4 v_colour;
void main() {
  v_colour = a_colour;
  gl_Position = u_view_projection * vec4(a_position, 1.0);
}
)";

const char* const kFlatFragmentShader = R"(#version 330 core
in vec4 v_colour;
uniform int u_use_override;
uniform vec4 u_override_colour;
out vec4 frag_colour;
void main() {
  frag_colour = u_use_override != 0 ? u_override_colour : v_colour;
}
)";

// Lines as screen-space quads of u_line_width px (core profile has no wide lines); segments
// are clipped against a small positive w first so that the expansion stays finite.
const char* const kLineVertexShader = R"(#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec4 a_colour;
uniform mat4 u_view_projection;
out vec4 g_colour;
void main() {
  g_colour = a_colour;
  gl_Position = u_view_projection * vec4(a_position, 1.0);
}
)";

const char* const kLineGeometryShader = R"(#version 330 core
layout(lines) in;
layout(triangle_strip, max_vertices = 4) out;
in vec4 g_colour[];
out vec4 v_colour;
uniform vec2 u_viewport;
uniform float u_line_width;
void main() {
  const float kMinW = 1e-3;
  vec4 p0 = gl_in[0].gl_Position;
  vec4 p1 = gl_in[1].gl_Position;
  if (p0.w < kMinW && p1.w < kMinW) return;
  if (p0.w < kMinW) p0 = mix(p0, p1, (kMinW - p0.w) / (p1.w - p0.w));
  if (p1.w < kMinW) p1 = mix(p1, p0, (kMinW - p1.w) / (p0.w - p1.w));
  vec2 half_viewport = 0.5 * u_viewport;
  vec2 s0 = p0.xy / p0.w * half_viewport;
  vec2 s1 = p1.xy / p1.w * half_viewport;
  vec2 d = s1 - s0;
  if (dot(d, d) < 1e-12) d = vec2(1.0, 0.0);
  vec2 n = normalize(vec2(-d.y, d.x)) * (0.5 * u_line_width) / half_viewport;
  v_colour = g_colour[0];
  gl_Position = vec4(p0.xy + n * p0.w, p0.zw); EmitVertex();
  gl_Position = vec4(p0.xy - n * p0.w, p0.zw); EmitVertex();
  v_colour = g_colour[1];
  gl_Position = vec4(p1.xy + n * p1.w, p1.zw); EmitVertex();
  gl_Position = vec4(p1.xy - n * p1.w, p1.zw); EmitVertex();
  EndPrimitive();
}
)";

}  // namespace canopy::render::internal

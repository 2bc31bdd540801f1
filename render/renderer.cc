#include "render/renderer.h"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/glcorearb.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "common/check.h"
#include "render/gl_util.h"
#include "render/mesh.h"

namespace canopy::render {

using internal::CheckGl;

void RenderOptions::Validate() const {
  auto fail = [](const std::string& field, double value) {
    throw std::invalid_argument("RenderOptions::Validate: " + field + " = " +
                                std::to_string(value) + " is out of range");
  };
  if (width < 16 || width > 8192) fail("width", width);
  if (height < 16 || height > 8192) fail("height", height);
  if (samples < 1 || samples > 16) fail("samples", samples);
  egl.Validate();
  style.Validate();
  auto check_colour = [&](const std::string& field, const Eigen::Vector3d& c) {
    for (int i = 0; i < 3; ++i) {
      if (!(c[i] >= 0.0 && c[i] <= 1.0)) fail(field + "[" + std::to_string(i) + "]", c[i]);
    }
  };
  check_colour("background", background);
  check_colour("ground_colour", ground_colour);
  check_colour("grid_colour", grid_colour);
  check_colour("overlap_colour", overlap_colour);
  if (!(overlap_alpha >= 0.0 && overlap_alpha <= 1.0)) fail("overlap_alpha", overlap_alpha);
  if (!(grid_spacing > 0.0)) fail("grid_spacing", grid_spacing);
  if (!(ground_margin >= 0.0)) fail("ground_margin", ground_margin);
  if (!(line_width_px > 0.0 && line_width_px <= 32.0)) fail("line_width_px", line_width_px);
}

namespace {

// A mesh drawn with per-instance model matrix and colour (attributes 2-5 and 6).
struct InstancedBatch {
  GLuint vao = 0;
  GLuint instance_vbo = 0;
  GLsizei num_vertices = 0;
  GLsizei num_instances = 0;
};

// Coloured vertices (position at 0, colour at 1) for lines and flat triangles.
struct VertexBatch {
  GLuint vao = 0;
  GLuint vbo = 0;
  GLsizei num_vertices = 0;
};

InstancedBatch MakeInstancedBatch(GLuint mesh_vbo, GLsizei num_vertices) {
  InstancedBatch batch;
  batch.num_vertices = num_vertices;
  glGenVertexArrays(1, &batch.vao);
  glGenBuffers(1, &batch.instance_vbo);
  glBindVertexArray(batch.vao);
  glBindBuffer(GL_ARRAY_BUFFER, mesh_vbo);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float),
                        reinterpret_cast<void*>(3 * sizeof(float)));
  glBindBuffer(GL_ARRAY_BUFFER, batch.instance_vbo);
  for (int i = 0; i < 5; ++i) {
    const GLuint location = 2 + i;
    glEnableVertexAttribArray(location);
    glVertexAttribPointer(location, 4, GL_FLOAT, GL_FALSE, sizeof(MeshInstance),
                          reinterpret_cast<void*>(4 * i * sizeof(float)));
    glVertexAttribDivisor(location, 1);
  }
  glBindVertexArray(0);
  CheckGl("MakeInstancedBatch");
  return batch;
}

void Upload(InstancedBatch* batch, const std::vector<MeshInstance>& instances, GLenum usage) {
  glBindBuffer(GL_ARRAY_BUFFER, batch->instance_vbo);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(instances.size() * sizeof(MeshInstance)),
               instances.empty() ? nullptr : instances.data(), usage);
  batch->num_instances = static_cast<GLsizei>(instances.size());
  CheckGl("Upload instances");
}

VertexBatch MakeVertexBatch() {
  VertexBatch batch;
  glGenVertexArrays(1, &batch.vao);
  glGenBuffers(1, &batch.vbo);
  glBindVertexArray(batch.vao);
  glBindBuffer(GL_ARRAY_BUFFER, batch.vbo);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(ColouredVertex), nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 4, GL_FLOAT, GL_FALSE, sizeof(ColouredVertex),
                        reinterpret_cast<void*>(3 * sizeof(float)));
  glBindVertexArray(0);
  CheckGl("MakeVertexBatch");
  return batch;
}

void Upload(VertexBatch* batch, const std::vector<ColouredVertex>& vertices) {
  glBindBuffer(GL_ARRAY_BUFFER, batch->vbo);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vertices.size() * sizeof(ColouredVertex)),
               vertices.empty() ? nullptr : vertices.data(), GL_STREAM_DRAW);
  batch->num_vertices = static_cast<GLsizei>(vertices.size());
  CheckGl("Upload vertices");
}

GLuint UploadMesh(const Mesh& mesh) {
  std::vector<float> data;
  data.reserve(mesh.positions.size() * 6);
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    data.insert(data.end(), mesh.positions[i].data(), mesh.positions[i].data() + 3);
    data.insert(data.end(), mesh.normals[i].data(), mesh.normals[i].data() + 3);
  }
  GLuint vbo = 0;
  glGenBuffers(1, &vbo);
  glBindBuffer(GL_ARRAY_BUFFER, vbo);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(data.size() * sizeof(float)), data.data(),
               GL_STATIC_DRAW);
  CheckGl("UploadMesh");
  return vbo;
}

void DrawInstanced(const InstancedBatch& batch) {
  if (batch.num_instances == 0) return;
  glBindVertexArray(batch.vao);
  glDrawArraysInstanced(GL_TRIANGLES, 0, batch.num_vertices, batch.num_instances);
}

void SetMatrix(GLint location, const Eigen::Matrix4d& m) {
  const Eigen::Matrix4f f = m.cast<float>();
  glUniformMatrix4fv(location, 1, GL_FALSE, f.data());  // Eigen is column-major, as GL.
}

}  // namespace

struct Renderer::Gl {
  GLuint mesh_program = 0, ground_program = 0, flat_program = 0, line_program = 0;
  GLint mesh_view_projection = -1, mesh_light = -1;
  GLint ground_view_projection = -1, ground_colour = -1, grid_colour = -1, grid_spacing = -1;
  GLint flat_view_projection = -1, flat_use_override = -1, flat_override_colour = -1;
  GLint line_view_projection = -1, line_viewport = -1, line_width = -1;
  GLuint cylinder_vbo = 0, box_vbo = 0, sphere_vbo = 0;
  InstancedBatch world_cylinders, world_boxes, uav_boxes, goal_spheres, rotor_discs, ellipsoids;
  VertexBatch ground, lines, fov_ground, frusta;
  std::vector<LineStrip> line_strips;
  GLuint msaa_fbo = 0, msaa_colour = 0, msaa_depth = 0, resolve_fbo = 0, resolve_colour = 0;
  bool context_current = true;  // False when the context could not be made current at teardown.

  ~Gl() {
    if (!context_current) return;  // The objects die with the context.
    // The context is current (Renderer's destructor makes it so); deleting 0 is a no-op.
    for (GLuint p : {mesh_program, ground_program, flat_program, line_program}) {
      glDeleteProgram(p);
    }
    const GLuint buffers[] = {cylinder_vbo, box_vbo, sphere_vbo, world_cylinders.instance_vbo,
                              world_boxes.instance_vbo, uav_boxes.instance_vbo,
                              goal_spheres.instance_vbo, rotor_discs.instance_vbo,
                              ellipsoids.instance_vbo, ground.vbo, lines.vbo, fov_ground.vbo,
                              frusta.vbo};
    glDeleteBuffers(static_cast<GLsizei>(std::size(buffers)), buffers);
    const GLuint arrays[] = {world_cylinders.vao, world_boxes.vao, uav_boxes.vao, goal_spheres.vao,
                             rotor_discs.vao, ellipsoids.vao, ground.vao, lines.vao,
                             fov_ground.vao, frusta.vao};
    glDeleteVertexArrays(static_cast<GLsizei>(std::size(arrays)), arrays);
    const GLuint framebuffers[] = {msaa_fbo, resolve_fbo};
    glDeleteFramebuffers(2, framebuffers);
    const GLuint renderbuffers[] = {msaa_colour, msaa_depth, resolve_colour};
    glDeleteRenderbuffers(3, renderbuffers);
  }
};

Renderer::CreateResult Renderer::Create(const world_gen::WorldDescription& world,
                                        const RenderOptions& options) {
  options.Validate();
  world_gen::Validate(world);
  CreateResult result;
  EglContext::Result egl = EglContext::Create(options.egl);
  if (egl.status != RenderStatus::kOk) {
    result.status = egl.status;
    result.message = egl.message;
    return result;
  }
  try {
    result.renderer.reset(new Renderer(world, options, std::move(egl.context)));
  } catch (const internal::GlSetupError& e) {
    result.status = RenderStatus::kGlError;
    result.message = e.what();
    return result;
  }
  result.status = RenderStatus::kOk;
  result.message = result.renderer->description();
  return result;
}

Renderer::Renderer(const world_gen::WorldDescription& world, const RenderOptions& options,
                   std::unique_ptr<EglContext> context)
    : world_(world), options_(options), context_(std::move(context)), gl_(new Gl) {
  context_->MakeCurrent();
  CheckGl("context creation");
  Gl& gl = *gl_;
  gl.mesh_program = internal::CompileProgram("mesh", internal::kMeshVertexShader, nullptr,
                                             internal::kMeshFragmentShader);
  gl.ground_program = internal::CompileProgram("ground", internal::kGroundVertexShader, nullptr,
                                               internal::kGroundFragmentShader);
  gl.flat_program = internal::CompileProgram("flat", internal::kFlatVertexShader, nullptr,
                                             internal::kFlatFragmentShader);
  gl.line_program =
      internal::CompileProgram("line", internal::kLineVertexShader, internal::kLineGeometryShader,
                               internal::kFlatFragmentShader);
  using internal::UniformLocation;
  gl.mesh_view_projection = UniformLocation(gl.mesh_program, "u_view_projection");
  gl.mesh_light = UniformLocation(gl.mesh_program, "u_light_direction");
  gl.ground_view_projection = UniformLocation(gl.ground_program, "u_view_projection");
  gl.ground_colour = UniformLocation(gl.ground_program, "u_ground_colour");
  gl.grid_colour = UniformLocation(gl.ground_program, "u_grid_colour");
  gl.grid_spacing = UniformLocation(gl.ground_program, "u_grid_spacing");
  gl.flat_view_projection = UniformLocation(gl.flat_program, "u_view_projection");
  gl.flat_use_override = UniformLocation(gl.flat_program, "u_use_override");
  gl.flat_override_colour = UniformLocation(gl.flat_program, "u_override_colour");
  gl.line_view_projection = UniformLocation(gl.line_program, "u_view_projection");
  gl.line_viewport = UniformLocation(gl.line_program, "u_viewport");
  gl.line_width = UniformLocation(gl.line_program, "u_line_width");
  glUseProgram(gl.line_program);
  glUniform1i(UniformLocation(gl.line_program, "u_use_override"), 0);
  glUseProgram(0);
  CheckGl("uniforms");

  const Mesh cylinder = MakeCylinderMesh(20);
  const Mesh box = MakeBoxMesh();
  const Mesh sphere = MakeSphereMesh(10, 16);
  gl.cylinder_vbo = UploadMesh(cylinder);
  gl.box_vbo = UploadMesh(box);
  gl.sphere_vbo = UploadMesh(sphere);
  const auto n = [](const Mesh& m) { return static_cast<GLsizei>(m.positions.size()); };
  gl.world_cylinders = MakeInstancedBatch(gl.cylinder_vbo, n(cylinder));
  gl.world_boxes = MakeInstancedBatch(gl.box_vbo, n(box));
  gl.uav_boxes = MakeInstancedBatch(gl.box_vbo, n(box));
  gl.goal_spheres = MakeInstancedBatch(gl.sphere_vbo, n(sphere));
  gl.rotor_discs = MakeInstancedBatch(gl.cylinder_vbo, n(cylinder));
  gl.ellipsoids = MakeInstancedBatch(gl.sphere_vbo, n(sphere));
  gl.ground = MakeVertexBatch();
  gl.lines = MakeVertexBatch();
  gl.fov_ground = MakeVertexBatch();
  gl.frusta = MakeVertexBatch();

  // The static world, uploaded once.
  const WorldInstances instances = BuildWorldInstances(world_, options_.style);
  Upload(&gl.world_cylinders, instances.cylinders, GL_STATIC_DRAW);
  Upload(&gl.world_boxes, instances.boxes, GL_STATIC_DRAW);
  const Eigen::Vector2d lo = world_.bounds_min - Eigen::Vector2d::Constant(options_.ground_margin);
  const Eigen::Vector2d hi = world_.bounds_max + Eigen::Vector2d::Constant(options_.ground_margin);
  std::vector<ColouredVertex> ground;
  for (const auto& [x, y] : std::vector<std::pair<double, double>>{
           {lo.x(), lo.y()}, {hi.x(), lo.y()}, {hi.x(), hi.y()},
           {lo.x(), lo.y()}, {hi.x(), hi.y()}, {lo.x(), hi.y()}}) {
    ground.push_back(ColouredVertex{{static_cast<float>(x), static_cast<float>(y),
                                     static_cast<float>(world_.ground_z)},
                                    {0, 0, 0, 1}});
  }
  Upload(&gl.ground, ground);
  if (!options_.draw_ground) gl.ground.num_vertices = 0;

  // Framebuffers: multisampled colour + depth/stencil, resolved into single-sample colour.
  GLint max_samples = 0;
  glGetIntegerv(GL_MAX_SAMPLES, &max_samples);
  CheckGl("GL_MAX_SAMPLES");
  if (options_.samples > max_samples) {
    throw internal::GlSetupError("RenderOptions::samples = " + std::to_string(options_.samples) +
                                 " exceeds GL_MAX_SAMPLES = " + std::to_string(max_samples));
  }
  const GLsizei w = options_.width;
  const GLsizei h = options_.height;
  glGenRenderbuffers(1, &gl.msaa_colour);
  glBindRenderbuffer(GL_RENDERBUFFER, gl.msaa_colour);
  glRenderbufferStorageMultisample(GL_RENDERBUFFER, options_.samples, GL_RGBA8, w, h);
  glGenRenderbuffers(1, &gl.msaa_depth);
  glBindRenderbuffer(GL_RENDERBUFFER, gl.msaa_depth);
  glRenderbufferStorageMultisample(GL_RENDERBUFFER, options_.samples, GL_DEPTH24_STENCIL8, w, h);
  glGenFramebuffers(1, &gl.msaa_fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, gl.msaa_fbo);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, gl.msaa_colour);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_RENDERBUFFER,
                            gl.msaa_depth);
  CheckGl("multisampled framebuffer");
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
    throw internal::GlSetupError("multisampled framebuffer incomplete");
  }
  glGenRenderbuffers(1, &gl.resolve_colour);
  glBindRenderbuffer(GL_RENDERBUFFER, gl.resolve_colour);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, w, h);
  glGenFramebuffers(1, &gl.resolve_fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, gl.resolve_fbo);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                            gl.resolve_colour);
  CheckGl("resolve framebuffer");
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
    throw internal::GlSetupError("resolve framebuffer incomplete");
  }
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  CheckGl("Renderer setup");
}

Renderer::~Renderer() {
  if (gl_ != nullptr) gl_->context_current = context_ != nullptr && context_->TryMakeCurrent();
  gl_.reset();
}

std::string Renderer::description() const {
  return context_->platform() + " platform: " + context_->description() + ", " +
         std::to_string(options_.samples) + "x MSAA";
}

Image Renderer::Render(const SceneFrame& frame, const ViewSpec& view) {
  return RenderSideBySide(frame, {view});
}

void Renderer::DrawView(const FrameGeometry& geometry, const ViewCamera& camera, int x0,
                        int width) {
  Gl& gl = *gl_;
  const int height = options_.height;
  glViewport(x0, 0, width, height);
  glScissor(x0, 0, width, height);
  glEnable(GL_SCISSOR_TEST);
  glClearColor(static_cast<float>(options_.background.x()),
               static_cast<float>(options_.background.y()),
               static_cast<float>(options_.background.z()), 1.0f);
  glClearStencil(0);
  glStencilMask(0xFF);
  glDepthMask(GL_TRUE);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT | GL_STENCIL_BUFFER_BIT);
  CheckGl("clear");
  const Eigen::Matrix4d view_projection = camera.projection * camera.view;
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDisable(GL_BLEND);
  glDisable(GL_STENCIL_TEST);

  // Opaque: ground, world, UAVs, goal.
  if (gl.ground.num_vertices > 0) {
    glUseProgram(gl.ground_program);
    SetMatrix(gl.ground_view_projection, view_projection);
    glUniform3f(gl.ground_colour, static_cast<float>(options_.ground_colour.x()),
                static_cast<float>(options_.ground_colour.y()),
                static_cast<float>(options_.ground_colour.z()));
    glUniform3f(gl.grid_colour, static_cast<float>(options_.grid_colour.x()),
                static_cast<float>(options_.grid_colour.y()),
                static_cast<float>(options_.grid_colour.z()));
    glUniform1f(gl.grid_spacing, static_cast<float>(options_.grid_spacing));
    glBindVertexArray(gl.ground.vao);
    glDrawArrays(GL_TRIANGLES, 0, gl.ground.num_vertices);
    CheckGl("draw ground");
  }
  glUseProgram(gl.mesh_program);
  SetMatrix(gl.mesh_view_projection, view_projection);
  const Eigen::Vector3f light = Eigen::Vector3f(0.35f, 0.25f, 0.9f).normalized();
  glUniform3f(gl.mesh_light, light.x(), light.y(), light.z());
  DrawInstanced(gl.world_cylinders);
  DrawInstanced(gl.world_boxes);
  DrawInstanced(gl.uav_boxes);
  DrawInstanced(gl.goal_spheres);
  CheckGl("draw meshes");

  // Lines: planned trajectories, trails, frustum edges.
  if (!gl.line_strips.empty()) {
    glUseProgram(gl.line_program);
    SetMatrix(gl.line_view_projection, view_projection);
    glUniform2f(gl.line_viewport, static_cast<float>(width), static_cast<float>(height));
    glUniform1f(gl.line_width, static_cast<float>(options_.line_width_px));
    glBindVertexArray(gl.lines.vao);
    for (const LineStrip& strip : gl.line_strips) glDrawArrays(GL_LINE_STRIP, strip.first, strip.count);
    CheckGl("draw lines");
  }

  // Translucent: FOV ground triangles, counted in the stencil buffer; then the pixels covered by
  // two or more triangles once more in the overlap colour.
  glEnable(GL_BLEND);
  glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  glDepthMask(GL_FALSE);
  if (geometry.fov_ground.size() > 0) {
    glUseProgram(gl.flat_program);
    SetMatrix(gl.flat_view_projection, view_projection);
    glUniform1i(gl.flat_use_override, 0);
    glEnable(GL_STENCIL_TEST);
    glStencilFunc(GL_ALWAYS, 0, 0xFF);
    glStencilOp(GL_KEEP, GL_KEEP, GL_INCR);
    glBindVertexArray(gl.fov_ground.vao);
    glDrawArrays(GL_TRIANGLES, 0, gl.fov_ground.num_vertices);
    // Passes where 1 < stencil, i.e. covered >= 2 times; zeroes it so each pixel blends once.
    glStencilFunc(GL_LESS, 1, 0xFF);
    glStencilOp(GL_KEEP, GL_KEEP, GL_ZERO);
    glUniform1i(gl.flat_use_override, 1);
    glUniform4f(gl.flat_override_colour, static_cast<float>(options_.overlap_colour.x()),
                static_cast<float>(options_.overlap_colour.y()),
                static_cast<float>(options_.overlap_colour.z()),
                static_cast<float>(options_.overlap_alpha));
    glDrawArrays(GL_TRIANGLES, 0, gl.fov_ground.num_vertices);
    glUniform1i(gl.flat_use_override, 0);
    glDisable(GL_STENCIL_TEST);
    CheckGl("draw FOV ground triangles");
  }
  if (gl.frusta.num_vertices > 0) {
    glUseProgram(gl.flat_program);
    SetMatrix(gl.flat_view_projection, view_projection);
    glUniform1i(gl.flat_use_override, 0);
    glBindVertexArray(gl.frusta.vao);
    glDrawArrays(GL_TRIANGLES, 0, gl.frusta.num_vertices);
    CheckGl("draw frusta");
  }
  glUseProgram(gl.mesh_program);
  DrawInstanced(gl.rotor_discs);
  DrawInstanced(gl.ellipsoids);
  CheckGl("draw translucent meshes");
  glDepthMask(GL_TRUE);
  glDisable(GL_BLEND);
  glDisable(GL_SCISSOR_TEST);
  glBindVertexArray(0);
  glUseProgram(0);
}

Image Renderer::RenderSideBySide(const SceneFrame& frame, const std::vector<ViewSpec>& views) {
  CANOPY_REQUIRE(!views.empty(), "views is empty");
  for (const ViewSpec& v : views) v.Validate();
  const int n = static_cast<int>(views.size());
  CANOPY_REQUIRE(options_.width >= n, "width " << options_.width << " < " << n << " views");
  context_->MakeCurrent();
  Gl& gl = *gl_;
  const FrameGeometry geometry = BuildFrameGeometry(frame, world_.ground_z, options_.style);
  Upload(&gl.uav_boxes, geometry.boxes, GL_STREAM_DRAW);
  Upload(&gl.goal_spheres, geometry.spheres, GL_STREAM_DRAW);
  Upload(&gl.rotor_discs, geometry.rotor_discs, GL_STREAM_DRAW);
  Upload(&gl.ellipsoids, geometry.ellipsoids, GL_STREAM_DRAW);
  Upload(&gl.lines, geometry.line_vertices);
  gl.line_strips = geometry.line_strips;
  Upload(&gl.fov_ground, geometry.fov_ground);
  Upload(&gl.frusta, geometry.frusta);

  glBindFramebuffer(GL_FRAMEBUFFER, gl.msaa_fbo);
  CheckGl("bind framebuffer");
  for (int i = 0; i < n; ++i) {
    const int x0 = i * options_.width / n;
    const int x1 = (i + 1) * options_.width / n;
    const ViewCamera camera = ComputeViewCamera(views[i], world_, frame, x1 - x0, options_.height);
    DrawView(geometry, camera, x0, x1 - x0);
  }
  // Resolve the samples, then read back (GL rows run bottom-up; Image rows top-down).
  glBindFramebuffer(GL_READ_FRAMEBUFFER, gl.msaa_fbo);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, gl.resolve_fbo);
  glBlitFramebuffer(0, 0, options_.width, options_.height, 0, 0, options_.width, options_.height,
                    GL_COLOR_BUFFER_BIT, GL_NEAREST);
  CheckGl("resolve");
  glBindFramebuffer(GL_READ_FRAMEBUFFER, gl.resolve_fbo);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  Image flipped = Image::Blank(options_.width, options_.height);
  glReadPixels(0, 0, options_.width, options_.height, GL_RGB, GL_UNSIGNED_BYTE,
               flipped.rgb.data());
  CheckGl("glReadPixels");
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  Image image = Image::Blank(options_.width, options_.height);
  const size_t row = static_cast<size_t>(options_.width) * 3;
  for (int y = 0; y < options_.height; ++y) {
    std::memcpy(image.rgb.data() + row * y, flipped.rgb.data() + row * (options_.height - 1 - y),
                row);
  }
  return image;
}

}  // namespace canopy::render

#include "render/renderer.h"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/glcorearb.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "common/check.h"
#include "render/gl_util.h"
#include "render/mesh.h"

namespace canopy::render {

using internal::CheckGl;

namespace {

// An indexed mesh drawn with per-instance model matrix (attributes 2-5), normal matrix (6-8)
// and colour (9).
struct InstancedBatch {
  GLuint vao = 0;
  GLuint instance_vbo = 0;
  GLsizei num_indices = 0;
  GLsizei num_instances = 0;
};

// Vertex and index buffers of a mesh.
struct MeshBuffers {
  GLuint vbo = 0;
  GLuint ebo = 0;
  GLsizei num_indices = 0;
};

// Coloured vertices (position at 0, colour at 1) for lines and flat triangles.
struct VertexBatch {
  GLuint vao = 0;
  GLuint vbo = 0;
  GLsizei num_vertices = 0;
};

InstancedBatch MakeInstancedBatch(const MeshBuffers& mesh) {
  InstancedBatch batch;
  batch.num_indices = mesh.num_indices;
  glGenVertexArrays(1, &batch.vao);
  glGenBuffers(1, &batch.instance_vbo);
  glBindVertexArray(batch.vao);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, mesh.ebo);
  glBindBuffer(GL_ARRAY_BUFFER, mesh.vbo);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float),
                        reinterpret_cast<void*>(3 * sizeof(float)));
  glBindBuffer(GL_ARRAY_BUFFER, batch.instance_vbo);
  // (location, components, offset in floats): 4 model columns, 3 normal columns, colour.
  const int layout[8][3] = {{2, 4, 0},  {3, 4, 4},  {4, 4, 8},  {5, 4, 12},
                            {6, 3, 16}, {7, 3, 19}, {8, 3, 22}, {9, 4, 25}};
  for (const auto& [location, components, offset] : layout) {
    glEnableVertexAttribArray(location);
    glVertexAttribPointer(location, components, GL_FLOAT, GL_FALSE, sizeof(MeshInstance),
                          reinterpret_cast<void*>(offset * sizeof(float)));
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

MeshBuffers UploadMesh(const Mesh& mesh) {
  std::vector<float> data;
  data.reserve(mesh.positions.size() * 6);
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    data.insert(data.end(), mesh.positions[i].data(), mesh.positions[i].data() + 3);
    data.insert(data.end(), mesh.normals[i].data(), mesh.normals[i].data() + 3);
  }
  MeshBuffers buffers;
  glGenBuffers(1, &buffers.vbo);
  glBindBuffer(GL_ARRAY_BUFFER, buffers.vbo);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(data.size() * sizeof(float)), data.data(),
               GL_STATIC_DRAW);
  glGenBuffers(1, &buffers.ebo);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, buffers.ebo);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER,
               static_cast<GLsizeiptr>(mesh.indices.size() * sizeof(std::uint32_t)),
               mesh.indices.data(), GL_STATIC_DRAW);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, 0);
  buffers.num_indices = static_cast<GLsizei>(mesh.indices.size());
  CheckGl("UploadMesh");
  return buffers;
}

void DrawInstanced(const InstancedBatch& batch) {
  if (batch.num_instances == 0) return;
  glBindVertexArray(batch.vao);
  glDrawElementsInstanced(GL_TRIANGLES, batch.num_indices, GL_UNSIGNED_INT, nullptr,
                          batch.num_instances);
}

// Squared xy distance from `eye_W` to the instance's origin; orthographic views sort by height.
float SortKey(const MeshInstance& instance, const Eigen::Vector3d& eye_W, bool orthographic) {
  if (orthographic) return -instance.model[14] - instance.model[10];  // Higher tops first.
  const float dx = instance.model[12] - static_cast<float>(eye_W.x());
  const float dy = instance.model[13] - static_cast<float>(eye_W.y());
  return dx * dx + dy * dy;
}

void SetMatrix(GLint location, const Eigen::Matrix4d& m) {
  const Eigen::Matrix4f f = m.cast<float>();
  glUniformMatrix4fv(location, 1, GL_FALSE, f.data());  // Eigen is column-major, as GL.
}

// Sides of the unit cylinder of the rotor discs; stacks and slices of the unit sphere of the
// goal and the covariance ellipsoids.
constexpr int kCylinderSegments = 16;
constexpr int kSphereStacks = 10;
constexpr int kSphereSlices = 16;
// Samples of a renderbuffer that is not multisampled (MakeRenderbuffer).
constexpr GLsizei kSingleSample = 0;
// Every bit of the 8-bit stencil buffer, for its mask and its comparisons.
constexpr GLuint kAllStencilBits = 0xFF;
// Towards the light that shades the meshes, W (normalised where used).
constexpr float kLightTowards_W[3] = {0.35f, 0.25f, 0.9f};

// Two triangles covering the rectangle [lo, hi] (W xy, m) at height z. Their vertex colour is
// unused: the ground shader colours them.
std::vector<ColouredVertex> GroundVertices(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi,
                                           double z) {
  std::vector<ColouredVertex> ground;
  for (const auto& [x, y] : std::vector<std::pair<double, double>>{{lo.x(), lo.y()},
                                                                   {hi.x(), lo.y()},
                                                                   {hi.x(), hi.y()},
                                                                   {lo.x(), lo.y()},
                                                                   {hi.x(), hi.y()},
                                                                   {lo.x(), hi.y()}}) {
    ground.push_back(ColouredVertex{
        {static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)}, {0, 0, 0, 1}});
  }
  return ground;
}

// A new renderbuffer (left bound) of `format`, width x height, multisampled unless samples is
// kSingleSample.
GLuint MakeRenderbuffer(GLenum format, GLsizei samples, GLsizei width, GLsizei height) {
  GLuint renderbuffer = 0;
  glGenRenderbuffers(1, &renderbuffer);
  glBindRenderbuffer(GL_RENDERBUFFER, renderbuffer);
  if (samples == kSingleSample) {
    glRenderbufferStorage(GL_RENDERBUFFER, format, width, height);
  } else {
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, format, width, height);
  }
  return renderbuffer;
}

// A new framebuffer (left bound) with each (attachment, renderbuffer) pair attached.
GLuint MakeFramebuffer(std::initializer_list<std::pair<GLenum, GLuint>> attachments) {
  GLuint framebuffer = 0;
  glGenFramebuffers(1, &framebuffer);
  glBindFramebuffer(GL_FRAMEBUFFER, framebuffer);
  for (const auto& [attachment, renderbuffer] : attachments) {
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, attachment, GL_RENDERBUFFER, renderbuffer);
  }
  return framebuffer;
}

// Throws GlSetupError(`what`) unless the bound framebuffer is complete.
void RequireCompleteFramebuffer(const char* what) {
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
    throw internal::GlSetupError(what);
  }
}

}  // namespace

struct Renderer::Gl {
  GLuint mesh_program = 0, ground_program = 0, flat_program = 0, line_program = 0;
  GLint mesh_view_projection = -1, mesh_light = -1;
  GLint ground_view_projection = -1, ground_colour = -1, grid_colour = -1, grid_spacing = -1;
  GLint flat_view_projection = -1, flat_use_override = -1, flat_override_colour = -1;
  GLint line_view_projection = -1, line_viewport = -1, line_width = -1;
  MeshBuffers trunk, cylinder, box, sphere;
  InstancedBatch world_cylinders, world_boxes, uav_boxes, goal_spheres, rotor_discs, ellipsoids;
  VertexBatch ground, lines, fov_ground, frusta;
  std::vector<LineStrip> line_strips;
  // Trunks as uploaded, kept to re-order them front to back per view: a software rasteriser
  // rejects hidden fragments early only when the nearer ones were drawn first.
  std::vector<MeshInstance> trunks;
  std::vector<MeshInstance> trunks_sorted;
  std::vector<std::uint8_t> readback;  // RGBA rows, bottom-up.
  GLuint msaa_fbo = 0, msaa_colour = 0, msaa_depth = 0, resolve_fbo = 0, resolve_colour = 0;
  bool context_current = true;  // False when the context could not be made current at teardown.

  // The constructor's steps (the context current; a GL object is stored here as soon as it is
  // made, so that the destructor deletes it when a later step throws).
  void CompilePrograms();
  void MakeBatches(const RenderOptions& options);
  void UploadWorld(const world_gen::WorldDescription& world, const RenderOptions& options);
  void MakeFramebuffers(const RenderOptions& options);
  // DrawView's steps, in its order.
  void DrawOpaqueMeshes(const ViewCamera& camera, const Eigen::Matrix4d& view_projection);
  void DrawGround(const RenderOptions& options, const Eigen::Matrix4d& view_projection);
  void DrawLines(const RenderOptions& options, const Eigen::Matrix4d& view_projection, int width);
  void DrawFovGround(const RenderOptions& options, const Eigen::Matrix4d& view_projection);
  void DrawFrusta(const Eigen::Matrix4d& view_projection);
  void DrawTranslucentMeshes();

  ~Gl() {
    if (!context_current) return;  // The objects die with the context.
    // The context is current (Renderer's destructor makes it so); deleting 0 is a no-op.
    for (GLuint p : {mesh_program, ground_program, flat_program, line_program}) {
      glDeleteProgram(p);
    }
    const GLuint buffers[] = {trunk.vbo,
                              trunk.ebo,
                              cylinder.vbo,
                              cylinder.ebo,
                              box.vbo,
                              box.ebo,
                              sphere.vbo,
                              sphere.ebo,
                              world_cylinders.instance_vbo,
                              world_boxes.instance_vbo,
                              uav_boxes.instance_vbo,
                              goal_spheres.instance_vbo,
                              rotor_discs.instance_vbo,
                              ellipsoids.instance_vbo,
                              ground.vbo,
                              lines.vbo,
                              fov_ground.vbo,
                              frusta.vbo};
    glDeleteBuffers(static_cast<GLsizei>(std::size(buffers)), buffers);
    const GLuint arrays[] = {world_cylinders.vao, world_boxes.vao, uav_boxes.vao, goal_spheres.vao,
                             rotor_discs.vao,     ellipsoids.vao,  ground.vao,    lines.vao,
                             fov_ground.vao,      frusta.vao};
    glDeleteVertexArrays(static_cast<GLsizei>(std::size(arrays)), arrays);
    const GLuint framebuffers[] = {msaa_fbo, resolve_fbo};
    glDeleteFramebuffers(2, framebuffers);
    const GLuint renderbuffers[] = {msaa_colour, msaa_depth, resolve_colour};
    glDeleteRenderbuffers(3, renderbuffers);
  }
};

// Re-uploads the trunks inside the view frustum, nearest first (stable, so equal keys keep the
// world's order). Culling saves vertex work; the order lets hidden fragments fail early.
void Renderer::PrepareTrunks(const ViewCamera& camera, Gl* gl) {
  gl->trunks_sorted.clear();
  const Eigen::Matrix4d view_projection = camera.projection * camera.view;
  // Frustum planes (Gribb-Hartmann): a point p is inside when (row3 +- row_i) . p >= 0.
  Eigen::Matrix<double, 6, 4> planes;
  for (int i = 0; i < 3; ++i) {
    planes.row(2 * i) = view_projection.row(3) + view_projection.row(i);
    planes.row(2 * i + 1) = view_projection.row(3) - view_projection.row(i);
  }
  for (const MeshInstance& trunk : gl->trunks) {
    // Bounding sphere of the scaled unit cylinder (radius |column 0|, height |column 2|).
    const Eigen::Vector3d radial(trunk.model[0], trunk.model[1], trunk.model[2]);
    const Eigen::Vector3d axis(trunk.model[8], trunk.model[9], trunk.model[10]);
    const Eigen::Vector3d base(trunk.model[12], trunk.model[13], trunk.model[14]);
    const Eigen::Vector4d centre = (base + 0.5 * axis).homogeneous();
    const double radius = std::hypot(radial.norm(), 0.5 * axis.norm());
    bool inside = true;
    for (int k = 0; k < 6 && inside; ++k) {
      inside = planes.row(k).dot(centre) >= -radius * planes.row(k).head<3>().norm();
    }
    if (inside) gl->trunks_sorted.push_back(trunk);
  }
  std::stable_sort(gl->trunks_sorted.begin(), gl->trunks_sorted.end(),
                   [&](const MeshInstance& a, const MeshInstance& b) {
                     return SortKey(a, camera.eye_W, camera.orthographic) <
                            SortKey(b, camera.eye_W, camera.orthographic);
                   });
  gl->world_cylinders.num_instances = static_cast<GLsizei>(gl->trunks_sorted.size());
  if (gl->trunks_sorted.empty()) return;
  glBindBuffer(GL_ARRAY_BUFFER, gl->world_cylinders.instance_vbo);
  glBufferSubData(GL_ARRAY_BUFFER, 0,
                  static_cast<GLsizeiptr>(gl->trunks_sorted.size() * sizeof(MeshInstance)),
                  gl->trunks_sorted.data());
  CheckGl("prepare trunks");
}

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
  gl_->CompilePrograms();
  gl_->MakeBatches(options_);
  gl_->UploadWorld(world_, options_);
  gl_->MakeFramebuffers(options_);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  CheckGl("Renderer setup");
}

void Renderer::Gl::CompilePrograms() {
  mesh_program = internal::CompileProgram("mesh", internal::kMeshVertexShader, nullptr,
                                          internal::kMeshFragmentShader);
  ground_program = internal::CompileProgram("ground", internal::kGroundVertexShader, nullptr,
                                            internal::kGroundFragmentShader);
  flat_program = internal::CompileProgram("flat", internal::kFlatVertexShader, nullptr,
                                          internal::kFlatFragmentShader);
  line_program =
      internal::CompileProgram("line", internal::kLineVertexShader, internal::kLineGeometryShader,
                               internal::kFlatFragmentShader);
  using internal::UniformLocation;
  mesh_view_projection = UniformLocation(mesh_program, "u_view_projection");
  mesh_light = UniformLocation(mesh_program, "u_light_direction");
  ground_view_projection = UniformLocation(ground_program, "u_view_projection");
  ground_colour = UniformLocation(ground_program, "u_ground_colour");
  grid_colour = UniformLocation(ground_program, "u_grid_colour");
  grid_spacing = UniformLocation(ground_program, "u_grid_spacing");
  flat_view_projection = UniformLocation(flat_program, "u_view_projection");
  flat_use_override = UniformLocation(flat_program, "u_use_override");
  flat_override_colour = UniformLocation(flat_program, "u_override_colour");
  line_view_projection = UniformLocation(line_program, "u_view_projection");
  line_viewport = UniformLocation(line_program, "u_viewport");
  line_width = UniformLocation(line_program, "u_line_width");
  glUseProgram(line_program);
  glUniform1i(UniformLocation(line_program, "u_use_override"), 0);
  glUseProgram(0);
  CheckGl("uniforms");
}

void Renderer::Gl::MakeBatches(const RenderOptions& options) {
  // Trunks stand on the ground: no bottom cap. Vertex count matters more than pixels on llvmpipe.
  trunk = UploadMesh(MakeCylinderMesh(options.trunk_segments, /*bottom_cap=*/false));
  cylinder = UploadMesh(MakeCylinderMesh(kCylinderSegments));
  box = UploadMesh(MakeBoxMesh());
  sphere = UploadMesh(MakeSphereMesh(kSphereStacks, kSphereSlices));
  world_cylinders = MakeInstancedBatch(trunk);
  world_boxes = MakeInstancedBatch(box);
  uav_boxes = MakeInstancedBatch(box);
  goal_spheres = MakeInstancedBatch(sphere);
  rotor_discs = MakeInstancedBatch(cylinder);
  ellipsoids = MakeInstancedBatch(sphere);
  ground = MakeVertexBatch();
  lines = MakeVertexBatch();
  fov_ground = MakeVertexBatch();
  frusta = MakeVertexBatch();
}

// The static world, uploaded once.
void Renderer::Gl::UploadWorld(const world_gen::WorldDescription& world,
                               const RenderOptions& options) {
  const WorldInstances instances = BuildWorldInstances(world, options.style);
  trunks = instances.cylinders;
  Upload(&world_cylinders, instances.cylinders, GL_DYNAMIC_DRAW);
  Upload(&world_boxes, instances.boxes, GL_STATIC_DRAW);
  const Eigen::Vector2d margin = Eigen::Vector2d::Constant(options.ground_margin);
  Upload(&ground,
         GroundVertices(world.bounds_min - margin, world.bounds_max + margin, world.ground_z));
  if (!options.draw_ground) ground.num_vertices = 0;
}

// Multisampled colour + depth/stencil, resolved into single-sample colour.
void Renderer::Gl::MakeFramebuffers(const RenderOptions& options) {
  GLint max_samples = 0;
  glGetIntegerv(GL_MAX_SAMPLES, &max_samples);
  CheckGl("GL_MAX_SAMPLES");
  if (options.samples > max_samples) {
    throw internal::GlSetupError("RenderOptions::samples = " + std::to_string(options.samples) +
                                 " exceeds GL_MAX_SAMPLES = " + std::to_string(max_samples));
  }
  const GLsizei w = options.width;
  const GLsizei h = options.height;
  msaa_colour = MakeRenderbuffer(GL_RGBA8, options.samples, w, h);
  msaa_depth = MakeRenderbuffer(GL_DEPTH24_STENCIL8, options.samples, w, h);
  msaa_fbo = MakeFramebuffer(
      {{GL_COLOR_ATTACHMENT0, msaa_colour}, {GL_DEPTH_STENCIL_ATTACHMENT, msaa_depth}});
  CheckGl("multisampled framebuffer");
  RequireCompleteFramebuffer("multisampled framebuffer incomplete");
  resolve_colour = MakeRenderbuffer(GL_RGBA8, kSingleSample, w, h);
  resolve_fbo = MakeFramebuffer({{GL_COLOR_ATTACHMENT0, resolve_colour}});
  CheckGl("resolve framebuffer");
  RequireCompleteFramebuffer("resolve framebuffer incomplete");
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
  glStencilMask(kAllStencilBits);
  glDepthMask(GL_TRUE);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT | GL_STENCIL_BUFFER_BIT);
  CheckGl("clear");
  const Eigen::Matrix4d view_projection = camera.projection * camera.view;
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDisable(GL_BLEND);
  glDisable(GL_STENCIL_TEST);
  gl.DrawOpaqueMeshes(camera, view_projection);
  // The ground after the meshes: its fragments behind trunks then fail the early depth test.
  if (gl.ground.num_vertices > 0) gl.DrawGround(options_, view_projection);
  if (!gl.line_strips.empty()) gl.DrawLines(options_, view_projection, width);
  // Translucent geometry last, blended and without depth writes.
  glEnable(GL_BLEND);
  glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  glDepthMask(GL_FALSE);
  if (geometry.fov_ground.size() > 0) gl.DrawFovGround(options_, view_projection);
  if (gl.frusta.num_vertices > 0) gl.DrawFrusta(view_projection);
  gl.DrawTranslucentMeshes();
  glDepthMask(GL_TRUE);
  glDisable(GL_BLEND);
  glDisable(GL_SCISSOR_TEST);
  glBindVertexArray(0);
  glUseProgram(0);
}

// Opaque meshes (world, UAVs, goal), nearest trunks first. They are closed with outward
// counter-clockwise faces: the back faces are culled.
void Renderer::Gl::DrawOpaqueMeshes(const ViewCamera& camera,
                                    const Eigen::Matrix4d& view_projection) {
  glUseProgram(mesh_program);
  SetMatrix(mesh_view_projection, view_projection);
  const Eigen::Vector3f light =
      Eigen::Vector3f(kLightTowards_W[0], kLightTowards_W[1], kLightTowards_W[2]).normalized();
  glUniform3f(mesh_light, light.x(), light.y(), light.z());
  glEnable(GL_CULL_FACE);
  glCullFace(GL_BACK);
  PrepareTrunks(camera, this);
  DrawInstanced(world_cylinders);
  DrawInstanced(world_boxes);
  DrawInstanced(uav_boxes);
  DrawInstanced(goal_spheres);
  glDisable(GL_CULL_FACE);
  CheckGl("draw meshes");
}

void Renderer::Gl::DrawGround(const RenderOptions& options,
                              const Eigen::Matrix4d& view_projection) {
  glUseProgram(ground_program);
  SetMatrix(ground_view_projection, view_projection);
  glUniform3f(ground_colour, static_cast<float>(options.ground_colour.x()),
              static_cast<float>(options.ground_colour.y()),
              static_cast<float>(options.ground_colour.z()));
  glUniform3f(grid_colour, static_cast<float>(options.grid_colour.x()),
              static_cast<float>(options.grid_colour.y()),
              static_cast<float>(options.grid_colour.z()));
  glUniform1f(grid_spacing, static_cast<float>(options.grid_spacing));
  glBindVertexArray(ground.vao);
  glDrawArrays(GL_TRIANGLES, 0, ground.num_vertices);
  CheckGl("draw ground");
}

// Planned trajectories, trails, frustum edges, in a view `width` pixels wide.
void Renderer::Gl::DrawLines(const RenderOptions& options, const Eigen::Matrix4d& view_projection,
                             int width) {
  glUseProgram(line_program);
  SetMatrix(line_view_projection, view_projection);
  glUniform2f(line_viewport, static_cast<float>(width), static_cast<float>(options.height));
  glUniform1f(line_width, static_cast<float>(options.line_width_px));
  glBindVertexArray(lines.vao);
  for (const LineStrip& strip : line_strips) glDrawArrays(GL_LINE_STRIP, strip.first, strip.count);
  CheckGl("draw lines");
}

// Translucent FOV ground triangles, counted in the stencil buffer; then the pixels covered by
// two or more triangles once more in the overlap colour.
void Renderer::Gl::DrawFovGround(const RenderOptions& options,
                                 const Eigen::Matrix4d& view_projection) {
  glUseProgram(flat_program);
  SetMatrix(flat_view_projection, view_projection);
  glUniform1i(flat_use_override, 0);
  glEnable(GL_STENCIL_TEST);
  glStencilFunc(GL_ALWAYS, 0, kAllStencilBits);
  glStencilOp(GL_KEEP, GL_KEEP, GL_INCR);
  glBindVertexArray(fov_ground.vao);
  glDrawArrays(GL_TRIANGLES, 0, fov_ground.num_vertices);
  // Passes where 1 < stencil, i.e. covered >= 2 times; zeroes it so each pixel blends once.
  glStencilFunc(GL_LESS, 1, kAllStencilBits);
  glStencilOp(GL_KEEP, GL_KEEP, GL_ZERO);
  glUniform1i(flat_use_override, 1);
  glUniform4f(flat_override_colour, static_cast<float>(options.overlap_colour.x()),
              static_cast<float>(options.overlap_colour.y()),
              static_cast<float>(options.overlap_colour.z()),
              static_cast<float>(options.overlap_alpha));
  glDrawArrays(GL_TRIANGLES, 0, fov_ground.num_vertices);
  glUniform1i(flat_use_override, 0);
  glDisable(GL_STENCIL_TEST);
  CheckGl("draw FOV ground triangles");
}

void Renderer::Gl::DrawFrusta(const Eigen::Matrix4d& view_projection) {
  glUseProgram(flat_program);
  SetMatrix(flat_view_projection, view_projection);
  glUniform1i(flat_use_override, 0);
  glBindVertexArray(frusta.vao);
  glDrawArrays(GL_TRIANGLES, 0, frusta.num_vertices);
  CheckGl("draw frusta");
}

// Rotor discs and covariance ellipsoids, back faces culled (with the mesh program's uniforms of
// DrawOpaqueMeshes).
void Renderer::Gl::DrawTranslucentMeshes() {
  glUseProgram(mesh_program);
  glEnable(GL_CULL_FACE);
  DrawInstanced(rotor_discs);
  DrawInstanced(ellipsoids);
  glDisable(GL_CULL_FACE);
  CheckGl("draw translucent meshes");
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
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  // RGBA is the framebuffer's own layout (a plain copy in software drivers); RGB is packed here.
  std::vector<std::uint8_t>& rgba = gl.readback;
  rgba.resize(static_cast<size_t>(options_.width) * options_.height * 4);
  glReadPixels(0, 0, options_.width, options_.height, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
  CheckGl("glReadPixels");
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  Image image = Image::Blank(options_.width, options_.height);
  for (int y = 0; y < options_.height; ++y) {
    const std::uint8_t* src =
        rgba.data() + static_cast<size_t>(options_.height - 1 - y) * options_.width * 4;
    std::uint8_t* dst = image.rgb.data() + static_cast<size_t>(y) * options_.width * 3;
    for (int x = 0; x < options_.width; ++x) {
      dst[3 * x] = src[4 * x];
      dst[3 * x + 1] = src[4 * x + 1];
      dst[3 * x + 2] = src[4 * x + 2];
    }
  }
  return image;
}

}  // namespace canopy::render

#include "pruning_sim/renderer.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>

#include <epoxy/egl.h>
#include <epoxy/gl.h>

namespace pruning_sim {
namespace {

// The vertex inputs and the wind sway, shared by the camera's and the sun's (shadow) pass.
const char* kSwayedVertex = R"(#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec2 a_uv;
layout(location = 3) in vec3 a_color;
layout(location = 4) in float a_tex_mix;
layout(location = 5) in vec4 a_sway1;
layout(location = 6) in vec4 a_sway2;
uniform mat4 u_model;
uniform vec3 u_wind;  // amplitude [m], sin(w t), cos(w t)
vec4 SwayedWorld() {
  // sin(w t + phase) = sin(w t) cos(phase) + cos(w t) sin(phase)
  float s1 = u_wind.y * cos(a_sway1.w) + u_wind.z * sin(a_sway1.w);
  float s2 = u_wind.y * cos(a_sway2.w) + u_wind.z * sin(a_sway2.w);
  vec3 p = a_position + u_wind.x * (a_sway1.xyz * s1 + a_sway2.xyz * s2);
  return u_model * vec4(p, 1.0);
}
)";

const char* kVertexMain = R"(
uniform mat4 u_projection;
uniform mat4 u_view;
out vec3 v_normal;
out vec3 v_world;
out vec2 v_uv;
out vec3 v_color;
out float v_tex_mix;
out float v_z;
void main() {
  vec4 world = SwayedWorld();
  vec4 camera = u_view * world;
  v_z = camera.z;
  v_world = world.xyz;
  v_normal = mat3(u_model) * a_normal;
  v_uv = a_uv;
  v_color = a_color;
  v_tex_mix = a_tex_mix;
  gl_Position = u_projection * camera;
}
)";

// Without PLAIN the albedo is the vertex colour times the bark texture (by tex_mix); with it,
// the vertex colour alone (meshes whose tex_mix is 0 everywhere: no texture lookups).
const char* kFragmentShader = R"(
in vec3 v_normal;
in vec3 v_world;
in vec2 v_uv;
in vec3 v_color;
in float v_tex_mix;
in float v_z;
uniform sampler2D u_bark;
uniform vec3 u_sun;
uniform float u_sun_strength;
uniform float u_exposure;
uniform vec3 u_camera_position;
uniform bool u_shadows;
uniform sampler2DShadow u_shadow_map;
uniform mat4 u_shadow_matrix;  // world -> shadow map texture coordinates and depth
uniform float u_shadow_texel;  // [m]
layout(location = 0) out vec4 o_color;
layout(location = 1) out float o_depth;
// 1 in the sun, 0 in the sun's shadow: the bilinear depth comparison of the four texels around
// the point (hardware PCF), looked up a texel and a half off the surface along its normal so
// that a surface does not shadow itself.
float Lit(vec3 n) {
  vec4 s = u_shadow_matrix * vec4(v_world + 1.5 * u_shadow_texel * n, 1.0);
  if (any(lessThan(s.xyz, vec3(0.0))) || any(greaterThan(s.xyz, vec3(1.0)))) return 1.0;
  return texture(u_shadow_map, s.xyz);
}
void main() {
  vec3 n = normalize(v_normal);
  if (dot(n, u_camera_position - v_world) < 0.0) n = -n;  // two-sided lighting
  float diffuse = max(dot(n, u_sun), 0.0);
  if (u_shadows && diffuse > 0.0) diffuse *= Lit(n);
  float sky = 0.5 + 0.5 * n.z;
#ifdef PLAIN
  vec3 albedo = v_color;
#else
  vec3 tex = texture(u_bark, v_uv).rgb;
  vec3 albedo = v_color * mix(vec3(1.0), 1.6 * tex, v_tex_mix);
#endif
  // With sun_strength 1, lit 1 and exposure 1 every product below is exact: the flat light's
  // images stay bit for bit what they were before light had parameters.
  vec3 c = albedo * (0.30 + 0.55 * (u_sun_strength * diffuse) + 0.25 * sky);
  o_color = vec4(clamp(c * u_exposure, 0.0, 1.0), 1.0);
  o_depth = v_z;
}
)";

// The sun's pass writes depth only.
const char* kShadowVertexMain = R"(
uniform mat4 u_shadow_clip;  // world -> the sun's clip space
void main() { gl_Position = u_shadow_clip * SwayedWorld(); }
)";
const char* kShadowFragmentShader = R"(#version 330 core
void main() {}
)";

// Half the depth range of the sun's view, on both sides of the shadow square's centre [m]:
// a 3 m tree 40 m away still shadows the square when the sun stands 4 degrees up.
constexpr double kShadowDepthRange = 40.0;

GLuint Compile(GLenum type, std::vector<const char*> sources) {
  GLuint shader = glCreateShader(type);
  glShaderSource(shader, static_cast<GLsizei>(sources.size()), sources.data(), nullptr);
  glCompileShader(shader);
  GLint ok = 0;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetShaderInfoLog(shader, sizeof(log), nullptr, log);
    throw std::runtime_error(std::string("Renderer: shader compile failed: ") + log);
  }
  return shader;
}

// Tileable value noise on a periodic lattice.
class PeriodicNoise {
 public:
  PeriodicNoise(int period, uint32_t seed) : period_(period), values_(period * period) {
    uint64_t x = seed * 0x9E3779B97F4A7C15ULL + 1;
    for (float& v : values_) {
      x ^= x << 13;
      x ^= x >> 7;
      x ^= x << 17;
      v = static_cast<float>(x >> 40) / static_cast<float>(1 << 24);
    }
  }
  float At(double x, double y) const {  // x, y in [0, 1): one period
    const double fx = x * period_, fy = y * period_;
    const int ix = static_cast<int>(std::floor(fx)), iy = static_cast<int>(std::floor(fy));
    const double tx = fx - ix, ty = fy - iy;
    const double sx = tx * tx * (3 - 2 * tx), sy = ty * ty * (3 - 2 * ty);
    auto v = [&](int i, int j) { return values_[Wrap(j) * period_ + Wrap(i)]; };
    const double a = v(ix, iy) + sx * (v(ix + 1, iy) - v(ix, iy));
    const double b = v(ix, iy + 1) + sx * (v(ix + 1, iy + 1) - v(ix, iy + 1));
    return static_cast<float>(a + sy * (b - a));
  }

 private:
  int Wrap(int i) const { return ((i % period_) + period_) % period_; }
  int period_;
  std::vector<float> values_;
};

}  // namespace

std::vector<uint8_t> MakeBarkTexture(int size, uint32_t seed) {
  // Multi-octave noise (periods 4..128 per tile) plus longitudinal fissures and lenticels:
  // high-frequency, non-repetitive detail a point tracker can lock onto.
  std::vector<PeriodicNoise> octaves;
  const int periods[] = {4, 8, 16, 32, 64, 128};
  for (int i = 0; i < 6; ++i) octaves.emplace_back(periods[i], seed * 31u + i);
  PeriodicNoise warp(8, seed * 31u + 99);
  PeriodicNoise spots(96, seed * 31u + 7);
  std::vector<uint8_t> rgba(static_cast<size_t>(size) * size * 4);
  for (int j = 0; j < size; ++j) {
    for (int i = 0; i < size; ++i) {
      const double x = (i + 0.5) / size, y = (j + 0.5) / size;
      // Octave weights peak at periods 32-64 per tile (9-5 mm on the 0.3 m wood tile).
      const double weights[] = {0.35, 0.5, 0.8, 1.0, 0.9, 0.6};
      double n = 0.0, norm = 0.0;
      for (size_t k = 0; k < octaves.size(); ++k) {
        n += weights[k] * octaves[k].At(x, y);
        norm += weights[k];
      }
      n /= norm;
      // Fissures run along the branch (texture v): dark lines at about 10 per tile around.
      const double fissure_phase = x * 16.0 + 2.0 * warp.At(x, y);
      const double fissure = std::pow(std::abs(std::sin(M_PI * fissure_phase)), 0.35);
      // Fissures are kept faint: strong lines along the branch leave a tracker no grip along it.
      double lum = (0.5 + 2.2 * (n - 0.5)) * (0.75 + 0.25 * fissure);
      const double s = spots.At(x, y);
      if (s > 0.86) lum += 0.35 * (s - 0.86) / 0.14;  // lenticels: small light dots
      lum = std::min(1.0, std::max(0.0, lum));
      const double warm = octaves[1].At(y, x);
      uint8_t* p = &rgba[(static_cast<size_t>(j) * size + i) * 4];
      p[0] = static_cast<uint8_t>(255.0 * std::min(1.0, lum * (0.95 + 0.15 * warm)));
      p[1] = static_cast<uint8_t>(255.0 * std::min(1.0, lum * 0.92));
      p[2] = static_cast<uint8_t>(255.0 * std::min(1.0, lum * (0.85 - 0.1 * warm)));
      p[3] = 255;
    }
  }
  return rgba;
}

Eigen::Matrix4d ProjectionMatrix(const CameraIntrinsics& c, double n, double f) {
  // Window x = u + 0.5 (GL pixel i spans [i, i + 1), its centre is u = i); window row = v, so
  // GL's bottom row (read first by glReadPixels) is image row 0.
  Eigen::Matrix4d p = Eigen::Matrix4d::Zero();
  p(0, 0) = 2.0 * c.fx / c.width;
  p(0, 2) = 2.0 * (c.cx + 0.5) / c.width - 1.0;
  p(1, 1) = 2.0 * c.fy / c.height;
  p(1, 2) = 2.0 * (c.cy + 0.5) / c.height - 1.0;
  p(2, 2) = (f + n) / (f - n);
  p(2, 3) = -2.0 * f * n / (f - n);
  p(3, 2) = 1.0;
  return p;
}

struct Renderer::Impl {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
  std::string egl_path;
  // The camera's pass: one program for textured meshes, one for plain ones.
  struct CameraProgram {
    GLuint id = 0;
    GLint projection = -1, view = -1, model = -1, wind = -1, sun = -1, sun_strength = -1,
          exposure = -1, camera = -1, bark = -1, shadows = -1, shadow_map = -1, shadow_matrix = -1,
          shadow_texel = -1;
  };
  CameraProgram textured, plain;
  GLuint fbo = 0, color_rb = 0, depth_rb = 0, zbuf_rb = 0, texture = 0;
  // The sun's pass (RendererOptions::shadows).
  GLuint shadow_program = 0, shadow_fbo = 0, shadow_texture = 0;
  GLint loc_shadow_clip = -1, loc_shadow_model = -1, loc_shadow_wind = -1;
  Eigen::Matrix4d shadow_matrix = Eigen::Matrix4d::Zero();  // of the shadow map as rendered
  uint64_t scene_revision = 0;   // counts the changes of geometry (meshes, poses, sway)
  uint64_t shadow_revision = 0;  // scene_revision when the shadow map was rendered
  uint64_t shadow_renders = 0;
  int shadow_size = 0;  // texels per side of the shadow map
  Light light;
  struct GpuMesh {
    GLuint vao = 0, vbo = 0, ibo = 0;
    GLsizei count = 0;
    bool textured = true;  // some vertex has tex_mix > 0
    bool casts_shadows = true;
    bool closed = false;
    Eigen::Matrix4f model = Eigen::Matrix4f::Identity();
  };
  std::vector<GpuMesh> meshes;
  Eigen::Vector3f wind = Eigen::Vector3f(0.0f, 0.0f, 1.0f);
  size_t triangles = 0;

  void MakeCurrent() {
    if (!eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context)) {
      throw std::runtime_error("Renderer: eglMakeCurrent failed");
    }
  }
  // The steps of the constructor, in its order. The EGL ones leave context empty when their
  // path gives no OpenGL 3.3 core context.
  void OpenEglDevice(const std::string& want);
  void OpenSurfaceless(const std::string& want);
  void BuildProgram();
  void BuildFramebuffer(int width, int height);
  void BuildShadowMap(int size);
  // Renders the sun's depth map when the geometry or the sun's view of it changed.
  void UpdateShadowMap(const Eigen::Matrix4d& world_to_shadow);
  void UploadBarkTexture(uint32_t seed);
};

namespace {

bool TryContext(EGLDisplay display, EGLContext* context) {
  EGLint major = 0, minor = 0;
  if (display == EGL_NO_DISPLAY || !eglInitialize(display, &major, &minor)) return false;
  if (!eglBindAPI(EGL_OPENGL_API)) return false;
  const EGLint config_attribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
  EGLConfig config = nullptr;
  EGLint num = 0;
  eglChooseConfig(display, config_attribs, &config, 1, &num);
  if (num == 0) config = EGL_NO_CONFIG_KHR;  // EGL_KHR_no_config_context (Mesa surfaceless)
  const EGLint context_attribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                                    3,
                                    EGL_CONTEXT_MINOR_VERSION,
                                    3,
                                    EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                    EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                    EGL_NONE};
  *context = eglCreateContext(display, config, EGL_NO_CONTEXT, context_attribs);
  if (*context == EGL_NO_CONTEXT) {
    eglTerminate(display);
    return false;
  }
  return true;
}

}  // namespace

namespace {

void CheckOptions(const RendererOptions& options) {
  const CameraIntrinsics& cam = options.camera;
  if (cam.width <= 0 || cam.height <= 0 || !(cam.fx > 0) || !(cam.fy > 0)) {
    throw std::invalid_argument("Renderer: bad camera intrinsics");
  }
  if (!(options.near_clip > 0) || !(options.far_clip > options.near_clip)) {
    throw std::invalid_argument("Renderer: need 0 < near_clip < far_clip");
  }
  const std::string& want = options.egl_device;
  if (want != "auto" && want != "device" && want != "surfaceless") {
    throw std::invalid_argument("Renderer: egl_device must be auto | device | surfaceless, got " +
                                want);
  }
  if (options.shadows && (options.shadow_map_size < 64 || options.shadow_map_size > 8192 ||
                          !(options.shadow_extent > 0) || !(options.shadow_look_ahead >= 0))) {
    throw std::invalid_argument(
        "Renderer: shadows need 64 <= shadow_map_size <= 8192, shadow_extent > 0 and "
        "shadow_look_ahead >= 0");
  }
}

}  // namespace

void Renderer::Impl::OpenEglDevice(const std::string& want) {
  // A hardware EGL device (NVIDIA): the first device that is not Mesa's software one.
  if ((want == "auto" || want == "device") &&
      epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_EXT_device_enumeration")) {
    EGLDeviceEXT devices[16];
    EGLint count = 0;
    if (eglQueryDevicesEXT(16, devices, &count)) {
      for (int pass = 0; pass < 2 && context == EGL_NO_CONTEXT; ++pass) {
        for (EGLint i = 0; i < count; ++i) {
          const char* ext = eglQueryDeviceStringEXT(devices[i], EGL_EXTENSIONS);
          const bool software = ext && std::strstr(ext, "EGL_MESA_device_software");
          // pass 0: hardware devices; pass 1 (only when a device was asked for): any device
          if (software != (pass == 1)) continue;
          if (pass == 1 && want != "device") continue;
          EGLDisplay d = eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr);
          if (TryContext(d, &context)) {
            display = d;
            egl_path = software ? "EGL device (software)" : "EGL device";
            break;
          }
        }
      }
    }
  }
}

void Renderer::Impl::OpenSurfaceless(const std::string& want) {
  // Mesa's surfaceless platform (llvmpipe without a GPU).
  if (context == EGL_NO_CONTEXT && (want == "auto" || want == "surfaceless") &&
      epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_MESA_platform_surfaceless")) {
    EGLDisplay d =
        eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (TryContext(d, &context)) {
      display = d;
      egl_path = "EGL_MESA_platform_surfaceless";
    }
  }
}

namespace {

GLuint Link(const std::vector<const char*>& vertex, const std::vector<const char*>& fragment) {
  GLuint vs = Compile(GL_VERTEX_SHADER, vertex);
  GLuint fs = Compile(GL_FRAGMENT_SHADER, fragment);
  GLuint program = glCreateProgram();
  glAttachShader(program, vs);
  glAttachShader(program, fs);
  glLinkProgram(program);
  GLint ok = 0;
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (!ok) throw std::runtime_error("Renderer: shader link failed");
  glDeleteShader(vs);
  glDeleteShader(fs);
  return program;
}

}  // namespace

void Renderer::Impl::BuildProgram() {
  for (CameraProgram* p : {&textured, &plain}) {
    const char* version =
        p == &plain ? "#version 330 core\n#define PLAIN\n" : "#version 330 core\n";
    p->id = Link({kSwayedVertex, kVertexMain}, {version, kFragmentShader});
    const struct {
      GLint* location;
      const char* name;
    } uniforms[] = {{&p->projection, "u_projection"},
                    {&p->view, "u_view"},
                    {&p->model, "u_model"},
                    {&p->wind, "u_wind"},
                    {&p->sun, "u_sun"},
                    {&p->sun_strength, "u_sun_strength"},
                    {&p->exposure, "u_exposure"},
                    {&p->shadows, "u_shadows"},
                    {&p->shadow_map, "u_shadow_map"},
                    {&p->shadow_matrix, "u_shadow_matrix"},
                    {&p->shadow_texel, "u_shadow_texel"},
                    {&p->camera, "u_camera_position"},
                    {&p->bark, "u_bark"}};
    for (const auto& u : uniforms) *u.location = glGetUniformLocation(p->id, u.name);
  }
}

void Renderer::Impl::BuildFramebuffer(int width, int height) {
  // Off-screen framebuffer: RGBA8 colour, R32F linear depth, 24-bit z-buffer.
  glGenFramebuffers(1, &fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo);
  glGenRenderbuffers(1, &color_rb);
  glBindRenderbuffer(GL_RENDERBUFFER, color_rb);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color_rb);
  glGenRenderbuffers(1, &depth_rb);
  glBindRenderbuffer(GL_RENDERBUFFER, depth_rb);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_R32F, width, height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_RENDERBUFFER, depth_rb);
  glGenRenderbuffers(1, &zbuf_rb);
  glBindRenderbuffer(GL_RENDERBUFFER, zbuf_rb);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width, height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, zbuf_rb);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
    throw std::runtime_error("Renderer: framebuffer incomplete");
  }
  const GLenum buffers[] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
  glDrawBuffers(2, buffers);
  glViewport(0, 0, width, height);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDisable(GL_CULL_FACE);
}

void Renderer::Impl::BuildShadowMap(int size) {
  shadow_size = size;
  shadow_program = Link({kSwayedVertex, kShadowVertexMain}, {kShadowFragmentShader});
  loc_shadow_clip = glGetUniformLocation(shadow_program, "u_shadow_clip");
  loc_shadow_model = glGetUniformLocation(shadow_program, "u_model");
  loc_shadow_wind = glGetUniformLocation(shadow_program, "u_wind");
  // A depth texture that compares: texture() of a sampler2DShadow gives the lit fraction of
  // the 2x2 texels around the point (bilinear), 1 outside the map.
  glGenTextures(1, &shadow_texture);
  glBindTexture(GL_TEXTURE_2D, shadow_texture);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_DEPTH_COMPONENT24, size, size, 0, GL_DEPTH_COMPONENT,
               GL_UNSIGNED_INT, nullptr);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_MODE, GL_COMPARE_REF_TO_TEXTURE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_FUNC, GL_LEQUAL);
  glGenFramebuffers(1, &shadow_fbo);
  glBindFramebuffer(GL_FRAMEBUFFER, shadow_fbo);
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, shadow_texture, 0);
  glDrawBuffer(GL_NONE);
  glReadBuffer(GL_NONE);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
    throw std::runtime_error("Renderer: shadow framebuffer incomplete");
  }
  glBindFramebuffer(GL_FRAMEBUFFER, fbo);
}

void Renderer::Impl::UpdateShadowMap(const Eigen::Matrix4d& world_to_shadow) {
  if (shadow_renders > 0 && shadow_revision == scene_revision && world_to_shadow == shadow_matrix)
    return;  // nothing the sun sees has moved
  glBindFramebuffer(GL_FRAMEBUFFER, shadow_fbo);
  glViewport(0, 0, shadow_size, shadow_size);
  const GLfloat one = 1.0f;
  glClearBufferfv(GL_DEPTH, 0, &one);
  glUseProgram(shadow_program);
  // Texture coordinates [0, 1] -> clip space [-1, 1].
  Eigen::Matrix4d to_clip = Eigen::Matrix4d::Identity() * 2.0;
  to_clip(3, 3) = 1.0;
  to_clip.block<3, 1>(0, 3).setConstant(-1.0);
  const Eigen::Matrix4f clip = (to_clip * world_to_shadow).cast<float>();
  glUniformMatrix4fv(loc_shadow_clip, 1, GL_FALSE, clip.data());
  glUniform3fv(loc_shadow_wind, 1, wind.data());
  // Slope-scaled offset against acne on surfaces that face the sun at a grazing angle.
  glEnable(GL_POLYGON_OFFSET_FILL);
  glPolygonOffset(2.0f, 4.0f);
  for (const GpuMesh& g : meshes) {
    if (!g.casts_shadows) continue;
    glUniformMatrix4fv(loc_shadow_model, 1, GL_FALSE, g.model.data());
    glBindVertexArray(g.vao);
    glDrawElements(GL_TRIANGLES, g.count, GL_UNSIGNED_INT, nullptr);
  }
  glBindVertexArray(0);
  glDisable(GL_POLYGON_OFFSET_FILL);
  shadow_matrix = world_to_shadow;
  shadow_revision = scene_revision;
  ++shadow_renders;
}

void Renderer::Impl::UploadBarkTexture(uint32_t seed) {
  // Bark texture, mipmapped, repeating.
  const int tex_size = 512;
  const std::vector<uint8_t> bark = MakeBarkTexture(tex_size, seed);
  glGenTextures(1, &texture);
  glBindTexture(GL_TEXTURE_2D, texture);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, tex_size, tex_size, 0, GL_RGBA, GL_UNSIGNED_BYTE,
               bark.data());
  glGenerateMipmap(GL_TEXTURE_2D);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameterf(GL_TEXTURE_2D, GL_TEXTURE_LOD_BIAS, -0.7f);  // keep the fine bark detail
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
}

Renderer::Renderer(const RendererOptions& options) : options_(options), impl_(new Impl) {
  CheckOptions(options);
  const std::string& want = options.egl_device;
  // 1) A hardware EGL device (NVIDIA), 2) Mesa's surfaceless platform (llvmpipe without a GPU).
  impl_->OpenEglDevice(want);
  if (impl_->context == EGL_NO_CONTEXT) impl_->OpenSurfaceless(want);
  if (impl_->context == EGL_NO_CONTEXT) {
    throw std::runtime_error(
        "Renderer: no EGL display gives an OpenGL 3.3 core context (egl_device=" + want + ")");
  }
  impl_->MakeCurrent();
  impl_->BuildProgram();
  impl_->BuildFramebuffer(options.camera.width, options.camera.height);
  impl_->UploadBarkTexture(options.texture_seed);
  if (options.shadows) impl_->BuildShadowMap(options.shadow_map_size);
  if (glGetError() != GL_NO_ERROR) throw std::runtime_error("Renderer: GL error during setup");
}

Renderer::~Renderer() {
  if (impl_->context != EGL_NO_CONTEXT) {
    eglMakeCurrent(impl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, impl_->context);
    ClearMeshes();
    glDeleteTextures(1, &impl_->texture);
    if (impl_->shadow_program) {
      glDeleteTextures(1, &impl_->shadow_texture);
      glDeleteFramebuffers(1, &impl_->shadow_fbo);
      glDeleteProgram(impl_->shadow_program);
    }
    glDeleteRenderbuffers(1, &impl_->color_rb);
    glDeleteRenderbuffers(1, &impl_->depth_rb);
    glDeleteRenderbuffers(1, &impl_->zbuf_rb);
    glDeleteFramebuffers(1, &impl_->fbo);
    glDeleteProgram(impl_->textured.id);
    glDeleteProgram(impl_->plain.id);
    eglMakeCurrent(impl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(impl_->display, impl_->context);
    // No eglTerminate: the display is shared by every Renderer of the process.
  }
}

int Renderer::AddMesh(const Mesh& mesh) {
  impl_->MakeCurrent();
  Impl::GpuMesh g;
  glGenVertexArrays(1, &g.vao);
  glBindVertexArray(g.vao);
  glGenBuffers(1, &g.vbo);
  glBindBuffer(GL_ARRAY_BUFFER, g.vbo);
  glBufferData(GL_ARRAY_BUFFER, mesh.vertices.size() * sizeof(Vertex), mesh.vertices.data(),
               GL_STATIC_DRAW);
  glGenBuffers(1, &g.ibo);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.ibo);
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, mesh.indices.size() * sizeof(uint32_t), mesh.indices.data(),
               GL_STATIC_DRAW);
  const GLsizei stride = sizeof(Vertex);
  const struct {
    GLuint loc;
    GLint size;
    size_t offset;
  } attribs[] = {{0, 3, offsetof(Vertex, position)}, {1, 3, offsetof(Vertex, normal)},
                 {2, 2, offsetof(Vertex, uv)},       {3, 3, offsetof(Vertex, color)},
                 {4, 1, offsetof(Vertex, tex_mix)},  {5, 4, offsetof(Vertex, sway1)},
                 {6, 4, offsetof(Vertex, sway2)}};
  for (const auto& a : attribs) {
    glEnableVertexAttribArray(a.loc);
    glVertexAttribPointer(a.loc, a.size, GL_FLOAT, GL_FALSE, stride,
                          reinterpret_cast<const void*>(a.offset));
  }
  glBindVertexArray(0);
  g.count = static_cast<GLsizei>(mesh.indices.size());
  g.textured = std::any_of(mesh.vertices.begin(), mesh.vertices.end(),
                           [](const Vertex& v) { return v.tex_mix > 0.0f; });
  g.casts_shadows = mesh.casts_shadows;
  g.closed = mesh.closed;
  impl_->triangles += mesh.indices.size() / 3;
  impl_->meshes.push_back(g);
  ++impl_->scene_revision;
  return static_cast<int>(impl_->meshes.size()) - 1;
}

void Renderer::ClearMeshes() {
  impl_->MakeCurrent();
  for (Impl::GpuMesh& g : impl_->meshes) {
    glDeleteBuffers(1, &g.vbo);
    glDeleteBuffers(1, &g.ibo);
    glDeleteVertexArrays(1, &g.vao);
  }
  impl_->meshes.clear();
  impl_->triangles = 0;
  ++impl_->scene_revision;
}

void Renderer::SetModelPose(int handle, const Eigen::Isometry3d& wMo) {
  if (handle < 0 || handle >= static_cast<int>(impl_->meshes.size())) {
    throw std::out_of_range("Renderer::SetModelPose: bad handle");
  }
  const Eigen::Matrix4f model = wMo.matrix().cast<float>();
  if (model == impl_->meshes[handle].model) return;
  impl_->meshes[handle].model = model;
  ++impl_->scene_revision;
}

void Renderer::SetWind(double amplitude, double frequency, double time) {
  const double w = std::fmod(2.0 * M_PI * frequency * time, 2.0 * M_PI);
  Eigen::Vector3f wind(static_cast<float>(amplitude), static_cast<float>(std::sin(w)),
                       static_cast<float>(std::cos(w)));
  if (amplitude == 0.0) wind = Eigen::Vector3f(0.0f, 0.0f, 1.0f);  // still air: one state
  if (wind == impl_->wind) return;
  impl_->wind = wind;
  ++impl_->scene_revision;
}

void Renderer::SetLight(const Light& light) {
  if (!light.sun_direction.allFinite() || light.sun_direction.norm() < 1e-6 ||
      !(light.sun_strength >= 0) || !(light.exposure > 0) || !std::isfinite(light.sun_strength) ||
      !std::isfinite(light.exposure)) {
    throw std::invalid_argument(
        "Renderer::SetLight: need a finite non-zero sun direction, sun_strength >= 0 and "
        "exposure > 0");
  }
  impl_->light = light;
}

const Light& Renderer::light() const { return impl_->light; }

uint64_t Renderer::shadow_map_renders() const { return impl_->shadow_renders; }

Eigen::Matrix4d ShadowMatrix(const RendererOptions& options, const Eigen::Vector3f& sun_direction,
                             const Eigen::Isometry3d& wMc) {
  // The sun's frame: z towards the sun, x horizontal (world x when the sun stands overhead).
  const Eigen::Vector3d z = sun_direction.cast<double>().normalized();
  Eigen::Vector3d x = Eigen::Vector3d::UnitZ().cross(z);
  x = x.norm() > 1e-6 ? x.normalized() : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d y = z.cross(x);
  const Eigen::Vector3d centre = wMc * Eigen::Vector3d(0.0, 0.0, options.shadow_look_ahead);
  const double extent = options.shadow_extent;
  const double texel = 2.0 * extent / options.shadow_map_size;
  const double grid = texel * std::max(1.0, std::round(0.25 / texel));  // whole texels
  const double cx = grid * std::round(x.dot(centre) / grid);
  const double cy = grid * std::round(y.dot(centre) / grid);
  const double cz = grid * std::round(z.dot(centre) / grid);
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  m.block<1, 3>(0, 0) = x.transpose() / (2.0 * extent);
  m(0, 3) = 0.5 - cx / (2.0 * extent);
  m.block<1, 3>(1, 0) = y.transpose() / (2.0 * extent);
  m(1, 3) = 0.5 - cy / (2.0 * extent);
  // Depth 0 at cz + range (towards the sun), 1 at cz - range.
  m.block<1, 3>(2, 0) = -z.transpose() / (2.0 * kShadowDepthRange);
  m(2, 3) = 0.5 + cz / (2.0 * kShadowDepthRange);
  m(3, 3) = 1.0;
  return m;
}

void Renderer::Render(const Eigen::Isometry3d& wMc, RenderOutput* out) {
  impl_->MakeCurrent();
  const CameraIntrinsics& cam = options_.camera;
  const Light& light = impl_->light;
  Eigen::Matrix4f shadow_matrix = Eigen::Matrix4f::Identity();
  if (options_.shadows) {
    const Eigen::Matrix4d world_to_shadow = ShadowMatrix(options_, light.sun_direction, wMc);
    impl_->UpdateShadowMap(world_to_shadow);
    shadow_matrix = world_to_shadow.cast<float>();
  }
  glBindFramebuffer(GL_FRAMEBUFFER, impl_->fbo);
  glViewport(0, 0, cam.width, cam.height);
  const GLfloat sky[4] = {options_.sky_color[0], options_.sky_color[1], options_.sky_color[2],
                          1.0f};
  const GLfloat zero[4] = {0.0f, 0.0f, 0.0f, 0.0f};
  const GLfloat one = 1.0f;
  glClearBufferfv(GL_COLOR, 0, sky);
  glClearBufferfv(GL_COLOR, 1, zero);
  glClearBufferfv(GL_DEPTH, 0, &one);

  const Eigen::Matrix4f projection =
      ProjectionMatrix(cam, options_.near_clip, options_.far_clip).cast<float>();
  const Eigen::Matrix4f view = wMc.inverse().matrix().cast<float>();
  const Eigen::Vector3f sun = light.sun_direction.normalized();
  const Eigen::Vector3f camera_position = wMc.translation().cast<float>();
  for (const Impl::CameraProgram* p : {&impl_->textured, &impl_->plain}) {
    glUseProgram(p->id);
    glUniformMatrix4fv(p->projection, 1, GL_FALSE, projection.data());  // column-major
    glUniformMatrix4fv(p->view, 1, GL_FALSE, view.data());
    glUniform3fv(p->wind, 1, impl_->wind.data());
    glUniform3fv(p->sun, 1, sun.data());
    glUniform1f(p->sun_strength, light.sun_strength);
    glUniform1f(p->exposure, light.exposure);
    glUniform1i(p->shadows, options_.shadows ? 1 : 0);
    glUniformMatrix4fv(p->shadow_matrix, 1, GL_FALSE, shadow_matrix.data());
    glUniform1f(p->shadow_texel,
                static_cast<float>(2.0 * options_.shadow_extent / options_.shadow_map_size));
    glUniform3fv(p->camera, 1, camera_position.data());
    glUniform1i(p->bark, 0);
    // The shadow sampler reads texture unit 1 (an empty unit without shadows: never sampled).
    glUniform1i(p->shadow_map, 1);
  }
  glActiveTexture(GL_TEXTURE1);
  glBindTexture(GL_TEXTURE_2D, impl_->shadow_texture);
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, impl_->texture);
  GLuint in_use = 0;
  for (const Impl::GpuMesh& g : impl_->meshes) {
    const Impl::CameraProgram& p = g.textured ? impl_->textured : impl_->plain;
    if (p.id != in_use) glUseProgram(in_use = p.id);
    glUniformMatrix4fv(p.model, 1, GL_FALSE, g.model.data());
    if (g.closed) glEnable(GL_CULL_FACE);  // back faces of a closed mesh are never seen
    glBindVertexArray(g.vao);
    glDrawElements(GL_TRIANGLES, g.count, GL_UNSIGNED_INT, nullptr);
    if (g.closed) glDisable(GL_CULL_FACE);
  }
  glBindVertexArray(0);

  const size_t pixels = static_cast<size_t>(cam.width) * cam.height;
  out->rgb.resize(pixels * 3);
  out->depth.resize(pixels);
  glReadBuffer(GL_COLOR_ATTACHMENT0);
  glReadPixels(0, 0, cam.width, cam.height, GL_RGB, GL_UNSIGNED_BYTE, out->rgb.data());
  glReadBuffer(GL_COLOR_ATTACHMENT1);
  glReadPixels(0, 0, cam.width, cam.height, GL_RED, GL_FLOAT, out->depth.data());
  const GLenum err = glGetError();
  if (err != GL_NO_ERROR) {
    std::ostringstream os;
    os << "Renderer: GL error 0x" << std::hex << err << " while rendering";
    throw std::runtime_error(os.str());
  }
}

std::string Renderer::Description() const {
  impl_->MakeCurrent();
  std::ostringstream os;
  os << reinterpret_cast<const char*>(glGetString(GL_RENDERER)) << " | OpenGL "
     << reinterpret_cast<const char*>(glGetString(GL_VERSION)) << " | " << impl_->egl_path;
  return os.str();
}

size_t Renderer::triangle_count() const { return impl_->triangles; }

}  // namespace pruning_sim

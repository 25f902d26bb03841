// pruning_sim_benchmark: RGB+depth frame rate, step rate, a saved frame and the scene dump for
// the CPU peer renderer (run through scripts/benchmark_sim), for one of the scenes:
//   flat     the default row of 5 trees in flat light
//   shadows  the same in a low sun (15 degrees up, from the front left) with shadows
//   clutter  the row with three rows behind it (the clutter scenario), flat light
//   clutter_shadows  both
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>

#include "pruning_sim/simulator.h"

namespace {

double Seconds(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// The scene's configuration: the defaults of config/pruning_sim.yaml plus what the name adds.
bool SceneConfig(const std::string& scene, pruning_sim::SimConfig* config) {
  if (scene != "flat" && scene != "shadows" && scene != "clutter" && scene != "clutter_shadows")
    return false;
  if (scene == "shadows" || scene == "clutter_shadows") {
    const double elevation = 15.0 * M_PI / 180.0, azimuth = -120.0 * M_PI / 180.0;
    config->light.sun_direction = pruning_sim::SunDirection(elevation, azimuth);
    config->light.sun_strength_min = config->light.sun_strength_max = 1.5;
    config->renderer.shadows = true;
  }
  if (scene == "clutter" || scene == "clutter_shadows") config->orchard.background_rows = 3;
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  std::string urdf_path, out_dir, scene_file, scene_name = "flat";
  int frames = 300;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string key = argv[i], value = argv[i + 1];
    if (key == "--urdf")
      urdf_path = value;
    else if (key == "--frames")
      frames = std::stoi(value);
    else if (key == "--out-dir")
      out_dir = value;
    else if (key == "--scene")
      scene_file = value;
    else if (key == "--scenario")
      scene_name = value;
    else {
      std::cerr << "unknown option " << key << "\n";
      return 2;
    }
  }
  pruning_sim::SimConfig config;  // defaults = config/pruning_sim.yaml: a row of 5 trees
  if (urdf_path.empty() || frames <= 0 || !SceneConfig(scene_name, &config)) {
    std::cerr << "usage: pruning_sim_benchmark --urdf FILE [--frames N] [--out-dir DIR] "
                 "[--scene FILE] [--scenario flat|shadows|clutter|clutter_shadows]\n";
    return 2;
  }
  pruning_sim::Simulator sim(config, pruning_description::ReadFile(urdf_path));
  std::cout << "renderer: " << sim.renderer().Description() << "\n";
  std::cout << "scene: " << sim.orchard().params.num_trees << " trees, "
            << sim.orchard().branches.size() << " branches, "
            << sim.orchard().CollisionCylinders().size() << " collision cylinders, "
            << sim.renderer().triangle_count() << " triangles, "
            << sim.orchard().pruning_points.size() << " pruning points\n";
  std::printf("scenario %s: %s, shadows %s\n", scene_name.c_str(),
              pruning_sim::DescribeLight(sim.light()).c_str(),
              config.renderer.shadows ? "on" : "off");

  pruning_sim::RenderOutput out;
  std::vector<uint16_t> depth;
  sim.Render(&out, &depth);  // warm-up (shader compile, texture upload)
  if (!out_dir.empty()) {
    std::ofstream ppm(out_dir + "/color.ppm", std::ios::binary);
    ppm << "P6\n" << config.camera.width << " " << config.camera.height << "\n255\n";
    ppm.write(reinterpret_cast<const char*>(out.rgb.data()), out.rgb.size());
    std::ofstream pgm(out_dir + "/depth.pgm", std::ios::binary);  // 16-bit big-endian PGM, mm
    pgm << "P5\n" << config.camera.width << " " << config.camera.height << "\n65535\n";
    for (uint16_t d : depth) {
      const char be[2] = {static_cast<char>(d >> 8), static_cast<char>(d & 0xff)};
      pgm.write(be, 2);
    }
    int visible = 0;
    for (const auto& v : sim.ProjectPruningPoints()) {
      if (!v.visible) continue;
      ++visible;
      std::printf("visible pruning point %u: u %.1f v %.1f depth %.3f m, %.1f px from centre\n",
                  v.point.id, v.u, v.v, v.depth,
                  std::hypot(v.u - config.camera.cx, v.v - config.camera.cy));
    }
    std::printf("visible pruning points in the saved frame: %d\n", visible);
  }
  if (!scene_file.empty()) {
    std::ofstream scene(scene_file);
    const Eigen::Isometry3d wMc = sim.CameraPose();
    scene << "camera";
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) scene << " " << wMc.matrix()(r, c);
    scene << "\n";
    const Eigen::Vector3f sun = sim.light().sun_direction.normalized();
    scene << "sun " << sun.transpose() << " " << (config.renderer.shadows ? 1 : 0) << "\n";
    for (const auto& c : sim.orchard().CollisionCylinders(/*background_rows=*/true)) {
      scene << "cyl " << c.p0.transpose() << " " << c.p1.transpose() << " " << c.radius << "\n";
    }
  }

  // Render only: colour + linear depth read back + D435 depth model, camera moving a little.
  Eigen::VectorXd target = config.start_q;
  auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < frames; ++i) {
    sim.Render(&out, &depth);
  }
  auto t1 = std::chrono::steady_clock::now();
  const double render_fps = frames / Seconds(t0, t1);

  // Step only: joint controller, forward kinematics, wind, Bullet contact query.
  const int steps = frames * 5;
  t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < steps; ++i) {
    target[0] = config.start_q[0] + 0.05 * std::sin(0.05 * i);
    sim.SetJointTarget(target);
    sim.Step();
  }
  t1 = std::chrono::steady_clock::now();
  const double step_rate = steps / Seconds(t0, t1);

  // Both, as the node does per frame.
  t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < frames; ++i) {
    target[0] = config.start_q[0] + 0.05 * std::sin(0.05 * i);
    sim.SetJointTarget(target);
    sim.Step();
    sim.Render(&out, &depth);
  }
  t1 = std::chrono::steady_clock::now();
  const double full_fps = frames / Seconds(t0, t1);
  const uint64_t still_shadow_maps = sim.renderer().shadow_map_renders();

  // Step with wind: every swaying branch cylinder is moved in Bullet each step.
  pruning_sim::SimConfig windy_config = config;
  windy_config.wind.amplitude = 0.03;
  windy_config.occluder.enabled = true;
  pruning_sim::Simulator windy(windy_config, pruning_description::ReadFile(urdf_path));
  t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < frames; ++i) {
    windy.Step();
    windy.Render(&out, &depth);
  }
  t1 = std::chrono::steady_clock::now();
  const double windy_fps = frames / Seconds(t0, t1);

  std::printf("render RGB+depth 640x480: %.1f fps (%d frames)\n", render_fps, frames);
  std::printf("step (controller + FK + contacts): %.0f steps/s\n", step_rate);
  std::printf("step + render: %.1f fps (%llu shadow maps rendered in all)\n", full_fps,
              static_cast<unsigned long long>(still_shadow_maps));
  std::printf("step + render with wind (3 cm) and the occluder: %.1f fps (%llu shadow maps)\n",
              windy_fps, static_cast<unsigned long long>(windy.renderer().shadow_map_renders()));
  std::printf("RESULT scenario=%s render_fps=%.2f step_rate=%.1f full_fps=%.2f windy_fps=%.2f\n",
              scene_name.c_str(), render_fps, step_rate, full_fps, windy_fps);
  return 0;
}

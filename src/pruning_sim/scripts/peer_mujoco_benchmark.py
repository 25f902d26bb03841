#!/usr/bin/env python3
"""CPU peer for benchmark_sim: renders the same orchard (cylinders + ground) with MuJoCo.

Run with the venv's python (mujoco from PyPI); MUJOCO_GL selects osmesa or egl. Prints one
line "PEER backend=<b> rgb_fps=<f> rgbd_fps=<f> geoms=<n>".
"""
import argparse
import math
import os
import sys
import time


def build_mjcf(scene_path, width, height, fy):
    """MJCF text of the scene dumped by pruning_sim_benchmark --scene."""
    cylinders = []
    camera = None
    sun, shadows = [0.4, -0.5, 0.77], False  # towards the sun; pruning_sim's flat light
    with open(scene_path) as f:
        for line in f:
            parts = line.split()
            if parts[0] == 'camera':
                camera = [float(v) for v in parts[1:]]
            elif parts[0] == 'sun':
                sun = [float(v) for v in parts[1:4]]
                shadows = len(parts) > 4 and parts[4] == '1'
            elif parts[0] == 'cyl':
                cylinders.append([float(v) for v in parts[1:]])
    # wMc rows (3x4); MuJoCo cameras look along -z with y up: x_mj = x_opt, y_mj = -y_opt.
    r = [camera[0:3], camera[4:7], camera[8:11]]
    pos = [camera[3], camera[7], camera[11]]
    xaxis = [r[0][0], r[1][0], r[2][0]]
    yaxis = [-r[0][1], -r[1][1], -r[2][1]]
    fovy = 2.0 * math.degrees(math.atan(0.5 * height / fy))
    geoms = []
    for c in cylinders:
        geoms.append('<geom type="cylinder" fromto="%g %g %g %g %g %g" size="%g" '
                     'rgba="0.6 0.45 0.35 1"/>'
                     % tuple(c[:6] + [c[6]]))
    # The same sun; with shadows, MuJoCo's shadow map at pruning_sim's 2048 texels.
    return """<mujoco>
  <visual><global offwidth="%d" offheight="%d"/><quality shadowsize="%d"/></visual>
  <worldbody>
    <light directional="true" dir="%g %g %g" castshadow="%s"/>
    <geom type="plane" size="20 20 0.1" rgba="0.45 0.5 0.3 1"/>
    <camera name="d435" pos="%g %g %g" xyaxes="%g %g %g %g %g %g" fovy="%g"/>
    %s
  </worldbody>
</mujoco>""" % (width, height, 2048 if shadows else 0, -sun[0], -sun[1], -sun[2],
                'true' if shadows else 'false', pos[0], pos[1], pos[2],
                xaxis[0], xaxis[1], xaxis[2], yaxis[0], yaxis[1], yaxis[2], fovy,
                '\n    '.join(geoms)), len(geoms) + 1


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument('scene')
    parser.add_argument('--frames', type=int, default=30)
    parser.add_argument('--fy', type=float, default=615.0)
    args = parser.parse_args()
    import mujoco  # pylint: disable=import-outside-toplevel
    xml, ngeoms = build_mjcf(args.scene, 640, 480, args.fy)
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    renderer = mujoco.Renderer(model, 480, 640)
    renderer.update_scene(data, camera='d435')
    renderer.render()
    t0 = time.perf_counter()
    for _ in range(args.frames):
        renderer.update_scene(data, camera='d435')
        renderer.render()
    rgb_fps = args.frames / (time.perf_counter() - t0)
    t0 = time.perf_counter()
    for _ in range(args.frames):
        renderer.disable_depth_rendering()
        renderer.update_scene(data, camera='d435')
        renderer.render()
        renderer.enable_depth_rendering()
        renderer.update_scene(data, camera='d435')
        renderer.render()
    rgbd_fps = args.frames / (time.perf_counter() - t0)
    print('PEER backend=%s rgb_fps=%.2f rgbd_fps=%.2f geoms=%d mujoco=%s'
          % (os.environ.get('MUJOCO_GL', '?'), rgb_fps, rgbd_fps, ngeoms, mujoco.__version__))
    return 0


if __name__ == '__main__':
    sys.exit(main())

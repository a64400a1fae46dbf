"""The BRDF-table substitute (workers/simulators/brdf_lut.py) never changes a picture, and steps aside
for scenes with an environment map. Needs the rendering environment (marked sim)."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

from workers.runtime import PROJECT_ROOT, render_env

pytestmark = pytest.mark.sim


def test_pictures_are_identical_with_and_without_the_substitute():
    """Every frame (RGB and segmentation) of two task/shift cases, one with two cameras and one with
    changed lighting, in fresh processes with SAPIEN's table and with the substitute."""
    proc = subprocess.run([sys.executable, "scripts/brdf_lut_parity.py", "--steps", "8", "--cases",
                           "move_near_wrist:train", "move_near:dim"],
                          cwd=PROJECT_ROOT, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr[-2000:]
    assert "cases that differ: none" in proc.stdout


ENV_MAP_SCRIPT = textwrap.dedent("""
    import types
    import cv2, numpy as np, sapien
    from mani_skill.utils.structs.render_camera import RenderCamera
    from workers.simulators import brdf_lut

    brdf_lut.install()
    faces = []
    for i in range(6):
        faces.append(f"{tmp}/face{i}.png")
        cv2.imwrite(faces[-1], np.full((4, 4, 3), 40 * i, np.uint8))

    def camera(with_map):
        scene = sapien.Scene()
        if with_map:
            scene.render_system.set_cubemap(sapien.render.RenderCubemap(*faces))
        comp = scene.add_camera("c", 16, 16, 1.0, 0.01, 10)
        return scene, RenderCamera(_render_cameras=[comp], name="c", scene=types.SimpleNamespace(gpu_sim_enabled=False))

    _, mapped = camera(True)
    print("with map substituted:", brdf_lut.prepare(mapped._render_cameras[0]))
    scene, plain = camera(False)
    plain.take_picture()
    print("plain substituted:", getattr(plain, "_pcd_brdf_lut"))
    scene.render_system.set_cubemap(sapien.render.RenderCubemap(*faces))
    try:
        plain.take_picture()
    except RuntimeError as err:
        print("late map:", err)
    # Leave without SAPIEN's teardown: a scene destroyed within seconds of its process's first picture can
    # segfault in sapien's Scene.__del__ (measured: 6 of 8 runs with a cold Mesa shader cache, as on a fresh
    # clone; 0 of 12 warm; none after a 5 s wait). This test is about the table, not about SAPIEN's exit.
    import os, sys
    sys.stdout.flush()
    os._exit(0)
""")


def test_environment_maps_keep_sapiens_table_and_a_late_one_is_refused(tmp_path):
    env = {**__import__("os").environ, **render_env()}
    proc = subprocess.run([sys.executable, "-c", f"tmp = {str(tmp_path)!r}\n" + ENV_MAP_SCRIPT], cwd=PROJECT_ROOT,
                          env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "with map substituted: False" in proc.stdout
    assert "plain substituted: [True]" in proc.stdout
    assert "late map: camera c: an environment map was set after its first picture" in proc.stdout

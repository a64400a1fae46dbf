"""Skip SAPIEN's BRDF lookup table where it cannot change a pixel: 9.5 s of start-up per process.

SAPIEN's renderer (svulkan2) computes a BRDF lookup table on the first picture of every process. On
lavapipe, the software Vulkan these CPU machines render with, that one pass costs 9.4-9.5 s with one
rasteriser thread (4.9 s with two), every time: it is shader execution, so Mesa's shader cache cannot
keep it (BENCHMARKS.md "Throughput"). Two simulator workers pay it twice where a single process pays it
once.

The table is read in one place, the image-based specular term: ``environment(R) * (F * lut.x + lut.y)``.
With no environment map in the scene the environment term is zero, so the table's values multiply zero
and never reach an image. svulkan2 generates the table only when a camera has no custom ``BRDFLUT``
texture, so for cameras of scenes without an environment map this module gives one (2x2 zeros) before
their first picture. Pictures stay bit-identical (``tests/test_brdf_lut.py`` compares whole episodes of
every task). A scene with an environment map keeps SAPIEN's own table, and one that gains an
environment map after its cameras got the substitute raises rather than render with it.

``PCD_BRDF_LUT=sapien`` turns the substitution off.
"""

from __future__ import annotations

import os

import numpy as np

from workers.runtime import cache_dir

_FLAG = "_pcd_brdf_lut"
_state: dict[str, object] = {}


def enabled() -> bool:
    return os.environ.get("PCD_BRDF_LUT", "substitute") != "sapien"


def _texture():
    """The substitute table, created once per process (a file, as SAPIEN's Python API takes textures
    from files: its array constructors do not accept numpy 2 arrays)."""
    if "texture" not in _state:
        import cv2  # lazy: OpenCV only where images are resized or drawn
        import sapien  # lazy: ManiSkill/SAPIEN, after the render env is set and only where a scene is built


        path = cache_dir() / "brdf_lut_zeros.png"
        if not path.exists():
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_suffix(f".{os.getpid()}.png")
            cv2.imwrite(str(tmp), np.zeros((2, 2, 3), np.uint8))
            os.replace(tmp, path)
        renderer = sapien.render.SapienRenderer()  # the process's render context; kept alive with the texture
        _state["renderer"] = renderer
        _state["texture"] = renderer._internal_context.create_texture_from_file(
            str(path), 1, filter="linear", address_mode="edge")
    return _state["texture"]


def _has_environment_map(component) -> bool:
    return component.entity.scene.render_system.get_cubemap() is not None


def prepare(component) -> bool:
    """Give one SAPIEN camera the substitute table if its scene has no environment map; whether it did."""
    if _has_environment_map(component):
        return False  # SAPIEN's own table
    component._internal_renderer.set_custom_texture("BRDFLUT", _texture())
    return True


def install() -> None:
    """Wrap ManiSkill's camera capture so every camera is prepared before its first picture (idempotent)."""
    if not enabled():
        return
    # lazy: ManiSkill/SAPIEN, after the render env is set and only where a scene is built
    from mani_skill.utils.structs.render_camera import RenderCamera

    if getattr(RenderCamera.take_picture, _FLAG, False):
        return
    original = RenderCamera.take_picture

    def take_picture(self) -> None:
        if not self.scene.gpu_sim_enabled:
            substituted = getattr(self, _FLAG, None)
            if substituted is None:
                substituted = [prepare(c) for c in self._render_cameras]
                setattr(self, _FLAG, substituted)
            elif any(s and _has_environment_map(c) for s, c in zip(substituted, self._render_cameras, strict=True)):
                raise RuntimeError(f"camera {self.name}: an environment map was set after its first picture, which "
                                   "skipped SAPIEN's BRDF table; set it before, or run with PCD_BRDF_LUT=sapien")
        original(self)

    setattr(take_picture, _FLAG, True)
    RenderCamera.take_picture = take_picture

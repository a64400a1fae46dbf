"""ManiSkill3 simulator worker: one CPU env per process, the small simulator contract on top."""

from __future__ import annotations

import contextlib
import time

import numpy as np

from workers.simulators import brdf_lut
from workers.simulators.base import Observation
from workers.simulators.bridge_assets import free_the_gripper, srdf_present, substitute_missing_stage
from workers.simulators.bridge_scenes import ensure_registered
from workers.simulators.tasks import TaskInfo, load_tasks
from workers.simulators.tasks.simpler import check_assets, stage_of


def _np(x) -> np.ndarray:
    return x.detach().cpu().numpy() if hasattr(x, "detach") else np.asarray(x)


class ManiSkillSimulator:
    """``reset(seed) -> Observation``, ``step(action) -> (Observation, success, done)``.

    Example (needs the rendering environment, see README):
        sim = ManiSkillSimulator("pick_cube")
        obs = sim.reset(seed=0)
        obs, success, done = sim.step(np.zeros(7))
    """

    def __init__(self, task: str, image_size: int = 128, shift: str = "train", persistent_contacts: bool = True):
        """``persistent_contacts=False`` turns off PhysX's persistent contact manifolds (PCM), which carry contact
        state from one episode into the next in a long-lived env: with PCM on (ManiSkill's default, and every
        stored study's), an episode's physics depends on what the env ran before (BENCHMARKS.md,
        "Reproducibility"); off, it depends on its seed alone, and the contacts are computed differently."""
        import gymnasium as gym  # lazy: ManiSkill/SAPIEN, after the render env is set and only where a scene is built
        import mani_skill.envs  # noqa: F401  (registers ManiSkill's envs)


        brdf_lut.install()  # before the first picture: skips SAPIEN's 9.5 s BRDF table where it has no effect

        self.task: TaskInfo = load_tasks().get(task)
        check_assets(self.task)  # fails at once, naming the missing assets; never a download prompt
        kwargs = dict(self.task.env_kwargs)
        if self.task.shifts:
            kwargs["shift"] = shift
        elif shift != "train":
            raise ValueError(f"task {task} has no scene shifts (asked for '{shift}')")
        self.shift = shift
        self.persistent_contacts = persistent_contacts
        if not persistent_contacts:
            kwargs["sim_config"] = {"scene_config": {"enable_pcm": False}}
        self.instruction = self.task.instruction
        self.task_objects = self.task.task_objects
        self.max_steps = self.task.max_steps
        # SIMPLER's scenes render at their camera's own size (the real photo is overlaid at it); the policy
        # gets each frame resized to ``policy_size`` after masking (workers.rollout), the masker the full frame
        self.policy_size = image_size if self.task.native_camera else None
        if not self.task.native_camera:
            kwargs["sensor_configs"] = dict(width=image_size, height=image_size)
        self.stage = stage_of(self.task)  # Bridge: "scanned", or "substitute" where the flat box stands in
        env_id = self.task.env_id
        if self.task.shifts == "bridge":  # ManiSkill's Bridge env, subclassed to take a shift

            env_id = ensure_registered(env_id)
        with self._scene_loading():
            self.env = gym.make(
                env_id, obs_mode="rgb+segmentation", render_mode="rgb_array",
                sim_backend="cpu", render_backend="cpu", control_mode=self.task.control_mode, num_envs=1,
                max_episode_steps=self.task.max_steps, **kwargs,
            )
            self.unwrapped = self.env.unwrapped  # ManiSkill loads the scene in its constructor
        self.gripper = None  # Bridge: "srdf", or "exclusions" where the description has none (bridge_assets)
        if self.stage is not None:

            self.gripper = "srdf" if srdf_present() else "exclusions"
            if self.gripper == "exclusions":
                free_the_gripper(self.unwrapped.agent.robot)
        self._object_ids, self._robot_ids = self._segmentation_ids()
        self._t = 0
        self.last_timings: dict[str, float] = {}  # the last step's physics_ms and render_ms
        self._render_s = 0.0
        self._time_observations()

    def _time_observations(self) -> None:
        """Time ManiSkill's ``get_obs`` (sensor capture, rendering and readback) apart from the rest of a
        step (control and physics), by wrapping the env instance's method."""
        original = self.unwrapped.get_obs

        def timed_get_obs(*args, **kwargs):
            t0 = time.perf_counter()
            try:
                return original(*args, **kwargs)
            finally:
                self._render_s += time.perf_counter() - t0

        self.unwrapped.get_obs = timed_get_obs

    def _scene_loading(self):


        return substitute_missing_stage() if self.stage == "substitute" else contextlib.nullcontext()

    def _segmentation_ids(self) -> tuple[dict[str, tuple[int, ...]], tuple[int, ...]]:
        # lazy: ManiSkill/SAPIEN, after the render env is set and only where a scene is built
        from mani_skill.utils.structs import Link

        seg_map = self.unwrapped.segmentation_id_map
        by_name: dict[str, list[int]] = {}
        robot: list[int] = []
        for sid, obj in seg_map.items():
            by_name.setdefault(obj.name, []).append(int(sid))
            if isinstance(obj, Link):
                robot.append(int(sid))
        objects = {}
        for noun, actor in self.task.objects.items():
            if actor not in by_name:
                raise KeyError(f"task {self.task.name}: actor '{actor}' for '{noun}' is not in the scene")
            objects[noun] = tuple(by_name[actor])
        return objects, tuple(sorted(robot))

    def _observation(self, raw) -> Observation:
        sensors = raw["sensor_data"]
        tcp = _np(self._tcp().pose.p)[0]
        qpos = _np(raw["agent"]["qpos"])[0]
        proprio = np.concatenate([tcp, [qpos[-2] + qpos[-1]], [self._t / self.max_steps]]).astype(np.float32)
        return Observation(
            images={c: _np(sensors[c]["rgb"])[0].astype(np.uint8) for c in self.task.cameras},
            proprio=proprio,
            step=self._t,
            segmentation={c: _np(sensors[c]["segmentation"])[0, ..., 0].astype(np.int32) for c in self.task.cameras},
            object_ids=self._object_ids,
            robot_ids=self._robot_ids,
        )

    def _tcp(self):
        agent = self.unwrapped.agent
        return agent.tcp if hasattr(agent, "tcp") else agent.robot.links_map["ee_gripper_link"]

    def progress(self) -> dict:
        """Where the episode stands with the task's objects, now: whether the source object (the task's first
        noun) is grasped (the robot's own ``is_grasping``, as the envs' success checks use it), the gripper's
        (TCP's) distance to it, and its distance to the target object (the second noun; None for a one-object
        task), in metres between the actors' origins. Read by the rollout after every step."""
        env = self.unwrapped
        actors = [env.scene.actors[name] for name in self.task.objects.values()]
        source = _np(actors[0].pose.p)[0]
        grasped = bool(_np(env.agent.is_grasping(actors[0])).reshape(-1)[0])
        return {"grasped": grasped, "gripper_to_source": float(np.linalg.norm(_np(self._tcp().pose.p)[0] - source)),
                "source_to_target": float(np.linalg.norm(_np(actors[1].pose.p)[0] - source)) if len(actors) > 1
                else None}

    def reset(self, seed: int) -> Observation:
        self._t = 0
        with self._scene_loading():  # a reset may reload the scene (ManiSkill's reconfigure)
            options = self.task.reset_options(self.unwrapped, int(seed)) if self.task.reset_options else None
            raw, _ = self.env.reset(seed=int(seed), options=options)
        return self._observation(raw)

    def step(self, action: np.ndarray) -> tuple[Observation, bool, bool]:
        """``done`` is the time limit only; whether to stop at success is the caller's choice."""
        action = np.asarray(action, dtype=np.float32).reshape(1, -1)
        t0, self._render_s = time.perf_counter(), 0.0
        raw, _, terminated, truncated, info = self.env.step(action)
        self._t += 1
        success = bool(_np(info["success"]).reshape(-1)[0])
        done = self._t >= self.max_steps or bool(_np(truncated).reshape(-1)[0])
        t1 = time.perf_counter()
        obs = self._observation(raw)  # copies out of the sensor buffers: part of the readback
        render = self._render_s + time.perf_counter() - t1
        self.last_timings = {"physics_ms": 1e3 * (t1 - t0 - self._render_s), "render_ms": 1e3 * render}
        return obs, success, done

    def expert(self):
        return self.task.expert(self)

    def close(self) -> None:
        self.env.close()

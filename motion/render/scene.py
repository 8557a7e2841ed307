"""The scene in a private pybullet client: static obstacles, objects, doors and the arm."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from motion.checkers.geometry import LabelFunctions
from motion.errors import MotionError
from motion.quiet import import_pybullet, silenced
from motion.render.framing import Camera, box_bounds, box_corners, is_floor
from motion.render.style import ARM, AWAY, BUTTON, DOOR, FLOOR, GREY, HAND, LIGHT, OBJECT, PRESSED
from motion.world import Obstacle, Shape, World
from motion.world.robot import Kinematics, matrix_quaternion, robot_urdf_path, rpy_matrix


class Scene:
    """The world in one pybullet client, drawn for a given configuration and situation."""

    def __init__(self, world: World, mode: str = "direct") -> None:
        self.p = import_pybullet()
        p = self.p
        self.world = world
        with silenced((1, 2)):
            self.client = p.connect(p.GUI if mode == "gui" else p.DIRECT)
        if self.client < 0:
            raise MotionError(f"pybullet cannot open a {mode.upper()} client")
        try:
            self._load()
        except Exception:
            self.close()
            raise

    def _load(self) -> None:
        p = self.p
        cid = self.client
        robot = self.world.robot
        self.kin = Kinematics(robot)
        self.robot_pose = (
            list(robot.base.xyz),
            matrix_quaternion(rpy_matrix(robot.base.rpy)),
        )
        with silenced((1, 2)):
            self.robot = p.loadURDF(
                str(robot_urdf_path(robot)),
                basePosition=robot.base.xyz,
                baseOrientation=self.robot_pose[1],
                useFixedBase=True,
                flags=p.URDF_USE_IMPLICIT_CYLINDER,
                physicsClientId=cid,
            )
        if self.robot < 0:
            raise MotionError("pybullet cannot load the robot's URDF for rendering")
        self.joint_ids = list(self.kin.model.movable)
        hand_links = self.kin.hand_links
        self.robot_links = list(range(-1, p.getNumJoints(self.robot, physicsClientId=cid)))
        for link in self.robot_links:
            colour = HAND if link in hand_links else ARM
            p.changeVisualShape(self.robot, link, rgbaColor=colour, physicsClientId=cid)
        # links drawn but without a collision shape have no bounding box to window them by
        visual_links = {v[1] for v in p.getVisualShapeData(self.robot, physicsClientId=cid)}
        self.boxed_links = [
            link
            for link in self.robot_links
            if p.getCollisionShapeData(self.robot, link, physicsClientId=cid)
        ]
        self.windowable = visual_links <= set(self.boxed_links)
        self.movable: dict[str, tuple[int, Obstacle]] = {}
        self.statics: dict[int, tuple[list[float], tuple[float, ...]]] = {}  # body -> pose
        for obstacle in self.world.obstacles:
            box = box_bounds(obstacle.shape, obstacle.pose.xyz, obstacle.pose.rpy)
            colour = DOOR if obstacle.movable else FLOOR if is_floor(self.world, box) else GREY
            body = self._body(obstacle.shape, obstacle.pose.xyz, obstacle.pose.rpy, colour)
            self.statics[body] = (
                list(obstacle.pose.xyz),
                matrix_quaternion(rpy_matrix(obstacle.pose.rpy)),
            )
            if obstacle.movable:
                self.movable[obstacle.name] = (body, obstacle)
        self.labels = LabelFunctions(self.world)
        atoms = list(self.labels.atoms)
        self.buttons: dict[str, tuple[int, tuple[int, ...]]] = {}  # object -> (body, columns)
        self.object_bodies: dict[str, int] = {}
        for obj in self.world.objects:
            columns = tuple(
                atoms.index(la.atom)
                for la in self.world.labels
                if la.kind == "hand_near" and la.object == obj.name
            )
            colour = BUTTON if columns else OBJECT
            body = self._body(Shape("box", size=obj.size), obj.pose.xyz, obj.pose.rpy, colour)
            self.object_bodies[obj.name] = body
            self.statics[body] = (list(obj.pose.xyz), matrix_quaternion(rpy_matrix(obj.pose.rpy)))
            if columns:
                self.buttons[obj.name] = (body, columns)
        self.shown: dict[str, bool] = {name: True for name in self.movable}
        self.lit: dict[str, bool] = {name: False for name in self.buttons}

    def _body(
        self, shape: Shape, xyz: Sequence[float], rpy: Sequence[float], colour: tuple[float, ...]
    ) -> int:
        p = self.p
        cid = self.client
        if shape.kind == "box":
            vis = p.createVisualShape(
                p.GEOM_BOX,
                halfExtents=[s / 2 for s in shape.size],
                rgbaColor=colour,
                physicsClientId=cid,
            )
        elif shape.kind == "sphere":
            vis = p.createVisualShape(
                p.GEOM_SPHERE, radius=shape.radius, rgbaColor=colour, physicsClientId=cid
            )
        elif shape.kind == "cylinder":
            vis = p.createVisualShape(
                p.GEOM_CYLINDER,
                radius=shape.radius,
                length=shape.length,
                rgbaColor=colour,
                physicsClientId=cid,
            )
        else:
            with silenced((1, 2)):
                vis = p.createVisualShape(
                    p.GEOM_MESH,
                    fileName=shape.mesh,
                    meshScale=list(shape.scale),
                    rgbaColor=colour,
                    physicsClientId=cid,
                )
        if vis < 0:
            raise MotionError(f"pybullet cannot create a {shape.kind} visual shape")
        return p.createMultiBody(
            baseMass=0.0,
            baseVisualShapeIndex=vis,
            basePosition=list(xyz),
            baseOrientation=matrix_quaternion(rpy_matrix(rpy)),
            physicsClientId=cid,
        )

    def lit_objects(self, qs: np.ndarray) -> list[frozenset[str]]:
        """Per configuration, the objects one of whose `hand_near` labels holds."""
        truth = self.labels.truth(self.kin.hand_points(np.atleast_2d(qs)))
        return [
            frozenset(
                name for name, (_b, cols) in self.buttons.items() if any(row[c] for c in cols)
            )
            for row in truth
        ]

    def set_joints(self, q: np.ndarray) -> None:
        p = self.p
        for value, joint in zip(np.asarray(q, dtype=float).tolist(), self.joint_ids, strict=True):
            p.resetJointState(self.robot, joint, value, physicsClientId=self.client)

    def show(self, present: frozenset[str]) -> None:
        """Show the movable obstacles in `present`, hide the others."""
        p = self.p
        for name, (body, obstacle) in self.movable.items():
            visible = name in present
            if visible != self.shown[name]:
                xyz = obstacle.pose.xyz if visible else AWAY
                p.resetBasePositionAndOrientation(
                    body, xyz, self.statics[body][1], physicsClientId=self.client
                )
                self.shown[name] = visible

    def light(self, lit: frozenset[str]) -> None:
        """Colour the buttons in `lit` as pressed, the others plain."""
        for name, (body, _cols) in self.buttons.items():
            on = name in lit
            if on != self.lit[name]:
                self.p.changeVisualShape(
                    body, -1, rgbaColor=PRESSED if on else BUTTON, physicsClientId=self.client
                )
                self.lit[name] = on

    def pose(self, q: np.ndarray, present: frozenset[str]) -> None:
        """Put the arm at `q`, show the movable obstacles in `present`, light the buttons
        whose label holds."""
        self.set_joints(q)
        self.show(present)
        self.light(self.lit_objects(np.asarray(q, dtype=float)[None, :])[0])

    def place_robot(self, here: bool) -> None:
        xyz = self.robot_pose[0] if here else list(AWAY)
        self.p.resetBasePositionAndOrientation(
            self.robot, xyz, self.robot_pose[1], physicsClientId=self.client
        )

    def place_statics(self, here: bool) -> None:
        """Put every body but the robot back (the movable ones as `show` left them), or away."""
        movable_bodies = {body: name for name, (body, _o) in self.movable.items()}
        for body, (xyz, orn) in self.statics.items():
            name = movable_bodies.get(body)
            at = xyz if here and (name is None or self.shown[name]) else list(AWAY)
            self.p.resetBasePositionAndOrientation(body, at, orn, physicsClientId=self.client)

    def draw(
        self,
        size: tuple[int, int],
        view: Sequence[float],
        projection: Sequence[float],
        segmentation: bool = True,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """(rgb (H, W, 3) uint8, depth (H, W) float32 (1.0 where nothing is drawn),
        segmentation (H, W) int32 body ids (-1: nothing), None unless asked)."""
        p = self.p
        width, height = size
        result = p.getCameraImage(
            width,
            height,
            list(view),
            list(projection),
            renderer=p.ER_TINY_RENDERER,
            shadow=0,
            lightDirection=LIGHT,
            flags=0 if segmentation else p.ER_NO_SEGMENTATION_MASK,
            physicsClientId=self.client,
        )
        rgba = np.reshape(np.asarray(result[2], dtype=np.uint8), (height, width, 4))
        depth = np.reshape(np.asarray(result[3], dtype=np.float32), (height, width))
        seg = None
        if segmentation:
            seg = np.reshape(np.asarray(result[4], dtype=np.int32), (height, width))
        return rgba[:, :, :3].copy(), depth, seg

    def image(
        self, size: tuple[int, int], view: Sequence[float], projection: Sequence[float]
    ) -> np.ndarray:
        return self.draw(size, view, projection)[0]

    def robot_window(self, cam: Camera) -> tuple[int, int, int, int] | None:
        """The pixels (x0, y0, w, h) the robot's links' bounding boxes project to (with a
        margin), the whole picture when they cannot be bounded, None when out of sight."""
        width, height = cam.size
        if not self.windowable:
            return (0, 0, width, height)
        boxes = [
            np.asarray(self.p.getAABB(self.robot, link, physicsClientId=self.client), dtype=float)
            for link in self.boxed_links
        ]
        pixels, front = cam.project(np.concatenate([box_corners(b) for b in boxes]))
        if not front.all():
            return (0, 0, width, height)
        x0 = max(int(math.floor(pixels[:, 0].min())) - 3, 0)
        y0 = max(int(math.floor(pixels[:, 1].min())) - 3, 0)
        x1 = min(int(math.ceil(pixels[:, 0].max())) + 3, width)
        y1 = min(int(math.ceil(pixels[:, 1].max())) + 3, height)
        if x1 <= x0 or y1 <= y0:
            return None
        return (x0, y0, x1 - x0, y1 - y0)

    def close(self) -> None:
        if self.client >= 0:
            try:
                self.p.disconnect(physicsClientId=self.client)
            except Exception:  # noqa: BLE001 - already gone
                pass
            self.client = -1



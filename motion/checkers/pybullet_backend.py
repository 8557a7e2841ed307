"""The pybullet collision backend: a private physics client in DIRECT mode per checker.

The robot is loaded from its URDF (a generated arm's URDF is written to the cache directory)
with a fixed base; obstacles and objects are static multibodies (boxes, spheres, cylinders,
meshes as convex hulls). For each configuration the joints are reset and
`getClosestPoints` is asked, per scene body, for the pairs within `margin`, and per checked
link pair for self-collision. pybullet ids never leave this module.
"""

from __future__ import annotations

import numpy as np

from motion.checkers.collision import CheckerBase, ContactArrays
from motion.checkers.fcl_backend import self_collision_pairs
from motion.errors import MotionError
from motion.quiet import import_pybullet, silenced
from motion.world import Shape, World
from motion.world.robot import matrix_quaternion, robot_urdf_path, rpy_matrix

_OWNER_STATIC = -1
_OWNER_OBJECT = -2


class PybulletChecker(CheckerBase):
    def __init__(self, world: World, margin: float = 0.0) -> None:
        self.p = import_pybullet()
        p = self.p
        self._bind(world, margin)
        self.client = -1
        with silenced((1, 2)):
            self.client = p.connect(p.DIRECT)
        if self.client < 0:
            raise MotionError("pybullet: cannot open a DIRECT physics client")
        try:
            self._load()
        except Exception:
            self.close()
            raise

    def _load(self) -> None:
        p = self.p
        cid = self.client
        robot = self.world.robot
        urdf = str(robot_urdf_path(robot))
        orientation = matrix_quaternion(rpy_matrix(robot.base.rpy))
        with silenced((1, 2)):
            self.body = p.loadURDF(
                urdf,
                basePosition=robot.base.xyz,
                baseOrientation=orientation,
                useFixedBase=True,
                # collision shapes only: the visual meshes cost most of the load (the Panda's
                # 0.2 s of 0.23 s) and no check reads them
                flags=p.URDF_USE_IMPLICIT_CYLINDER | p.URDF_IGNORE_VISUAL_SHAPES,
                physicsClientId=cid,
            )
        if self.body < 0:
            raise MotionError(f"pybullet cannot load the URDF {urdf!r}")
        names = [
            p.getJointInfo(self.body, j, physicsClientId=cid)[1].decode()
            for j in range(p.getNumJoints(self.body, physicsClientId=cid))
        ]
        model = self.kin.model
        if tuple(names) != tuple(j.name for j in model.joints):
            raise MotionError(
                f"pybullet numbers the joints of {urdf!r} differently from the URDF parser"
            )
        self.joint_ids = list(model.movable)
        self.hand_links = frozenset(self.kin.hand_links)
        self.pairs = self_collision_pairs(self.world, self.kin)
        self.scene: list[tuple[int, int]] = []  # (body id, owner)
        movable = self.world.movable_names
        for obstacle in self.world.obstacles:
            owner = movable.index(obstacle.name) if obstacle.movable else _OWNER_STATIC
            self.scene.append((self._static_body(obstacle.shape, obstacle.pose), owner))
        for obj in self.world.objects:
            shape = Shape("box", size=obj.size)
            self.scene.append((self._static_body(shape, obj.pose), _OWNER_OBJECT))

    def _static_body(self, shape: Shape, pose: object) -> int:
        p = self.p
        cid = self.client
        if shape.kind == "box":
            col = p.createCollisionShape(
                p.GEOM_BOX, halfExtents=[s / 2 for s in shape.size], physicsClientId=cid
            )
        elif shape.kind == "sphere":
            col = p.createCollisionShape(p.GEOM_SPHERE, radius=shape.radius, physicsClientId=cid)
        elif shape.kind == "cylinder":
            col = p.createCollisionShape(
                p.GEOM_CYLINDER, radius=shape.radius, height=shape.length, physicsClientId=cid
            )
        else:
            with silenced((1, 2)):
                col = p.createCollisionShape(
                    p.GEOM_MESH,
                    fileName=shape.mesh,
                    meshScale=list(shape.scale),
                    physicsClientId=cid,
                )
        if col < 0:
            raise MotionError(f"pybullet cannot create a {shape.kind} collision shape")
        xyz = pose.xyz  # type: ignore[attr-defined]
        rpy = pose.rpy  # type: ignore[attr-defined]
        return p.createMultiBody(
            baseMass=0.0,
            baseCollisionShapeIndex=col,
            basePosition=xyz,
            baseOrientation=matrix_quaternion(rpy_matrix(rpy)),
            physicsClientId=cid,
        )

    def _set(self, q: np.ndarray) -> None:
        if len(q) != len(self.joint_ids):
            raise MotionError(f"{len(q)} joint values for {len(self.joint_ids)} joints")
        # one call for every joint (a quarter of the time of one resetJointState per joint)
        self.p.resetJointStatesMultiDof(self.body, self.joint_ids, [[v] for v in q.tolist()],
                                        physicsClientId=self.client)

    def _check(self) -> tuple[bool, int]:
        p = self.p
        cid = self.client
        margin = self.margin
        query = max(margin, 0.0)
        movable = 0
        for body, owner in self.scene:
            points = p.getClosestPoints(self.body, body, query, physicsClientId=cid)
            for point in points:
                if point[8] > margin:
                    continue
                link = point[3]
                if owner == _OWNER_OBJECT:
                    if link not in self.hand_links:
                        return True, movable
                elif owner == _OWNER_STATIC:
                    return True, movable
                else:
                    movable |= 1 << owner
        for a, b in self.pairs:
            points = p.getClosestPoints(
                self.body, self.body, query, linkIndexA=a, linkIndexB=b, physicsClientId=cid
            )
            if any(point[8] <= margin for point in points):
                return True, movable
        return False, movable

    def contact_arrays(self, qs: np.ndarray) -> ContactArrays:
        qs = self._as_batch(qs)
        count = len(qs)
        static = self.limits_violated(qs)
        movable = np.zeros(count, dtype=np.int64)
        for i in range(count):
            self._set(qs[i])
            hit_static, hit_movable = self._check()
            static[i] |= hit_static
            movable[i] = hit_movable
        labels = self.labels.masks(self.kin.hand_points(qs))
        return self._arrays(static, movable, labels)

    def link_frames(self, q: np.ndarray) -> np.ndarray:
        """(links, 4, 4) world frames of links 0.. as pybullet computes them (for tests)."""
        p = self.p
        self._set(np.asarray(q, dtype=float))
        out = []
        for j in range(len(self.kin.model.links)):
            state = p.getLinkState(
                self.body, j, computeForwardKinematics=True, physicsClientId=self.client
            )
            frame = np.eye(4)
            frame[:3, 3] = state[4]
            frame[:3, :3] = np.asarray(p.getMatrixFromQuaternion(state[5])).reshape(3, 3)
            out.append(frame)
        return np.array(out)

    def close(self) -> None:
        if self.client >= 0:
            try:
                self.p.disconnect(physicsClientId=self.client)
            except Exception:  # noqa: BLE001 - the client is gone already
                pass
            self.client = -1

    def __del__(self) -> None:
        self.close()

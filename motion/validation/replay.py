"""`PybulletReplay`: the world in a private pybullet client, a robot configuration set and what
it touches read back (the exact check every decoded trajectory is validated by)."""

from __future__ import annotations

import numpy as np

from motion.world import World

BOX_SLACK = 1e-3  # metres: the replay's broadphase grows every box by this much


class PybulletReplay:
    """A pybullet scene (DIRECT mode) that names what the robot meets in a configuration.

    It reuses the pybullet backend's loading (robot URDF with a fixed base, one static body per
    obstacle and object) and asks `getClosestPoints` for every pair within 0, without stopping
    at the first contact, so a failure can say which link met which body.

    A broadphase first: the scene bodies' axis-aligned boxes (pybullet's `getAABB`, which
    contains each shape with its collision margin) are read once, the robot links' per
    configuration, and the exact query runs only for a body (or a self-collision pair) whose
    box overlaps a link's box, grown by `BOX_SLACK`. Two shapes in contact have overlapping
    boxes, so the contacts named are exactly those of the query over every pair. The scene
    bodies do not move during a replay; one that does must call `refresh_boxes`."""

    def __init__(self, world: World) -> None:
        from motion.checkers.pybullet_backend import PybulletChecker

        self.world = world
        self.checker = PybulletChecker(world)
        self.p = self.checker.p
        model = self.checker.kin.model
        self.link_names = list(model.links)
        self.root_name = model.root
        self.hand_index = self.checker.kin.hand_index
        self.hand_offset = np.asarray(world.robot.hand_offset, dtype=float)
        n_obstacles = len(world.obstacles)
        self.bodies: list[tuple[int, str, str, str | None]] = []  # (id, kind, name, condition)
        for index, (body, _owner) in enumerate(self.checker.scene):
            if index < n_obstacles:
                obstacle = world.obstacles[index]
                kind = "movable" if obstacle.movable else "static"
                self.bodies.append((body, kind, obstacle.name, obstacle.condition_text))
            else:
                obj = world.objects[index - n_obstacles]
                self.bodies.append((body, "object", obj.name, None))
        p = self.p
        cid = self.checker.client
        self.robot_links = tuple(range(-1, p.getNumJoints(self.checker.body, physicsClientId=cid)))
        rows = {link: row for row, link in enumerate(self.robot_links)}
        pairs = list(self.checker.pairs)
        self.pair_rows = (
            np.array([rows[a] for a, _b in pairs], dtype=np.intp),
            np.array([rows[b] for _a, b in pairs], dtype=np.intp),
        )
        self.body_low = np.empty((len(self.bodies), 3))
        self.body_high = np.empty((len(self.bodies), 3))
        self.refresh_boxes()

    def refresh_boxes(self) -> None:
        """Read the scene bodies' boxes again (after a body moved)."""
        p = self.p
        cid = self.checker.client
        for i, (body, _kind, _name, _condition) in enumerate(self.bodies):
            low, high = p.getAABB(body, -1, physicsClientId=cid)
            self.body_low[i] = low
            self.body_high[i] = high
        self.body_low -= BOX_SLACK
        self.body_high += BOX_SLACK

    def link_boxes(self) -> tuple[np.ndarray, np.ndarray]:
        """The robot links' boxes (rows in `robot_links` order) in the configuration last
        `set`."""
        p = self.p
        cid = self.checker.client
        robot = self.checker.body
        boxes = [p.getAABB(robot, link, physicsClientId=cid) for link in self.robot_links]
        low = np.array([box[0] for box in boxes])
        high = np.array([box[1] for box in boxes])
        return low, high

    def link_name(self, index: int) -> str:
        return self.root_name if index < 0 else self.link_names[index]

    def set(self, q: np.ndarray) -> None:
        self.checker._set(np.asarray(q, dtype=float))

    def hand_point(self) -> np.ndarray:
        """The hand point of the configuration last `set`, from pybullet's kinematics."""
        p = self.p
        cid = self.checker.client
        if self.hand_index < 0:
            pos, orn = p.getBasePositionAndOrientation(self.checker.body, physicsClientId=cid)
        else:
            state = p.getLinkState(
                self.checker.body,
                self.hand_index,
                computeForwardKinematics=True,
                physicsClientId=cid,
            )
            pos, orn = state[4], state[5]
        rot = np.asarray(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
        return np.asarray(pos, dtype=float) + rot @ self.hand_offset

    def meets(self) -> list[tuple[str, str, str, str | None]]:
        """Every (link, body kind, body name, condition) in contact in the configuration last
        `set`; self-collisions are `(link, "self", other link, None)`."""
        p = self.p
        cid = self.checker.client
        robot = self.checker.body
        found: list[tuple[str, str, str, str | None]] = []
        seen: set[tuple[int, int]] = set()
        low, high = self.link_boxes()
        # near[link row, body]: the boxes overlap
        near = np.all(
            (low[:, None, :] <= self.body_high[None, :, :])
            & (self.body_low[None, :, :] <= high[:, None, :]),
            axis=2,
        )
        for index in np.flatnonzero(near.any(axis=0)).tolist():
            body, kind, name, condition = self.bodies[index]
            for point in p.getClosestPoints(robot, body, 0.0, physicsClientId=cid):
                if point[8] > 0.0 or (point[3], body) in seen:
                    continue
                seen.add((point[3], body))
                found.append((self.link_name(point[3]), kind, name, condition))
        low -= BOX_SLACK
        high += BOX_SLACK
        rows_a, rows_b = self.pair_rows  # the pairs' links' rows in the boxes
        overlap = np.all((low[rows_a] <= high[rows_b]) & (low[rows_b] <= high[rows_a]), axis=1)
        for index in np.flatnonzero(overlap).tolist():
            a, b = self.checker.pairs[index]
            points = p.getClosestPoints(
                robot, robot, 0.0, linkIndexA=a, linkIndexB=b, physicsClientId=cid
            )
            if any(point[8] <= 0.0 for point in points):
                found.append((self.link_name(a), "self", self.link_name(b), None))
        return found

    def is_hand_link(self, link: str) -> bool:
        names = {self.link_name(i) for i in self.checker.hand_links}
        return link in names

    def close(self) -> None:
        self.checker.close()

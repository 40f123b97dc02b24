"""interplay's side of highway-env: one environment at a true 10 Hz, stable vehicle ids, y-up output.

Loaded by traffic/src/pybridge.rs; the Rust side sees only tuples of plain values.
"""
import json
import warnings

warnings.filterwarnings("ignore")

import gymnasium as gym  # noqa: E402
import highway_env  # noqa: E402,F401  (registers the envs)

gym.register_envs(highway_env)

SAMPLE_STEP_M = 2.0


class Session:
    def __init__(self, env_id, config_json, seed, ego_driver):
        config = json.loads(config_json)
        # 10 Hz for real: one policy step = simulation_frequency // policy_frequency frames of
        # 1 / simulation_frequency s. 15 / 10 would advance 1/15 s per step.
        config["policy_frequency"] = 10
        if config.get("simulation_frequency") not in (10, 20):
            config["simulation_frequency"] = 20
        self.env = gym.make(env_id, config=config)
        self.env.reset(seed=int(seed))
        u = self.env.unwrapped
        self.idle = u.action_type.actions_indexes["IDLE"]
        if ego_driver == "idm":
            self._ego_to_idm(u, lane_changes=env_id not in ("intersection-v0",))
        self.names = {}
        self.alive = []  # keeps every named vehicle alive, so id() is never reused within a run

    @staticmethod
    def _ego_to_idm(u, lane_changes):
        """The ego drives like the env's other vehicles (IDM + MOBIL) instead of holding its lane and speed
        blindly; a commanded target speed becomes its desired speed."""
        from highway_env.vehicle.behavior import IDMVehicle

        old = u.vehicle
        new = IDMVehicle.create_from(old)
        new.route = getattr(old, "route", None)
        new.enable_lane_change = lane_changes
        u.road.vehicles[u.road.vehicles.index(old)] = new
        u.controlled_vehicles[0] = new

    def _name(self, v):
        u = self.env.unwrapped
        if v is u.vehicle:
            return "ego"
        key = id(v)
        name = self.names.get(key)
        if name is None:
            name = "hw%d" % len(self.names)
            self.names[key] = name
            self.alive.append(v)
        return name

    def step(self, target_speed):
        u = self.env.unwrapped
        if target_speed is not None and hasattr(u.vehicle, "target_speed"):
            u.vehicle.target_speed = float(target_speed)
        _, _, terminated, truncated, _ = self.env.step(self.idle)
        return bool(terminated or truncated)

    def take_ego_control(self):
        """The ego becomes a plain ControlledVehicle: it keeps to its lane and route and tracks the commanded
        target speed, blind to every other vehicle (no IDM, no lane changes of its own). Its desired speed is
        the target speed it had."""
        from highway_env.vehicle.controller import ControlledVehicle

        u = self.env.unwrapped
        old = u.vehicle
        new = ControlledVehicle.create_from(old)
        u.road.vehicles[u.road.vehicles.index(old)] = new
        u.controlled_vehicles[0] = new
        self.desired_speed = float(old.target_speed)

    def ego_path(self, ahead_m):
        """The centreline the ego will follow, y-up: from 10 m behind it on its lane to about ahead_m ahead,
        along its route (or the road's next lanes, chosen with a copy of the road's random generator, as the
        vehicle itself would choose them); every vertex with the ego's desired speed."""
        import copy

        u = self.env.unwrapped
        v = u.vehicle
        net = u.road.network
        rng = copy.deepcopy(u.road.np_random)
        index = v.lane_index
        lane = net.get_lane(index)
        s, _ = lane.local_coordinates(v.position)
        start = max(0.0, s - 10.0)
        pts = []
        covered = -10.0
        for _ in range(8):
            length = lane.length
            n = max(2, int((length - start) // SAMPLE_STEP_M) + 1)
            for k in range(n):
                p = lane.position(start + (length - start) * k / (n - 1), 0.0)
                pts.append([float(p[0]), -float(p[1])])
            covered += length - start
            if covered > ahead_m:
                break
            try:
                index = net.next_lane(index, route=list(v.route) if v.route else None, position=v.position, np_random=rng)
            except Exception:
                break
            lane = net.get_lane(index)
            start = 0.0
        return pts, [self.desired_speed] * len(pts)

    def rollout(self, steps, ego_speed):
        """A deep copy of the env simulated `steps` steps with the ego holding ego_speed; the original is
        untouched. Rows as read(), named as in the original (vehicles born in the copy get names of their
        own)."""
        import copy

        memo = {}
        env = copy.deepcopy(self.env, memo)
        names = {}
        for v in self.alive:
            c = memo.get(id(v))
            if c is not None:
                names[id(c)] = self.names[id(v)]
        u = env.unwrapped
        out = []
        for _ in range(int(steps)):
            if hasattr(u.vehicle, "target_speed"):
                u.vehicle.target_speed = float(ego_speed)
            _, _, terminated, truncated, _ = env.step(self.idle)
            rows = []
            for v in u.road.vehicles:
                if v is u.vehicle:
                    name = "ego"
                else:
                    name = names.setdefault(id(v), "rollout%d" % len(names))
                rows.append(self._row(v, name, v is u.vehicle))
            out.append(rows)
            if terminated or truncated:
                break
        env.close()
        return out

    @staticmethod
    def _row(v, name, is_ego):
        return (
            name,
            float(v.position[0]),
            -float(v.position[1]),  # y-down -> y-up
            -float(v.heading),
            float(v.speed),
            float(v.LENGTH),
            float(v.WIDTH),
            type(v).__name__,
            is_ego,
        )

    def read(self):
        u = self.env.unwrapped
        rows = []
        for v in u.road.vehicles:
            rows.append(self._row(v, self._name(v), v is u.vehicle))
        return float(u.time), rows

    def lanes(self):
        u = self.env.unwrapped
        out = []
        for start, ends in u.road.network.graph.items():
            for end, lanes in ends.items():
                for i, lane in enumerate(lanes):
                    n = max(2, int(lane.length // SAMPLE_STEP_M) + 1)
                    ss = [lane.length * k / (n - 1) for k in range(n)]
                    w = float(lane.width_at(0.0))

                    def at(s, lat):
                        p = lane.position(s, lat)
                        return [float(p[0]), -float(p[1])]

                    out.append((
                        "%s_%s_%d" % (start, end, i),
                        [at(s, 0.0) for s in ss],
                        [at(s, -w / 2) for s in ss],
                        [at(s, w / 2) for s in ss],
                        w,
                        float(getattr(lane, "speed_limit", 0.0) or 0.0),
                        (int(lane.line_types[0]), int(lane.line_types[1])),
                    ))
        return out

"""The expert that labels DAgger states: it knows the true map.

For a one-step direction it takes the action that lies on the shortest path
to the goal: the least path length of the action plus the true cost-to-go
from the action's end, among the actions that bring the chair at least
min_progress_m nearer the goal (by the true cost-to-go) when any does. Near
the goal the actions on the mapper's grid may all be poor (the room beyond
a door is still unknown, its only action a long one to a frontier): the
least total alone then picks a short step back, from whose end it picks a
step in again, and the chair rocks in the doorway.

For an intermediate step of a multi-step behaviour (`navigate(type:hallway)`
then `navigate(type:kitchen)`) the step's target is the first region of the
route with the step's type, and it stops there.
The expert stops when the chair is at its target.
"""
import numpy as np
from sim.geometry import distance_to_boundary

from .belief import Belief
from .features import ARRIVE_DEPTH_M, ground, grounded_share
from .gridplan import distances_from
from .truemap import floor_planning_grid


class Expert:
    def __init__(self, world, direction, resolution: float = 0.1, arrive_inset_m: float = ARRIVE_DEPTH_M,
                 min_progress_m: float = 0.5):
        from sim.floorgrid import goal_mask
        self.world, self.direction = world, direction
        self.grid, fg = floor_planning_grid(world, resolution)
        self.inset, self.min_progress_m = arrive_inset_m, min_progress_m
        mask = goal_mask(world, fg, direction.goal, direction.radius)
        self._goal_cells = np.flatnonzero(mask.ravel())
        if not len(self._goal_cells):
            raise ValueError(f"{direction.source}: goal {direction.goal} has no free cell in {world.name}")
        self._fields = {}
        kind, gid = next(iter(direction.goal.items()))
        # A region goal's cost-to-go leads where arrived() holds (arrive_inset_m
        # inside), not to its edge: at the edge every action the mapper's grid
        # offers may lead away, and the chair stood in the doorway of its goal.
        if kind == "region" and len(self.grid.cells_in_polygon(world.region_by_id(gid).polygon, self.inset)):
            self._fields[None] = self._field(gid)
        else:
            self._fields[None] = distances_from(self.grid, self._goal_cells, with_paths=False).dist

    # -- targets ---------------------------------------------------------------
    def target_region(self, step_type: str | None, final: bool) -> str | None:
        """World region id the current step aims at (None: the direction's goal)."""
        if final or step_type is None:
            return None
        start = self.direction.start_pose(self.world)
        here = self.world.region_at(start[0], start[1])
        for rid in self.direction.route:
            if (here is None or rid != here.id) and self.world.region_by_id(rid).type == step_type:
                return rid
        return None

    def _field(self, region_id):
        if region_id not in self._fields:
            cells = self.grid.cells_in_polygon(self.world.region_by_id(region_id).polygon, self.inset)
            self._fields[region_id] = distances_from(self.grid, cells, with_paths=False).dist
        return self._fields[region_id]

    def cost_to_go(self, xy, region_id=None) -> np.ndarray:
        """True path length (m) from each point to the target; points off the
        free plan take their nearest free cell's value plus the gap."""
        field = self._field(region_id)
        xy = np.atleast_2d(np.asarray(xy, float))
        r, c = self.grid.cell_of(xy)
        d = field[r * self.grid.shape[1] + c]
        bad = ~np.isfinite(d)
        if bad.any():
            finite = np.flatnonzero(np.isfinite(field))
            pts = self.grid.xy_of(finite)
            for i in np.flatnonzero(bad):
                gap = np.hypot(*(pts - xy[i]).T)
                k = int(np.argmin(gap))
                d[i] = field[finite[k]] + gap[k]
        return d

    def arrived(self, xy, region_id=None) -> bool:
        """At the target: well inside a region (arrive_inset_m from its walls,
        so odometry drift does not leave the chair in the doorway), within
        the radius of a landmark or point."""
        x, y = float(xy[0]), float(xy[1])
        if region_id is None:
            kind, gid = next(iter(self.direction.goal.items()))
            if kind != "region":
                target = (np.asarray(gid, float) if kind == "point" else
                          next(l.at for l in self.world.landmarks if l.id == gid))
                return float(np.hypot(x - target[0], y - target[1])) <= self.direction.radius
            region_id = gid
        poly = self.world.region_by_id(region_id).polygon
        return bool(self.world.region_by_id(region_id).contains(x, y)) and \
            distance_to_boundary((x, y), poly) >= self.inset

    # -- labelling --------------------------------------------------------------
    def _step_target(self, step, belief: Belief | None, chair_xy, final: bool) -> str | None:
        """World region id the step aims at (None: the direction's goal). A
        step naming a region id takes the type its samples give that region."""
        step_type = None
        if step.target is not None:
            step_type = step.target.type
            if step_type is None and belief is not None:
                regions = [ground(s, step.target, chair_xy) for s in belief.samples]
                step_type = next((r.type for r in regions if r is not None), None)
        return self.target_region(step_type, final)

    def label(self, actions, chair_xy, step, belief: Belief, final: bool) -> int:
        """Index of the expert's action among actions (actions[0] is stop)."""
        return self.judge(actions, chair_xy, step, belief, final)[0]

    def misled(self, belief: Belief, step, chair_xy_local, to_world, final: bool) -> float:
        """Weight of the map samples whose landmark for this step is an
        observed region that is not the expert's target (its centre, in the
        world, more than 1 m outside the target region): the direction was
        grounded to the wrong place ("the office next to the kitchen" to the
        office it was said in). No policy over such a belief can follow the
        expert, whose true-map action then drives away from the landmark."""
        if step.target is None or belief is None:
            return 0.0
        target = self._step_target(step, belief, chair_xy_local, final)
        if target is None:
            kind, gid = next(iter(self.direction.goal.items()))
            if kind != "region":
                return 0.0
            target = gid
        region = self.world.region_by_id(target)

        def elsewhere(r) -> bool:
            x, y = to_world(r.center)
            return not region.contains(x, y) and distance_to_boundary((x, y), region.polygon) > 1.0
        return grounded_share(belief, step.target, chair_xy_local, lambda r, _: r.observed and elsewhere(r))

    def judge(self, actions, chair_xy, step, belief: Belief, final: bool) -> tuple:
        """(the expert's action, every action's regret in m).

        An action's true cost is its length plus the true cost-to-go from its
        end; stop costs 0 once arrived and is infinite before (it fails the
        direction). The regret is how much more than the expert's action an
        action costs: inf for stop before arrival (it fails). An action the
        expert rules out for making no progress also pays min_progress_m on
        top: by its myopic total it can even look better than the expert's
        (the step back at the door), yet following such steps rocks the
        chair in place."""
        target = self._step_target(step, belief, chair_xy, final)
        total = np.full(len(actions), np.inf)
        moving = [i for i, a in enumerate(actions) if a.kind != "stop"]
        if moving:
            ends = np.array([actions[i].end for i in moving])
            ctg = self.cost_to_go(ends, target)
            total[moving] = np.array([actions[i].length for i in moving]) + ctg
        if self.arrived(chair_xy, target) or not moving:
            total[0] = 0.0
            return 0, total - total[0]
        nearer = ctg <= self.cost_to_go(chair_xy, target)[0] - self.min_progress_m
        ruled_out = np.array(moving)[~nearer] if nearer.any() else np.array([], int)
        allowed = total.copy()
        allowed[ruled_out] = np.inf
        best = int(np.argmin(allowed))
        regret = np.maximum(total - total[best], 0.0)
        regret[ruled_out] += self.min_progress_m
        return best, regret

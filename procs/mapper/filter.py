"""The Rao-Blackwellized particle filter over semantic maps (paper, section
"Semantic Mapping", eqs. (4)-(10)).

Each particle is a sample of the topology (which regions language added,
what every annotation slot is grounded to) with a Gaussian over the metric
placement of each hypothesised region (mean and isotropic sigma); the
observed topology and its odometry pose graph are shared (topology.py).
Per-particle data are columns of numpy arrays (P particles x K slots), so a
step is a fixed number of vectorised calls whatever P is.

Slots: every symbol of a command opens one or two slots (symbols.py). A
slot's `ref` is the region id it is grounded to in a particle: an observed
region (id = its first node), a hypothesis (id = the slot's deterministic
hypothesis id), or -1 where the particle's sampled annotation set does not
contain the symbol. When an observed region is grounded to a hypothesis,
the hypothesis is removed and every ref to it becomes the observed id.
"""
from dataclasses import dataclass, field

import numpy as np

from ..vocab import REGION_TYPES, RELATIONS
from .geometry import signed_distance
from .inference import (appearance_likelihood, dp_grounding, effective_sample_size,
                        region_appearance_likelihood, sample_constraint, sample_free_placement,
                        sample_rows, systematic_resample)
from .relations import RelationModel, relation_features
from .symbols import HYPOTHESIS_ID_BASE as HYP_BASE, hypothesis_id, parse_symbol, processing_order
from .topology import ObservedTopology, TopologyParams

TYPE_INDEX = {t: i for i, t in enumerate(REGION_TYPES)}


@dataclass
class FilterParams:
    n_particles: int = 100
    dp_alpha: float = 0.05            # DP concentration of annotations: mass of "a region not yet in the map"
    visit_alpha: float = 0.05         # ... of visits: mass of "a visited region language did not mention"
    dp_base: float = 0.1              # compatibility a region never seen would have
    grounding_sigma_m: float = 6.0    # spatial tolerance of grounding a visited region to a hypothesis
    resample_log_change: float = float(np.log(2.0))  # re-sample a constraint when its likelihood moves this much
    resample_extent_change_m: float = 1.0  # ... or its anchor region's box moved or grew this much
    n_candidates: int = 48            # placements scored per sampled constraint
    reach_m: float = 8.0              # candidates lie this far around the anchor region
    sharpness: float = 4.0            # candidate chosen with probability ~ score^sharpness
    free_min_m: float = 2.0           # an unanchored hypothesis lies this far ...
    free_max_m: float = 10.0          # ... to this far from the chair
    unanchored_sigma_m: float = 8.0   # position uncertainty of an unanchored hypothesis
    anchored_sigma_m: float = 2.5     # ... of one placed against a region by a relation
    v_max: float = 0.9                # eq. (10): p(v = 1) with the chair well inside the region
    appearance_edge_m: float = 0.3    # eq. (10): width of the soft edge of p(v = 1)
    epsilon: float = 0.05             # eq. (10): p(other type observed | valid)
    ess_fraction: float = 0.5         # resample when ESS < this * P
    half_extent: dict = field(default_factory=lambda: {"hallway": (8.0, 1.25)})
    default_half_extent: tuple = (2.25, 2.0)
    topology: TopologyParams = field(default_factory=TopologyParams)


@dataclass
class Slot:
    command_id: str
    symbol: str
    role: str          # "figure" or "landmark"
    type: str
    hyp_id: int


@dataclass
class Edge:
    figure: int        # slot index
    landmark: int      # slot index
    relation: int      # index in RELATIONS
    robot: np.ndarray  # chair pose (x, y, yaw) when the command was spoken


class SemanticMapFilter:
    def __init__(self, model: RelationModel, params: FilterParams | None = None, seed: int = 0):
        self.model = model
        self.params = p = params or FilterParams()
        self.rng = np.random.default_rng(seed)
        self.topo = ObservedTopology(p.topology)
        n = p.n_particles
        self.logw = np.zeros(n)
        self.slots: list[Slot] = []
        self.edges: list[Edge] = []
        self.commands: list[str] = []
        self.ref = np.zeros((n, 0), np.int64)
        self.alive = np.zeros((n, 0), bool)
        self.hc = np.zeros((n, 0, 2))
        self.ha = np.zeros((n, 0))
        self.hh = np.zeros((n, 0, 2))
        self.hs = np.zeros((n, 0))
        self.grounded_to = np.zeros((n, 0), np.int64)
        self.edge_lik = np.ones((n, 0))
        self.edge_anchor = np.zeros((n, 0, 4))  # anchor box (center, half) the constraint was sampled against
        self.seen: dict[int, tuple[int, float, float]] = {}   # tag id -> (type index, x, y)
        self.resamples = 0

    @property
    def n(self) -> int:
        return len(self.logw)

    def weights(self) -> np.ndarray:
        w = np.exp(self.logw - self.logw.max())
        return w / w.sum()

    # -- region lookup ------------------------------------------------------
    def _table(self):
        """Every region a ref can name, per particle: ids (N,), types (N,),
        centers (P, N, 2), angles (P, N), halves (P, N, 2); observed regions
        first, then one column per slot's own hypothesis."""
        ids, types, oc, oa, oh = self.topo.boxes()
        n = self.n
        all_ids = np.concatenate([ids, np.array([s.hyp_id for s in self.slots], np.int64)])
        all_types = np.array([TYPE_INDEX[t] for t in types] + [TYPE_INDEX[s.type] for s in self.slots], int)
        c = np.concatenate([np.broadcast_to(oc, (n,) + oc.shape), self.hc], axis=1)
        a = np.concatenate([np.broadcast_to(oa, (n,) + oa.shape), self.ha], axis=1)
        h = np.concatenate([np.broadcast_to(oh, (n,) + oh.shape), self.hh], axis=1)
        return all_ids, all_types, c, a, h

    def _boxes_of(self, ref: np.ndarray, table=None):
        """Boxes (center, angle, half) of the regions ref (P,) names; refs of
        -1 give an arbitrary box (callers mask them)."""
        ids, _, c, a, h = table or self._table()
        order = np.argsort(ids, kind="stable")
        pos = order[np.minimum(np.searchsorted(ids[order], ref), len(ids) - 1)]
        rows = np.arange(self.n)
        return c[rows, pos], a[rows, pos], h[rows, pos]

    def _half(self, region_type: str) -> np.ndarray:
        return np.array(self.params.half_extent.get(region_type, self.params.default_half_extent), float)

    def _obstacles(self):
        _, _, oc, oa, oh = self.topo.boxes()
        return oc, oa, oh

    def _seen(self):
        vals = [self.seen[k] for k in sorted(self.seen)]
        return (np.array([v[1:] for v in vals], float).reshape(-1, 2),
                np.array([v[0] for v in vals], int))

    def _add_slot(self, slot: Slot) -> int:
        n = self.n
        self.slots.append(slot)
        self.ref = np.concatenate([self.ref, np.full((n, 1), -1, np.int64)], axis=1)
        self.alive = np.concatenate([self.alive, np.zeros((n, 1), bool)], axis=1)
        self.hc = np.concatenate([self.hc, np.zeros((n, 1, 2))], axis=1)
        self.ha = np.concatenate([self.ha, np.zeros((n, 1))], axis=1)
        self.hh = np.concatenate([self.hh, np.broadcast_to(self._half(slot.type), (n, 1, 2))], axis=1)
        self.hs = np.concatenate([self.hs, np.zeros((n, 1))], axis=1)
        self.grounded_to = np.concatenate([self.grounded_to, np.full((n, 1), -1, np.int64)], axis=1)
        return len(self.slots) - 1

    # -- annotations ----------------------------------------------------------
    def add_annotations(self, command_id: str, sets: list[tuple[float, list[str]]],
                        robot_pose: tuple[float, float, float]) -> bool:
        """Language annotations as observations (eq. (5)'s annotation proposal,
        and eq. (9)'s annotation factor). sets: (probability, symbols) of each
        annotation set, the top of the language's distribution, renormalised
        here (the language reports only its best sets). Each particle
        samples one set, then grounds each of its symbols with the DP prior:
        to a region of the right type already in its map, or to a new
        hypothesis placed by the relation. Returns False for a command seen
        before (the language process may repeat itself)."""
        if command_id in self.commands:
            return False
        parsed = [(float(pr), [parse_symbol(s) for s in syms]) for pr, syms in sets]
        for pr, _ in parsed:
            if not 0.0 <= pr <= 1.0:
                raise ValueError(f"command {command_id!r}: annotation set probability {pr} not in [0, 1]")
        total = sum(pr for pr, _ in parsed)
        if total > 1.0 + 1e-6:
            raise ValueError(f"command {command_id!r}: annotation set probabilities sum to {total:.3f} > 1")
        if total <= 0.0:
            raise ValueError(f"command {command_id!r}: no annotation set has probability > 0")
        self.commands.append(command_id)
        probs = np.array([pr for pr, _ in parsed])
        choice = sample_rows(np.broadcast_to(probs, (self.n, len(probs))), self.rng)
        union = sorted({s.text: s for _, syms in parsed for s in syms}.values(),
                       key=lambda s: (processing_order(s), s.text))
        robot = np.asarray(robot_pose, float)
        for sym in union:
            active = np.isin(choice, [i for i, (_, syms) in enumerate(parsed)
                                      if sym.text in {s.text for s in syms}])
            if sym.figure and sym.landmark:
                self._ground_relation(command_id, sym, active, robot)
                continue
            role, kind = ("figure", sym.figure) if sym.figure else ("landmark", sym.landmark)
            k = self._add_slot(Slot(command_id, sym.text, role, kind, hypothesis_id(command_id, sym.text, role)))
            self._ground_slot(k, active, robot)
        self._normalise_and_resample()
        return True

    def _ground_relation(self, command_id: str, sym, active: np.ndarray, robot: np.ndarray) -> None:
        """figure(relation(landmark)): ground the landmark, then the figure
        against it; where the particle knows a region of the figure's type
        but none of the landmark's (a kitchen seen, no hallway yet), the
        figure first and the landmark placed against it."""
        lm = self._add_slot(Slot(command_id, sym.text, "landmark", sym.landmark,
                                 hypothesis_id(command_id, sym.text, "landmark")))
        fig = self._add_slot(Slot(command_id, sym.text, "figure", sym.figure,
                                  hypothesis_id(command_id, sym.text, "figure")))
        edge = Edge(fig, lm, RELATIONS.index(sym.relation), robot)
        table = self._table()
        known = {k: self._candidates(k, table)[1].any(axis=1) for k in (lm, fig)}
        figure_first = active & ~known[lm] & known[fig]
        landmark_first = active & ~figure_first
        self._ground_slot(lm, landmark_first, robot)
        self._ground_slot(fig, landmark_first, robot, edge)
        self._ground_slot(fig, figure_first, robot)
        self._ground_slot(lm, figure_first, robot, edge)
        self.edges.append(edge)
        fig_box, lm_box = self._boxes_of(self.ref[:, fig]), self._boxes_of(self.ref[:, lm])
        lik = self.model.likelihood(edge.relation, relation_features(*fig_box, *lm_box, robot))
        self.edge_lik = np.concatenate([self.edge_lik, np.where(active, lik, 1.0)[:, None]], axis=1)
        anchor = np.where(figure_first[:, None], np.concatenate([fig_box[0], fig_box[2]], axis=1),
                          np.concatenate([lm_box[0], lm_box[2]], axis=1))
        self.edge_anchor = np.concatenate([self.edge_anchor, anchor[:, None, :]], axis=1)

    def _candidates(self, k: int, table, exclude: tuple = ()):
        """Existing regions slot k could be grounded to: observed regions of its
        type and other slots' live hypotheses of its type (not those of the
        slots in exclude). Returns ids (C,), validity (P, C) and boxes (P, C, ...)."""
        ids, types, c, a, h = table
        kind = TYPE_INDEX[self.slots[k].type]
        r_obs = len(self.topo.regions)
        cols = [i for i in range(len(ids)) if types[i] == kind and (i < r_obs or i - r_obs not in (k, *exclude))]
        valid = np.ones((self.n, len(cols)), bool)
        for j, i in enumerate(cols):
            if i >= r_obs:
                valid[:, j] = self.alive[:, i - r_obs]
        return ids[cols], valid, (c[:, cols], a[:, cols], h[:, cols])

    def _ground_slot(self, k: int, active: np.ndarray, robot: np.ndarray, edge: Edge | None = None) -> None:
        """DP grounding of slot k in the active particles, then a hypothesis
        for those that chose "new". With edge, the other end of the edge is
        already grounded: candidates are scored by the relation and a new
        region is placed against it; without, every candidate of the type
        is as good and a new region is placed near the chair."""
        if not active.any():
            return
        p = self.params
        table = self._table()
        is_figure = edge is not None and k == edge.figure
        other = None if edge is None else edge.landmark if is_figure else edge.figure
        cand_ids, valid, cand = self._candidates(k, table, () if other is None else (other,))
        compat = valid.astype(float)
        if edge is not None:
            anchor = self._boxes_of(self.ref[:, other], table)
            if len(cand_ids):
                anc = tuple(x[:, None] for x in anchor)
                fig, lm = (cand, anc) if is_figure else (anc, cand)
                compat = compat * self.model.likelihood(edge.relation, relation_features(*fig, *lm, robot))
        probs, evidence = dp_grounding(compat, p.dp_alpha, p.dp_base)
        pick = sample_rows(probs, self.rng)
        self.logw[active] += np.log(evidence[active])
        existing = active & (pick < len(cand_ids))
        self.ref[existing, k] = cand_ids[pick[existing]]
        new = active & (pick == len(cand_ids))
        if not new.any():
            return
        slot, half = self.slots[k], self._half(self.slots[k].type)
        self.ref[new, k] = slot.hyp_id
        self.alive[new, k] = True
        self.hh[new, k] = half
        rows = np.flatnonzero(new)
        if edge is not None:
            cen, ang, _ = sample_constraint(self.model, edge.relation, tuple(x[rows] for x in anchor),
                                            is_figure, robot, half, TYPE_INDEX[slot.type],
                                            self._obstacles(), self._seen(), self.rng,
                                            p.n_candidates, p.reach_m, p.sharpness)
            anchored = self.ref[rows, other] < HYP_BASE
            sigma = np.where(anchored, p.anchored_sigma_m, p.unanchored_sigma_m)
        else:
            cen, ang = sample_free_placement(robot[:2], len(rows), half, TYPE_INDEX[slot.type],
                                             self._obstacles(), self._seen(), self.rng,
                                             p.free_min_m, p.free_max_m, self.topo.wall_axis)
            sigma = np.full(len(rows), p.unanchored_sigma_m)
        self.hc[rows, k], self.ha[rows, k], self.hs[rows, k] = cen, ang, sigma

    # -- observations -----------------------------------------------------------
    def add_node(self, x: float, y: float, yaw: float, region_type: str, transition: bool,
                 confidence: float, tag_points: dict[int, tuple[float, float]]) -> int:
        """One filter step at a new motion node (eqs. (5)-(10)): place the node
        in the observed topology; on a new region, DP-ground it to a
        hypothesis of its type; re-evaluate and where needed re-sample the
        constraints that touch the changed region; re-weight by the region
        appearance likelihood; resample on low ESS. Returns the node id."""
        if region_type and region_type not in TYPE_INDEX:
            raise ValueError(f"region observation: unknown region type {region_type!r}")
        nid, rid, is_new = self.topo.add_node(x, y, yaw, region_type, transition, tag_points)
        if rid < 0:
            return nid
        self._region_changed(rid, is_new)
        if region_type:
            self._reweight_appearance(x, y, TYPE_INDEX[region_type], confidence)
        self._normalise_and_resample()
        return nid

    def extend_region(self, rid: int, points, walls=None, angle: float | None = None) -> None:
        """The LIDAR saw observed region rid free to points (N, 2), and its
        walls across at walls (2, 2) (or None): its box grows to the points and
        keeps within the walls (ObservedTopology.extend), and the constraints
        touching it are re-evaluated as when the chair's nodes grow it (the
        no-transition branch): "the kitchen down the hallway" may lie along
        all the hallway the chair has seen, not only the part it drove.
        angle: the axis they were measured along (ObservedTopology.extend)."""
        if self.topo.extend(rid, points, walls, angle):
            self._region_changed(rid, False)

    def add_sightings(self, sightings: list[tuple[int, str, float, float]], confidence: float,
                      chair_xy, facings: dict | None = None) -> int:
        """Regions seen but not entered (tag id, region type, tag x, y), seen
        from chair_xy; facings: tag id -> the unit xy direction its face looks
        (TAG_DETECTIONS' orientation), the side its room lies on (the observer
        reports a tag as long as it remembers it nearby, also once the chair
        has passed it, and a tag on a side wall is seen at a slant). Each
        tag, the first time it is seen, is a region appearance observation
        at its position (eq. (10) as for the chair's own region), so a hypothesis on top of a room seen through its door
        loses weight; the tags also keep later placements off that room. A
        tag of no region of its type in the map makes a sighted region
        (ObservedTopology.add_sighted: a default-sized box in front of the
        tag; a tag whose box did not fit is tried at each sighting), which
        is then treated as a newly visited region: language hypotheses of
        its type may be grounded to it and the constraints touching it are
        re-evaluated, so a room seen through its door is in the map before
        the chair enters it. The sighted region's whole box is then the
        appearance observation (region_appearance_likelihood): the hypotheses
        lying on it lose weight by how much of them it covers, not only
        those on the tag. Returns how many were new."""
        new = [(tid, t, x, y) for tid, t, x, y in sightings if tid not in self.seen]
        for tid, t, _, _ in new:
            if t not in TYPE_INDEX:
                raise ValueError(f"region sighting of tag {tid}: unknown region type {t!r}")
        made = {}
        facings = facings or {}
        for tid, t, x, y in sightings:
            rid = self.topo.add_sighted(tid, t, (x, y), chair_xy, self._half(t), facings.get(tid))
            if rid is not None:
                self._region_changed(rid, True)
                self._reweight_region(rid, confidence)
                made[tid] = rid
        for tid, t, x, y in new:
            self.seen[tid] = (TYPE_INDEX[t], float(x), float(y))
            if tid not in made:
                self._reweight_appearance(x, y, TYPE_INDEX[t], confidence)
        if new or made:
            self._normalise_and_resample()
        return len(new)

    def _region_changed(self, rid: int, is_new: bool) -> None:
        """An observed region appeared (is_new) or grew: DP-ground a new one to
        the hypotheses of its type, re-evaluate the constraints touching it."""
        just_grounded = np.zeros(self.n, bool)
        if is_new and self.slots:
            just_grounded = self._ground_observed(rid)
        if self.edges:
            self._update_constraints(rid, just_grounded)

    def _reweight_appearance(self, x: float, y: float, kind: int, confidence: float) -> None:
        if not self.slots:
            return
        self.logw += np.log(appearance_likelihood(
            np.array([x, y]), kind, confidence, self.alive, self._slot_types(), self.hc, self.ha, self.hh,
            self.params.appearance_edge_m, self.params.v_max, self.params.epsilon))

    def _reweight_region(self, rid: int, confidence: float) -> None:
        if not self.slots:
            return
        reg = self.topo.regions[rid]
        self.logw += np.log(region_appearance_likelihood(
            (reg.center, reg.angle, reg.half), TYPE_INDEX[reg.type], confidence, self.alive,
            self._slot_types(), self.hc, self.ha, self.hh, self.params.v_max, self.params.epsilon))

    def _slot_types(self) -> np.ndarray:
        return np.array([TYPE_INDEX[s.type] for s in self.slots])

    def _ground_observed(self, rid: int) -> np.ndarray:
        """A newly visited (or sighted) region may be one language
        hypothesised: DP over the particle's live hypotheses of its type,
        compatible by place (a Gaussian of the distance with variance
        grounding_sigma_m^2 plus the hypothesis' own, relative to one of
        grounding_sigma_m alone) and by the relations the hypothesis is the
        figure of (their likelihood for the region). Its concentration is visit_alpha, small as
        dp_alpha by default: the hallway the chair enters is most likely the
        hallway that was mentioned (at 1.0 a third of the particles kept a
        phantom hallway in paper_office). Returns the particles that grounded one."""
        p = self.params
        reg = self.topo.regions[rid]
        kind = TYPE_INDEX[reg.type]
        cols = [k for k, s in enumerate(self.slots) if TYPE_INDEX[s.type] == kind]
        grounded = np.zeros(self.n, bool)
        if not cols:
            return grounded
        table = self._table()
        compat = np.zeros((self.n, len(cols)))
        # where the chair entered it; a region only sighted, its box's centre
        xy = np.asarray(reg.points[0] if reg.node_ids else reg.center)
        for j, k in enumerate(cols):
            sd = np.maximum(signed_distance(xy, self.hc[:, k], self.ha[:, k], self.hh[:, k]), 0.0)
            var = p.grounding_sigma_m ** 2 + self.hs[:, k] ** 2
            # a Gaussian density: a vague hypothesis predicts any one place less well
            spatial = np.exp(-0.5 * sd ** 2 / var) * (p.grounding_sigma_m ** 2 / var)
            compat[:, j] = self.alive[:, k] * spatial
            for e in self.edges:
                if e.figure == k:
                    lm = self._boxes_of(self.ref[:, e.landmark], table)
                    compat[:, j] *= self.model.likelihood(
                        e.relation, relation_features(reg.center, reg.angle, reg.half, *lm, e.robot))
        probs, evidence = dp_grounding(compat, p.visit_alpha, p.dp_base)
        pick = sample_rows(probs, self.rng)
        has = self.alive[:, cols].any(axis=1)
        self.logw[has] += np.log(evidence[has])
        for j, k in enumerate(cols):
            m = has & (pick == j)
            if m.any():
                self._ground(m, k, rid)
                grounded |= m
        return grounded

    def _ground(self, mask: np.ndarray, k: int, rid: int) -> None:
        """Hypothesis of slot k becomes observed region rid in the masked particles."""
        hid = self.slots[k].hyp_id
        self.alive[mask, k] = False
        self.grounded_to[mask, k] = rid
        m = mask[:, None] & (self.ref == hid)
        self.ref[m] = rid

    def _update_constraints(self, rid: int, just_grounded: np.ndarray) -> None:
        """The no-transition branch's "constraints to hypothesised regions whose
        likelihood changed much are resampled", and the transition branch's
        re-evaluation of a grounded hypothesis' relations: for each relation
        edge between a live hypothesis and an observed region that just grew
        or was just grounded, re-sample the hypothesis' placement against it
        where its likelihood moved by more than resample_log_change, or the
        region's box moved or grew by resample_extent_change_m, since the
        placement was sampled (the likelihood of placements elsewhere moved,
        even if this one's did not)."""
        p = self.params
        table = self._table()
        obs, seen = self._obstacles(), self._seen()
        for ei, e in enumerate(self.edges):
            rf, rl = self.ref[:, e.figure], self.ref[:, e.landmark]
            fig, lm = self._boxes_of(rf, table), self._boxes_of(rl, table)
            lik = self.model.likelihood(e.relation, relation_features(*fig, *lm, e.robot))
            for hyp_slot, other_ref, anchor, hyp_is_figure in (
                    (e.figure, rl, lm, True), (e.landmark, rf, fig, False)):
                hyp_alive = self.alive[:, hyp_slot]
                # the region that grew or was just grounded is always rid
                touched = hyp_alive & (other_ref == rid)
                anchor_now = np.concatenate([anchor[0], anchor[2]], axis=1)
                moved = (np.abs(np.log(lik) - np.log(self.edge_lik[:, ei])) > p.resample_log_change) | \
                    (np.abs(anchor_now - self.edge_anchor[:, ei]).max(axis=1) > p.resample_extent_change_m)
                redo = touched & (moved | just_grounded)
                if not redo.any():
                    continue
                rows = np.flatnonzero(redo)
                cen, ang, new_lik = sample_constraint(
                    self.model, e.relation, tuple(x[rows] for x in anchor), hyp_is_figure, e.robot,
                    self.hh[rows[0], hyp_slot], TYPE_INDEX[self.slots[hyp_slot].type], obs, seen,
                    self.rng, p.n_candidates, p.reach_m, p.sharpness)
                self.hc[rows, hyp_slot], self.ha[rows, hyp_slot] = cen, ang
                self.hs[rows, hyp_slot] = p.anchored_sigma_m
                self.edge_anchor[rows, ei] = anchor_now[rows]
                self.edge_lik[rows, ei] = new_lik   # the likelihood at placement, for "moved"

    # -- weights ------------------------------------------------------------------
    def _normalise_and_resample(self) -> None:
        self.logw -= self.logw.max()
        w = self.weights()
        if effective_sample_size(w) < self.params.ess_fraction * self.n:
            idx = systematic_resample(w, self.rng)
            for name in ("ref", "alive", "hc", "ha", "hh", "hs", "grounded_to", "edge_lik",
                         "edge_anchor"):
                setattr(self, name, getattr(self, name)[idx].copy())
            self.logw = np.zeros(self.n)
            self.resamples += 1

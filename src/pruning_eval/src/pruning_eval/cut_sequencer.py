"""Several cuts on one tree (docs/evaluation.md, "Several cuts"), without ROS: which pruning
points to cut, in which order, and what to do after each approach.

The plan is made again at the view pose after every cut: cutting a lateral can uncover points
behind it, and the part cut off takes its own points with it. Each time, the candidates are
the tree's points that are visible and reachable from the view pose (the same rules as a
trial's target: in view, the approach's lines of sight clear, the arm along it touching
nothing but the target's branch) and have not been tried yet. Their order is a shortest open
path from where the shear is, nearest-next improved by 2-opt: the approach is the slow part,
and a short hop keeps the next point near the centre of the view. Only its first point is
used; the rest is a forecast (the plan is remade after the cut).

After an approach:
- REACHED: the cut is made, then the arm retreats to the view pose;
- LOST, FAULT, TIMEOUT: no cut, retreat, the point counts as attempted and failed (it is not
  tried again: the same view would give the same approach);
- COLLISION: the tree is done: on a real tree the arm stops where it hit (the remaining points
  are reported as not attempted).
"""

import dataclasses
import math

RETREAT, STOP = "RETREAT", "STOP"
CUT_TOLERANCE_MM = 5.0  # a cut is a success within this of its pruning point (issue's target)


@dataclasses.dataclass
class Candidate:
    """A pruning point as the view pose's listing gives it."""
    point_id: int
    tree_id: int
    position: tuple  # world (x, y, z) [m]
    visible: bool
    reachable: bool


@dataclasses.dataclass
class CutRecord:
    """One approach: its outcome, E_pos at the cut, and the contacts of its run."""
    point_id: int
    outcome: str
    e_pos_mm: float = math.nan
    collisions: int = 0
    time_s: float = math.nan  # simulated, approach start to the end of the retreat
    cut: bool = False


def path_length(start, points):
    """Length of the open path start -> points[0] -> points[1] -> ..."""
    total, here = 0.0, start
    for p in points:
        total += math.dist(here, p)
        here = p
    return total


def order_targets(start, candidates):
    """The candidates in the order of a short open path from start (positions, metres):
    nearest-next, then 2-opt (reversing any stretch that shortens the path) until no reversal
    does. Ties break by point id, so the order is the same on every machine."""
    remaining = sorted(candidates, key=lambda c: c.point_id)
    order, here = [], tuple(start)
    while remaining:
        nearest = min(remaining, key=lambda c: (math.dist(here, c.position), c.point_id))
        order.append(nearest)
        remaining.remove(nearest)
        here = nearest.position
    improved = True
    while improved:
        improved = False
        for i in range(len(order) - 1):
            for j in range(i + 1, len(order)):
                trial = order[:i] + order[i:j + 1][::-1] + order[j + 1:]
                if (path_length(start, [c.position for c in trial])
                        < path_length(start, [c.position for c in order]) - 1e-9):
                    order, improved = trial, True
    return order


class CutSequencer:
    """The plan and the bookkeeping of the cuts on one tree."""

    def __init__(self, tree_id):
        self.tree_id = tree_id
        self.records = []
        self.stopped = False
        self._tried = set()
        self.reachable_seen = set()  # every point of the tree reachable in some plan's view

    def candidates(self, listing):
        """The points of this tree still to try: visible, reachable, not tried yet."""
        reachable = [c for c in listing
                     if c.tree_id == self.tree_id and c.visible and c.reachable]
        self.reachable_seen.update(c.point_id for c in reachable)
        return [c for c in reachable if c.point_id not in self._tried]

    def plan(self, listing, shear_position):
        """The remaining order from where the shear is (the first is the next target); empty
        when the tree is done (nothing left, or a collision stopped it)."""
        if self.stopped:
            return []
        return order_targets(shear_position, self.candidates(listing))

    def next_target(self, listing, shear_position):
        plan = self.plan(listing, shear_position)
        return plan[0] if plan else None

    def approached(self, point_id, outcome, e_pos_mm=math.nan, collisions=0):
        """Records an approach; returns (cut, action): whether to close the shear, and RETREAT
        (then plan again) or STOP (the tree is done)."""
        self._tried.add(point_id)
        record = CutRecord(point_id, outcome, e_pos_mm, collisions, cut=outcome == "REACHED")
        self.records.append(record)
        if outcome == "COLLISION":
            self.stopped = True
            return False, STOP
        return record.cut, RETREAT

    def retreated(self, time_s, collisions=0):
        """The retreat after the last approach ended: its time closes that cut's; a contact
        on the way back is a collision of that cut and stops the tree."""
        record = self.records[-1]
        record.time_s = time_s
        if collisions:
            record.collisions += collisions
            record.outcome = "COLLISION"
            self.stopped = True
            return STOP
        return RETREAT

    def summary(self, reachable_at_start):
        """The tree's figures: cuts attempted and succeeded (reached, cut within
        CUT_TOLERANCE_MM, no contact of the arm with anything but the target's branch), E_pos
        per cut, collisions, the mean time per cut; the success rate is over every point of
        the tree that some plan could reach (a cut can uncover points behind it);
        reachable_at_start: those the first plan could reach, for the record."""
        succeeded = [r for r in self.records
                     if r.cut and r.collisions == 0 and r.e_pos_mm < CUT_TOLERANCE_MM]
        times = [r.time_s for r in self.records if not math.isnan(r.time_s)]
        reachable = len(self.reachable_seen)
        return {"tree_id": self.tree_id, "attempted": len(self.records),
                "succeeded": len(succeeded), "reachable_at_start": reachable_at_start,
                "reachable": reachable,
                "success_rate": len(succeeded) / reachable if reachable else math.nan,
                "collisions": sum(r.collisions for r in self.records),
                "e_pos_mm": [r.e_pos_mm for r in self.records],
                "cut": [r.cut for r in self.records],
                "points": [r.point_id for r in self.records],
                "outcomes": [r.outcome for r in self.records],
                "mean_time_per_cut_s": sum(times) / len(times) if times else math.nan,
                "stopped_by_collision": self.stopped}


def trees_summary(trees):
    """The campaign's figures over its trees' results (CutSequencer.summary dicts, each with
    its trial index and seed): cuts attempted and succeeded, the share of the points some plan
    could reach that were cut within CUT_TOLERANCE_MM without contact (the target: >= 95 %),
    E_pos over the cuts made, collisions, the mean time per cut."""
    cut_errors = [e for tree in trees for e, cut in zip(tree["e_pos_mm"], tree["cut"]) if cut
                  and e is not None and not math.isnan(e)]
    reachable = sum(tree["reachable"] for tree in trees)
    succeeded = sum(tree["succeeded"] for tree in trees)
    times = [t for t in (tree["mean_time_per_cut_s"] for tree in trees)
             if t is not None and not math.isnan(t)]
    return {"trees": len(trees), "attempted": sum(tree["attempted"] for tree in trees),
            "succeeded": succeeded, "reachable": reachable,
            "success_rate": succeeded / reachable if reachable else math.nan,
            "mean_e_pos_mm": sum(cut_errors) / len(cut_errors) if cut_errors else math.nan,
            "max_e_pos_mm": max(cut_errors) if cut_errors else math.nan,
            "collisions": sum(tree["collisions"] for tree in trees),
            "mean_time_per_cut_s": sum(times) / len(times) if times else math.nan}


def _mm(values):
    return ", ".join("n/a" if v is None or math.isnan(v) else "%.2f" % v for v in values) or "-"


def trees_table(trees):
    """The report's table (Markdown): one row per tree, then the campaign's totals."""
    lines = ["| tree (trial, seed) | reachable (at start) | attempted | cut < %g mm, no contact "
             "| E_pos per cut [mm] | collisions | mean time per cut [s] |" % CUT_TOLERANCE_MM,
             "|---|---|---|---|---|---|---|"]
    for tree in trees:
        time_per_cut = tree["mean_time_per_cut_s"]
        lines.append("| %d (%d, %d) | %d (%d) | %d | %d | %s | %d | %s |" % (
            tree["tree_id"], tree["trial"], tree["seed"], tree["reachable"],
            tree["reachable_at_start"],
            tree["attempted"], tree["succeeded"], _mm(tree["e_pos_mm"]), tree["collisions"],
            "n/a" if time_per_cut is None or math.isnan(time_per_cut) else "%.1f" % time_per_cut))
    total = trees_summary(trees)
    lines.append("| **all trees (%d)** | %d | %d | **%d (%s of the reachable)** | mean %s, "
                 "max %s | %d | %s |" % (
                     total["trees"], total["reachable"], total["attempted"],
                     total["succeeded"], "n/a" if math.isnan(total["success_rate"])
                     else "%.1f %%" % (100 * total["success_rate"]),
                     _mm([total["mean_e_pos_mm"]]), _mm([total["max_e_pos_mm"]]),
                     total["collisions"], "n/a" if math.isnan(total["mean_time_per_cut_s"])
                     else "%.1f" % total["mean_time_per_cut_s"]))
    return "\n".join(lines) + "\n"

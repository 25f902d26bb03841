"""The several-cuts sequencer without ROS: the order of the cuts, and what follows each
approach (docs/evaluation.md, "Several cuts")."""
import itertools
import math
import random

from pruning_eval.cut_sequencer import (RETREAT, STOP, Candidate, CutSequencer, order_targets,
                                        path_length, trees_summary, trees_table)

START = (0.0, 0.30, 1.20)


def point(point_id, x, z, tree=2, visible=True, reachable=True):
    return Candidate(point_id, tree, (x, 0.85, z), visible, reachable)


def positions(order):
    return [c.position for c in order]


def test_points_on_a_line_are_cut_from_the_nearest_on():
    points = [point(i, 0.1 * i, 1.2) for i in (3, 1, 4, 2, 0)]
    assert [c.point_id for c in order_targets(START, points)] == [0, 1, 2, 3, 4]


def test_two_opt_shortens_the_path_nearest_next_would_take():
    # Nearest-next goes right to 1, back left past the start to 2 and 3, then right again to
    # 4: the reversal of a stretch makes one sweep of it.
    points = [point(1, 0.05, 1.2), point(2, -0.06, 1.2), point(3, -0.30, 1.2),
              point(4, 0.40, 1.2)]
    greedy = [1, 2, 3, 4]
    order = order_targets(START, points)
    by_id = {c.point_id: c.position for c in points}
    assert path_length(START, positions(order)) < path_length(
        START, [by_id[i] for i in greedy]) - 0.05


def test_the_order_is_never_longer_than_nearest_next_and_near_the_best():
    rng = random.Random(3)
    for _ in range(40):
        points = [point(i, rng.uniform(-0.5, 0.5), rng.uniform(0.9, 1.6)) for i in range(6)]
        order = order_targets(START, points)
        assert sorted(c.point_id for c in order) == list(range(6))
        best = min(path_length(START, positions(p)) for p in itertools.permutations(points))
        assert path_length(START, positions(order)) <= 1.15 * best + 1e-9


def test_equal_distances_break_by_point_id():
    points = [point(7, 0.1, 1.2), point(5, -0.1, 1.2)]
    assert order_targets(START, points)[0].point_id == 5


def test_only_this_trees_visible_reachable_untried_points_are_candidates():
    listing = [point(1, 0.0, 1.2), point(2, 0.1, 1.2, tree=3), point(3, 0.2, 1.2, visible=False),
               point(4, 0.3, 1.2, reachable=False), point(5, 0.4, 1.2)]
    sequencer = CutSequencer(tree_id=2)
    assert [c.point_id for c in sequencer.candidates(listing)] == [1, 5]
    sequencer.approached(1, "REACHED", 1.2)
    assert [c.point_id for c in sequencer.candidates(listing)] == [5]


def test_a_reached_point_is_cut_a_failed_one_is_not_and_neither_is_tried_again():
    sequencer = CutSequencer(tree_id=2)
    listing = [point(1, 0.0, 1.2), point(2, 0.1, 1.2), point(3, 0.2, 1.2)]
    assert sequencer.next_target(listing, START).point_id == 1
    assert sequencer.approached(1, "REACHED", 0.8) == (True, RETREAT)
    assert sequencer.retreated(4.0) == RETREAT
    # After the cut the listing no longer has point 1 and shows a point it uncovered.
    listing = [point(2, 0.1, 1.2), point(3, 0.2, 1.2), point(9, 0.05, 1.25)]
    assert sequencer.next_target(listing, START).point_id == 9
    assert sequencer.approached(9, "LOST") == (False, RETREAT)
    sequencer.retreated(3.0)
    assert [c.point_id for c in sequencer.plan(listing, START)] == [2, 3]


def test_a_collision_stops_the_tree_whether_on_the_way_in_or_back():
    sequencer = CutSequencer(tree_id=2)
    listing = [point(1, 0.0, 1.2), point(2, 0.1, 1.2), point(3, 0.2, 1.2)]
    assert sequencer.approached(1, "COLLISION", collisions=1) == (False, STOP)
    assert sequencer.plan(listing, START) == []
    back = CutSequencer(tree_id=2)
    back.approached(1, "REACHED", 0.5)
    assert back.retreated(4.0, collisions=2) == STOP
    assert back.records[0].outcome == "COLLISION" and back.next_target(listing, START) is None


def test_the_summary_counts_a_cut_as_a_success_only_within_5_mm_and_without_contact():
    sequencer = CutSequencer(tree_id=2)
    # Four points reachable at the start; a fifth uncovered later counts too.
    sequencer.candidates([point(i, 0.1 * i, 1.2) for i in range(1, 5)])
    sequencer.candidates([point(7, 0.5, 1.3), point(8, 0.6, 1.3, reachable=False)])
    for point_id, outcome, e_pos in ((1, "REACHED", 0.9), (2, "REACHED", 6.0), (3, "LOST", None),
                                     (4, "REACHED", 1.5)):
        sequencer.approached(point_id, outcome, math.nan if e_pos is None else e_pos)
        sequencer.retreated(5.0 + point_id)
    summary = sequencer.summary(reachable_at_start=4)
    assert summary["attempted"] == 4
    assert summary["succeeded"] == 2
    assert summary["reachable"] == 5 and summary["reachable_at_start"] == 4
    assert summary["success_rate"] == 0.4
    assert summary["collisions"] == 0 and not summary["stopped_by_collision"]
    assert summary["mean_time_per_cut_s"] == 7.5


def test_the_campaign_table_counts_the_cuts_of_every_tree_against_its_reachable_points():
    trees = []
    for trial, (outcomes, errors) in enumerate(((["REACHED", "REACHED"], [0.5, 1.5]),
                                                (["REACHED", "LOST"], [7.0, None]))):
        sequencer = CutSequencer(tree_id=2)
        sequencer.candidates([point(0, 0.0, 1.2), point(1, 0.1, 1.2)])
        for point_id, (outcome, e_pos) in enumerate(zip(outcomes, errors)):
            sequencer.approached(point_id, outcome, math.nan if e_pos is None else e_pos)
            sequencer.retreated(10.0)
        tree = sequencer.summary(reachable_at_start=2)
        tree.update(trial=trial, seed=1000 + trial)
        trees.append(tree)
    total = trees_summary(trees)
    assert (total["trees"], total["attempted"], total["succeeded"]) == (2, 4, 2)
    assert total["success_rate"] == 0.5 and total["max_e_pos_mm"] == 7.0
    assert abs(total["mean_e_pos_mm"] - 3.0) < 1e-12  # over the three cuts made
    table = trees_table(trees)
    assert "| 2 (1, 1001) | 2 (2) | 2 | 0 | 7.00, n/a | 0 | 10.0 |" in table
    assert "**2 (50.0 % of the reachable)**" in table

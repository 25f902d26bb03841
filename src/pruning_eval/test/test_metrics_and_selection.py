"""Table 1 figures, target selection over the image, and atomic, resumable results."""
import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from pruning_eval import metrics, target_selection
from pruning_eval.results_store import ResultsStore, write_atomically


def trial(index, e_pos_mm, pixel, outcome="REACHED"):
    return metrics.TrialMetrics(trial=index, bag="", outcome=outcome, e_pos_mm=e_pos_mm,
                                final_pixel_error_tracked=pixel, final_pixel_error_true=pixel)


def test_summary_matches_hand_computed_values():
    trials = [trial(0, 2.0, 4.0), trial(1, 4.0, 6.0), trial(2, 7.0, 8.0),
              trial(3, math.nan, math.nan, outcome="LOST")]
    summary = metrics.summarize(trials)
    assert summary["total_trials"] == 4 and summary["reached"] == 3
    assert summary["mean_ee_error_mm"] == pytest.approx(13.0 / 3)
    assert summary["std_ee_error_mm"] == pytest.approx(2.5166114784, rel=1e-9)  # sample std
    assert summary["mean_pixel_error"] == pytest.approx(6.0)
    assert summary["success_5mm"] == pytest.approx(50.0)   # 2 of 4: a lost trial is a failure
    assert summary["success_10mm"] == pytest.approx(75.0)
    assert summary["outcomes"] == {"REACHED": 3, "LOST": 1}


def test_table1_markdown_sets_columns_side_by_side():
    summary = metrics.summarize([trial(0, 1.0, 2.0)])
    text = metrics.table1_markdown({"ours": summary, "paper": metrics.PAPER_TABLE1})
    assert "| Mean EE error (at rest) | 1.00 mm | 4.28 mm |" in text
    assert "| Success rate (< 5 mm) | 100.00 % | 77.77 % |" in text


def test_the_robustness_table_has_one_row_per_scenario_and_a_cell_per_campaign(tmp_path):
    still = [trial(i, 0.5 + 0.1 * i, 1.0) for i in range(4)]
    for t in still:
        t.e_pos_cut_mm, t.cut_at = t.e_pos_mm, "rest"
    windy = [trial(0, 9.0, 1.0), trial(1, 8.0, 1.0), trial(2, math.nan, math.nan, "COLLISION")]
    for t, cut in zip(windy, (1.5, 5.5, math.nan)):
        t.e_pos_cut_mm, t.cut_at = cut, "following"
    rows = {"still": {"ibvs": metrics.summarize(still)},
            "wind": {"ibvs + compensation": metrics.summarize(windy)}}
    text = metrics.robustness_markdown(rows, ["ibvs", "ibvs + compensation"])
    assert "| Scenario | ibvs | ibvs + compensation |" in text
    assert "| still | 4/4 · 0.65 mm (p95 0.79 mm) · 100.00 % |  |" in text
    # At the cut, not at rest: 1.5 and 5.5 mm; one of three trials within 5 mm.
    assert "| wind |  | 2/3 · 3.50 mm (p95 5.30 mm) · 33.33 % |" in text
    # The script reads the campaigns' summaries and refuses what is not SCENARIO:COLUMN=DIR.
    run = tmp_path / "run" / "report"
    run.mkdir(parents=True)
    (run / "summary.json").write_text(json.dumps(metrics.summarize(still)))
    script = os.path.join(os.path.dirname(__file__), "..", "scripts", "robustness_table")
    out = subprocess.run([sys.executable, script, "still:ibvs=%s" % (tmp_path / "run")],
                         capture_output=True, text=True)
    assert out.returncode == 0 and "| still | 4/4 ·" in out.stdout
    bad = subprocess.run([sys.executable, script, "still=%s" % (tmp_path / "run")],
                         capture_output=True, text=True)
    assert bad.returncode != 0 and "SCENARIO:COLUMN=RUN_DIR" in bad.stderr


def test_projection_and_pixel_error():
    assert metrics.project((0.0, 0.0, 1.0), 615, 615, 320, 240) == (320.0, 240.0)
    assert metrics.project((0.1, -0.1, -1.0), 615, 615, 320, 240) is None
    assert metrics.pixel_error(323.0, 244.0, 320.0, 240.0) == 5.0


def grid_candidates(step=10):
    return [target_selection.Candidate(point_id=i * 1000 + j, u=float(i), v=float(j))
            for i in range(0, 641, step) for j in range(0, 481, step)]


def test_selected_targets_respect_the_offset_band_and_cover_the_image():
    rules = target_selection.SelectionRules()
    candidates = grid_candidates()
    chosen = [target_selection.choose_target(candidates, i, rules) for i in range(40)]
    offsets = [target_selection.offset(c, rules) for c in chosen]
    assert min(offsets) >= 50.0 and max(offsets) <= 350.0
    quadrants = {(c.u > 320, c.v > 240) for c in chosen}
    assert len(quadrants) == 4
    assert max(offsets) - min(offsets) > 150.0  # near and far targets both appear
    assert len({c.point_id for c in chosen}) >= 20


def test_invisible_unreachable_and_central_points_are_never_chosen():
    rules = target_selection.SelectionRules()
    candidates = [target_selection.Candidate(1, 330.0, 250.0),                  # 14 px: too central
                  target_selection.Candidate(2, 500.0, 240.0, visible=False),
                  target_selection.Candidate(3, 500.0, 240.0, reachable=False),
                  target_selection.Candidate(4, 5.0, 240.0)]                    # on the border
    assert target_selection.choose_target(candidates, 0, rules) is None
    candidates.append(target_selection.Candidate(5, 150.0, 100.0))
    assert target_selection.choose_target(candidates, 0, rules).point_id == 5


def test_the_chosen_candidate_is_the_one_nearest_the_trial_cell():
    rules = target_selection.SelectionRules()
    candidates = grid_candidates(step=40)
    for index in range(8):
        chosen = target_selection.choose_target(candidates, index, rules)
        best = min(target_selection.distance_to_cell(c, index, rules)
                   for c in candidates if target_selection.is_eligible(c, rules))
        assert target_selection.distance_to_cell(chosen, index, rules) == best


def test_bad_selection_rules_are_refused():
    with pytest.raises(ValueError, match="min_offset_px"):
        target_selection.SelectionRules(min_offset_px=400.0)


def test_results_are_written_atomically_and_a_campaign_resumes(tmp_path):
    store = ResultsStore(str(tmp_path / "run"))
    assert not store.is_done(0)
    store.save_trial(0, {"trial": 0, "outcome": "REACHED"})
    store.save_trial(2, {"trial": 2, "outcome": "FAULT"})
    again = ResultsStore(str(tmp_path / "run"))
    assert again.is_done(0) and not again.is_done(1) and again.is_done(2)
    assert [r["trial"] for r in again.load_trials()] == [0, 2]
    assert [n for n in os.listdir(again.trials_dir) if n.startswith(".tmp-")] == []


def test_a_failed_write_keeps_the_previous_file(tmp_path):
    path = str(tmp_path / "summary.json")
    write_atomically(path, json.dumps({"ok": 1}))

    class Unwritable:
        def __str__(self):
            raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        write_atomically(path, "%s" % Unwritable())
    assert json.load(open(path)) == {"ok": 1}


def test_the_rest_frame_is_the_last_of_enough_quiet_frames_in_a_row():
    speeds = [0.4, 0.1, 0.001, 0.001, 0.003, 0.001, 0.0005, 0.0, 0.0]
    assert metrics.rest_index(speeds, rest_speed=0.002, rest_frames=3) == 7
    assert metrics.rest_index(speeds, rest_speed=0.002, rest_frames=1) == 2
    assert metrics.rest_index(speeds, rest_speed=0.002, rest_frames=5) is None
    assert metrics.rest_index([], rest_speed=0.002, rest_frames=1) is None


def test_only_the_shear_on_the_target_branch_is_an_allowed_contact():
    contacts = [("shear_link", "tree_1/branch_4", 0.002), ("shear_link", "tree_1/leader", 0.001),
                ("camera_link", "tree_1/branch_4", 0.001), ("wrist_1_link", "wire_2", 0.0)]
    allowed, forbidden = metrics.classify_contacts(contacts, "tree_1/branch_4", {"shear_link"})
    assert allowed == contacts[:1] and forbidden == contacts[1:]


def test_occlusion_figures_count_hidden_flagged_and_lost_frames():
    # (hidden, reported visible, error [px]) per frame
    frames = [(False, True, 0.2), (True, True, 0.4), (True, False, None), (False, False, 9.0),
              (False, True, 5.0), (False, True, 0.3)]
    figures = metrics.occlusion_figures(frames)
    assert (figures.occluded_frames, figures.flagged_frames, figures.lost_frames) == (2, 1, 2)
    assert figures.reacquired == "yes"  # the last frame: visible, 0.3 px from the truth
    # Reported visible again, but 5 px off: a look-alike, not the target.
    assert metrics.occlusion_figures(frames[:5]).reacquired == "no"
    assert metrics.occlusion_figures([(False, True, 0.1)]).reacquired == ""


def test_the_95th_percentile_of_the_error_at_rest():
    trials = [metrics.TrialMetrics(trial=i, bag="", outcome="REACHED", e_pos_mm=float(i))
              for i in range(1, 21)]
    assert metrics.summarize(trials)["p95_ee_error_mm"] == pytest.approx(19.05)


def test_the_cut_plane_is_square_to_the_branch_or_tilted_up_by_the_cut_angle():
    axis = np.array([1.0, 0.0, 0.2]) / np.linalg.norm([1.0, 0.0, 0.2])
    up = (0.0, 0.0, 1.0)
    assert np.allclose(metrics.cut_plane_normal(axis, up, 0.0), axis)
    tilted = metrics.cut_plane_normal(axis, up, math.radians(20.0))
    assert math.isclose(math.degrees(math.acos(tilted @ axis)), 20.0, abs_tol=1e-9)
    assert tilted[2] > axis[2] and abs(tilted[1]) < 1e-12  # face up, about the line across
    vertical = metrics.cut_plane_normal(up, up, 0.3)  # a vertical branch: still defined
    assert math.isclose(np.linalg.norm(vertical), 1.0) and math.isclose(vertical[2], math.cos(0.3))


def test_the_plane_angle_is_unoriented_and_between_0_and_90_degrees():
    assert metrics.plane_angle_deg((0, 0, 1), (0, 0, -1)) == 0.0
    assert math.isclose(metrics.plane_angle_deg((1, 0, 0), (1, 1, 0)), 45.0)
    assert math.isclose(metrics.plane_angle_deg((1, 0, 0), (-1, 1, 0)), 45.0)
    assert math.isclose(metrics.plane_angle_deg((1, 0, 0), (0, 1, 0)), 90.0)


def test_the_blade_plane_error_is_summarised_over_the_reached_trials():
    trials = [metrics.TrialMetrics(trial=i, bag="", outcome="REACHED", e_pos_mm=1.0,
                                   cut_plane_error_deg=float(i)) for i in range(1, 5)]
    trials.append(metrics.TrialMetrics(trial=9, bag="", outcome="FAULT",
                                       cut_plane_error_deg=80.0))
    summary = metrics.summarize(trials)
    assert summary["mean_cut_plane_error_deg"] == 2.5
    assert summary["max_cut_plane_error_deg"] == 4.0
    assert math.isclose(summary["p95_cut_plane_error_deg"], 3.85)
    assert "Mean blade-plane error (at rest) | 2.50 deg" in metrics.table1_markdown({"x": summary})

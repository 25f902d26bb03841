"""Chooses each trial's target so that a campaign covers the whole image (docs/evaluation.md).

A candidate is a ground-truth pruning point with its projection in the start image. It is
eligible when it is visible, reachable and 50-350 px from the image centre. Trial i prefers
a cell of a polar grid around the centre (8 directions x 3 distance bands, visited in a
fixed interleaved order), so that 40 trials spread over every direction and distance.
"""
import dataclasses
import math


@dataclasses.dataclass(frozen=True)
class Candidate:
    point_id: int
    u: float
    v: float
    visible: bool = True
    reachable: bool = True


@dataclasses.dataclass(frozen=True)
class SelectionRules:
    image_width: int = 640
    image_height: int = 480
    min_offset_px: float = 50.0
    max_offset_px: float = 350.0
    border_px: float = 20.0      # keep targets off the very edge, where tracking windows clip
    directions: int = 8
    bands: int = 3

    def __post_init__(self):
        if not 0 <= self.min_offset_px < self.max_offset_px:
            raise ValueError("min_offset_px must be >= 0 and < max_offset_px")
        if self.directions < 1 or self.bands < 1:
            raise ValueError("directions and bands must be >= 1")


def offset(candidate, rules):
    return math.hypot(candidate.u - rules.image_width / 2.0, candidate.v - rules.image_height / 2.0)


def is_eligible(candidate, rules):
    inside = (rules.border_px <= candidate.u <= rules.image_width - rules.border_px
              and rules.border_px <= candidate.v <= rules.image_height - rules.border_px)
    return (candidate.visible and candidate.reachable and inside
            and rules.min_offset_px <= offset(candidate, rules) <= rules.max_offset_px)


def preferred_cell(trial_index, rules):
    """(direction angle [rad], distance [px]) that trial trial_index should aim for."""
    direction = (trial_index * 3) % rules.directions  # 3 is coprime with 8: all directions early
    band = (trial_index // rules.directions) % rules.bands
    angle = 2.0 * math.pi * (direction + 0.5) / rules.directions
    # The image is wider than tall: the outer bands are only reachable left and right.
    band_width = (rules.max_offset_px - rules.min_offset_px) / rules.bands
    distance = rules.min_offset_px + (band + 0.5) * band_width
    return angle, distance


def distance_to_cell(candidate, trial_index, rules=SelectionRules()):
    """[px] from the candidate to the centre of the trial's preferred cell."""
    angle, distance = preferred_cell(trial_index, rules)
    goal_u = rules.image_width / 2.0 + distance * math.cos(angle)
    goal_v = rules.image_height / 2.0 + distance * math.sin(angle)
    return math.hypot(candidate.u - goal_u, candidate.v - goal_v)


def choose_target(candidates, trial_index, rules=SelectionRules()):
    """The eligible candidate nearest to the trial's preferred cell, or None."""
    eligible = [c for c in candidates if is_eligible(c, rules)]
    if not eligible:
        return None
    return min(eligible, key=lambda c: (distance_to_cell(c, trial_index, rules), c.point_id))

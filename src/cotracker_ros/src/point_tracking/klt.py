"""Classical backend `klt`: pyramidal Lucas-Kanade with checks and template re-acquisition.

Per frame and query:
1. frame-to-frame pyramidal LK (cv2.calcOpticalFlowPyrLK) from the previous frame;
2. forward-backward check: track the result back to the previous frame, error e_fb [px];
3. drift correction: LK from the query's reference frame (its first frame, renewed when the
   zoom reaches `reanchor_scale`), zoomed about the point by the point's tracked scale (the best
   of three scales around the last one, by NCC), to this frame, with the frame-to-frame result
   as the initial guess, accepted when it moves the estimate by < `anchor_max_jump_px`. Why:
   an approaching camera zooms by 2-3x; anchoring to the key frame renewed at every ~10 % of
   zoom instead inherits the estimate's error at each renewal, and those errors add up
   (docs/tracker.md). With `scale_anchor: false`, the LK from the key frame (below);
   then, with `support_points` > 0 (12 by default), where the point's own window is
   ill-conditioned (a straight branch: the aperture problem), the estimate is moved along the
   branch's axis towards what the corners around the point (support points, tracked with it)
   say its motion was (docs/tracker.md, "Thin straight branches"); with
   `support_parallax_memory` > 0 (the tracker profile support_depth) not when the support moves
   otherwise than the point across the branch (another depth), and then, with
   `along_anchor_contrast`, to where the drift anchor's reference matches a strip along the
   branch, if that match has a clear peak (docs/tracker.md, "Support at another depth");
4. appearance check: normalised cross-correlation (NCC) between the query's template (a square
   patch of its key frame) and the patch at the estimate;
5. key-frame renewal: when that NCC drops below `ncc_refresh` while the point is tracked well
   and it fell slowly (by at most SLOW_CHANGE_DROP since the previous frame), the current frame
   becomes the key frame and template source (no fixed template survives the zoom and the
   turning of an approach; an occluder entering the patch makes it fall at once).
The point is visible when LK converged, moved less than `max_motion_change_px` from the
constant-velocity prediction, e_fb < fb_threshold_px (or the key-frame LK confirms
the estimate) and the centre-weighted NCC >= ncc_visible;
confidence = max(NCC, 0) * exp(-e_fb / fb_threshold_px). Once lost, every frame searches the
template (cv2.matchTemplate, normalised) around where the point's support points (tracked on
through the loss) say it went, in a region of fixed size, a peak >= ncc_reacquire within
max_motion_change_px of that place re-acquiring it; without a support, around the
constant-velocity prediction, in a region that grows with the frames lost (sub-pixel refined
by the key-frame LK either way). Internal pixels: OpenCV convention (0 = centre of pixel 0).
"""

import collections
import math
from dataclasses import dataclass

import cv2
import numpy as np

from point_tracking.interface import PointTracker


# Largest fall of the template's NCC from one frame to the next that counts as a slow change
# of appearance (zoom, turning), for which the key frame is renewed.
SLOW_CHANGE_DROP = 0.1
# Smallest tracked scale (moving away to half the size); it sizes the reference crop. The
# largest needs no bound: the reference is renewed at reanchor_scale (<= 4).
MIN_SCALE = 0.5


@dataclass
class KltOptions:
    """Parameters of the `klt` backend (see config/tracker.yaml for meanings and units)."""

    win_size: int = 7
    max_level: int = 2
    max_iterations: int = 30
    epsilon: float = 0.01
    fb_threshold_px: float = 1.0
    anchor_max_jump_px: float = 2.0
    template_size: int = 15
    ncc_visible: float = 0.6
    ncc_reacquire: float = 0.8
    ncc_refresh: float = 0.90
    search_radius_px: float = 12.0
    search_distance_penalty: float = 0.1
    search_growth_px: float = 4.0
    max_search_radius_px: float = 150.0
    velocity_smoothing: float = 0.5
    max_motion_change_px: float = 5.0
    scale_anchor: bool = True
    scale_step: float = 0.02
    reanchor_scale: float = 1.5
    support_points: int = 12
    support_radius_px: float = 100.0
    support_min_distance_px: float = 6.0
    support_corner_ratio: float = 0.3
    support_outlier_px: float = 1.0
    aperture_ratio: float = 0.3
    support_agreement_px: float = 0.2
    along_anchor_contrast: float = 0.0
    along_anchor_half_length_px: int = 20
    along_anchor_half_width_px: int = 4
    along_anchor_search_px: int = 3
    support_parallax_memory: int = 0
    support_parallax_prior_px2: float = 1.0
    support_parallax_max: float = 0.05
    follow_turns: bool = False
    turn_deadband: float = 0.003


class _Query:
    """State of one query: key frame, template and the current estimate."""

    __slots__ = ("key_gray", "key_origin", "key_pt", "template", "pos", "vel", "visible",
                 "conf", "lost", "last_ncc", "ref_gray", "ref_pt", "scale", "angle", "support",
                 "parallax")

    def __init__(self, key_pt):
        # Set by KltTracker._renew_key_frame and _set_reference when the query is added.
        self.key_gray = None  # crop of the key frame around the query
        self.key_origin = None  # [x, y] of the crop's top-left pixel in the key frame
        self.key_pt = key_pt
        self.template = None
        self.pos = key_pt.copy()
        self.vel = np.zeros(2)
        self.visible = True
        self.conf = 1.0
        self.lost = 0
        self.last_ncc = 1.0  # the template's plain NCC at the previous estimate
        self.ref_gray = None  # crop of the drift anchor's reference frame around the point
        self.ref_pt = None  # the point in that crop's pixels
        self.scale = 1.0  # image scale now relative to the reference frame (zoom)
        self.angle = 0.0  # image rotation now relative to the reference frame [rad] (turns)
        self.support = np.zeros((0, 2))  # corners around the point, tracked with it
        # Decayed sums (own * (theirs - own), own * own) of the point's and its support's motion
        # across the branch: the support's relative excess of motion (_aperture_correction).
        self.parallax = np.zeros(2)


def _ncc(a, b, weights=None):
    """Normalised cross-correlation of two patches, optionally weighted per pixel."""
    if weights is None:
        weights = np.ones_like(a)
    a = a - (weights * a).sum() / weights.sum()
    b = b - (weights * b).sum() / weights.sum()
    den = math.sqrt(float((weights * a * a).sum()) * float((weights * b * b).sum()))
    return float((weights * a * b).sum()) / den if den > 1e-9 else 0.0


def _centre_weights(size):
    """Gaussian weights (sigma = size / 3) for a size x size patch. Why: on a thin branch the
    patch corners hold background at another depth, which parallax changes while the point
    itself is tracked well (e.g. the horizon passing behind it); the centre decides."""
    g = cv2.getGaussianKernel(size, size / 3.0, cv2.CV_32F)
    return g @ g.T


class KltTracker(PointTracker):
    """Pyramidal LK tracker with forward-backward check and template re-acquisition."""

    name = "klt"

    def __init__(self, options=None, frame_buffer_size=15):
        super().__init__(frame_buffer_size)
        self.opt = options or KltOptions()
        if self.opt.win_size % 2 == 0 or self.opt.template_size % 2 == 0:
            raise ValueError("win_size and template_size must be odd")
        self._win = (self.opt.win_size, self.opt.win_size)
        self._weights = _centre_weights(self.opt.template_size)
        self._criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS,
                          self.opt.max_iterations, self.opt.epsilon)
        # Half side of the crops used by the key-frame LK (both crops must have one size).
        self._anchor_half = self.opt.win_size + int(math.ceil(self.opt.anchor_max_jump_px)) + 4
        # Half side of the zoomed reference around the strip of the along anchor at its farthest
        # offset (_along_anchor), and of the reference crop that covers both down to MIN_SCALE.
        self._along_half = int(math.ceil(math.hypot(
            self.opt.along_anchor_half_length_px + 2 * self.opt.along_anchor_search_px,
            self.opt.along_anchor_half_width_px))) + 1
        reach = self._anchor_half
        if self.opt.along_anchor_contrast > 0:  # (else the crop as before, to the bit)
            reach = max(reach, self._along_half)
        self._reference_half = int(math.ceil(reach / MIN_SCALE)) + 1
        self._grays = collections.deque(maxlen=frame_buffer_size)  # (frame_index, gray)
        self._prev_gray = None
        self._queries = {}

    # -- LK (the Python binding builds the pyramids itself; it takes no prebuilt ones) ----
    def _lk(self, img_a, img_b, pts, guess=None, max_level=None):
        pts = np.ascontiguousarray(pts, np.float32).reshape(-1, 1, 2)
        flags = 0
        if guess is not None:
            guess = np.ascontiguousarray(guess, np.float32).reshape(-1, 1, 2).copy()
            flags = cv2.OPTFLOW_USE_INITIAL_FLOW
        level = self.opt.max_level if max_level is None else max_level
        nxt, status, _ = cv2.calcOpticalFlowPyrLK(
            img_a, img_b, pts, guess, winSize=self._win, maxLevel=level,
            criteria=self._criteria, flags=flags)
        return nxt.reshape(-1, 2).astype(np.float64), status.reshape(-1).astype(bool)

    def _crop(self, gray, centre, half):
        """Integer-aligned crop around centre: (crop, origin [x, y])."""
        h, w = gray.shape
        x0 = int(min(max(math.floor(centre[0]) - half, 0), max(w - 2 * half - 1, 0)))
        y0 = int(min(max(math.floor(centre[1]) - half, 0), max(h - 2 * half - 1, 0)))
        return gray[y0:y0 + 2 * half + 1, x0:x0 + 2 * half + 1], np.array([x0, y0], np.float64)

    def _anchor(self, q, gray, guess):
        """Drift correction: LK from the query's reference view to a crop of this frame around
        the guess. The reference is the query's frame (renewed at reanchor_scale) zoomed by the
        tracked scale (scale_anchor), else the key frame. Returns (estimate, converged)."""
        crop, origin = self._crop(gray, guess, self._anchor_half)
        if not self.opt.scale_anchor:
            ref, ok = self._lk(q.key_gray, crop, q.key_pt - q.key_origin, guess=guess - origin,
                               max_level=1)
            return ref[0] + origin, bool(ok[0])
        side = 2 * self._anchor_half + 1
        if crop.shape != (side, side):  # the image is smaller than the crop
            return guess, False
        best = None  # (NCC, estimate, scale)
        for factor in (1.0 / (1.0 + self.opt.scale_step), 1.0, 1.0 + self.opt.scale_step):
            scale = max(q.scale * factor, MIN_SCALE)
            zoomed, centre = self._zoomed_reference(q, scale, self._anchor_half)
            # Full resolution only: the guess is within a pixel or two, and a coarser level's
            # wider window takes in the background behind a thin branch, which differs from
            # the first frame's as the camera moves (the horizon passing behind it).
            ref, ok = self._lk(zoomed, crop, centre, guess=guess - origin, max_level=0)
            if not ok[0]:
                continue
            estimate = ref[0] + origin
            score = _ncc(self._patch(zoomed, centre), self._patch(gray, estimate), self._weights)
            if best is None or score > best[0]:
                best = (score, estimate, scale)
        if best is None:
            return guess, False
        q.scale = best[2]
        if not 1.0 / self.opt.reanchor_scale < q.scale < self.opt.reanchor_scale:
            # Zoomed this far, the first frame is too blurred (or too small) to anchor to: LK
            # on it drifted 8 px at 0.2 m in one trial. The current frame becomes the
            # reference, at scale 1 (an approach re-anchors two or three times, not at every
            # renewal of the key frame).
            self._set_reference(q, gray, best[1])
        return best[1], True

    def _patch(self, gray, pt):
        size = self.opt.template_size
        return cv2.getRectSubPix(gray, (size, size), (float(pt[0]), float(pt[1])),
                                 patchType=cv2.CV_32F)

    def _inside(self, pt, gray):
        h, w = gray.shape
        return 0.0 <= pt[0] <= w - 1 and 0.0 <= pt[1] <= h - 1

    # -- support points (the aperture problem, docs/tracker.md "Thin straight branches") ----
    def _conditioning(self, gray, pt):
        """Smaller over larger eigenvalue of the centre-weighted structure tensor (sum of
        gradient outer products) of the template window at pt, and the eigenvector of the
        smaller: near 0 on a straight edge, whose direction that vector is (LK determines the
        point across the edge only), near 1 on a corner."""
        size = self.opt.template_size + 2
        patch = cv2.getRectSubPix(gray, (size, size), (float(pt[0]), float(pt[1])),
                                  patchType=cv2.CV_32F)
        gx = cv2.Sobel(patch, cv2.CV_32F, 1, 0, ksize=3)[1:-1, 1:-1]
        gy = cv2.Sobel(patch, cv2.CV_32F, 0, 1, ksize=3)[1:-1, 1:-1]
        wgt = self._weights
        tensor = np.array([[float((wgt * gx * gx).sum()), float((wgt * gx * gy).sum())],
                           [float((wgt * gx * gy).sum()), float((wgt * gy * gy).sum())]])
        values, vectors = np.linalg.eigh(tensor)  # ascending
        return (values[0] / values[1] if values[1] > 1e-9 else 0.0), vectors[:, 0]

    def _detect_support(self, q, gray):
        """Corners (support_corner_ratio) around the point, not on it, tracked with it."""
        q.support = np.zeros((0, 2))
        q.parallax = np.zeros(2)  # new corners, maybe at another depth
        if self.opt.support_points == 0:
            return
        mask = np.zeros(gray.shape, np.uint8)
        centre = (int(round(q.pos[0])), int(round(q.pos[1])))
        cv2.circle(mask, centre, int(round(self.opt.support_radius_px)), 255, -1)
        cv2.circle(mask, centre, self.opt.win_size, 0, -1)  # the point's own window
        corners = cv2.goodFeaturesToTrack(gray, 4 * self.opt.support_points, 0.01,
                                          self.opt.support_min_distance_px, mask=mask)
        if corners is None:
            return
        kept = [c for c in corners.reshape(-1, 2).astype(np.float64)
                if self._conditioning(gray, c)[0] >= self.opt.support_corner_ratio]
        q.support = np.array(kept[:self.opt.support_points]).reshape(-1, 2)

    def _support_displacement(self, q, prev_gray, gray):
        """The point's displacement since the previous frame as its support points see it: a
        zoom and shift about the point, fitted with Tukey weights so that corners at another
        depth (parallax) drop out. None with fewer than 3 that agree."""
        if len(q.support) == 0:
            return None
        pts = q.support
        fwd, ok_f = self._lk(prev_gray, gray, pts, guess=pts + q.vel)
        back, ok_b = self._lk(gray, prev_gray, fwd, guess=fwd - q.vel)
        h, w = gray.shape
        good = (ok_f & ok_b & np.all(np.isfinite(fwd), axis=1)
                & (np.linalg.norm(back - pts, axis=1) < self.opt.fb_threshold_px)
                & (fwd[:, 0] >= 0) & (fwd[:, 0] <= w - 1) & (fwd[:, 1] >= 0) & (fwd[:, 1] <= h - 1))
        pts, fwd = pts[good], fwd[good]
        q.support = fwd
        if len(pts) < 3:
            return None
        turn = self._turn(pts - q.pos, fwd - q.pos) if self.opt.follow_turns else None
        if turn is not None:
            # A turning camera (the cut orientation rolls it): the image turns about the point
            # by `angle` this frame, which the zoom-and-shift fit below cannot follow.
            angle, shift, inliers = turn
            q.angle += angle
            q.support = fwd[inliers]
            return shift
        d = (pts - q.pos).reshape(-1)
        design = np.zeros((len(d), 3))  # x' - x0 = s (x - x0) + t
        design[:, 0] = d
        design[0::2, 1] = 1.0
        design[1::2, 2] = 1.0
        shift = np.median(fwd - pts, axis=0)  # start: the median shift, no zoom
        fit = self._robust_fit(design, (fwd - q.pos).reshape(-1), [1.0, shift[0], shift[1]])
        if fit is None:
            return None
        params, inliers = fit
        q.support = fwd[inliers]
        return params[1:]

    def _robust_fit(self, design, target, params):
        """Least squares design @ params = target over 2D points (rows x, y interleaved) with
        Tukey weights (support_outlier_px), five times from params: (params, inlier mask of the
        points), or None when fewer than 3 points keep a weight or fit within it at the end."""
        params = np.array(params, dtype=float)
        cutoff = self.opt.support_outlier_px
        for _ in range(5):
            error = np.linalg.norm((target - design @ params).reshape(-1, 2), axis=1)
            weights = np.where(error < cutoff, (1.0 - (error / cutoff) ** 2) ** 2, 0.0)
            if np.count_nonzero(weights) < 3:
                return None
            root = np.sqrt(np.repeat(weights, 2))
            params = np.linalg.lstsq(design * root[:, None], target * root, rcond=None)[0]
        inliers = np.linalg.norm((target - design @ params).reshape(-1, 2), axis=1) < cutoff
        if np.count_nonzero(inliers) < 3:
            return None
        return params, inliers

    def _turn(self, before, after):
        """The support's motion about the point as a similarity, after = [a -b; b a] before + t
        (Tukey weights as in the zoom-and-shift fit), when it turns the image by more than
        turn_deadband [rad] this frame: (angle, t, inliers); else None (no turn worth following:
        the zoom-and-shift fit stands)."""
        design = np.zeros((2 * len(before), 4))
        design[0::2, 0], design[0::2, 1], design[0::2, 2] = before[:, 0], -before[:, 1], 1.0
        design[1::2, 0], design[1::2, 1], design[1::2, 3] = before[:, 1], before[:, 0], 1.0
        shift = np.median(after - before, axis=0)  # start: the median shift, no turn
        fit = self._robust_fit(design, after.reshape(-1), [1.0, 0.0, shift[0], shift[1]])
        if fit is None:
            return None
        params, inliers = fit
        angle = math.atan2(params[1], params[0])
        if abs(angle) <= self.opt.turn_deadband:
            return None
        return angle, params[2:], inliers

    def _zoomed_reference(self, q, scale, half):
        """The drift anchor's reference crop seen at `scale`, the point at its centre: pixel x
        of the zoomed view is ref_pt + (x - centre) / scale of the reference; turned by the
        image's rotation since the reference (_turn), ref_pt + R(-angle) (x - centre) / scale.
        Returns (zoomed view, 2 half + 1 px square, and its centre)."""
        side = 2 * half + 1
        centre = np.array([half, half], np.float64)
        if q.angle == 0.0:  # unturned: the warp as before turns were followed, to the bit
            to_reference = np.array([[1.0 / scale, 0.0, q.ref_pt[0] - half / scale],
                                     [0.0, 1.0 / scale, q.ref_pt[1] - half / scale]])
        else:
            c, s = math.cos(q.angle) / scale, math.sin(q.angle) / scale
            linear = np.array([[c, s], [-s, c]])
            to_reference = np.column_stack([linear, q.ref_pt - linear @ centre])
        zoomed = cv2.warpAffine(q.ref_gray, to_reference, (side, side),
                                flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                                borderMode=cv2.BORDER_REPLICATE)
        return zoomed, centre

    def _strip(self, gray, centre, axis):
        """The image along `axis` about centre: 2 along_anchor_half_length_px + 1 px along it,
        2 along_anchor_half_width_px + 1 across (bilinear)."""
        along, across = self.opt.along_anchor_half_length_px, self.opt.along_anchor_half_width_px
        normal = np.array([-axis[1], axis[0]])
        origin = centre - axis * along - normal * across
        to_image = np.array([[axis[0], normal[0], origin[0]], [axis[1], normal[1], origin[1]]])
        return cv2.warpAffine(gray, to_image, (2 * along + 1, 2 * across + 1),
                              flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                              borderMode=cv2.BORDER_REPLICATE).astype(np.float32)

    def _along_anchor(self, q, gray, est, axis):
        """Where the drift anchor's reference, seen as a strip along the branch (axis), matches
        this frame best along it, as an offset from est [px]; None when that match has no clear
        peak (streaked bark: the strip's NCC falls by less than along_anchor_contrast at
        along_anchor_search_px from the best offset). The point's own window is too short to
        tell the motion along the branch; a strip 41 px long takes in the knots and side shoots
        along it (docs/tracker.md, "Support at another depth")."""
        zoomed, centre = self._zoomed_reference(q, q.scale, self._along_half)
        reference = self._strip(zoomed, centre, axis)
        reach = self.opt.along_anchor_search_px
        offsets = np.arange(-2 * reach, 2 * reach + 1)
        match = np.array([_ncc(reference, self._strip(gray, est + t * axis, axis))
                          for t in offsets])
        best = reach + int(np.argmax(match[reach:3 * reach + 1]))  # within +-reach
        contrast = match[best] - 0.5 * (match[best - reach] + match[best + reach])
        if contrast < self.opt.along_anchor_contrast:
            return None
        before, peak, after = match[best - 1], match[best], match[best + 1]
        curvature = before - 2.0 * peak + after
        refine = 0.5 * (before - after) / curvature if curvature < -1e-9 else 0.0
        return float(offsets[best]) + float(np.clip(refine, -0.5, 0.5))

    def _aperture_correction(self, q, gray, est, previous, shift):
        """est moved towards the support's prediction (previous + shift) along the direction
        in which the point's own window is ill-conditioned (the branch's axis), the more the
        worse it is conditioned; a window with a ratio >= aperture_ratio keeps its own
        estimate. With support_parallax_memory, a support that has moved otherwise than the
        point across the branch, where the point measures its own motion well, is not used:
        the point goes where the drift anchor's reference matches a strip along the branch
        (along_anchor_contrast), or keeps its own estimate (docs/tracker.md, "Support at another
        depth")."""
        ratio, weak = self._conditioning(gray, est)
        if ratio >= self.opt.aperture_ratio:
            return est
        strong = np.array([-weak[1], weak[0]])
        if self.opt.support_parallax_memory > 0:
            # Corners nearer or farther than the branch move by more or less than the point
            # (parallax), along the branch as across it; across it the point's own LK is right.
            # Their relative excess of motion across, fitted over the last frames (a ratio
            # through the origin, shrunk towards 0 while the point has moved little across):
            # beyond support_parallax_max they would slide the point along its branch (trial 37
            # of seeds 41000: 20.8 mm). Why not divide their motion by the ratio instead: the
            # ratio holds for a camera that translates only; turning too, the fit gave 60-100 %
            # at little motion across and the point slid 30 mm (trial 32 of seeds 91000).
            own, theirs = float(strong @ (est - previous)), float(strong @ shift)
            keep = 1.0 - 1.0 / self.opt.support_parallax_memory
            q.parallax = keep * q.parallax + np.array([own * (theirs - own), own * own])
            excess = q.parallax[0] / (q.parallax[1] + self.opt.support_parallax_prior_px2)
            if abs(excess) > self.opt.support_parallax_max:
                # Without its support, LK with the drift anchor may still slide along the branch
                # (trial 24 of seeds 81000: 3 px in 20 frames); where the appearance along the
                # branch has a clear peak, that peak says where the point is.
                if self.opt.along_anchor_contrast > 0:
                    offset = self._along_anchor(q, gray, est, weak)
                    if offset is not None:
                        return est + offset * weak
                return est
        predicted = previous + shift
        if abs(float(strong @ (predicted - est))) > self.opt.support_agreement_px:
            # The support moves otherwise than the point where the point's own motion is
            # measured well: they are at another depth (parallax), so it says nothing here.
            return est
        trust_prediction = 1.0 - ratio / self.opt.aperture_ratio
        return est + trust_prediction * weak * float(weak @ (predicted - est))

    # -- per-frame step ----------------------------------------------------------------------
    def _step(self, prev_gray, gray, queries):
        """Advances the given queries from the previous frame to the current one."""
        tracked = [q for q in queries if q.lost == 0]
        if tracked:
            pts = np.array([q.pos for q in tracked])
            # Constant-velocity guess: LK then corrects only the change of motion, so a camera
            # sweeping several px per frame does not need the coarse pyramid levels, whose
            # wide windows take in the background (parallax) and drag the point off.
            vel = np.array([q.vel for q in tracked])
            fwd, ok_f = self._lk(prev_gray, gray, pts, guess=pts + vel)
            back, ok_b = self._lk(gray, prev_gray, fwd, guess=fwd - vel)
            fb = np.linalg.norm(back - pts, axis=1)
            for i, q in enumerate(tracked):
                support_shift = self._scene_motion(
                    q, self._support_displacement(q, prev_gray, gray))
                est = fwd[i]
                ok = ok_f[i] and ok_b[i] and np.all(np.isfinite(est))
                # Motion gate: LK along a branch is ill-conditioned (the aperture problem) and
                # bark repeats, so a result far from the constant-velocity prediction is a jump to
                # another piece of bark, which the drift anchor can even confirm; the image
                # motion a servoing arm causes changes far less than this from frame to frame.
                ok = ok and np.linalg.norm(est - pts[i] - vel[i]) <= self.opt.max_motion_change_px
                anchored = False  # the key-frame LK agrees with the frame-to-frame LK
                if ok:
                    ref, ok_r = self._anchor(q, gray, est)
                    anchored = ok_r and np.linalg.norm(ref - est) < self.opt.anchor_max_jump_px
                    if anchored:
                        est = ref
                    if support_shift is not None:
                        est = self._aperture_correction(q, gray, est, pts[i], support_shift)
                ok = ok and self._inside(est, gray)
                patch = self._patch(gray, est) if ok else None
                # Visibility from the centre-weighted NCC (robust to background at the patch
                # corners); renewal from the plain NCC, which notices the zoom sooner.
                ncc = _ncc(q.template, patch, self._weights) if ok else -1.0
                plain_ncc = _ncc(q.template, patch) if ok else -1.0
                # Consistent: the backward track returns, or the key frame confirms the point
                # (a nearer branch crossing behind the point can spoil the backward track).
                consistent = fb[i] < self.opt.fb_threshold_px or anchored
                visible = ok and consistent and ncc >= self.opt.ncc_visible
                # Renew only for a slow change of appearance (zoom, turning): an occluder
                # entering the patch makes the match fall abruptly. Why the template's match
                # and not the patch's change since the previous frame: on rendered bark the
                # patch flickers by ~0.1 NCC from frame to frame (aliasing), and a test on that
                # never renewed it (docs/tracker.md, "Template renewal").
                if (visible and plain_ncc < self.opt.ncc_refresh
                        and fb[i] < 0.5 * self.opt.fb_threshold_px
                        and q.last_ncc - plain_ncc <= SLOW_CHANGE_DROP):
                    self._renew_key_frame(q, gray, est)
                elif ok:
                    q.last_ncc = plain_ncc
                if visible:
                    a = self.opt.velocity_smoothing
                    q.vel = a * q.vel + (1.0 - a) * (est - q.pos)
                    q.pos = est
                    q.visible = True
                    q.conf = max(ncc, 0.0) * math.exp(-fb[i] / self.opt.fb_threshold_px)
                    wanted = self.opt.support_points
                    if wanted and len(q.support) < max(3, wanted // 2):
                        self._detect_support(q, gray)
                else:
                    # The support points go on being tracked while the point is lost: they
                    # say where it went (_search).
                    q.lost = 1
                    q.visible = False
                    q.conf = 0.0
                    # The search starts from LK's estimate when LK itself was consistent
                    # (only the appearance check failed), else from where the support points
                    # say the point went, else from the constant-velocity prediction.
                    if ok and consistent:
                        q.pos = est
                    elif support_shift is not None:
                        q.vel = support_shift
                        q.pos = pts[i] + support_shift
                    else:
                        q.pos = q.pos + q.vel
        for q in queries:
            if q.lost > 0 and q not in tracked:
                self._search(q, gray, self._support_displacement(q, prev_gray, gray))

    def _set_reference(self, q, gray, pt):
        """This frame, around pt, becomes the drift anchor's reference, at scale 1. Its crop
        covers the zoomed view down to MIN_SCALE."""
        crop, origin = self._crop(gray, pt, self._reference_half)
        q.ref_gray, q.ref_pt, q.scale, q.angle = crop.copy(), pt - origin, 1.0, 0.0

    def _renew_key_frame(self, q, gray, pt):
        """The current frame becomes the query's key frame and template source."""
        crop, origin = self._crop(gray, pt, self._anchor_half)
        q.key_gray, q.key_origin, q.key_pt = crop.copy(), origin, pt.copy()
        q.template = self._patch(gray, pt)
        q.last_ncc = 1.0

    def _scene_motion(self, q, support_shift):
        """support_shift when it is a motion the scene can make from one frame to the next:
        within max_motion_change_px of the point's last velocity (the motion gate the point
        itself passes). Else None, and the support points are dropped: they moved otherwise
        than the scene (a branch passing in front dragged them along; docs/tracker.md,
        "Re-acquisition")."""
        if support_shift is None:
            return None
        if np.linalg.norm(support_shift - q.vel) <= self.opt.max_motion_change_px:
            return support_shift
        q.support = np.zeros((0, 2))
        return None

    def _search(self, q, gray, support_shift=None):
        """Looks for a lost query's template around its predicted position: moved by what its
        support points saw (support_shift, when at least 3 of them agree), else by its last
        velocity. With the support, the prediction does not age: the region keeps its first
        size and a match farther than max_motion_change_px from it is a look-alike (bark
        repeats along a branch; trial 25 of seeds 21000 was re-acquired 18 px along its
        branch after the camera had sped up during two lost frames)."""
        h, w = gray.shape
        half = self.opt.template_size // 2
        support_shift = self._scene_motion(q, support_shift)
        if support_shift is not None:
            q.vel = support_shift
            radius = self.opt.search_radius_px
        else:
            radius = min(self.opt.search_radius_px + self.opt.search_growth_px * q.lost,
                         self.opt.max_search_radius_px)
        centre = q.pos + q.vel
        x0 = int(max(0, math.floor(centre[0] - radius - half)))
        y0 = int(max(0, math.floor(centre[1] - radius - half)))
        x1 = int(min(w, math.ceil(centre[0] + radius + half + 1)))
        y1 = int(min(h, math.ceil(centre[1] + radius + half + 1)))
        q.lost += 1
        q.pos = np.clip(centre, [0.0, 0.0], [w - 1.0, h - 1.0])
        if x1 - x0 <= 2 * half + 2 or y1 - y0 <= 2 * half + 2:
            return
        region = gray[y0:y1, x0:x1].astype(np.float32)
        # Centre-weighted as the visibility check: background behind a thin branch (another
        # depth, moving by parallax) must not decide where the point is.
        score = cv2.matchTemplate(region, q.template, cv2.TM_CCOEFF_NORMED, mask=self._weights)
        score = np.nan_to_num(score, nan=-1.0, posinf=-1.0, neginf=-1.0)  # flat regions: 0 / 0
        # A branch's bark repeats along it: of several good matches take the one nearest the
        # prediction (NCC lowered by search_distance_penalty per search radius of distance).
        ys, xs = np.mgrid[0:score.shape[0], 0:score.shape[1]]
        distance = np.hypot(x0 + xs + half - centre[0], y0 + ys + half - centre[1])
        ranked = score - self.opt.search_distance_penalty * distance / radius
        _, _, _, (bx, by) = cv2.minMaxLoc(ranked)
        best = float(score[by, bx])
        if best < self.opt.ncc_reacquire:
            return
        # Sub-pixel peak by a parabola through the neighbours on each axis.
        dx = dy = 0.0
        if 0 < bx < score.shape[1] - 1:
            l, c, r = score[by, bx - 1], score[by, bx], score[by, bx + 1]
            den = l - 2 * c + r
            dx = 0.5 * (l - r) / den if den < 0 else 0.0
        if 0 < by < score.shape[0] - 1:
            l, c, r = score[by - 1, bx], score[by, bx], score[by + 1, bx]
            den = l - 2 * c + r
            dy = 0.5 * (l - r) / den if den < 0 else 0.0
        found = np.array([x0 + bx + half + dx, y0 + by + half + dy])
        if (support_shift is not None
                and np.linalg.norm(found - centre) > self.opt.max_motion_change_px):
            return
        ref, ok_r = self._anchor(q, gray, found)
        if ok_r and np.linalg.norm(ref - found) < self.opt.anchor_max_jump_px:
            found = ref
        if not self._inside(found, gray):
            return
        q.pos = found
        if support_shift is None:  # else the support's motion goes on
            q.vel = np.zeros(2)
        q.lost = 0
        q.visible = True
        q.conf = max(_ncc(q.template, self._patch(gray, found)), 0.0)
        self._detect_support(q, gray)

    # -- PointTracker ------------------------------------------------------------------------
    def _process_frame(self, image, frame_index):
        gray = cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)
        if self._queries and self._prev_gray is not None:
            self._step(self._prev_gray, gray, list(self._queries.values()))
        self._grays.append((frame_index, gray))
        self._prev_gray = gray
        return {qid: (q.pos[0], q.pos[1], q.visible, q.conf, True)
                for qid, q in self._queries.items()}

    def _held_frame_indices(self):
        return [index for index, _ in self._grays]

    def _add_query(self, query_id, x, y, frame_index):
        frames = [(i, g) for i, g in self._grays if i >= frame_index]
        key_gray = frames[0][1]
        key_pt = np.array([x, y], np.float64)
        q = _Query(key_pt)
        self._set_reference(q, key_gray, key_pt)
        self._renew_key_frame(q, key_gray, key_pt)
        self._detect_support(q, key_gray)
        # Catch up through the frames held after the key frame.
        prev_gray = key_gray
        for _, gray in frames[1:]:
            self._step(prev_gray, gray, [q])
            prev_gray = gray
        self._queries[query_id] = q

    def _remove_query(self, query_id):
        del self._queries[query_id]

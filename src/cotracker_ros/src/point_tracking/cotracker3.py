# SPDX-License-Identifier: CC-BY-NC-4.0
# LICENCE: backend around the CoTracker3 online model (architecture and published weights by
# Meta Platforms, facebookresearch/co-tracker, CC BY-NC 4.0): non-commercial use only.
"""Backend `cotracker3`: the CoTracker3 online model behind the PointTracker interface.

Sliding window of S = 16 frames. Step mode (default, as published): every `step` (8) frames
the window of the last 16 frames is refined; the first 8 start from the previous estimates
and the new ones from the last estimate repeated; outputs are new on those frames only
(fresh = False in between, the last estimate repeated). Per-frame mode: the same refinement
on the latest window at every frame (a new estimate every frame, S - 1 frames of overlap).

What this adds to the published online predictor:
- encoder features are computed once per frame on arrival and cached for the window
  (`cache_features`; the published code re-encodes all 16 frames every step); the output is
  the same either way (the encoder works frame by frame);
- bounded memory: features and estimates of the last 16 frames only;
- queries added and removed at any time; a query is applied on any held frame;
- confidence exposed (sigmoid of the confidence logit); visible = p_vis * p_conf > threshold;
- an optional support grid per query (a local grid around it and a coarse global grid),
  tracked with it and not reported, against drift after occlusion.
- an opt-in bfloat16 encoder (`encoder_precision`), ~2.5x faster encoding on hardware with
  bfloat16 units, refused on a CPU without them (check_encoder_precision); an approximation
  (see _encode);
- an opt-in early first window (`early_first_window`): the first refinement on the first 8
  frames of the stream, padded to 16 (a fresh estimate 8 frames sooner; not the published
  schedule, whose first window is frames 0-15, see _window_ready).
Internal pixel convention: OpenCV (0 = centre of pixel 0); the model samples with
align_corners=True, which is the same convention.
"""

import collections
import copy
import ctypes
import os
import pickle
from dataclasses import dataclass

import numpy as np
import torch
import torch.nn.functional as F

from point_tracking.cotracker3_model import (MODEL_RESOLUTION, STRIDE, WINDOW_LEN,
                                             CoTrackerThreeOnline)
from point_tracking.config import PRECISIONS
from point_tracking.cpu_features import BFLOAT16_UNITS, read_cpu_info
from point_tracking.interface import PointTracker

CHECKPOINT_NAME = "scaled_online.pth"


@dataclass
class CoTracker3Options:
    """Parameters of the `cotracker3` backend (see config/tracker.yaml)."""

    model_resolution: tuple = MODEL_RESOLUTION  # (height, width), multiples of 32
    iters: int = 6
    step: int = WINDOW_LEN // 2
    per_frame: bool = False
    cache_features: bool = True
    visibility_threshold: float = 0.6
    support_grid_size: int = 0  # local grid g x g around each query, 0 = none
    support_grid_span_px: float = 50.0  # side of the local grid [image px]
    global_grid_size: int = 0  # G x G grid over the whole image per query, 0 = none
    encoder_precision: str = "float32"  # float32 | bfloat16 (see CoTracker3Tracker._encode)
    early_first_window: bool = False  # refine before the window holds 16 frames (_window_ready)


class CheckpointError(Exception):
    """A checkpoint file that cannot be used; the message names the file and what is wrong."""

    def __init__(self, path, reason):
        super().__init__("checkpoint %s %s" % (path, reason))
        self.path = path
        self.reason = reason


class DeviceError(ValueError):
    """A device that does not exist or cannot take the network."""


class PrecisionError(ValueError):
    """An encoder precision this hardware cannot compute at speed."""


def find_checkpoint(path=""):
    """Returns an existing checkpoint file: `path`, else the torch hub cache; never downloads.

    Raises FileNotFoundError naming the places looked at.
    """
    if path:
        path = os.path.expanduser(path)
        if os.path.isdir(path):
            raise FileNotFoundError("checkpoint %s is a directory, not a file" % path)
        if not os.path.isfile(path):
            raise FileNotFoundError("checkpoint %s does not exist" % path)
        return path
    cached = os.path.join(torch.hub.get_dir(), "checkpoints", CHECKPOINT_NAME)
    if os.path.isfile(cached):
        return cached
    raise FileNotFoundError(
        "no CoTracker3 checkpoint: none given and %s does not exist (download "
        "scaled_online.pth from huggingface.co/facebook/cotracker3 by hand; this code never "
        "downloads)" % cached)


def _names(keys, limit=8):
    """'a, b, c' of the first `limit` keys, then how many more."""
    keys = list(keys)
    shown = ", ".join(keys[:limit])
    return shown + (", ... (%d more)" % (len(keys) - limit) if len(keys) > limit else "")


def _describe(obj):
    if isinstance(obj, torch.Tensor):
        return "a bare tensor of shape %s" % list(obj.shape)
    if isinstance(obj, (list, tuple)):
        return "a %s of %d items" % (type(obj).__name__, len(obj))
    return "a %s" % type(obj).__name__


def read_state_dict(path):
    """The state dict stored in `path`, loaded with torch.load(weights_only=True).

    A {"model": state_dict} wrapper (training checkpoints) is unwrapped. Raises CheckpointError
    (path and reason) for an unreadable, empty, damaged or refused file and for anything but a
    mapping of names to tensors; never runs code from the file.
    """
    try:
        with open(path, "rb") as f:
            head = f.read(4)
    except OSError as err:
        raise CheckpointError(path, "cannot be read: %s" % (err.strerror or err)) from None
    if not head:
        raise CheckpointError(path, "is empty (0 bytes)")
    # torch.save writes a zip archive; its legacy format and plain pickles start with the pickle
    # protocol opcode 0x80. Anything else (text, an image, random bytes) is no checkpoint, and
    # torch's own message for it would wrongly suggest loading with weights_only=False.
    zipped = head.startswith(b"PK\x03\x04")
    if not zipped and head[:1] != b"\x80":
        raise CheckpointError(path, "is not a torch checkpoint: it starts with %r, neither the "
                              "zip header of torch.save nor a pickle header" % head)
    try:
        obj = torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as err:
        detail = str(err).rpartition("WeightsUnpickler error:")[2].strip() or str(err)
        raise CheckpointError(path, "is refused by the weights-only loader: it is damaged or "
                              "holds objects other than tensors and plain containers "
                              "(%s)" % detail) from None
    except EOFError:
        raise CheckpointError(path, "ends before its data does (truncated)") from None
    except Exception as err:  # torch reports damaged archives as RuntimeError and others
        raise CheckpointError(path, "is %s that torch cannot load: %s"
                              % ("a zip archive" if zipped else "a pickle", err)) from None
    if isinstance(obj, dict) and isinstance(obj.get("model"), dict):
        obj = obj["model"]
    if not isinstance(obj, dict):
        raise CheckpointError(path, "holds %s, not a state dict (a mapping of parameter "
                              "names to tensors)" % _describe(obj))
    bad = ["%s (%s)" % (k, _describe(v)[2:] if isinstance(v, (list, tuple)) else
                        type(v).__name__)
           for k, v in obj.items() if not (isinstance(k, str) and isinstance(v, torch.Tensor))]
    if bad:
        raise CheckpointError(path, "is not a state dict: %d of its %d entries are not "
                              "name -> tensor: %s" % (len(bad), len(obj), _names(bad)))
    return obj


def check_state_dict(path, state, model):
    """Raises CheckpointError listing the missing, extra and mis-shaped keys of `state`."""
    expected = model.state_dict()
    missing = sorted(set(expected) - set(state))
    extra = sorted(set(state) - set(expected))
    misshaped = ["%s %s (expected %s)" % (k, list(state[k].shape), list(expected[k].shape))
                 for k in sorted(set(state) & set(expected))
                 if state[k].shape != expected[k].shape]
    not_float = ["%s %s" % (k, state[k].dtype) for k in sorted(set(state) & set(expected))
                 if not state[k].is_floating_point()]
    problems = ["%d %s key%s: %s" % (len(keys), what, "s" if len(keys) > 1 else "", _names(keys))
                for what, keys in (("missing", missing), ("extra", extra),
                                   ("mis-shaped", misshaped), ("non-float", not_float))
                if keys]
    if problems:
        raise CheckpointError(path, "does not match the CoTracker3 online network "
                              "(scaled_online.pth, %d keys): %s"
                              % (len(expected), "; ".join(problems)))


def load_model(checkpoint_path, device="cpu"):
    """Builds the network and loads a state dict strictly (weights_only=True, no download).

    CheckpointError for any problem of the file, DeviceError when the device cannot take it.
    """
    state = read_state_dict(checkpoint_path)
    model = CoTrackerThreeOnline()
    check_state_dict(checkpoint_path, state, model)
    try:
        model.load_state_dict(state, strict=True)
    except RuntimeError as err:  # what check_state_dict does not foresee
        raise CheckpointError(checkpoint_path, "does not load strictly: %s" % err) from None
    try:
        return model.to(device).eval()
    except RuntimeError as err:  # e.g. CUDA out of memory, a broken driver
        raise DeviceError("the network cannot be moved to %s: %s" % (device, err)) from None


def resolve_device(name):
    """'auto' -> cuda when available else cpu; otherwise the name itself (checked).

    DeviceError for CUDA without CUDA, a CUDA index beyond the GPUs present, an unknown name.
    """
    if name == "auto":
        return "cuda" if torch.cuda.is_available() else "cpu"
    try:
        device = torch.device(name)
    except RuntimeError as err:
        raise DeviceError("device %s: %s" % (name, err)) from None
    if device.type == "cuda":
        if not torch.cuda.is_available():
            raise DeviceError("device %s requested but CUDA is not available" % name)
        if device.index is not None and device.index >= torch.cuda.device_count():
            raise DeviceError("device %s requested but only %d CUDA device(s) exist"
                              % (name, torch.cuda.device_count()))
    return name


def check_encoder_precision(precision, device, cpu=None):
    """Raises PrecisionError for bfloat16 on hardware without bfloat16 units.

    There the bfloat16 encoder is emulated and far slower than float32 (44.2 s against 0.78 s
    per frame on an AVX2-only AMD EPYC), so the option is refused rather than silently slow.
    cpu: a cpu_features.CpuInfo (default: this machine's /proc/cpuinfo).
    """
    if precision != "bfloat16":
        return
    device = torch.device(device)
    if device.type == "cuda":
        if not torch.cuda.is_bf16_supported():
            raise PrecisionError("bfloat16 needs a GPU with bfloat16 units (Ampere or later); "
                                 "%s has none: use float32" % torch.cuda.get_device_name(device))
        return
    cpu = cpu or read_cpu_info()
    if not cpu.bfloat16_units:
        raise PrecisionError(
            "bfloat16 needs a CPU with bfloat16 units (flags %s in /proc/cpuinfo); %s has "
            "none, so bfloat16 would be emulated, far slower than float32 (57x on an AVX2 "
            "AMD EPYC): use float32" % (" or ".join(sorted(BFLOAT16_UNITS)), cpu.summary()))


class _Track:
    """One internal track (a query or one of its support points)."""

    __slots__ = ("frame", "xy", "feats", "history")

    def __init__(self, frame, xy, feats):
        self.frame = frame  # frame index of the query
        self.xy = xy  # [2] feature pixels on its frame
        self.feats = feats  # per level [49, C]
        self.history = {}  # frame index -> tensor [4] (x, y, vis logit, conf logit)


class CoTracker3Tracker(PointTracker):
    """CoTracker3 online tracker with feature cache, bounded history and dynamic queries."""

    name = "cotracker3"

    def __init__(self, model, options=None, frame_buffer_size=WINDOW_LEN, device=None,
                 allow_emulated_bfloat16=False):
        """allow_emulated_bfloat16: accept encoder_precision bfloat16 on hardware without
        bfloat16 units (slow; for accuracy tests and benchmarks), else PrecisionError."""
        # Queries may be applied on the frames whose features are still held: the window.
        super().__init__(max(frame_buffer_size, WINDOW_LEN))
        self.opt = options or CoTracker3Options()
        h, w = self.opt.model_resolution
        if h % 32 or w % 32:
            raise ValueError("model_resolution must be multiples of 32, got %s"
                             % (self.opt.model_resolution,))
        if not 1 <= self.opt.step <= WINDOW_LEN:
            raise ValueError("step must be in [1, %d]" % WINDOW_LEN)
        if self.opt.encoder_precision not in PRECISIONS:
            raise ValueError("encoder_precision must be one of %s, got %r"
                             % (", ".join(PRECISIONS), self.opt.encoder_precision))
        self.model = model.eval().requires_grad_(False)
        self.device = torch.device(device or next(model.parameters()).device)
        if not allow_emulated_bfloat16:
            check_encoder_precision(self.opt.encoder_precision, self.device)
        self.model.to(self.device)
        if self.opt.encoder_precision == "bfloat16":
            # Autocast re-casts float32 weights at every call (its cache holds only weights
            # that require grad); the convolutions keep theirs in bfloat16, in a copy of the
            # network so that the caller's stays float32. Only the encoder is copied: the
            # memo shares every other tensor (~90 % of the weights) with the caller's network.
            encoder = {id(t) for t in list(self.model.fnet.parameters())
                       + list(self.model.fnet.buffers())}
            shared = {id(t): t for t in list(self.model.parameters()) + list(self.model.buffers())
                      if id(t) not in encoder}
            self.model = copy.deepcopy(self.model, memo=shared)
            for module in self.model.fnet.modules():
                if isinstance(module, torch.nn.Conv2d):
                    module.to(torch.bfloat16)
        self._window = collections.deque(maxlen=WINDOW_LEN)  # (frame_index, pyramid or frame)
        self._tracks = {}  # (query_id, j) -> _Track; j = 0 is the query itself
        self._last = {}  # query_id -> (x, y, visible, confidence)
        self.last_step_frames = 0  # frames in the last refined window (statistics)

    # -- images and features -----------------------------------------------------------------
    def _preprocess(self, image):
        with torch.inference_mode():
            t = torch.from_numpy(image).to(self.device).permute(2, 0, 1)[None].float()
            t = F.interpolate(t, tuple(self.opt.model_resolution), mode="bilinear",
                              align_corners=True)
            return 2.0 * (t / 255.0) - 1.0

    def _encode(self, frames):
        """Feature pyramid (float32) of frames [F,3,H,W].

        encoder_precision bfloat16: the encoder runs under bfloat16 autocast (convolutions in
        bfloat16 with float32 accumulation); its features are returned as float32 and the
        refinement stays float32. An approximation of the published network, ~2.5x faster
        encoding where the hardware has bfloat16 units (Intel AMX / AVX512-BF16 CPUs, CUDA
        GPUs since Ampere); on other CPUs it is emulated and slower than float32. (bfloat16
        in the refinement too was tried: 6x the track deviation and no faster, its token
        matrices being too small for the matrix units to pay off.)
        """
        with torch.inference_mode():
            if self.opt.encoder_precision != "bfloat16":
                return self.model.encode(frames)
            with torch.autocast(device_type=self.device.type, dtype=torch.bfloat16):
                pyramid = self.model.encode(frames)
            return [level.float() for level in pyramid]

    def _pyramid_of(self, entry):
        return entry if self.opt.cache_features else self._encode(entry)

    def _scale(self):
        """Factor image px -> model px per axis (x, y)."""
        (w, h), (hm, wm) = self.image_size, self.opt.model_resolution
        return torch.tensor([(wm - 1) / max(w - 1, 1), (hm - 1) / max(h - 1, 1)],
                            device=self.device)

    # -- queries -----------------------------------------------------------------------------
    def _support_points(self, x, y):
        w, h = self.image_size
        pts = [(x, y)]
        g = self.opt.support_grid_size
        if g > 0:
            offs = np.linspace(-0.5, 0.5, g) * self.opt.support_grid_span_px
            pts += [(x + dx, y + dy) for dy in offs for dx in offs]
        gg = self.opt.global_grid_size
        if gg > 0:
            xs = np.linspace(0.1, 0.9, gg) * (w - 1)
            ys = np.linspace(0.1, 0.9, gg) * (h - 1)
            pts += [(px, py) for py in ys for px in xs]
        return [(min(max(px, 0.0), w - 1.0), min(max(py, 0.0), h - 1.0)) for px, py in pts]

    def _add_query(self, query_id, x, y, frame_index):
        entry = dict(self._window)[frame_index]
        pyramid = self._pyramid_of(entry)
        pts = torch.tensor(self._support_points(x, y), dtype=torch.float32, device=self.device)
        xy = pts * self._scale() / STRIDE
        with torch.inference_mode():
            feats = self.model.query_features(pyramid, xy)
        for j in range(xy.shape[0]):
            self._tracks[(query_id, j)] = _Track(frame_index, xy[j],
                                                 [f[j] for f in feats])
        self._last[query_id] = (x, y, True, 1.0)

    def _remove_query(self, query_id):
        for key in [k for k in self._tracks if k[0] == query_id]:
            del self._tracks[key]
        del self._last[query_id]

    def _held_frame_indices(self):
        return [index for index, _ in self._window]

    # -- frames ------------------------------------------------------------------------------
    def _process_frame(self, image, frame_index):
        frame = self._preprocess(image)
        self._window.append((frame_index, self._encode(frame) if self.opt.cache_features
                             else frame))
        run = (bool(self._tracks) and self._window_ready()
               and (self.opt.per_frame or (frame_index + 1) % self.opt.step == 0))
        if run:
            self._refine_window()
        return {qid: (x, y, vis, conf, run) for qid, (x, y, vis, conf) in self._last.items()}

    def _window_ready(self):
        """Whether the window may be refined: it holds 16 frames, or early_first_window.

        The published online predictor refines its first window on frames 0-15, whatever
        frame a query arrives on, and every 8 frames after. early_first_window also refines
        the windows of the stream's first 15 frames, the last frame repeated up to 16: a query
        that arrives on frames 0-6 gets its first fresh estimate on frame 7 instead of 15 (8
        frames sooner), but a half-filled first window changes every later estimate (2.1 px
        and 17 % of the visibility flags on one random network at 384x512;
        test_cotracker3_schedule.py checks both schedules against the published one).
        """
        return self.opt.early_first_window or len(self._window) == WINDOW_LEN

    def _window_pyramid(self):
        """Per level [S, C, h, w] of the window frames, the last repeated up to S frames."""
        entries = [e for _, e in self._window]
        if not self.opt.cache_features:
            # Re-encode every window frame (what the published predictor does), one frame at a
            # time: batching changes the float summation order of the convolutions (~1e-6 px).
            entries = [self._encode(e) for e in entries]
        levels = [torch.cat([e[lvl] for e in entries]) for lvl in range(len(entries[0]))]
        pad = WINDOW_LEN - len(entries)
        if pad:
            levels = [torch.cat([lv, lv[-1:].expand(pad, -1, -1, -1)]) for lv in levels]
        return levels

    def _initial_state(self, frames, keys):
        """coords [S,N,2], vis [S,N], conf [S,N] to start the refinement from."""
        s = WINDOW_LEN
        columns = []
        for key in keys:
            track = self._tracks[key]
            if not track.history:
                xy = track.xy.to(self.device, torch.float32)
                columns.append(torch.cat([xy, xy.new_zeros(2)]).expand(s, 4))
                continue
            last = track.history[max(track.history)]
            rows = [track.history.get(frames[i], last) if i < len(frames) else last
                    for i in range(s)]
            columns.append(torch.stack(rows))
        init = torch.stack(columns, dim=1)  # [S, N, 4]
        return init[..., :2], init[..., 2], init[..., 3]

    def _refine_window(self):
        frames = [index for index, _ in self._window]
        keys = list(self._tracks)
        pyramid = self._window_pyramid()
        feats = [torch.stack([self._tracks[k].feats[lvl] for k in keys])
                 for lvl in range(len(pyramid))]
        feature_size = pyramid[0].shape[-2:]
        with torch.inference_mode():
            coords, vis, conf = self._initial_state(frames, keys)
            coords, vis, conf = self.model.forward_window(
                pyramid, feats, coords, vis, conf, self.opt.iters, feature_size)
            out = torch.cat([coords, vis[..., None], conf[..., None]], dim=-1)[:len(frames)]
            rows = out.unbind(1)  # per track [S', 4]
        oldest = frames[0]
        for j, key in enumerate(keys):
            hist = self._tracks[key].history
            hist.update(zip(frames, rows[j].unbind(0)))
            for f in [f for f in hist if f < oldest]:
                del hist[f]
        self.last_step_frames = len(frames)
        # Report the newest frame.
        newest = out[-1].cpu()
        scale = self._scale().cpu()
        for j, key in enumerate(keys):
            if key[1] != 0:
                continue
            xy = newest[j, :2] * STRIDE / scale
            p_vis = torch.sigmoid(newest[j, 2]).item()
            p_conf = torch.sigmoid(newest[j, 3]).item()
            self._last[key[0]] = (float(xy[0]), float(xy[1]),
                                  p_vis * p_conf > self.opt.visibility_threshold, p_conf)

    def history(self, query_id):
        """{frame index: (x, y, visible, confidence)} of a query over the held window."""
        track = self._tracks[(query_id, 0)]
        scale = self._scale().cpu()
        result = {}
        for f, row in sorted(track.history.items()):
            if f < track.frame:
                continue
            row = row.cpu()
            xy = row[:2] * STRIDE / scale
            p_vis, p_conf = torch.sigmoid(row[2]).item(), torch.sigmoid(row[3]).item()
            result[f] = (float(xy[0]), float(xy[1]),
                         p_vis * p_conf > self.opt.visibility_threshold, p_conf)
        return result


def set_blas_threads(num_threads):
    """Sets OpenBLAS's own thread pool (used by torch's CPU matrix products) to num_threads.

    torch.set_num_threads sets the OpenMP pool only; Debian's pthread OpenBLAS otherwise keeps
    one thread per core, whose busy-waiting competes with the OpenMP threads. Only libraries
    already loaded by torch are looked at (RTLD_NOLOAD). Returns False when the BLAS in use is
    not OpenBLAS (nothing to do).
    """
    mode = getattr(os, "RTLD_NOLOAD", 0) | getattr(os, "RTLD_LAZY", 1)
    for name in ("libblas.so.3", "libopenblas.so.0"):
        try:
            lib = ctypes.CDLL(name, mode=mode)
            setter = lib.openblas_set_num_threads
        except (OSError, AttributeError):
            continue
        setter(ctypes.c_int(int(num_threads)))
        return True
    return False


def set_cpu_threads(num_threads=0):
    """torch intra-op (and OpenBLAS) threads: num_threads, or the usable cores when 0."""
    if num_threads <= 0:
        try:
            num_threads = len(os.sched_getaffinity(0))
        except AttributeError:
            num_threads = os.cpu_count() or 1
    torch.set_num_threads(num_threads)
    set_blas_threads(num_threads)
    return num_threads


def make_tracker(options, checkpoint="", device="auto", num_threads=0, frame_buffer_size=16):
    """Loads the checkpoint (strict) and returns a ready CoTracker3Tracker.

    Raises CheckpointError (the file), DeviceError (the device), PrecisionError (bfloat16
    without bfloat16 units) and FileNotFoundError (no checkpoint found).
    """
    device = resolve_device(device)
    check_encoder_precision(options.encoder_precision, device)  # before the slow load
    if device == "cpu":
        set_cpu_threads(num_threads)
    model = load_model(find_checkpoint(checkpoint), device)
    return CoTracker3Tracker(model, options, frame_buffer_size, device)

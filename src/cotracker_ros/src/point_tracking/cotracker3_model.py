# SPDX-License-Identifier: CC-BY-NC-4.0
# LICENCE: this model definition reproduces the architecture (parameter names and shapes) of
# CoTracker3 online by Meta Platforms (facebookresearch/co-tracker), whose code and weights are
# released under CC BY-NC 4.0 (Attribution-NonCommercial 4.0 International). This file and any
# use of the published weights fall under that licence: non-commercial use only.
"""CoTracker3 online network, state-dict compatible with the published `scaled_online.pth`.

Written from the published architecture description (docs/tracker.md, "cotracker3"):
a convolutional encoder (`fnet`), a 4-level correlation sampler with an MLP (`corr_mlp`) and a
transformer with virtual tracks (`updateformer`) that refines coordinates, visibility and
confidence logits of every track in a window of 16 frames. Only the network lives here; the
sliding-window bookkeeping (feature cache, queries, history) is in `cotracker3.py`.

Tensor naming: B batch, S frames in the window, N tracks, C channels, h/w feature map size.
Coordinates inside the network are in feature-map units (model pixels / stride), (x, y).

Fast mode (`CoTrackerThreeOnline.set_fast`, on by default) computes the same function with
cheaper kernels; the results differ only by float rounding (test_cotracker3_fast.py compares):
- on CPU, one frame at a time, the encoder in channels-last layout (oneDNN convolves it
  without reordering) with instance norm as batch norm over the single frame; otherwise
  instance norm as group norm with one group per channel (the same normalisations; torch
  1.13's CPU instance_norm kernel is several times slower); ReLU and residual sums in place;
- the bilinear resize of a map that already has the target size skipped (an identity);
- tanh-GELU written as x * sigmoid(2 z) (= 0.5 x (1 + tanh z)), faster than torch's tanh;
- attention over a single key (one track: its weights are exactly 1) reduced to the projected
  value, without the query projection;
- the correlation MLP run once on the rows of the 4 levels instead of once per level.
The plain mode (`set_fast(False)`) is the straightforward formulation, kept as the reference.
"""

import math

import torch
import torch.nn.functional as F
from torch import nn
from torch.autograd.profiler import record_function

WINDOW_LEN = 16
STRIDE = 4
CORR_RADIUS = 3
CORR_LEVELS = 4
NUM_VIRTUAL_TRACKS = 64
LATENT_DIM = 128
TOKEN_DIM = 1110  # vis 1 + conf 1 + correlation 4*256 + displacement encoding 84
HIDDEN_DIM = 384
NUM_HEADS = 8
MODEL_RESOLUTION = (384, 512)  # (height, width) of the published model


def sincos_time_embedding(dim, length):
    """Returns [1, length, dim] fixed sin/cos embedding of positions 0..length-1."""
    half = dim // 2
    freq = 1.0 / 10000.0 ** (torch.arange(half, dtype=torch.float64) / half)
    angle = torch.arange(length, dtype=torch.float64)[:, None] * freq[None, :]
    return torch.cat([torch.sin(angle), torch.cos(angle)], dim=1)[None].float()


def displacement_encoding(x, octaves=10):
    """Concatenates x with sin/cos of x * 2^k, k = 0..octaves-1 (last dim: D -> D*(1+2*octaves))."""
    scales = 2.0 ** torch.arange(octaves, dtype=x.dtype, device=x.device)
    scaled = (x[..., None, :] * scales[:, None]).flatten(-2)
    return torch.cat([x, torch.sin(scaled), torch.cos(scaled)], dim=-1)


_GELU_2C = 2.0 * math.sqrt(2.0 / math.pi)


def gelu_tanh_fast(x):
    """tanh-GELU 0.5 x (1 + tanh(c (x + 0.044715 x^3))) computed as x * sigmoid(2 c (...)).

    Equal up to float rounding (tanh z = 2 sigmoid(2 z) - 1); torch 1.13's CPU tanh-GELU
    kernel is about twice slower than these four in-place passes. Does not modify x.
    """
    y = x * x
    y.mul_(_GELU_2C * 0.044715).add_(_GELU_2C).mul_(x)
    return y.sigmoid_().mul_(x)


def norm_relu(x, relu=True, fast=True):
    """Instance norm without affine (eps 1e-5), then ReLU if `relu`.

    fast: the same per-sample per-channel normalisation (float rounding aside) with a faster
    kernel: batch norm with batch statistics for one channels-last frame (its statistics are
    the instance's), else group norm with one group per channel.
    """
    if fast:
        if x.shape[0] == 1 and x.is_contiguous(memory_format=torch.channels_last):
            x = F.batch_norm(x, None, None, training=True, eps=1e-5)
        else:
            x = F.group_norm(x, x.shape[1], eps=1e-5)
        return x.relu_() if relu else x
    x = F.instance_norm(x, eps=1e-5)
    return F.relu(x) if relu else x


class TwoLayerMlp(nn.Module):
    """Linear - activation - linear (state-dict names fc1, fc2)."""

    def __init__(self, in_dim, hidden_dim, out_dim, tanh_gelu):
        super().__init__()
        self.fc1 = nn.Linear(in_dim, hidden_dim)
        self.fc2 = nn.Linear(hidden_dim, out_dim)
        self._approximate = "tanh" if tanh_gelu else "none"
        self.fast = True

    def forward(self, x):
        h = self.fc1(x)
        if self.fast and self._approximate == "tanh":
            return self.fc2(gelu_tanh_fast(h))
        return self.fc2(F.gelu(h, approximate=self._approximate))


class ResBlock(nn.Module):
    """Two 3x3 conv + instance norm + ReLU with an identity or 1x1-conv shortcut."""

    def __init__(self, in_ch, out_ch, stride):
        super().__init__()
        self.conv1 = nn.Conv2d(in_ch, out_ch, 3, stride=stride, padding=1)
        self.conv2 = nn.Conv2d(out_ch, out_ch, 3, padding=1)
        # The shortcut is a Sequential so that its conv is named downsample.0 as published.
        self.downsample = (nn.Sequential(nn.Conv2d(in_ch, out_ch, 1, stride=stride))
                           if stride != 1 else None)
        self.fast = True

    def forward(self, x):
        fast = self.fast
        y = norm_relu(self.conv1(x), fast=fast)
        y = norm_relu(self.conv2(y), fast=fast)
        if self.downsample is not None:
            x = norm_relu(self.downsample(x), relu=False, fast=fast)
        if fast:
            return y.add_(x).relu_()
        return F.relu(x + y)


class FeatureEncoder(nn.Module):
    """Per-frame CNN: image [B,3,H,W] in [-1,1] -> features [B,128,H/4,W/4] (not normalised)."""

    def __init__(self, out_dim=LATENT_DIM):
        super().__init__()
        self.conv1 = nn.Conv2d(3, out_dim // 2, 7, stride=2, padding=3)
        dims = [out_dim // 2, out_dim // 4 * 3, out_dim, out_dim]
        strides = [1, 2, 2, 2]
        in_ch = out_dim // 2
        for i, (dim, stride) in enumerate(zip(dims, strides)):
            setattr(self, "layer%d" % (i + 1),
                    nn.Sequential(ResBlock(in_ch, dim, stride), ResBlock(dim, dim, 1)))
            in_ch = dim
        self.conv2 = nn.Conv2d(sum(dims), out_dim * 2, 3, padding=1)
        self.conv3 = nn.Conv2d(out_dim * 2, out_dim, 1)
        for module in self.modules():
            if isinstance(module, nn.Conv2d):
                nn.init.kaiming_normal_(module.weight, mode="fan_out", nonlinearity="relu")
        self.fast = True

    def forward(self, x):
        size = (x.shape[-2] // STRIDE, x.shape[-1] // STRIDE)
        fast = self.fast
        channels_last = fast and x.device.type == "cpu" and x.shape[0] == 1
        if channels_last:
            # oneDNN convolves NHWC without reordering to and from its blocked layout.
            x = x.contiguous(memory_format=torch.channels_last)
        x = norm_relu(self.conv1(x), fast=fast)
        outs = []
        for layer in (self.layer1, self.layer2, self.layer3, self.layer4):
            x = layer(x)
            if fast and tuple(x.shape[-2:]) == size:
                outs.append(x)  # align_corners resize to its own size: the identity
            else:
                outs.append(F.interpolate(x, size, mode="bilinear", align_corners=True))
        x = norm_relu(self.conv2(torch.cat(outs, dim=1)), fast=fast)
        x = self.conv3(x)
        return x.contiguous() if channels_last else x


class MultiHeadAttention(nn.Module):
    """Plain softmax attention with separate q and fused kv projections (8 heads x 48)."""

    def __init__(self, dim, num_heads=NUM_HEADS):
        super().__init__()
        self.num_heads = num_heads
        self.to_q = nn.Linear(dim, dim)
        self.to_kv = nn.Linear(dim, 2 * dim)
        self.to_out = nn.Linear(dim, dim)
        self._scale = (dim // num_heads) ** -0.5
        self.fast = True

    def forward(self, x, context):
        b, n_q, c = x.shape
        n_k = context.shape[1]
        h = self.num_heads
        if self.fast and n_k == 1:
            # A single key: the softmax weights are exactly 1, every query gets the value.
            v = F.linear(context, self.to_kv.weight[c:], self.to_kv.bias[c:])
            return self.to_out(v).expand(b, n_q, c)
        q = self.to_q(x).view(b, n_q, h, c // h).transpose(1, 2)
        k, v = self.to_kv(context).chunk(2, dim=-1)
        k = k.reshape(b, n_k, h, c // h).transpose(1, 2)
        v = v.reshape(b, n_k, h, c // h).transpose(1, 2)
        weights = torch.softmax((q @ k.transpose(-2, -1)) * self._scale, dim=-1)
        return self.to_out((weights @ v).transpose(1, 2).reshape(b, n_q, c))


class SelfAttentionBlock(nn.Module):
    """Pre-norm transformer block: x += attn(norm(x)); x += mlp(norm(x))."""

    def __init__(self, dim, mlp_ratio=4.0):
        super().__init__()
        self.attn = MultiHeadAttention(dim)
        self.mlp = TwoLayerMlp(dim, int(dim * mlp_ratio), dim, tanh_gelu=True)

    def forward(self, x):
        y = F.layer_norm(x, x.shape[-1:], eps=1e-6)
        x = x + self.attn(y, y)
        return x + self.mlp(F.layer_norm(x, x.shape[-1:], eps=1e-6))


class CrossAttentionBlock(nn.Module):
    """Pre-norm cross-attention block; the context has its own affine LayerNorm."""

    def __init__(self, dim, mlp_ratio=4.0):
        super().__init__()
        self.norm_context = nn.LayerNorm(dim)
        self.cross_attn = MultiHeadAttention(dim)
        self.mlp = TwoLayerMlp(dim, int(dim * mlp_ratio), dim, tanh_gelu=True)

    def forward(self, x, context):
        x = x + self.cross_attn(F.layer_norm(x, x.shape[-1:], eps=1e-6),
                                self.norm_context(context))
        return x + self.mlp(F.layer_norm(x, x.shape[-1:], eps=1e-6))


class UpdateTransformer(nn.Module):
    """Alternating time attention and virtual-track space attention over track tokens."""

    def __init__(self, depth=3, input_dim=TOKEN_DIM, dim=HIDDEN_DIM,
                 num_virtual=NUM_VIRTUAL_TRACKS):
        super().__init__()
        self.input_transform = nn.Linear(input_dim, dim)
        self.flow_head = nn.Linear(dim, 2)
        self.vis_conf_head = nn.Linear(dim, 2)
        # Spelling as in the published checkpoint.
        self.virual_tracks = nn.Parameter(torch.randn(1, num_virtual, 1, dim))
        self.time_blocks = nn.ModuleList([SelfAttentionBlock(dim) for _ in range(depth)])
        self.space_virtual_blocks = nn.ModuleList([SelfAttentionBlock(dim) for _ in range(depth)])
        self.space_point2virtual_blocks = nn.ModuleList(
            [CrossAttentionBlock(dim) for _ in range(depth)])
        self.space_virtual2point_blocks = nn.ModuleList(
            [CrossAttentionBlock(dim) for _ in range(depth)])
        for module in self.modules():
            if isinstance(module, nn.Linear):
                nn.init.xavier_uniform_(module.weight)
                nn.init.zeros_(module.bias)
        nn.init.trunc_normal_(self.flow_head.weight, std=0.001)
        nn.init.trunc_normal_(self.vis_conf_head.weight, std=0.001)

    def forward(self, tokens):
        """tokens [B,N,S,input_dim] -> [B,N,S,4] (dx, dy, dvis, dconf)."""
        x = self.input_transform(tokens)
        b, n, s, c = x.shape
        m = n + self.virual_tracks.shape[1]
        for i in range(len(self.time_blocks)):
            if i == 0:
                # The virtual tokens enter identical at every frame, so the first time
                # attention maps each of them to one token for all frames: computed once
                # (saves ~10 % of the work; equal up to float rounding).
                points = self.time_blocks[0](x.reshape(b * n, s, c)).view(b, n, s, c)
                virtual = self.time_blocks[0](self.virual_tracks[0])  # [V, 1, C]
                x = torch.cat([points, virtual[None].expand(b, -1, s, -1)], dim=1)
            else:
                x = self.time_blocks[i](x.reshape(b * m, s, c)).view(b, m, s, c)
            space = x.permute(0, 2, 1, 3).reshape(b * s, m, c)
            points, virtual = space[:, :n], space[:, n:]
            virtual = self.space_virtual2point_blocks[i](virtual, points)
            virtual = self.space_virtual_blocks[i](virtual)
            points = self.space_point2virtual_blocks[i](points, virtual)
            x = torch.cat([points, virtual], dim=1).view(b, s, m, c).permute(0, 2, 1, 3)
        x = x[:, :n]
        return torch.cat([self.flow_head(x), self.vis_conf_head(x)], dim=-1)


def patch_offsets(radius, device):
    """[(2r+1)^2, 2] (dx, dy) offsets; dx runs along the FIRST patch axis (published quirk)."""
    d = torch.arange(-radius, radius + 1, dtype=torch.float32, device=device)
    dx, dy = torch.meshgrid(d, d, indexing="ij")
    return torch.stack([dx, dy], dim=-1).reshape(-1, 2)


def sample_patches(fmap, centres, radius):
    """Bilinear patches (align_corners, border padding).

    fmap [F,C,h,w]; centres [F,N,2] (x, y) in feature pixels -> [F,N,(2r+1)^2,C].
    """
    f, c, h, w = fmap.shape
    pts = centres[:, :, None, :] + patch_offsets(radius, fmap.device)[None, None]
    scale = torch.tensor([2.0 / max(w - 1, 1), 2.0 / max(h - 1, 1)], device=fmap.device)
    grid = pts * scale - 1.0
    out = F.grid_sample(fmap, grid, mode="bilinear", padding_mode="border", align_corners=True)
    return out.permute(0, 2, 3, 1)


class CoTrackerThreeOnline(nn.Module):
    """CoTracker3 online network (window 16); parameter names as in scaled_online.pth."""

    def __init__(self, window_len=WINDOW_LEN, fast=True):
        super().__init__()
        self.window_len = window_len
        self.fnet = FeatureEncoder(LATENT_DIM)
        self.updateformer = UpdateTransformer()
        self.corr_mlp = TwoLayerMlp((2 * CORR_RADIUS + 1) ** 4, 384, 256, tanh_gelu=False)
        self.register_buffer("time_emb", sincos_time_embedding(TOKEN_DIM, window_len))
        self.set_fast(fast)

    def set_fast(self, fast=True):
        """Selects the fast kernels (default) or the plain reference formulation (module doc)."""
        for module in self.modules():
            if module is self or hasattr(module, "fast"):
                module.fast = bool(fast)
        return self

    def encode(self, frames):
        """frames [F,3,H,W] in [-1,1] -> feature pyramid: CORR_LEVELS tensors [F,C,h_l,w_l].

        Per-frame computation (instance norm per sample), so frames may be encoded one at a
        time or in batches and cached.
        """
        fmap = self.fnet(frames)
        norm = torch.sqrt(torch.clamp(torch.sum(fmap * fmap, dim=1, keepdim=True), min=1e-12))
        fmap = fmap / norm
        pyramid = [fmap]
        for _ in range(CORR_LEVELS - 1):
            fmap = F.avg_pool2d(fmap, 2, stride=2)
            pyramid.append(fmap)
        return pyramid

    @staticmethod
    def query_features(pyramid_one_frame, coords):
        """Support patches of the queries on their own frame.

        pyramid_one_frame: CORR_LEVELS tensors [1,C,h,w]; coords [N,2] in feature pixels
        -> CORR_LEVELS tensors [N,(2r+1)^2,C].
        """
        return [sample_patches(fmap, coords[None] / 2 ** lvl, CORR_RADIUS)[0]
                for lvl, fmap in enumerate(pyramid_one_frame)]

    def forward_window(self, pyramid, query_feats, coords, vis, conf, iters, feature_size):
        """Refines one window.

        pyramid: CORR_LEVELS tensors [S,C,h,w]; query_feats: CORR_LEVELS tensors [N,49,C];
        coords [S,N,2] feature pixels; vis, conf [S,N] logits; feature_size (h, w) of level 0.
        Returns coords [S,N,2], vis [S,N], conf [S,N] after `iters` updates.
        """
        s, n, _ = coords.shape
        p = (2 * CORR_RADIUS + 1) ** 2
        disp_scale = torch.tensor([float(feature_size[1]), float(feature_size[0])],
                                  device=coords.device)
        time_emb = self.time_emb
        if s != time_emb.shape[1]:
            time_emb = F.interpolate(time_emb.permute(0, 2, 1), size=s,
                                     mode="linear").permute(0, 2, 1)
        query_t = [q.transpose(1, 2)[None] for q in query_feats]  # [1,N,C,P'] per level
        for _ in range(iters):
            with record_function("corr_sample"):
                volumes = []
                for lvl in range(CORR_LEVELS):
                    patches = sample_patches(pyramid[lvl], coords / 2 ** lvl, CORR_RADIUS)
                    # [S,N,P,C] x [N,C,P'] -> [S,N,P,P'] (P the track patch, P' the query's).
                    volumes.append(torch.matmul(patches, query_t[lvl]).reshape(s * n, p * p))
            with record_function("corr_mlp"):
                if self.fast:
                    # One MLP call on the 4 levels' rows (rows are independent).
                    corr = self.corr_mlp(torch.cat(volumes)).view(CORR_LEVELS, s, n, -1)
                    corr = corr.permute(1, 2, 0, 3).reshape(s, n, -1)
                else:
                    corr = torch.cat([self.corr_mlp(v) for v in volumes], dim=-1).view(s, n, -1)
            fwd = F.pad(coords[:-1] - coords[1:], (0, 0, 0, 0, 0, 1)) / disp_scale
            bwd = F.pad(coords[1:] - coords[:-1], (0, 0, 0, 0, 1, 0)) / disp_scale
            disp = displacement_encoding(torch.cat([fwd, bwd], dim=-1))
            tokens = torch.cat([vis[..., None], conf[..., None], corr, disp], dim=-1)
            tokens = tokens.permute(1, 0, 2) + time_emb  # N S D
            with record_function("transformer"):
                delta = self.updateformer(tokens[None])[0].permute(1, 0, 2)  # S N 4
            coords = coords + delta[..., :2]
            vis = vis + delta[..., 2]
            conf = conf + delta[..., 3]
        return coords, vis, conf


def count_parameters(module):
    """Number of scalar parameters (buffers excluded)."""
    return sum(int(math.prod(p.shape)) for p in module.parameters())

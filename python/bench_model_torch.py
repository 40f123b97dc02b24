#!/usr/bin/env python3
"""PyTorch (CPU) peer of `harness bench model`: the SpAGNN model of the Rust crate `spagnn` (spagnn/src/), layer
for layer and parameter for parameter, timed on one sample so the burn implementation has a reference.

Usage:
    python bench_model_torch.py --preset cpu|paper [--variant spagnn] [--threads 2] [--warmup 2] [--iters 5]
        [--lidar-channels 50] [--map-channels 17] [--ny 100] [--nx 175] [--voxel-m 0.4]
        [--x-min-m X] [--y-min-m Y] [--actors 20]

Prints exactly one line of JSON on stdout:
    {"preset": "cpu", "params": <int>, "forward_ms": <median>, "backbone_ms": <median>, "second_ms": <median>,
     "train_step_ms": <median>, "torch": "<torch.__version__>", "threads": <int>}

- forward_ms: a no-grad forward of one sample: backbone + header, then the second stage (Rotated RoI Align via
  F.grid_sample, CNN_R, the initial-output MLP, K GNN steps) on `--actors` fixed boxes. Detection decoding
  (top-k + NMS) is not part of it: the second stage runs on the fixed boxes.
- backbone_ms, second_ms: the forward's two parts, each timed alone (backbone + header; the second stage on
  the backbone's features).
- train_step_ms: forward + loss + backward + Adam step on that sample, the second stage on the same boxes
  (as the Rust trainer does while scheduled sampling feeds ground-truth boxes).

Weights are random (seed 0): only shapes and operations matter here. The input is random 0/1 LiDAR occupancy
(about 2 % of the cells set) and a random 0/1 map raster. The boxes (4.5 m x 2.0 m) are laid on a regular grid
over the BEV extent: with k = ceil(sqrt(n * W / H)) columns and r = ceil(n / k) rows, box i sits at the centre
of cell (i // k, i % k) of that r x k grid, with heading -pi + 2 pi (i + 0.5) / n.

Mirrors of the Rust code (file: item):
- config.rs: the `paper` and `cpu` presets (PRESETS below).
- backbone.rs: groups_for, ConvGn (conv without bias + GroupNorm + ReLU), ResBlock, Stream, Backbone. The
  streams' resampling is burn's `interpolate`, bilinear with align_corners = false, as here.
- rroi.rs: Rroi (pixel-centre sample points, F.grid_sample bilinear, zeros, align_corners=False).
- transform.rs: transform_states / transform_all_pairs (T_uv).
- relational.rs: Mlp, GruCell (nn.GRUCell: the same parameters, gate order r, z, n and update equations),
  parametrize, state_features, pair_box_features, edge_first_layer (the edge MLP's first layer as a sum of
  its input parts' products), SecondStage. pair_kernels.rs (the same T_uv features as one fused loop on flex)
  has no counterpart here: PyTorch runs transform_all_pairs as its eager ops.
- detect.rs + model.rs: detection targets, BCE with hard negative mining (every positive plus the
  3 x positives, at least 16, negatives of highest detached loss: a topk, as mining_mask's sort), smooth L1
  over the positives; loss.rs: the trajectory NLL (bivariate Gaussian + Von Mises, ln I0 as
  ln(i0e(kappa)) + kappa via torch.special.i0e instead of the Rust Abramowitz-Stegun polynomials).
  The trajectory targets are zeros (each actor stays at its box), every step valid.
- train.rs: Adam (burn defaults: betas 0.9 / 0.999, eps 1e-5), lr = base_lr x batch_size.
"""

import argparse
import json
import math
import statistics
import sys
import time

import torch
import torch.nn as nn
import torch.nn.functional as F

FUTURE_STEPS = 30
STEP_S = 0.1
STATE_DIM = 7
STATE_FEATURES = 8
BOX_FEATURES = 6
VARIANTS = ["mlp", "mlp_rroi", "gnn", "gnn_global_boxes", "gnn_relative_boxes", "spagnn"]

# config.rs: SpagnnConfig::paper and SpagnnConfig::cpu (the fields that shape the model and the loss).
PRESETS = {
    "paper": dict(
        lidar_stream=dict(layers=[2, 2, 3, 6], widths=[32, 64, 128, 256], strides=[1, 2, 2, 2]),
        map_stream=dict(layers=[2, 2, 3, 3], widths=[16, 32, 64, 128], strides=[1, 2, 2, 2]),
        stem_stride=2,
        header_layers=4,
        header_width=256,
        anchor_length_m=4.5,
        anchor_width_m=2.0,
        rroi=dict(ahead_m=31.0, behind_m=10.0, half_width_m=12.5, pixel_m=1.0),
        gnn=dict(steps=3, cnn_r_widths=[256, 384, 512], mlp_hidden=256, edge_hidden=256, state_embed=64),
        future_steps=FUTURE_STEPS,
        batch_size=12,
        base_lr=1.25e-5,
        negative_ratio=3,
        min_negatives=16,
        loss_weights=[1.0, 1.0, 1.0],
    ),
}
PRESETS["cpu"] = dict(
    PRESETS["paper"],
    lidar_stream=dict(PRESETS["paper"]["lidar_stream"], widths=[16, 32, 64, 128]),
    map_stream=dict(PRESETS["paper"]["map_stream"], widths=[8, 16, 32, 64]),
    header_width=128,
    rroi=dict(PRESETS["paper"]["rroi"], pixel_m=2.0),
    gnn=dict(steps=3, cnn_r_widths=[128, 192, 256], mlp_hidden=128, edge_hidden=128, state_embed=32),
    batch_size=2,
    base_lr=2.5e-4,
)


def round_half_away(x):
    """Rust's f32::round (half away from zero), not Python's banker's rounding: 20.5 -> 21."""
    return int(math.floor(abs(x) + 0.5)) * (1 if x >= 0 else -1)


def div_ceil(a, b):
    return -(-a // b)


# ---------------------------------------------------------------------------------------------------------------
# backbone.rs
# ---------------------------------------------------------------------------------------------------------------


def groups_for(channels):
    """GroupNorm groups: 32 or fewer so that each group has >= 4 channels."""
    g = 32
    while g > 1 and (channels % g != 0 or channels // g < 4):
        g //= 2
    return g


class ConvGn(nn.Module):
    """k x k convolution ("same" padding k // 2, no bias) + GroupNorm (+ ReLU in `forward`)."""

    def __init__(self, cin, cout, k, stride):
        super().__init__()
        self.conv = nn.Conv2d(cin, cout, k, stride=stride, padding=k // 2, bias=False)
        self.norm = nn.GroupNorm(groups_for(cout), cout, eps=1e-5, affine=True)

    def forward(self, x):
        return F.relu(self.norm(self.conv(x)))

    def forward_linear(self, x):
        return self.norm(self.conv(x))


class ResBlock(nn.Module):
    """`layers` 3x3 ConvGn (the first strided, the last without ReLU) + a 1x1 ConvGn skip (no ReLU), sum, ReLU."""

    def __init__(self, cin, cout, layers, stride):
        super().__init__()
        self.convs = nn.ModuleList(
            [ConvGn(cin if i == 0 else cout, cout, 3, stride if i == 0 else 1) for i in range(layers)]
        )
        self.skip = ConvGn(cin, cout, 1, stride)

    def forward(self, x):
        skip = self.skip.forward_linear(x)
        y = x
        last = len(self.convs) - 1
        for i, c in enumerate(self.convs):
            y = c.forward_linear(y) if i == last else c(y)
        return F.relu(y + skip)


class Stream(nn.Module):
    """Stem + four residual blocks; the blocks' outputs resampled to block 1's size and concatenated."""

    def __init__(self, cin, cfg, stem_stride):
        super().__init__()
        self.stem = ConvGn(cin, cfg["widths"][0], 3, stem_stride)
        blocks = []
        c = cfg["widths"][0]
        for i in range(4):
            blocks.append(ResBlock(c, cfg["widths"][i], cfg["layers"][i], cfg["strides"][i]))
            c = cfg["widths"][i]
        self.blocks = nn.ModuleList(blocks)

    def forward(self, x):
        y = self.stem(x)
        outs = []
        for b in self.blocks:
            y = b(y)
            outs.append(y)
        h, w = outs[1].shape[-2:]
        outs = [
            o if tuple(o.shape[-2:]) == (h, w)
            # as backbone.rs: bilinear, align_corners = false (half-pixel, PIXOR and torch default).
            else F.interpolate(o, size=(h, w), mode="bilinear", align_corners=False)
            for o in outs
        ]
        return torch.cat(outs, 1)


class Backbone(nn.Module):
    def __init__(self, cfg, inp):
        super().__init__()
        self.lidar = Stream(inp["lidar_channels"], cfg["lidar_stream"], cfg["stem_stride"])
        self.map = Stream(max(inp["map_channels"], 1), cfg["map_stream"], cfg["stem_stride"])
        c = sum(cfg["lidar_stream"]["widths"]) + sum(cfg["map_stream"]["widths"])
        header = []
        for _ in range(cfg["header_layers"]):
            header.append(ConvGn(c, cfg["header_width"], 3, 1))
            c = cfg["header_width"]
        self.header = nn.ModuleList(header)
        self.cls = nn.Conv2d(c, 1, 1, bias=True)
        self.reg = nn.Conv2d(c, 6, 1, bias=True)

    def forward(self, lidar, map_):
        x = torch.cat([self.lidar(lidar), self.map(map_)], 1)
        for c in self.header:
            x = c(x)
        return x, self.cls(x), self.reg(x)  # features, logits [b, 1, h, w], boxes [b, 6, h, w]


# ---------------------------------------------------------------------------------------------------------------
# rroi.rs
# ---------------------------------------------------------------------------------------------------------------


class Rroi(nn.Module):
    """Rotated RoI Align: per box a heading-aligned region sampled at the output pixel centres."""

    def __init__(self, ahead_m, behind_m, half_width_m, pixel_m, x_min_m, y_min_m, cell_m):
        super().__init__()
        self.out_h = max(round_half_away((ahead_m + behind_m) / pixel_m), 1)
        self.out_w = max(round_half_away(2.0 * half_width_m / pixel_m), 1)
        self.x_min_m, self.y_min_m, self.cell_m = x_min_m, y_min_m, cell_m
        dl = (ahead_m + behind_m) / self.out_h
        dw = 2.0 * half_width_m / self.out_w
        lon = torch.tensor([-behind_m + (r + 0.5) * dl for r in range(self.out_h)], dtype=torch.float32)
        lat = torch.tensor([-half_width_m + (q + 0.5) * dw for q in range(self.out_w)], dtype=torch.float32)
        self.register_buffer("lon", lon.view(1, 1, self.out_h, 1), persistent=False)
        self.register_buffer("lat", lat.view(1, 1, 1, self.out_w), persistent=False)

    def forward(self, features, boxes):
        """features [b, c, h, w]; boxes [b, n, 3] (x, y, heading) -> [b * n, c, out_h, out_w]."""
        b, c, h, w = features.shape
        n = boxes.shape[1]
        cx = boxes[:, :, 0:1].unsqueeze(3)  # [b, n, 1, 1]
        cy = boxes[:, :, 1:2].unsqueeze(3)
        heading = boxes[:, :, 2:3].unsqueeze(3)
        cos, sin = heading.cos(), heading.sin()
        x = cx + cos * self.lon - sin * self.lat  # [b, n, out_h, out_w]
        y = cy + sin * self.lon + cos * self.lat
        u = (x - self.x_min_m) * (2.0 / (w * self.cell_m)) - 1.0
        v = (y - self.y_min_m) * (2.0 / (h * self.cell_m)) - 1.0
        grid = torch.stack([u, v], 4).reshape(b, n * self.out_h, self.out_w, 2)
        sampled = F.grid_sample(features, grid, mode="bilinear", padding_mode="zeros", align_corners=False)
        sampled = sampled.reshape(b, c, n, self.out_h, self.out_w).transpose(1, 2)
        return sampled.reshape(b * n, c, self.out_h, self.out_w)


# ---------------------------------------------------------------------------------------------------------------
# transform.rs
# ---------------------------------------------------------------------------------------------------------------

MIN_VARIANCE = 1e-12


def transform_states(states, frm, to):
    """states [m, steps, 7] in the frame of `frm` [m, 3] -> the frame of `to` [m, 3]."""
    dx = (frm[:, 0:1] - to[:, 0:1]).unsqueeze(2)  # [m, 1, 1]
    dy = (frm[:, 1:2] - to[:, 1:2]).unsqueeze(2)
    to_heading = to[:, 2:3].unsqueeze(2)
    d = frm[:, 2:3].unsqueeze(2) - to_heading
    ct, st = to_heading.cos(), to_heading.sin()
    ox = ct * dx + st * dy
    oy = ct * dy - st * dx
    c, s = d.cos(), d.sin()
    mu_x, mu_y, sigma_x, sigma_y, rho, eta, kappa = states.split(1, dim=2)
    new_mu_x = c * mu_x - s * mu_y + ox
    new_mu_y = s * mu_x + c * mu_y + oy
    a = sigma_x.square()
    b = rho * sigma_x * sigma_y
    e = sigma_y.square()
    cc, ss, cs = c.square(), s.square(), c * s
    var_x = cc * a + ss * e - cs * b * 2.0
    var_y = ss * a + cc * e + cs * b * 2.0
    cov_xy = cs * (a - e) + (cc - ss) * b
    new_sigma_x = var_x.clamp_min(MIN_VARIANCE).sqrt()
    new_sigma_y = var_y.clamp_min(MIN_VARIANCE).sqrt()
    new_rho = cov_xy / (new_sigma_x * new_sigma_y)
    shifted = eta + d
    new_eta = torch.atan2(shifted.sin(), shifted.cos())
    return torch.cat([new_mu_x, new_mu_y, new_sigma_x, new_sigma_y, new_rho, new_eta, kappa], 2)


def transform_all_pairs(states, boxes):
    """states [n, steps, 7], boxes [n, 3] -> [n, n, steps, 7], element [u, v] = u's state in v's frame."""
    n, steps, k = states.shape
    states_u = states.unsqueeze(1).expand(n, n, steps, k).reshape(n * n, steps, k)
    frm = boxes.unsqueeze(1).expand(n, n, 3).reshape(n * n, 3)
    to = boxes.unsqueeze(0).expand(n, n, 3).reshape(n * n, 3)
    return transform_states(states_u, frm, to).reshape(n, n, steps, k)


# ---------------------------------------------------------------------------------------------------------------
# relational.rs
# ---------------------------------------------------------------------------------------------------------------


class Mlp(nn.Module):
    """Linear layers dims[0] -> dims[1] -> ... with ReLU between them (not after the last)."""

    def __init__(self, dims):
        super().__init__()
        self.layers = nn.ModuleList([nn.Linear(a, b) for a, b in zip(dims[:-1], dims[1:])])

    def forward(self, x):
        last = len(self.layers) - 1
        for i, layer in enumerate(self.layers):
            x = layer(x)
            if i != last:
                x = F.relu(x)
        return x


def parametrize(raw, steps, scale):
    """raw [n, steps * 7] -> valid output states [n, steps, 7]."""
    n = raw.shape[0]
    raw = raw.reshape(n, steps, STATE_DIM)
    mu = raw[:, :, 0:2] * scale
    sigma = F.softplus(raw[:, :, 2:4]) + 0.01
    rho = torch.tanh(raw[:, :, 4:5]) * 0.99
    eta = raw[:, :, 5:6]
    kappa = F.softplus(raw[:, :, 6:7]) * 50.0 + 0.01
    return torch.cat([mu, sigma, rho, eta, kappa], 2)


def state_features(states):
    """[n, steps, 7] -> [n, steps * 8]: mu / 10, ln sigma, rho, sin eta, cos eta, ln kappa."""
    n, steps, _ = states.shape
    eta = states[:, :, 5:6]
    f = torch.cat(
        [states[:, :, 0:2] / 10.0, states[:, :, 2:4].log(), states[:, :, 4:5], eta.sin(), eta.cos(),
         states[:, :, 6:7].log()],
        2,
    )
    return f.reshape(n, steps * STATE_FEATURES)


def box_features(x, y, heading, length, width):
    return torch.stack(
        [x / 20.0, y / 20.0, (length.clamp_min(0.1) / 4.5).log(), (width.clamp_min(0.1) / 2.0).log(),
         heading.sin(), heading.cos()],
        -1,
    )


def pair_box_features(boxes, relative):
    """boxes [n, 5] (x, y, heading, length, width) -> [n * n, 12] in [v, u] order (receiver first)."""
    n = boxes.shape[0]
    bv = boxes.unsqueeze(1).expand(n, n, 5)  # [v, u] = box v
    bu = boxes.unsqueeze(0).expand(n, n, 5)  # [v, u] = box u
    xu, yu, hu, lu, wu = bu.unbind(-1)
    xv, yv, hv, lv, wv = bv.unbind(-1)
    if relative:
        c, s = hv.cos(), hv.sin()
        dx, dy = xu - xv, yu - yv
        fu = box_features(c * dx + s * dy, -s * dx + c * dy, hu - hv, lu, wu)
        zero = torch.zeros_like(xv)
        fv = box_features(zero, zero, zero, lv, wv)
    else:
        fu = box_features(xu, yu, hu, lu, wu)
        fv = box_features(xv, yv, hv, lv, wv)
    return torch.cat([fu, fv], -1).reshape(n * n, 2 * BOX_FEATURES)


class SecondStage(nn.Module):
    def __init__(self, cfg, inp, variant):
        super().__init__()
        self.variant = variant
        r = cfg["rroi"]
        cell = inp["voxel_m"] * feature_stride(cfg)
        if variant == "mlp":
            self.rroi = Rroi(0.0, 0.0, 0.0, 1.0, inp["x_min_m"], inp["y_min_m"], cell)
        else:
            self.rroi = Rroi(r["ahead_m"], r["behind_m"], r["half_width_m"], r["pixel_m"], inp["x_min_m"],
                             inp["y_min_m"], cell)
        g = cfg["gnn"]
        self.future_steps = cfg["future_steps"]
        self.steps = g["steps"]
        steps_out = self.future_steps * STATE_DIM
        convs = []
        c = cfg["header_width"]
        if variant != "mlp":
            for w in g["cnn_r_widths"]:
                convs.append(ConvGn(c, w, 3, 2))
                c = w
        self.cnn_r = nn.ModuleList(convs)
        self.hidden = c
        self.init = Mlp([c, g["mlp_hidden"], steps_out])
        self.uses_gnn = variant not in ("mlp", "mlp_rroi")
        self.edge = self.state_embed = self.gru = self.output = None
        if self.uses_gnn:
            state_in = self.future_steps * STATE_FEATURES
            edge_in = 2 * c + {
                "gnn": 0,
                "gnn_global_boxes": 2 * BOX_FEATURES,
                "gnn_relative_boxes": 2 * BOX_FEATURES,
            }.get(variant, 2 * BOX_FEATURES + g["state_embed"] + state_in)
            if variant == "spagnn":
                self.state_embed = Mlp([state_in, g["state_embed"], g["state_embed"]])
            self.edge = Mlp([edge_in, g["edge_hidden"], g["edge_hidden"], g["edge_hidden"]])
            # GruCell of relational.rs: input -> 3H and hidden -> 3H linears with bias, gates r, z, n,
            # n = tanh(W_n a + r * (U_n h)), h' = (1 - z) n + z h: exactly nn.GRUCell.
            self.gru = nn.GRUCell(g["edge_hidden"], c)
            self.output = Mlp([c, g["mlp_hidden"], steps_out])
        scale = torch.tensor([10.0 * STEP_S * k for k in range(1, self.future_steps + 1)], dtype=torch.float32)
        self.register_buffer("scale", scale.view(1, self.future_steps, 1), persistent=False)

    def initial_hidden(self, features, boxes):
        n = boxes.shape[0]
        x = self.rroi(features, boxes[:, 0:3].unsqueeze(0))  # [n, c, oh, ow]
        for c in self.cnn_r:
            x = c(x)
        return x.reshape(n, x.shape[1], -1).amax(2)

    def forward(self, features, boxes):
        """features [1, c, h, w]; boxes [n, 5] (x, y, heading, length, width) -> states [n, steps, 7]."""
        n = boxes.shape[0]
        fs = self.future_steps
        h = self.initial_hidden(features, boxes)
        o = parametrize(self.init(h), fs, self.scale)
        if not self.uses_gnn:
            return o
        pair_boxes = None
        if self.variant == "gnn_global_boxes":
            pair_boxes = pair_box_features(boxes, False)
        elif self.variant in ("gnn_relative_boxes", "spagnn"):
            pair_boxes = pair_box_features(boxes, True)
        boxes3 = boxes[:, 0:3]
        diagonal = torch.eye(n, dtype=torch.bool, device=features.device).unsqueeze(2)  # [n, n, 1]
        hd = self.hidden
        for _ in range(self.steps):
            if n < 2:
                a = h.new_zeros(n, self.edge.layers[-1].out_features)
                h = self.gru(a, h)
                o = parametrize(self.output(h), fs, self.scale)
                continue
            # relational.rs edge_first_layer: the edge MLP's first layer as the sum of its input parts'
            # products, the per-actor parts (h_u, h_v, o_v) multiplied once per actor and broadcast.
            first = self.edge.layers[0]
            w = first.weight  # [e, in]
            pre = (h @ w[:, 0:hd].t()).unsqueeze(0) + (h @ w[:, hd:2 * hd].t()).unsqueeze(1)  # [v, u, e]
            offset = 2 * hd
            pairwise = []
            if pair_boxes is not None:
                pairwise.append(pair_boxes)
            if self.state_embed is not None:
                moved = transform_all_pairs(o, boxes3).transpose(0, 1).reshape(n * n, fs, STATE_DIM)
                pairwise.append(self.state_embed(state_features(moved)))
            if pairwise:
                x = torch.cat(pairwise, 1)
                k = x.shape[1]
                pre = pre + (x @ w[:, offset:offset + k].t()).reshape(n, n, -1)
                offset += k
            if self.state_embed is not None:
                own = state_features(o)
                f = own.shape[1]
                pre = pre + (own @ w[:, offset:offset + f].t()).unsqueeze(1)
            x = (pre + first.bias).reshape(n * n, -1)
            for layer in self.edge.layers[1:]:
                x = layer(F.relu(x))
            messages = x
            m = messages.shape[1]
            messages = messages.reshape(n, n, m).masked_fill(diagonal, -1.0e9)
            a = messages.amax(1)
            h = self.gru(a, h)
            o = parametrize(self.output(h), fs, self.scale)
        return o


# ---------------------------------------------------------------------------------------------------------------
# model.rs, detect.rs, loss.rs
# ---------------------------------------------------------------------------------------------------------------


def feature_stride(cfg):
    return cfg["stem_stride"] * cfg["lidar_stream"]["strides"][0] * cfg["lidar_stream"]["strides"][1]


class Spagnn(nn.Module):
    def __init__(self, cfg, inp, variant):
        super().__init__()
        self.backbone = Backbone(cfg, inp)
        self.second = SecondStage(cfg, inp, variant)

    def forward(self, lidar, map_, boxes):
        features, logits, reg = self.backbone(lidar, map_)
        states = self.second(features[0:1], boxes)
        return logits, reg, states


def detection_targets(cfg, inp, boxes):
    """detect.rs: positive anchors are those whose centre lies inside a box plus the anchor under each box's
    centre; an anchor inside several boxes takes the nearest centre. Returns cls [1, 1, h, w], reg [1, 6, h, w],
    positives."""
    s = feature_stride(cfg)
    h, w = div_ceil(inp["ny"], s), div_ceil(inp["nx"], s)
    cell = inp["voxel_m"] * s
    x_min, y_min = inp["x_min_m"], inp["y_min_m"]
    l0, w0 = cfg["anchor_length_m"], cfg["anchor_width_m"]
    owner = [None] * (h * w)

    def claim(k, g, d2):
        if owner[k] is None or d2 < owner[k][1]:
            owner[k] = (g, d2)

    for g, (bx, by, bh, bl, bw) in enumerate(boxes.tolist()):
        c, sn = math.cos(bh), math.sin(bh)
        for i in range(h):
            for j in range(w):
                ax, ay = x_min + (j + 0.5) * cell, y_min + (i + 0.5) * cell
                dx, dy = ax - bx, ay - by
                lon, lat = c * dx + sn * dy, -sn * dx + c * dy
                if abs(lon) <= 0.5 * bl and abs(lat) <= 0.5 * bw:
                    claim(i * w + j, g, dx * dx + dy * dy)
        cj, ci = math.floor((bx - x_min) / cell), math.floor((by - y_min) / cell)
        if 0 <= cj < w and 0 <= ci < h:
            ax, ay = x_min + (cj + 0.5) * cell, y_min + (ci + 0.5) * cell
            claim(ci * w + cj, g, -1.0 / (1.0 + (ax - bx) ** 2 + (ay - by) ** 2))
    cls = torch.zeros(h * w)
    reg = torch.zeros(6, h * w)
    bl = boxes.tolist()
    for k, o in enumerate(owner):
        if o is None:
            continue
        bx, by, bh, blen, bw = bl[o[0]]
        i, j = divmod(k, w)
        ax, ay = x_min + (j + 0.5) * cell, y_min + (i + 0.5) * cell
        cls[k] = 1.0
        reg[:, k] = torch.tensor([(bx - ax) / cell, (by - ay) / cell, math.log(max(bw, 0.1) / w0),
                                  math.log(max(blen, 0.1) / l0), math.sin(bh), math.cos(bh)])
    positives = int(cls.sum().item())
    return cls.view(1, 1, h, w), reg.view(1, 6, h, w), positives


LN_2PI = math.log(2.0 * math.pi)


def trajectory_nll(states, targets):
    """loss.rs: per-step Gaussian + Von Mises NLL, [n, steps]."""
    mu_x, mu_y, sigma_x, sigma_y, rho, eta, kappa = states.unbind(2)
    x, y, theta = targets.unbind(2)
    dx = (x - mu_x) / sigma_x
    dy = (y - mu_y) / sigma_y
    one_minus_rho2 = 1.0 - rho.square()
    quadratic = (dx.square() + dy.square() - rho * dx * dy * 2.0) / (one_minus_rho2 * 2.0)
    gaussian = sigma_x.log() + sigma_y.log() + one_minus_rho2.log() * 0.5 + quadratic + LN_2PI
    kappa = kappa.clamp_min(0.0)
    von_mises = torch.special.i0e(kappa).log() + kappa * (((theta - eta) * 0.5).sin().square() * 2.0) + LN_2PI
    return gaussian + von_mises


def total_loss(cfg, logits, reg, states, targets):
    cls_t, reg_t, positives, traj_t, traj_mask = targets
    bce = F.binary_cross_entropy_with_logits(logits, cls_t, reduction="none")  # [1, 1, h, w]
    # Hard negative mining (detect.rs mining_mask): every positive plus the ratio x positives (at least
    # min_negatives) negatives of highest loss, chosen on the detached loss.
    with torch.no_grad():
        flat_t = cls_t.reshape(-1)
        negatives = int((flat_t <= 0.5).sum().item())
        want = min(max(cfg["negative_ratio"] * positives, cfg["min_negatives"]), negatives)
        neg_loss = bce.detach().reshape(-1).masked_fill(flat_t > 0.5, float("-inf"))
        mask = (flat_t > 0.5).to(bce.dtype)
        if want > 0:
            mask[torch.topk(neg_loss, want).indices] = 1.0
        selected = mask.sum().clamp_min(1.0)
        mask = mask.view_as(bce)
    cls = (bce * mask).sum() / selected
    box = (F.smooth_l1_loss(reg, reg_t, reduction="none", beta=1.0) * cls_t).sum() / max(positives, 1)
    nll = (trajectory_nll(states, traj_t) * traj_mask).sum() / max(int(traj_mask.sum().item()), 1)
    wc, wr, wn = cfg["loss_weights"]
    return cls * wc + box * wr + nll * wn


def count_params_formula(cfg, inp, variant):
    """The parameter count from the layer sizes alone (as the Rust model's), to cross-check the torch model."""
    total = 0

    def convgn(cin, cout, k):
        return cout * cin * k * k + 2 * cout

    def linear(a, b):
        return a * b + b

    def stream(cin, s):
        t = convgn(cin, s["widths"][0], 3)
        c = s["widths"][0]
        for i in range(4):
            w = s["widths"][i]
            t += convgn(c, w, 3) + (s["layers"][i] - 1) * convgn(w, w, 3) + convgn(c, w, 1)
            c = w
        return t

    total += stream(inp["lidar_channels"], cfg["lidar_stream"]) + stream(max(inp["map_channels"], 1), cfg["map_stream"])
    c = sum(cfg["lidar_stream"]["widths"]) + sum(cfg["map_stream"]["widths"])
    for _ in range(cfg["header_layers"]):
        total += convgn(c, cfg["header_width"], 3)
        c = cfg["header_width"]
    total += (c * 1 + 1) + (c * 6 + 6)
    g = cfg["gnn"]
    steps_out = cfg["future_steps"] * STATE_DIM
    c = cfg["header_width"]
    if variant != "mlp":
        for w in g["cnn_r_widths"]:
            total += convgn(c, w, 3)
            c = w
    total += linear(c, g["mlp_hidden"]) + linear(g["mlp_hidden"], steps_out)
    if variant not in ("mlp", "mlp_rroi"):
        state_in = cfg["future_steps"] * STATE_FEATURES
        extra = {"gnn": 0, "gnn_global_boxes": 12, "gnn_relative_boxes": 12}.get(variant, 12 + g["state_embed"] + state_in)
        eh = g["edge_hidden"]
        total += linear(2 * c + extra, eh) + 2 * linear(eh, eh)
        if variant == "spagnn":
            total += linear(state_in, g["state_embed"]) + linear(g["state_embed"], g["state_embed"])
        total += linear(eh, 3 * c) + linear(c, 3 * c)
        total += linear(c, g["mlp_hidden"]) + linear(g["mlp_hidden"], steps_out)
    return total


def fixed_boxes(inp, n):
    """n boxes of 4.5 x 2.0 m on a regular grid over the BEV extent, headings spread over the circle."""
    ext_x, ext_y = inp["nx"] * inp["voxel_m"], inp["ny"] * inp["voxel_m"]
    k = max(1, math.ceil(math.sqrt(n * ext_x / ext_y)))
    r = max(1, math.ceil(n / k))
    rows = []
    for i in range(n):
        row, col = divmod(i, k)
        x = inp["x_min_m"] + ext_x * (col + 0.5) / k
        y = inp["y_min_m"] + ext_y * (row + 0.5) / r
        heading = -math.pi + 2.0 * math.pi * (i + 0.5) / n
        rows.append([x, y, heading, 4.5, 2.0])
    return torch.tensor(rows, dtype=torch.float32).reshape(n, 5)


def median_ms(fn, warmup, iters):
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(iters):
        t0 = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t0) * 1000.0)
    return statistics.median(times)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--preset", choices=sorted(PRESETS), default="cpu")
    p.add_argument("--variant", choices=VARIANTS, default="spagnn")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--warmup", type=int, default=2)
    p.add_argument("--iters", type=int, default=5)
    p.add_argument("--lidar-channels", type=int, default=50)
    p.add_argument("--map-channels", type=int, default=17)
    p.add_argument("--ny", type=int, default=100)
    p.add_argument("--nx", type=int, default=175)
    p.add_argument("--voxel-m", type=float, default=0.4)
    p.add_argument("--x-min-m", type=float, default=None, help="default: -nx * voxel / 2")
    p.add_argument("--y-min-m", type=float, default=None, help="default: -ny * voxel / 2")
    p.add_argument("--actors", type=int, default=20)
    a = p.parse_args()
    if a.iters < 1 or a.warmup < 0 or a.actors < 1 or a.threads < 1:
        p.error("--iters >= 1, --warmup >= 0, --actors >= 1, --threads >= 1")

    torch.set_num_threads(a.threads)
    torch.set_num_interop_threads(1)
    torch.manual_seed(0)

    cfg = PRESETS[a.preset]
    inp = dict(
        lidar_channels=a.lidar_channels,
        map_channels=a.map_channels,
        ny=a.ny,
        nx=a.nx,
        voxel_m=a.voxel_m,
        x_min_m=a.x_min_m if a.x_min_m is not None else -a.nx * a.voxel_m / 2.0,
        y_min_m=a.y_min_m if a.y_min_m is not None else -a.ny * a.voxel_m / 2.0,
    )
    model = Spagnn(cfg, inp, a.variant)
    params = sum(t.numel() for t in model.parameters())
    expected = count_params_formula(cfg, inp, a.variant)
    if params != expected:
        print(f"parameter count {params} != {expected} from the layer sizes", file=sys.stderr)
        sys.exit(1)

    g = torch.Generator().manual_seed(1)
    lidar = (torch.rand(1, a.lidar_channels, a.ny, a.nx, generator=g) < 0.02).float()
    map_ = (torch.rand(1, max(a.map_channels, 1), a.ny, a.nx, generator=g) < 0.5).float()
    if a.map_channels == 0:
        map_.zero_()
    boxes = fixed_boxes(inp, a.actors)
    cls_t, reg_t, positives = detection_targets(cfg, inp, boxes)
    traj_t = torch.zeros(a.actors, cfg["future_steps"], 3)
    traj_mask = torch.ones(a.actors, cfg["future_steps"])
    targets = (cls_t, reg_t, positives, traj_t, traj_mask)

    def forward():
        with torch.no_grad():
            model(lidar, map_, boxes)

    model.eval()
    # The forward's parts, each timed alone, then the whole forward (as `harness bench model` times burn's).
    with torch.no_grad():
        features = model.backbone(lidar, map_)[0][0:1]
        backbone_ms = median_ms(lambda: model.backbone(lidar, map_), a.warmup, a.iters)
        second_ms = median_ms(lambda: model.second(features, boxes), a.warmup, a.iters)
    forward_ms = median_ms(forward, a.warmup, a.iters)

    model.train()
    optim = torch.optim.Adam(model.parameters(), lr=cfg["base_lr"] * cfg["batch_size"], betas=(0.9, 0.999), eps=1e-5)

    def train_step():
        optim.zero_grad(set_to_none=True)
        logits, reg, states = model(lidar, map_, boxes)
        loss = total_loss(cfg, logits, reg, states, targets)
        loss.backward()
        optim.step()
        if not torch.isfinite(loss):
            raise RuntimeError(f"non-finite loss {loss.item()}")

    train_step_ms = median_ms(train_step, a.warmup, a.iters)

    print(json.dumps({
        "preset": a.preset,
        "params": params,
        "forward_ms": round(forward_ms, 3),
        "backbone_ms": round(backbone_ms, 3),
        "second_ms": round(second_ms, 3),
        "train_step_ms": round(train_step_ms, 3),
        "torch": torch.__version__,
        "threads": torch.get_num_threads(),
    }), flush=True)


if __name__ == "__main__":
    main()

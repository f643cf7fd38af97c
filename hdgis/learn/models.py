"""The networks: the thesis' GeoPointNet, its focal + cross-entropy loss, and a context model.

``ContextNet`` is a small PointNet++ / RandLA-Net-style network on the voxel pyramid of
:mod:`hdgis.learn.features`: each coarser level mean-pools the level below, then every
voxel max-pools its k neighbours' features with their relative positions (neighbour
indices precomputed by cKDTree, gathered in torch); the levels are decoded back by their
parent indices. Pure PyTorch, no compiled extension.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
import torch.nn.functional as F
from torch import nn

from hdgis.learn.data import IGNORE


class GeoPointNet(nn.Module):
    """The thesis' Algorithm 2: a per-point MLP (Conv1D, kernel 1) on ``[B, N, d]``.

    >>> net = GeoPointNet(6, 10)
    >>> net(torch.zeros(2, 5, 6)).shape
    torch.Size([2, 5, 10])
    """

    def __init__(self, in_channels: int = 6, classes: int = 10) -> None:
        super().__init__()
        widths = [in_channels, 64, 128, 256, 512, 256]
        self.convs = nn.ModuleList(nn.Conv1d(a, b, 1) for a, b in zip(widths, widths[1:]))
        self.dropout = nn.Dropout(0.3)
        self.head = nn.Conv1d(256, classes, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = x.permute(0, 2, 1)                 # [B, d, N] for Conv1D
        for conv in self.convs:
            x = F.relu(conv(x))
        return self.head(self.dropout(x)).permute(0, 2, 1)


def focal_ce_loss(logits: torch.Tensor, target: torch.Tensor, weight: torch.Tensor | None = None,
                  gamma: float = 2.0, alpha: float = 1.0) -> torch.Tensor:
    """The thesis' Algorithm 3 with class weights, added to the weighted cross-entropy.

    Per point i of true class t: ``ce_i = -w_t log p_t`` (``w`` the class weights),
    ``p_t = softmax(logits_i)[t]`` and ``focal_i = alpha (1 - p_t)^gamma ce_i``; the loss is
    ``sum(ce_i + focal_i) / n`` over the n points whose target is not ``IGNORE``.

    >>> logits = torch.tensor([[2.0, 0.0], [0.0, 1.0]])
    >>> round(float(focal_ce_loss(logits, torch.tensor([0, 0]), gamma=0.0)), 4)
    1.4402
    """
    logits = logits.reshape(-1, logits.shape[-1])
    target = target.reshape(-1)
    valid = target != IGNORE
    if not bool(valid.any()):
        return logits.sum() * 0.0
    logits, target = logits[valid], target[valid]
    log_p = F.log_softmax(logits, dim=1).gather(1, target[:, None])[:, 0]
    w = torch.ones_like(log_p) if weight is None else weight.to(logits)[target]
    ce = -w * log_p
    focal = alpha * (1.0 - log_p.exp()) ** gamma * ce
    return (ce + focal).sum() / len(target)


class _Aggregate(nn.Module):
    """Max-pool each voxel's neighbours: ``max_j relu(W f_j + P(p_j - p_i))``, then a linear."""

    def __init__(self, cin: int, cout: int) -> None:
        super().__init__()
        self.feat = nn.Linear(cin, cout)
        self.pos = nn.Sequential(nn.Linear(4, cout), nn.ReLU(), nn.Linear(cout, cout))
        self.out = nn.Sequential(nn.Linear(cout, cout), nn.BatchNorm1d(cout), nn.ReLU())
        self.skip = nn.Linear(cin, cout) if cin != cout else nn.Identity()

    def forward(self, x: torch.Tensor, xyz: torch.Tensor, nbr: torch.Tensor, scale: float) -> torch.Tensor:
        rel = (xyz[nbr] - xyz[:, None, :]) / scale                     # (M, k, 3)
        enc = self.pos(torch.cat([rel, rel.norm(dim=2, keepdim=True)], dim=2))
        h = F.relu(self.feat(x)[nbr] + enc).amax(dim=1)                  # (M, cout)
        return self.out(h) + self.skip(x)


def _pool(x: torch.Tensor, parent: torch.Tensor, size: int) -> torch.Tensor:
    """Mean of the features of the voxels that share a parent voxel."""
    total = x.new_zeros((size, x.shape[1])).index_add_(0, parent, x)
    count = x.new_zeros(size).index_add_(0, parent, torch.ones_like(parent, dtype=x.dtype))
    return total / count.clamp_min(1.0)[:, None]


class ContextNet(nn.Module):
    """A voxel-pyramid network: a per-voxel MLP at level 0, then on each coarser level mean
    pooling and neighbour aggregation; decoded back down by the parent indices.

    Level 0 has no neighbour gather on purpose: its backward pass dominated the CPU time
    (the gather of M x k x C features), while the coarse levels, 7 and 50 times smaller,
    carry the context. ``forward`` takes the batch of :func:`hdgis.learn.train.collate`.
    """

    def __init__(self, in_features: int, classes: int, scales: Sequence[float],
                 widths: Sequence[int] = (32, 64, 96), k: int = 8) -> None:
        super().__init__()
        if len(widths) != len(scales):
            raise ValueError(f"{len(widths)} widths for {len(scales)} scales")
        self.scales = [float(s) for s in scales]
        self.k = k
        self.register_buffer("mean", torch.zeros(in_features))
        self.register_buffer("std", torch.ones(in_features))
        self.stem = nn.Sequential(nn.Linear(in_features, widths[0]), nn.ReLU(),
                                  nn.Linear(widths[0], widths[0]), nn.ReLU())
        self.encoders = nn.ModuleList(_Aggregate(widths[i - 1], widths[i]) for i in range(1, len(widths)))
        self.decoders = nn.ModuleList(
            nn.Sequential(nn.Linear(widths[i] + widths[i + 1], widths[i]), nn.ReLU())
            for i in range(len(widths) - 1))
        self.head = nn.Sequential(nn.Linear(widths[0], widths[0]), nn.ReLU(), nn.Dropout(0.1),
                                  nn.Linear(widths[0], classes))

    def forward(self, batch: dict[str, torch.Tensor | list[torch.Tensor]]) -> torch.Tensor:
        x = self.stem((batch["features"] - self.mean) / self.std)
        skips = [x]
        for i, encoder in enumerate(self.encoders, start=1):
            x = _pool(x, batch["parent"][i - 1], len(batch["xyz"][i]))
            x = encoder(x, batch["xyz"][i], batch["neighbours"][i][:, :self.k], self.scales[i])
            skips.append(x)
        for i in range(len(self.decoders) - 1, -1, -1):
            x = self.decoders[i](torch.cat([skips[i], x[batch["parent"][i]]], dim=1))
        return self.head(x)


def build_model(config: dict, in_features: int, classes: int) -> nn.Module:
    """The network a resolved configuration names, untrained."""
    if config["model"]["name"] == "geopointnet":
        return GeoPointNet(in_features, classes)
    return ContextNet(in_features, classes, config["data"]["scales"], config["model"]["widths"])

r"""An object-centric interaction network that foresees a scene's trajectories in one pass.

The input is a :class:`~pik_kernel.dynamics.scene.Graph`: bodies (the dynamic objects and the
placed body) and static capsules. The network

1. encodes each body from its position, its shape's support (how far it reaches in eight
   directions) and its material;
2. lets every body read its ``k`` nearest static capsules (nearest point, clearance, surface
   direction, material), the surfaces it can hit;
3. runs ``rounds`` of message passing among the bodies (an interaction network, Battaglia et
   al. 2016: a message per ordered pair from both bodies and their offset and clearance,
   summed at the receiver, then a residual update with layer norm);
4. decodes each body into its whole trajectory: the displacement of its box centre (in units
   of 100 px) and its turn (rad) at each of the next ``steps`` clock steps.

Decoding the whole horizon at once, rather than stepping a learned simulator forward, makes a
prediction one forward pass, so hundreds of candidate actions cost milliseconds on a CPU; the
price is that a trajectory is the network's best single guess of a possibly chaotic future.

Shapes: ``B`` scenes, ``N`` bodies, ``S`` capsules, ``V`` points per body.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import torch
from torch import Tensor, nn

from pik_kernel.dynamics.scene import PROPS, Graph

__all__ = ["DynamicsNetwork", "NetworkConfig"]

UNIT = 100.0
"""Lengths enter and leave the network in units of 100 px."""

_DIRECTIONS = 8


@dataclass(frozen=True)
class NetworkConfig:
    r"""The network's size.

    Attributes:
        hidden: width of every hidden layer.
        rounds: message-passing rounds among the bodies.
        k_static: static capsules each body reads (the nearest by clearance).
        steps: predicted clock steps (the horizon over the clock step: 60 for 6 s on VT).
    """

    hidden: int = 64
    rounds: int = 3
    k_static: int = 6
    steps: int = 60


def _mlp(d_in: int, d_hidden: int, d_out: int) -> nn.Sequential:
    return nn.Sequential(nn.Linear(d_in, d_hidden), nn.SiLU(), nn.Linear(d_hidden, d_out))


class _Messages(nn.Module):
    r"""Summed messages ``sum_j W2 silu(A h_i + B h_j + C e_ij)`` to each receiver ``i``.

    A one-hidden-layer message function whose output layer is applied after the sum (it is
    linear, so the result is the same): each pair costs one ``H``-wide activation, not a
    matrix product, which is what makes hundreds of candidate scenes cheap.
    """

    def __init__(self, hidden: int, edge_features: int, senders: bool) -> None:
        super().__init__()
        self.receiver = nn.Linear(hidden, hidden)
        self.sender = nn.Linear(hidden, hidden, bias=False) if senders else None
        self.edge = nn.Linear(edge_features, hidden, bias=False)
        self.out = nn.Linear(hidden, hidden)

    def forward(self, h: Tensor, edges: Tensor, mask: Tensor) -> Tensor:
        r"""``B x N x H`` summed messages from ``B x N x M x e`` edges (``M`` senders: the
        bodies themselves when the module has senders) and their ``B x N x M`` mask."""
        z = self.receiver(h).unsqueeze(2) + self.edge(edges)
        if self.sender is not None:
            z = z + self.sender(h).unsqueeze(1)
        return self.out((nn.functional.silu(z) * mask.unsqueeze(-1)).sum(2))


def support(points: Tensor, pads: Tensor, u: Tensor) -> Tensor:
    r"""How far a body reaches from its position along unit directions ``u``.

    Args:
        points: ``... x V x 2`` body-frame points.
        pads: ``... x V`` their radii.
        u: ``... x M x 2`` unit directions (same leading shape as ``points``).

    Returns:
        ``... x M``: ``max_v (points_v . u + pads_v)``.
    """
    return (torch.einsum("...vc,...mc->...mv", points, u) + pads.unsqueeze(-2)).amax(-1)


def _directions(dtype: torch.dtype) -> Tensor:
    a = torch.arange(_DIRECTIONS, dtype=dtype) * (2 * math.pi / _DIRECTIONS)
    return torch.stack([a.cos(), a.sin()], -1)


def _unit(d: Tensor) -> tuple[Tensor, Tensor]:
    n = d.norm(dim=-1, keepdim=True)
    return d / n.clamp_min(1e-6), n.squeeze(-1)


class DynamicsNetwork(nn.Module):
    r"""Bodies and static surfaces in, every body's trajectory over ``steps`` clock steps out.

    Args:
        config: the sizes (:class:`NetworkConfig`).
    """

    node_features = 2 + _DIRECTIONS + PROPS
    static_features = 9
    pair_features = 4

    def __init__(self, config: NetworkConfig = NetworkConfig()) -> None:
        super().__init__()
        self.config = config
        H = config.hidden
        self.encode = _mlp(self.node_features, H, H)
        self.static_messages = _Messages(H, self.static_features, senders=False)
        self.messages = nn.ModuleList(_Messages(H, self.pair_features, senders=True)
                                      for _ in range(config.rounds))
        self.updates = nn.ModuleList(_mlp(2 * H, H, H) for _ in range(config.rounds + 1))
        self.norms = nn.ModuleList(nn.LayerNorm(H) for _ in range(config.rounds + 1))
        self.decode = _mlp(H, 2 * H, config.steps * 3)

    def extra_repr(self) -> str:
        return ", ".join(f"{k}={v}" for k, v in asdict(self.config).items())

    def _nodes(self, g: Graph) -> Tensor:
        dirs = _directions(g.centre.dtype).expand(*g.centre.shape[:2], _DIRECTIONS, 2)
        reach = support(g.points, g.pads, dirs) / UNIT
        return torch.cat([g.centre / UNIT, reach, g.props], -1)

    def _static_edges(self, g: Graph) -> tuple[Tensor, Tensor]:
        r"""``B x N x k x 9`` features of each body's ``k`` nearest capsules and their mask."""
        a, b, r = g.segments[..., 0:2], g.segments[..., 2:4], g.segments[..., 4]
        ab = b - a  # B x S x 2
        c = g.centre.unsqueeze(2)  # B x N x 1 x 2
        length2 = (ab * ab).sum(-1).clamp_min(1e-9).unsqueeze(1)  # B x 1 x S
        t = (((c - a.unsqueeze(1)) * ab.unsqueeze(1)).sum(-1) / length2).clamp(0, 1)
        q = a.unsqueeze(1) + t.unsqueeze(-1) * ab.unsqueeze(1)  # B x N x S x 2
        u, dist = _unit(q - c)
        gap = dist - r.unsqueeze(1) - support(g.points, g.pads, u)
        gap = gap.masked_fill(~g.seg_mask.unsqueeze(1), float("inf"))
        k = min(self.config.k_static, g.segments.shape[1])
        gap_k, idx = gap.topk(k, dim=-1, largest=False)  # B x N x k
        take = lambda x: x.gather(2, idx.unsqueeze(-1).expand(*idx.shape, x.shape[-1]))  # noqa: E731
        ang = torch.atan2(ab[..., 1], ab[..., 0])  # B x S
        seg = torch.stack([(2 * ang).cos(), (2 * ang).sin(), ab.norm(dim=-1) / UNIT], -1)
        seg = torch.cat([seg, g.seg_props], -1).unsqueeze(1).expand(-1, g.centre.shape[1], -1, -1)
        mask = torch.isfinite(gap_k)
        feats = torch.cat([take(q - c) / UNIT, take(dist.unsqueeze(-1)) / UNIT,
                           gap_k.nan_to_num(0.0, posinf=0.0).unsqueeze(-1) / UNIT,
                           take(seg)], -1)
        return feats * mask.unsqueeze(-1), mask

    def _pair_edges(self, g: Graph) -> Tensor:
        r"""``B x N x N x 4`` features of each ordered pair (receiver ``i``, sender ``j``)."""
        d = g.centre.unsqueeze(1) - g.centre.unsqueeze(2)  # [b, i, j] = c_j - c_i
        u, dist = _unit(d)
        N = g.centre.shape[1]
        pts_i = g.points.unsqueeze(2).expand(-1, -1, N, -1, -1)
        pad_i = g.pads.unsqueeze(2).expand(-1, -1, N, -1)
        pts_j = g.points.unsqueeze(1).expand(-1, N, -1, -1, -1)
        pad_j = g.pads.unsqueeze(1).expand(-1, N, -1, -1)
        reach_i = support(pts_i, pad_i, u.unsqueeze(-2)).squeeze(-1)
        reach_j = support(pts_j, pad_j, -u.unsqueeze(-2)).squeeze(-1)
        gap = dist - reach_i - reach_j
        return torch.cat([d / UNIT, dist.unsqueeze(-1) / UNIT, gap.unsqueeze(-1) / UNIT], -1)

    def forward(self, g: Graph) -> Tensor:
        r"""Predict the trajectories of the bodies of ``g``.

        Args:
            g: a batch :class:`~pik_kernel.dynamics.scene.Graph` (``B x N`` bodies).

        Returns:
            ``B x N x steps x 3``: each body's box-centre displacement from its start (units
            of 100 px) and its turn (rad) at clock steps ``1 .. steps``; 0 for masked bodies.
        """
        mask = g.mask.to(g.centre.dtype)
        h = self.encode(self._nodes(g))
        feats, smask = self._static_edges(g)
        s = self.static_messages(h, feats, smask.to(h.dtype))
        h = self.norms[0](h + self.updates[0](torch.cat([h, s], -1)))
        pairs = self._pair_edges(g)
        N = h.shape[1]
        eye = torch.eye(N, dtype=torch.bool, device=h.device)
        pair_mask = (mask.unsqueeze(1) * mask.unsqueeze(2)).masked_fill(eye, 0.0)
        for message, update, norm in zip(self.messages, self.updates[1:], self.norms[1:]):
            m = message(h, pairs, pair_mask)
            h = norm(h + update(torch.cat([h, m], -1)))
        out = self.decode(h).reshape(*h.shape[:2], self.config.steps, 3)
        return out * mask[..., None, None]

"""The noise-prediction network: a transformer over the action sequence, conditioned on the
diffusion time and the observation history (the design of Diffusion Policy's low-dim
transformer, written for nsil: causal self-attention over action tokens, cross-attention to
one time token and one token per observation step)."""

from __future__ import annotations

import math
from typing import Any

import torch
from torch import nn


class TimeEmbedding(nn.Module):
    """Sinusoidal embedding of the diffusion timestep, then an MLP."""

    def __init__(self, width: int) -> None:
        super().__init__()
        self.width = width
        self.mlp = nn.Sequential(
            nn.Linear(width, 4 * width), nn.Mish(), nn.Linear(4 * width, width)
        )

    def forward(self, t: torch.Tensor) -> torch.Tensor:
        half = self.width // 2
        freqs = torch.exp(
            -math.log(10000.0) * torch.arange(half, device=t.device) / max(1, half - 1)
        )
        args = t.float()[:, None] * freqs[None]
        emb = torch.cat([args.sin(), args.cos()], dim=-1)
        out: torch.Tensor = self.mlp(emb)
        return out


class TransformerDenoiser(nn.Module):
    def __init__(
        self,
        action_dim: int,
        obs_dim: int,
        horizon: int,
        n_obs: int,
        width: int = 128,
        layers: int = 4,
        heads: int = 4,
        dropout: float = 0.1,
    ) -> None:
        super().__init__()
        self.action_in = nn.Linear(action_dim, width)
        self.obs_in = nn.Linear(obs_dim, width)
        self.time = TimeEmbedding(width)
        self.action_pos = nn.Parameter(torch.zeros(1, horizon, width))
        self.cond_pos = nn.Parameter(torch.zeros(1, 1 + n_obs, width))
        self.cond_mlp = nn.Sequential(
            nn.Linear(width, 4 * width), nn.Mish(), nn.Linear(4 * width, width)
        )
        layer = nn.TransformerDecoderLayer(
            d_model=width,
            nhead=heads,
            dim_feedforward=4 * width,
            dropout=dropout,
            activation="gelu",
            batch_first=True,
            norm_first=True,
        )
        self.decoder = nn.TransformerDecoder(layer, num_layers=layers)
        self.norm = nn.LayerNorm(width)
        self.out = nn.Linear(width, action_dim)
        mask = torch.triu(torch.full((horizon, horizon), float("-inf")), diagonal=1)
        self.register_buffer("causal", mask, persistent=False)
        nn.init.normal_(self.action_pos, std=0.02)
        nn.init.normal_(self.cond_pos, std=0.02)

    def forward(self, noisy: torch.Tensor, t: torch.Tensor, obs: torch.Tensor) -> torch.Tensor:
        """noisy: (B, H, Da) actions, t: (B,) timesteps, obs: (B, To, Do) -> (B, H, Da)."""
        x = self.action_in(noisy) + self.action_pos[:, : noisy.shape[1]]
        cond = torch.cat([self.time(t)[:, None], self.obs_in(obs)], dim=1)
        cond = self.cond_mlp(cond + self.cond_pos[:, : cond.shape[1]])
        causal: Any = self.causal
        h = self.decoder(x, cond, tgt_mask=causal[: x.shape[1], : x.shape[1]])
        out: torch.Tensor = self.out(self.norm(h))
        return out

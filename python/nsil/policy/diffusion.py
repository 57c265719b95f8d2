"""A diffusion policy for one action step (Chi et al.'s Diffusion Policy, low-dim variant).

Training: windows of ``n_obs`` observations and the ``horizon`` actions from the last of
them, both min-max normalised to [-1, 1]; DDPM noise prediction over ``diffusion_steps``
with the squared-cosine schedule; AdamW with linear warm-up then cosine decay; an EMA copy of
the weights is what acts. Acting: deterministic DDIM with ``sampling_steps`` steps, and the
first ``n_action`` actions of the predicted horizon are executed (receding horizon).

Checkpoints (weights, EMA, optimiser, schedule position, normalisers, config, random state)
are written atomically every ``checkpoint_every`` iterations; :meth:`DiffusionPolicy.fit`
resumes from a checkpoint in its folder, so an interrupted training loses at most that much.
"""

from __future__ import annotations

import copy
import json
import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray

from nsil._atomic import write_text, write_with
from nsil.errors import CheckpointError
from nsil.policy import checkpoint
from nsil.policy.config import RESUMABLE, PolicyConfig, resolve_device
from nsil.policy.denoiser import TransformerDenoiser
from nsil.policy.normalizer import MinMax
from nsil.policy.schedule import Schedule

Progress = Callable[[dict[str, Any]], None]


def windows(
    episodes: Sequence[tuple[NDArray[Any], NDArray[Any]]], n_obs: int, horizon: int
) -> tuple[NDArray[Any], NDArray[Any]]:
    """Every (observation history, action sequence) pair: histories start padded with the
    first observation, action sequences end padded with the last action."""
    obs_w, act_w = [], []
    for obs, act in episodes:
        obs, act = np.asarray(obs), np.asarray(act)
        if len(obs) != len(act) or len(act) == 0:
            raise ValueError(
                f"an episode needs as many observations as actions (>0), not "
                f"{len(obs)} and {len(act)}"
            )
        for t in range(len(act)):
            idx = np.clip(np.arange(t - n_obs + 1, t + 1), 0, None)
            aid = np.clip(np.arange(t, t + horizon), None, len(act) - 1)
            obs_w.append(obs[idx])
            act_w.append(act[aid])
    return np.stack(obs_w).astype(np.float32), np.stack(act_w).astype(np.float32)


class DiffusionPolicy:
    """One action step's policy: observation history -> action chunk."""

    def __init__(self, obs_dim: int, action_dim: int, config: PolicyConfig | None = None) -> None:
        self.cfg = config or PolicyConfig()
        self.obs_dim, self.action_dim = obs_dim, action_dim
        self.device = resolve_device(self.cfg.device)
        torch.manual_seed(self.cfg.seed)
        self.model = TransformerDenoiser(
            action_dim,
            obs_dim,
            self.cfg.horizon,
            self.cfg.n_obs,
            self.cfg.width,
            self.cfg.layers,
            self.cfg.heads,
            self.cfg.dropout,
        ).to(self.device)
        self.ema = copy.deepcopy(self.model).eval()
        for p in self.ema.parameters():
            p.requires_grad_(False)
        self.schedule = Schedule(self.cfg.diffusion_steps)
        self.obs_norm: MinMax | None = None
        self.act_norm: MinMax | None = None
        self.step = 0
        self.losses: list[float] = []
        self.seconds = 0.0
        """Seconds spent training, summed over the runs of a resumed training."""
        self._gen_state: torch.Tensor | None = None

    # --- training -------------------------------------------------------------------------
    def _lr(self, step: int) -> float:
        c = self.cfg
        if step < c.warmup:
            return c.lr * (step + 1) / c.warmup
        done = (step - c.warmup) / max(1, c.iterations - c.warmup)
        return c.lr * 0.5 * (1 + math.cos(math.pi * min(1.0, done)))

    def fit(
        self,
        episodes: Sequence[tuple[NDArray[Any], NDArray[Any]]],
        folder: str | os.PathLike[str] | None = None,
        progress: Progress | None = None,
    ) -> DiffusionPolicy:
        """Trains on ``(observations (T, Do), actions (T, Da))`` episodes. With ``folder``,
        checkpoints go there and training resumes from the one found there."""
        c = self.cfg
        obs_w, act_w = windows(episodes, c.n_obs, c.horizon)
        opt = torch.optim.AdamW(self.model.parameters(), lr=c.lr, weight_decay=c.weight_decay)
        gen = torch.Generator().manual_seed(c.seed)
        ckpt = Path(folder) / "policy.pt" if folder is not None else None
        if ckpt is not None and ckpt.exists():
            state = checkpoint.read(ckpt, _NEEDS)
            mine, theirs = asdict(c), dict(checkpoint.mapping(state["config"], ckpt))
            differ = [k for k in mine if k not in RESUMABLE and mine[k] != theirs.get(k)]
            for key, here in (("obs_dim", self.obs_dim), ("action_dim", self.action_dim)):
                if state[key] != here:
                    differ.append(key)
                    theirs[key], mine[key] = state[key], here
            if differ:
                raise CheckpointError(
                    "was trained with other settings ("
                    + ", ".join(f"{k}: {theirs.get(k)} there, {mine[k]} here" for k in differ)
                    + "); train into another folder or with the same settings",
                    path=str(ckpt),
                )
            if "model" not in state:
                raise CheckpointError(
                    "holds acting weights only (saved for_acting); it cannot resume "
                    "training: train into another folder",
                    path=str(ckpt),
                )
            checkpoint.loading(ckpt, lambda: self._load_state(state, opt))
            if self._gen_state is not None:
                gen.set_state(self._gen_state)
        else:
            self.obs_norm, self.act_norm = MinMax.fit(obs_w, c.obs_floor), MinMax.fit(act_w)
        self._train(obs_w, act_w, opt, gen, c.iterations, self._lr, ckpt, progress)
        self.model.eval()
        return self

    def _train(
        self,
        obs_w: NDArray[Any],
        act_w: NDArray[Any],
        opt: Any,
        gen: torch.Generator,
        until: int,
        lr_at: Callable[[int], float],
        ckpt: Path | None,
        progress: Progress | None,
        base: int = 0,
    ) -> None:
        """Denoising steps on the windows until ``self.step`` reaches ``until``, at the
        learning rate ``lr_at(step)``; checkpoints into ``ckpt`` when it is given. Progress
        counts iterations from ``base``."""
        c = self.cfg
        assert self.obs_norm is not None and self.act_norm is not None
        obs_t = torch.from_numpy(self.obs_norm.normalise(obs_w)).to(self.device)
        act_t = torch.from_numpy(self.act_norm.normalise(act_w)).to(self.device)
        abar = torch.tensor(self.schedule.alphas_cumprod, dtype=torch.float32, device=self.device)
        self.model.train()
        t0 = time.monotonic()
        before = self.seconds
        while self.step < until:
            idx = torch.randint(0, len(obs_t), (c.batch,), generator=gen).to(self.device)
            x0, cond = act_t[idx], obs_t[idx]
            if c.obs_noise > 0:
                cond = cond + c.obs_noise * torch.randn(cond.shape, generator=gen).to(self.device)
            noise = torch.randn(x0.shape, generator=gen).to(self.device)
            t = torch.randint(0, c.diffusion_steps, (c.batch,), generator=gen).to(self.device)
            a = abar[t][:, None, None]
            noisy = a.sqrt() * x0 + (1 - a).sqrt() * noise
            loss = torch.nn.functional.mse_loss(self.model(noisy, t, cond), noise)
            for g in opt.param_groups:
                g["lr"] = lr_at(self.step)
            opt.zero_grad()
            loss.backward()  # type: ignore[no-untyped-call]
            torch.nn.utils.clip_grad_norm_(self.model.parameters(), 1.0)
            opt.step()
            with torch.no_grad():
                decay = min(c.ema_decay, (1 + self.step) / (10 + self.step))
                for pe, pm in zip(self.ema.parameters(), self.model.parameters(), strict=True):
                    pe.mul_(decay).add_(pm.detach(), alpha=1 - decay)
            self.step += 1
            self.losses.append(float(loss.detach()))
            if progress and (self.step % 10 == 0 or self.step == until):
                progress(
                    {
                        "iteration": self.step - base,
                        "of": until - base,
                        "loss": self.losses[-1],
                        "seconds": time.monotonic() - t0,
                    }
                )
            self.seconds = before + time.monotonic() - t0
            if ckpt is not None and (self.step % c.checkpoint_every == 0 or self.step == until):
                self._gen_state = gen.get_state()
                self.save(ckpt.parent, opt)
        self.model.eval()

    def finetune(
        self,
        episodes: Sequence[tuple[NDArray[Any], NDArray[Any]]],
        iterations: int,
        *,
        lr_scale: float = 0.3,
        seed: int = 0,
        progress: Progress | None = None,
    ) -> DiffusionPolicy:
        """Goes on training a trained policy for ``iterations`` more steps on ``episodes``
        (the old demonstrations and the new ones, so it does not forget the old), with a
        fresh optimiser at ``lr_scale`` times the learning rate (short warm-up, cosine
        decay). The normalisers stay: the new data is read on the scale the model knows."""
        c = self.cfg
        if self.obs_norm is None or self.act_norm is None:
            raise RuntimeError("the policy has not been trained or loaded")
        obs_w, act_w = windows(episodes, c.n_obs, c.horizon)
        peak = c.lr * lr_scale
        opt = torch.optim.AdamW(self.model.parameters(), lr=peak, weight_decay=c.weight_decay)
        gen = torch.Generator().manual_seed(seed)
        start, warm = self.step, max(1, iterations // 10)

        def lr_at(step: int) -> float:
            k = step - start
            if k < warm:
                return peak * (k + 1) / warm
            done = min(1.0, (k - warm) / max(1, iterations - warm))
            return peak * 0.5 * (1 + math.cos(math.pi * done))

        self._train(obs_w, act_w, opt, gen, start + iterations, lr_at, None, progress, start)
        return self

    # --- acting ---------------------------------------------------------------------------
    @torch.no_grad()
    def predict(self, history: NDArray[Any], seed: int | None = None) -> NDArray[Any]:
        """The whole predicted horizon ``(horizon, Da)`` for an observation history
        ``(n_obs, Do)`` (the latest last; shorter histories are padded with the first).

        An observation beyond the demonstrated range is read as the range's edge: the
        network never saw inputs past [-1, 1] and extrapolates them arbitrarily, while a
        demonstrated skill past its range does what it did at the edge (a descent from
        higher than any demonstrated one goes down at full speed until it is in range).
        This is what lets a skill learned on Hanoi 3x3 act on taller scenes."""
        if self.obs_norm is None or self.act_norm is None:
            raise RuntimeError("the policy has not been trained or loaded")
        c = self.cfg
        h = np.asarray(history, dtype=np.float32).reshape(-1, self.obs_dim)
        if len(h) < c.n_obs:
            h = np.concatenate([np.repeat(h[:1], c.n_obs - len(h), axis=0), h])
        cond = torch.from_numpy(self.obs_norm.normalise(h[-c.n_obs :], clip=True))[None].to(
            self.device
        )
        gen = torch.Generator().manual_seed(seed if seed is not None else c.seed)
        x = torch.randn((1, c.horizon, self.action_dim), generator=gen).to(self.device)
        steps = self.schedule.sampling_steps(c.sampling_steps)
        for i, t in enumerate(steps):
            t_prev = steps[i + 1] if i + 1 < len(steps) else -1
            eps = self.ema(x, torch.tensor([t], device=self.device), cond)
            sa, s1a, sp, s1p = self.schedule.ddim_coefficients(t, t_prev)
            x0 = ((x - s1a * eps) / sa).clamp(-1.0, 1.0)
            x = sp * x0 + s1p * ((x - sa * x0) / s1a)
        out: NDArray[Any] = self.act_norm.unnormalise(x[0].cpu().numpy())
        return out

    def act(self, history: NDArray[Any], seed: int | None = None) -> NDArray[Any]:
        """The ``n_action`` actions to execute now (receding horizon)."""
        return self.predict(history, seed)[: self.cfg.n_action]

    # --- checkpoints ----------------------------------------------------------------------
    def save(
        self, folder: str | os.PathLike[str], optimizer: Any = None, *, for_acting: bool = False
    ) -> Path:
        """Writes ``policy.pt`` (and ``config.json``) into ``folder``, atomically.
        ``for_acting``: only what acting needs (the EMA weights and normalisers, without
        the loss history), for shipping; such a checkpoint cannot resume training."""
        assert self.obs_norm is not None and self.act_norm is not None
        out = Path(folder)
        out.mkdir(parents=True, exist_ok=True)
        state: dict[str, Any] = {
            "config": asdict(self.cfg),
            "obs_dim": self.obs_dim,
            "action_dim": self.action_dim,
            "ema": self.ema.state_dict(),
            "step": self.step,
            "seconds": self.seconds,
            "losses": [] if for_acting else self.losses,
            "obs_norm": self.obs_norm.to_dict(),
            "act_norm": self.act_norm.to_dict(),
        }
        if not for_acting:
            state |= {
                "model": self.model.state_dict(),
                "optimizer": optimizer.state_dict() if optimizer is not None else None,
                "generator": self._gen_state,
                "torch_rng": torch.get_rng_state(),  # dropout's randomness, exact resumes
            }
        write_with(out / "policy.pt", lambda f: torch.save(state, f))
        write_text(out / "config.json", json.dumps(asdict(self.cfg), indent=1))
        return out / "policy.pt"

    def _load_state(self, state: dict[str, Any], optimizer: Any = None) -> None:
        self.model.load_state_dict(state.get("model", state["ema"]))
        self.ema.load_state_dict(state["ema"])
        if optimizer is not None and state.get("optimizer") is not None:
            optimizer.load_state_dict(state["optimizer"])
        self.step = int(state["step"])
        self.seconds = float(state.get("seconds", 0.0))  # 0 in a checkpoint from before
        self.losses = list(state.get("losses", []))
        self.obs_norm = MinMax.from_dict(state["obs_norm"])
        self.act_norm = MinMax.from_dict(state["act_norm"])
        if state.get("generator") is not None:
            self._gen_state = state["generator"]
        if state.get("torch_rng") is not None:
            torch.set_rng_state(state["torch_rng"])

    @staticmethod
    def load(folder: str | os.PathLike[str], device: str = "auto") -> DiffusionPolicy:
        """The policy saved in ``folder`` (``policy.pt``), to act on ``device``; a missing
        or damaged file is a :class:`~nsil.errors.CheckpointError` naming it."""
        resolve_device(device)
        path = Path(folder) / "policy.pt"
        state = checkpoint.read(path, _NEEDS)
        cfg = checkpoint.config(PolicyConfig, state["config"], path, device=device)
        obs_dim = checkpoint.size(state, "obs_dim", path)
        action_dim = checkpoint.size(state, "action_dim", path)
        policy = DiffusionPolicy(obs_dim, action_dim, cfg)
        checkpoint.loading(path, lambda: policy._load_state(state))
        policy.model.eval()
        return policy


_NEEDS = ("config", "obs_dim", "action_dim", "ema", "step", "obs_norm", "act_norm")
"""What every policy checkpoint holds (one saved for acting holds no more)."""

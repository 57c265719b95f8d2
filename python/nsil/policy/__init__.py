"""Diffusion policies for action steps (torch is imported only here)."""

from nsil.policy.config import PolicyConfig
from nsil.policy.diffusion import DiffusionPolicy, windows
from nsil.policy.normalizer import MinMax
from nsil.policy.schedule import Schedule, squared_cosine_betas
from nsil.policy.termination import Stopper, Termination, TerminationConfig

__all__ = [
    "DiffusionPolicy",
    "MinMax",
    "PolicyConfig",
    "Schedule",
    "Stopper",
    "Termination",
    "TerminationConfig",
    "squared_cosine_betas",
    "windows",
]

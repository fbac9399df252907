"""What the benchmark runs: a named agent with its provenance."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path


@dataclass
class Loaded:
    """An agent ready for the benchmark (a baseline of :mod:`pneumatic_gym.control` or a policy of
    :mod:`pneumatic_gym.rl.loading`)."""

    name: str
    """agent name in reports"""
    env_id: str
    agent: object
    """has SB3's predict(obs, state, episode_start, deterministic)"""
    kind: str
    """"baseline" (classical controller) or "policy" (learned)"""
    label: str
    """one line for the report: what the agent is and where it came from"""
    config: Path | None = None
    """the run's config.yaml (provenance), None for baselines and external models"""

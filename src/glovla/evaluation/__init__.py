"""Evaluation: the episode runner (and, later, protocol, result store, tables and report)."""

from glovla.evaluation.episode import EpisodeConfig, run_episode

__all__ = ["EpisodeConfig", "run_episode"]

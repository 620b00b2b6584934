"""Scripted privileged pick-and-place expert and demo recording."""

from glovla.expert.scripted import ExpertConfig, ScriptedExpert

__all__ = ["ExpertConfig", "ScriptedExpert"]

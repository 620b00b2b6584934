"""Our small VLA: a two-camera CNN with language conditioning that predicts action chunks.

Plain PyTorch (install ``glovla[torch]``); checkpoints are safetensors weights plus a JSON config.
Import :class:`SmallVLAPolicy` from :mod:`glovla.policies.vla.policy` and the trainer from
:mod:`glovla.policies.vla.train`; this package imports nothing heavy.
"""

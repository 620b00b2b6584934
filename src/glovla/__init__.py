"""glovla: geometric transport + local VLA policies for object-centric manipulation in LIBERO.

The package mirrors the method of the GloVLA paper (*Let Geometry Move and Local VLA Interact*):

- :mod:`glovla.sim`        LIBERO-Object adapter (tasks table, environment wrapper)
- :mod:`glovla.expert`     scripted privileged expert and HDF5 demo recording
- :mod:`glovla.extraction` sphere-conditioned clip extraction (Sec. III-B, Eqs. 3-6)
- :mod:`glovla.control`    transport controller (Eqs. 7-9) and hybrid switching policy (Eqs. 10-11)
- :mod:`glovla.policies`   the policy interface and its implementations

Importing this package has no side effects: LIBERO and MuJoCo are imported only when a simulator is built.
"""

__version__ = "0.1.0"

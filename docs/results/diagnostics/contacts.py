"""The simulator's current contacts between named bodies, for the diagnostics beside this file."""

import numpy as np


def print_contacts(sim, keep) -> None:
    """Print every current contact whose two bodies' names make ``keep(names)`` true: the two
    body names and the contact point (m, world)."""
    import mujoco

    inner = sim.raw_env.env
    m, d = inner.sim.model._model, inner.sim.data._data
    for i in range(d.ncon):
        con = d.contact[i]
        names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[g]) for g in (con.geom1, con.geom2)]
        if keep(names):
            print(f"    contact {names[0]} - {names[1]} at {np.round(con.pos, 3)}")

"""Which recorded episodes a change of step budgets cannot change, so that they need not run again.

An episode is deterministic given its seed, policies, scene and settings. A step budget N_m of
the switching policy (Eq. 11: B_m = 1[t - t_m >= N_m]) enters an episode only through the budget
guard of mode m, which is tested after the mode's other guards (handoff, lift, success) at every
step of a visit to m. So a visit to m of L steps plays out the same under another budget N'_m
exactly when the budget guard could not fire in it under either budget:

| how the visit ended | the same under N'_m iff |
| --- | --- |
| another guard (handoff, lift, success, dropped) after L steps | L <= N'_m (guards at s = 0 .. L-1 were not it) |
| the budget guard, after L = N_m steps | N'_m == N_m |
| the episode's end after L steps (no exit) | L <= N'_m |

(An episode ends without an exit when the runner, which checks the success predicate and the
step limit after each step, stops it.)

An episode recorded under budgets N is the same under budgets N' when every visit to every mode
whose budget differs passes that test (FullVLA episodes never visit these modes). Any other
difference of the transport settings (offsets, gains, tolerance, n_act, recovery) changes the
episode, and the record does not carry over. Checked in ``tests/evaluation/test_reuse.py``: on
literal records, and in the simulator by rerunning episodes under other budgets and comparing.
"""

from __future__ import annotations

#: The budget fields of :class:`~glovla.control.transport.TransportConfig` and the mode each bounds.
BUDGET_MODES = {"N_app": "app", "N_grasp": "grasp", "N_trans": "trans", "N_place": "place"}


def mode_visits(record: dict) -> list[tuple[str, int, str | None]]:
    """The record's visits to its modes, in order: ``(mode, steps, guard)``.

    ``steps`` is the number of control steps acted in the visit; ``guard`` the Eq. 11 guard that
    ended it (``None`` for a visit the episode's end cut: success after a step, or the step limit;
    ``"?"`` for a visit that ended on a guard the record does not name, as in records without
    ``exits``). Read from ``mode_timeline`` (mode entries, ``"end"`` last when the switching policy
    ended the episode), ``exits`` (one per mode exit, in order) and ``steps``. ``ValueError`` when
    they disagree.
    """
    try:
        timeline = [(int(t), str(m)) for t, m in record.get("mode_timeline") or []]
    except (TypeError, ValueError) as exc:
        raise ValueError(f"record's mode_timeline is not a list of (t, mode): {exc}") from None
    exits = list(record.get("exits") or [])
    steps = int(record.get("steps") or 0)
    visits = []
    for i, (t, mode) in enumerate(timeline):
        if mode == "end":
            break
        t_next = timeline[i + 1][0] if i + 1 < len(timeline) else steps
        # a visit another entry follows ended on a guard; "?" when the record does not say which
        guard = "?" if i + 1 < len(timeline) else None
        if i < len(exits):
            e = exits[i]
            if not isinstance(e, dict) or e.get("mode") != mode or int(e.get("t", -1)) != t_next:
                raise ValueError(f"record's exit {e!r} does not match its timeline entry {(t, mode)!r}")
            guard = str(e.get("guard"))
        visits.append((mode, t_next - t, guard))
    return visits


def same_under_budgets(record: dict, have: dict, want: dict) -> bool:
    """True iff an episode recorded under transport settings ``have`` plays out the same under
    ``want`` (both resolved :class:`~glovla.control.transport.TransportConfig` dicts): they differ
    in step budgets only, and no visit of the record could meet a changed budget (module table)."""
    if set(have) != set(want):
        return False
    changed = {k for k in have if have[k] != want[k]}
    if not changed:
        return True
    if not changed <= set(BUDGET_MODES):
        return False
    try:
        visits = mode_visits(record)
    except (ValueError, TypeError):  # a record that does not read cleanly is not trusted
        return False
    for field in changed:
        old, new, mode = int(have[field]), int(want[field]), BUDGET_MODES[field]
        for m, steps, guard in visits:
            if m != mode:
                continue
            if guard == "budget" or (guard == "?" and steps >= old):
                return False  # it spent N_m (old == new was excluded above), or may have
            if steps > new:
                return False  # the new, smaller budget would have ended it earlier
            if steps > old:  # cannot happen under the old budget; a record that shows it is not trusted
                return False
    return True

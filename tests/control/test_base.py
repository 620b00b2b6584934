"""The controller protocol's log: copied from a controller, read back from a record."""


def test_controller_log_copies_round_trips_through_json_and_finds_the_failing_mode():
    import json
    from types import SimpleNamespace

    from glovla.control.base import ControllerLog

    ctrl = SimpleNamespace(
        queries=3, steps_per_mode={"app": 20, "grasp": 100, "trans": 0, "place": 0},
        mode_timeline=[(0, "app"), (20, "grasp"), (120, "trans")],
        handoffs=[{"t": 20, "mode": "app", "guard": "handoff", "p_ee": [0.0, 0.1, 0.2], "target": [0.0, 0.1, 0.21],
                   "center": [0.0, 0.1, 0.09], "error": 0.01, "center_distance": 0.11}],
        exits=[{"t": 20, "mode": "app", "guard": "handoff"}, {"t": 120, "mode": "grasp", "guard": "budget"}])
    log = ControllerLog.of(ctrl)
    ctrl.exits.append({"t": 130, "mode": "trans", "guard": "budget"})  # a copy: later steps do not leak in
    ctrl.steps_per_mode["trans"] = 10
    assert len(log.exits) == 2 and log.steps_per_mode["trans"] == 0
    fields = json.loads(json.dumps(log.record_fields()))
    assert fields["mode_timeline"] == [[0, "app"], [20, "grasp"], [120, "trans"]]
    assert ControllerLog.of_record(fields) == log
    assert log.first_budget_exit() == {"t": 120, "mode": "grasp", "guard": "budget"}
    assert ControllerLog.of_record({"exits": [{"t": 9, "mode": "app", "guard": "handoff"}]}).first_budget_exit() is None

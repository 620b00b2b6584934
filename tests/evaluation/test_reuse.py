"""Records a change of step budgets cannot change: the rule on literal records, the evaluator's
use of it, and the simulator check that such episodes do play out the same."""

import pytest

from glovla.evaluation.protocol import evaluate, plan, resolved_transport
from glovla.evaluation.records import MACHINE_FIELDS
from glovla.evaluation.reuse import mode_visits, same_under_budgets

BASE = resolved_transport({})  # N_app 120, N_grasp 100, N_trans 120, N_place (the default)


def cfg(**kw):
    return {**BASE, **kw}


def record(timeline, exits, steps):
    return {"mode_timeline": timeline, "exits": exits, "steps": steps}


#: approach 19, grasp 28 (lift), transport 29, place 60 spent (the place budget fired)
PLACE_SPENT = record([[0, "app"], [19, "grasp"], [47, "trans"], [76, "place"], [136, "end"]],
                     [{"t": 19, "mode": "app", "guard": "handoff"}, {"t": 47, "mode": "grasp", "guard": "lift"},
                      {"t": 76, "mode": "trans", "guard": "handoff"}, {"t": 136, "mode": "place", "guard": "budget"}],
                     136)
#: the same, but place ended on its success guard after 12 steps
PLACE_OK = record([[0, "app"], [19, "grasp"], [47, "trans"], [76, "place"], [88, "end"]],
                  [{"t": 19, "mode": "app", "guard": "handoff"}, {"t": 47, "mode": "grasp", "guard": "lift"},
                   {"t": 76, "mode": "trans", "guard": "handoff"}, {"t": 88, "mode": "place", "guard": "success"}],
                  88)
#: the step limit (280) came during place, 204 steps into it
STEP_LIMIT = record([[0, "app"], [19, "grasp"], [47, "trans"], [76, "place"]],
                    [{"t": 19, "mode": "app", "guard": "handoff"}, {"t": 47, "mode": "grasp", "guard": "lift"},
                     {"t": 76, "mode": "trans", "guard": "handoff"}], 280)


def test_mode_visits_reads_lengths_and_guards():
    assert mode_visits(PLACE_SPENT) == [("app", 19, "handoff"), ("grasp", 28, "lift"), ("trans", 29, "handoff"),
                                        ("place", 60, "budget")]
    assert mode_visits(STEP_LIMIT)[-1] == ("place", 204, None)
    assert mode_visits({"mode_timeline": [[0, "full"]], "exits": [], "steps": 280}) == [("full", 280, None)]
    # a record without exits: a visit that lasted its whole budget may have spent it
    no_exits = {**PLACE_SPENT, "exits": []}
    assert mode_visits(no_exits)[2:] == [("trans", 29, "?"), ("place", 60, "?")]
    assert not same_under_budgets(no_exits, cfg(N_place=60), cfg(N_place=170))
    assert same_under_budgets(no_exits, cfg(N_place=60, N_trans=120), cfg(N_place=60, N_trans=200))
    with pytest.raises(ValueError, match="does not match"):
        mode_visits(record([[0, "app"], [19, "grasp"]], [{"t": 18, "mode": "app", "guard": "handoff"}], 50))


def test_a_spent_budget_never_carries_over():
    have = cfg(N_place=60)
    assert not same_under_budgets(PLACE_SPENT, have, cfg(N_place=170))
    assert not same_under_budgets(PLACE_SPENT, have, cfg(N_place=30))
    assert same_under_budgets(PLACE_SPENT, have, cfg(N_place=60))
    # the grasp budget did not fire: a larger one, or a smaller one down to the visit's 28 steps, is the same
    assert same_under_budgets(PLACE_SPENT, have, cfg(N_place=60, N_grasp=150))
    assert same_under_budgets(PLACE_SPENT, have, cfg(N_place=60, N_grasp=28))
    assert not same_under_budgets(PLACE_SPENT, have, cfg(N_place=60, N_grasp=27))


def test_a_goal_guard_or_the_step_limit_carries_over_while_the_budget_stays_out_of_reach():
    have = cfg(N_place=60)
    assert same_under_budgets(PLACE_OK, have, cfg(N_place=170))
    assert same_under_budgets(PLACE_OK, have, cfg(N_place=12))  # guards ran at 0..11 steps into place
    assert not same_under_budgets(PLACE_OK, have, cfg(N_place=11))
    limit = cfg(N_place=300)  # a record whose place visit ran 204 steps into the step limit
    assert same_under_budgets(STEP_LIMIT, limit, cfg(N_place=204))
    assert not same_under_budgets(STEP_LIMIT, limit, cfg(N_place=203))


def test_only_budgets_may_differ():
    fullvla = {"mode_timeline": [[0, "full"]], "exits": [], "steps": 280}
    assert same_under_budgets(fullvla, cfg(N_place=60), cfg(N_place=170, N_trans=5))  # no such modes
    assert not same_under_budgets(PLACE_OK, cfg(N_place=60), cfg(N_place=170, z_p=0.2))
    assert not same_under_budgets(PLACE_OK, cfg(), {k: v for k, v in cfg().items() if k != "n_act"})
    assert not same_under_budgets({"exits": ["junk"], "steps": 3, "mode_timeline": [[0, "app"]]},
                                  cfg(N_app=10), cfg(N_app=20))


def _fake_eval_job(calls):
    def fake(job):
        calls.append(job["init_index"])
        return {"suite": "libero_object", "scene": None, "task": job["task"], "init_index": job["init_index"],
                "method": job["method"], "policy_id": job["policy_id"], "success": job["init_index"] == 0,
                "error": None, "run": job["run"], "transport_config": job["transport_config"], "seed": job["seed"],
                "image_size": job["image_size"], **(PLACE_OK if job["init_index"] == 0 else PLACE_SPENT)}

    return fake


def test_the_evaluator_reruns_only_the_episodes_a_new_default_budget_reaches(tmp_path, monkeypatch):
    from glovla.evaluation import protocol

    calls = []
    monkeypatch.setattr(protocol, "eval_job", _fake_eval_job(calls))
    old = plan(["milk"], runs=1, episodes=2, method="glovla", policy_spec="oracle", seed=0, image_size=64,
               transport={"N_place": 60})
    evaluate(old, tmp_path, progress=False)
    assert calls == [0, 1]
    # today's default budget differs (same policy id, as when a default changes): init 0 ended on
    # success 12 steps into place and stands; init 1 spent the old budget and runs again
    new = plan(["milk"], runs=1, episodes=2, method="glovla", policy_spec="oracle", seed=0, image_size=64,
               transport={"N_place": 170})
    for j, o in zip(new, old):
        j["policy_id"] = o["policy_id"]
    evaluate(new, tmp_path, progress=False)
    assert calls == [0, 1, 1]
    # another offset is no budget: both run again
    moved = plan(["milk"], runs=1, episodes=2, method="glovla", policy_spec="oracle", seed=0, image_size=64,
                 transport={"N_place": 170, "z_p": 0.2})
    for j, o in zip(moved, old):
        j["policy_id"] = o["policy_id"]
    evaluate(moved, tmp_path, progress=False)
    assert calls == [0, 1, 1, 0, 1]


@pytest.mark.sim
def test_episodes_the_rule_carries_over_play_out_the_same_in_the_simulator(sim):
    """The rule's premise, checked: an episode whose place visit ended on success runs the same
    under a larger and a just-large-enough place budget; one that spent a small budget does not."""
    from glovla.control.transport import TransportConfig
    from glovla.evaluation.episode import EpisodeConfig, run_episode
    from glovla.policies.oracle import OracleLocalPolicy

    def run(**kw):
        pol = {"grasp": OracleLocalPolicy(sim, "grasp", seed=1), "place": OracleLocalPolicy(sim, "place", seed=1)}
        rec = run_episode(sim, "alphabet_soup", 0, pol, EpisodeConfig(method="glovla", transport=TransportConfig(**kw)),
                          seed=7)
        return {k: v for k, v in rec.items() if k not in MACHINE_FIELDS and k not in ("transport_config",)}

    base = run(N_place=60)
    # the runner stops on the success predicate after a step: the place visit has no exit guard
    assert base["success"] and mode_visits(base)[-1][0] == "place" and mode_visits(base)[-1][2] is None
    place_steps = mode_visits(base)[-1][1]
    assert same_under_budgets(base, cfg(N_place=60), cfg(N_place=200))
    assert run(N_place=200) == base
    assert run(N_place=place_steps) == base  # the smallest budget the rule accepts
    short = run(N_place=place_steps - 1)
    assert short != base and not short["success"]  # one step less and the budget ends place first
    assert not same_under_budgets(short, cfg(N_place=place_steps - 1), cfg(N_place=60))

"""Studies own their arms: a study file names a base agent and the knobs each arm changes, the
arms keep the names (and settings) of the runs archived under them, and a preset takes what it
leaves out from its agents."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from sb3_essgg.experiments import ablation
from sb3_essgg.experiments.identity import as_plain
from sb3_essgg.experiments.schema import PresetError, validate_preset
from sb3_essgg.experiments.specs import RunSpec
from sb3_essgg.experiments.study import preset_agents
from sb3_essgg.zoo.agent import AgentSpec
from sb3_essgg.zoo.arms import ArmError, resolve_arms, shipped_arms, shipped_studies
from sb3_essgg.zoo.registry import AGENTS, agent_hyperparams, agent_spec

ROOT = Path(__file__).resolve().parents[1]
#: Archives of presets retired with the thesis protocol: their agents train differently now.
RETIRED = {"thesis_10envs", "thesis_1env"}
#: Presets merged into another study.
MERGED = {"graph_ablation_a2c_ego": "graph_ablation"}


def _archived_runs() -> list[Path]:
    return sorted(p.parent for p in ROOT.glob("results/*/archive/*/runs/*/settings.json")
                  if p.parents[2].name not in RETIRED)


def _invocation(run_dir: Path) -> dict:
    lines = (run_dir.parents[1] / "invocations.jsonl").read_text().splitlines()
    found = [json.loads(line) for line in lines if line.strip()]
    return [inv for inv in found if run_dir.name in inv["plan"]][-1]


def _rebuilt(run_dir: Path, archived: dict) -> dict:
    """The run's training settings as the current studies give them."""
    inv = _invocation(run_dir)
    recorded = inv["preset"]
    name = MERGED.get(inv["preset_name"], inv["preset_name"])
    agents = preset_agents(ablation.load_preset(name), name)
    agent = archived["agent"]
    spec = RunSpec(agent=agent, seed=archived["seed"],
                   visibility_update=archived["hyperparams"]["env_kwargs"]["visibility_update"],
                   timesteps=archived["timesteps"], vision=recorded.get("vision", "cached"),
                   overrides=recorded.get("overrides") or {},
                   visibility=recorded.get("visibility", "recorded"),
                   episodes=archived.get("episodes"), arm=agents[agent])
    return spec.train_settings()


@pytest.mark.parametrize("run_dir", _archived_runs(),
                         ids=lambda p: f"{p.parents[1].name}/{p.name}")
def test_every_archived_run_is_what_its_study_trains_now(run_dir):
    archived = json.loads((run_dir / "settings.json").read_text())["settings"]
    now = _rebuilt(run_dir, archived)
    if "visibility" not in archived["hyperparams"]["env_kwargs"]:
        # trained before v's parameters were a setting: on the recorded values
        assert now["hyperparams"]["env_kwargs"].pop("visibility") == "recorded"
    for key in ("agent", "algo", "hyperparams", "timesteps", "seed"):
        assert now[key] == archived[key], (run_dir, key)


def test_the_registry_is_the_agents_a_user_picks():
    assert 12 <= len(AGENTS) <= 15
    for name, spec in AGENTS.items():
        assert spec.name == name and spec.summary and spec.builder
        assert spec.block("none")["n_timesteps"] > 0
    assert sum("start here" in s.summary for s in AGENTS.values()) >= 2
    assert not set(AGENTS) & set(shipped_arms(AGENTS))


def test_every_earlier_name_still_resolves_through_its_study():
    for name in ("graph_a2c_lstm_gssg", "graph_explorer_gssg", "explorer_rho005",
                 "explorer_full_dagger", "graph_ppo_ego_nomem", "explorer_thesis_reward"):
        spec = agent_spec(name)
        assert spec.name == name and name not in AGENTS
    assert agent_spec("explorer_full_dagger").algo == "dagger_ppo"
    assert agent_spec("graph_ppo_ego_nomem").algo == "ppo"
    nomem = agent_hyperparams("graph_ppo_ego_nomem")
    assert nomem["policy"] == "MultiInputPolicy" and nomem["n_epochs"] == 2
    thesis_reward = agent_hyperparams("explorer_thesis_reward")
    assert thesis_reward["env_kwargs"]["step_penalty"] == 0.014
    assert "RecallReward" not in json.dumps(thesis_reward["env_wrapper"])


def _recall_rho(block: dict) -> float:
    wrappers = block["env_wrapper"]
    wrappers = wrappers if isinstance(wrappers, list) else [wrappers]
    (entry,) = [w for w in wrappers if isinstance(w, dict) and any("RecallReward" in k
                                                                  for k in w)]
    return next(iter(entry.values()))["rho"]


def test_an_arm_is_its_base_with_the_knobs_it_sets():
    arms = resolve_arms({"low": {"base": "explorer_thesis", "set": {"rho": 0.001}},
                         "lower": {"base": "low", "set": {"n_timesteps": 1000}},
                         "greedy": {"base": "explorer_strict", "deterministic": True}},
                        "study", agent_spec)
    assert _recall_rho(arms["lower"].block()) == 0.001
    assert arms["lower"].block()["n_timesteps"] == 1000
    assert arms["lower"].deterministic is True  # explorer_thesis's action mode, inherited
    assert arms["greedy"].deterministic and not AGENTS["explorer_strict"].deterministic
    same = {k: v for k, v in arms["low"].block().items() if k != "env_wrapper"}
    base = {k: v for k, v in AGENTS["explorer_thesis"].block().items() if k != "env_wrapper"}
    assert same == base


@pytest.mark.parametrize("arms, match", [
    ({"a": {"base": "nobody"}}, "arm 'a': base: unknown agent 'nobody'"),
    ({"a": {"base": "b"}, "b": {"base": "a"}}, "are each other's base"),
    ({"a": {"base": "explorer_thesis", "set": {"rhoo": 1}}}, "does not build.*rhoo"),
    ({"a": {"base": "explorer_thesis", "unset": ["radius"]}}, "unset \\['radius'\\]"),
    ({"a": {"base": "explorer_thesis", "builder": "sb3"}}, "one of base"),
    ({"a": {"builder": "graph_a2c"}}, "with an algo expected"),
    ({"a": {"base": "explorer_thesis", "sett": {}}}, "expected a mapping of"),
])
def test_a_bad_arm_names_its_study_and_what_is_wrong(arms, match):
    with pytest.raises(ArmError, match=f"study: .*{match}"):
        resolve_arms(arms, "study", agent_spec)


def test_an_arm_sharing_a_registry_name_stays_in_its_study():
    ablation_arm = preset_agents(ablation.load_preset("graph_ablation"), "x")[
        "graph_explorer_scalars"]
    assert _recall_rho(ablation_arm.block()) == 0.01
    assert _recall_rho(agent_hyperparams("graph_explorer_scalars")) == 0.006


def test_shipped_studies_define_each_arm_once_and_every_arm_builds():
    studies = shipped_studies()
    defined: dict[str, list[str]] = {}
    for study, preset in studies.items():
        for arm in (preset.get("arms") or {}):
            defined.setdefault(arm, []).append(study)
    shared = {a: s for a, s in defined.items() if len(s) > 1 and a not in AGENTS}
    assert not shared, shared
    assert len(shipped_arms(AGENTS)) >= 20


def _preset(**extra) -> dict:
    return {"agents": ["explorer_thesis"], "seeds": [0], **extra}


def test_a_preset_takes_steps_cap_mode_and_rule_from_its_agents():
    runs, baselines = ablation.plan(validate_preset(
        _preset(agents=["explorer_thesis", "explorer_quick"]), "p"))
    assert {r.agent: r.timesteps for r in runs} == {"explorer_thesis": 400_000,
                                                     "explorer_quick": 50_000}
    assert {r.eval.max_steps for r in runs} == {40} and all(r.eval.deterministic for r in runs)
    assert {r.vision for r in runs} == {"none"}
    (strict,), _ = ablation.plan(validate_preset(_preset(agents=["explorer_strict"]), "p"))
    assert strict.visibility_update == "once_per_position" and not strict.eval.deterministic
    (full,), (base,) = ablation.plan(validate_preset(_preset(agents=["explorer_full"]), "p"))
    assert full.eval.max_steps == 200 and base.eval.max_steps == 200


def test_a_preset_whose_agents_disagree_must_say_which_value():
    with pytest.raises(PresetError, match="differ in the step cap.*give eval.max_steps"):
        validate_preset(_preset(agents=["explorer_thesis", "explorer_full"]), "p")
    with pytest.raises(PresetError, match="action mode.*give eval.deterministic"):
        validate_preset(_preset(agents=["explorer_thesis", "explorer_full"],
                                eval={"max_steps": 40}), "p")
    ok = validate_preset(_preset(agents=["explorer_thesis", "explorer_full"],
                                 eval={"max_steps": 40, "deterministic": False}), "p")
    assert ablation.plan(ok)[0][1].eval.max_steps == 40


def test_a_preset_set_changes_a_knob_of_every_agent_and_keeps_their_names():
    (run,), _ = ablation.plan(validate_preset(_preset(set={"rho": 0.002}), "p"))
    assert run.agent == "explorer_thesis" and run.run_id.startswith("explorer_thesis-")
    assert _recall_rho(run.train_settings()["hyperparams"]) == 0.002
    with pytest.raises(PresetError, match="set \\{'rhoo': 1\\}"):
        validate_preset(_preset(set={"rhoo": 1}), "p")


def test_a_run_of_an_arm_writes_a_config_that_stands_alone(tmp_path):
    import runpy

    from sb3_essgg.experiments.runs import _conf_text

    (run,), _ = ablation.plan(validate_preset(_preset(
        agents=["mine"], arms={"mine": {"base": "explorer_thesis", "set": {"rho": 0.002}}}),
        "p"))
    conf = tmp_path / "conf.py"
    conf.write_text(_conf_text(run))
    block = runpy.run_path(str(conf))["hyperparams"]["ESSGG-v0"]
    assert as_plain(block) == run.train_settings()["hyperparams"]
    assert _recall_rho(block) == 0.002 and "AgentSpec(name='mine'" in conf.read_text()
    assert isinstance(run.arm, AgentSpec) and run.agent_spec().name == "mine"

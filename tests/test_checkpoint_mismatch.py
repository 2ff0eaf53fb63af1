"""Checkpoints that do not fit (sb3_essgg/checkpoints.py): another observation space or other
weight shapes give one short ValueError naming the file and what differs (keys with shapes,
parameters with shapes), not SB3's / torch's walls of bound arrays and parameter lists; a
fitting checkpoint loads with its env and acts as saved."""

from __future__ import annotations

import zipfile
from types import SimpleNamespace

import pytest
import torch
from stable_baselines3 import A2C
from stable_baselines3.common.env_util import make_vec_env

import sb3_essgg  # noqa: F401  (registers ESSGG-v0)
from sb3_essgg.checkpoints import check_compatible, load_checkpoint
from sb3_essgg.features import ESSGGExtractor
from sb3_essgg.recurrent_a2c import RecurrentA2C

pytestmark = pytest.mark.usefixtures("one_torch_thread")


def _env(**kwargs):
    return make_vec_env("ESSGG-v0", n_envs=1, seed=0, env_kwargs=dict(
        scenes=["FloorPlan4"], observe_rgb=False, max_steps=6, **kwargs))


def _model(algo, graph_hidden: int):
    extractor = dict(vision="none", graph_hidden=graph_hidden, graph_heads=2)
    if algo is A2C:
        return A2C("MultiInputPolicy", _env(), n_steps=4, seed=0, device="cpu", policy_kwargs=dict(
            features_extractor_class=ESSGGExtractor, features_extractor_kwargs=extractor,
            net_arch=[16]))
    return RecurrentA2C("SequencePolicy", _env(), n_steps=4, seed=0, device="cpu",
                        policy_kwargs=dict(sequence_model="lstm", hidden_dim=16, n_layers=1,
                                           trunk_arch=[16], net_arch=dict(pi=[16], vf=[16]),
                                           features_extractor_kwargs=extractor))


@pytest.fixture(scope="module", params=[A2C, RecurrentA2C], ids=["A2C", "RecurrentA2C"])
def saved(request, tmp_path_factory):
    """(algo class, a fitting zip, a zip whose policy.pth comes from a wider policy)."""
    algo, folder = request.param, tmp_path_factory.mktemp("ckpt")
    _model(algo, 8).save(folder / "narrow.zip")
    _model(algo, 16).save(folder / "wide.zip")
    with (zipfile.ZipFile(folder / "narrow.zip") as narrow,
          zipfile.ZipFile(folder / "wide.zip") as wide,
          zipfile.ZipFile(folder / "mixed.zip", "w") as mixed):
        for name in narrow.namelist():  # narrow's data and settings, wide's weights
            mixed.writestr(name, (wide if name == "policy.pth" else narrow).read(name))
    return algo, folder / "narrow.zip", folder / "mixed.zip"


def _short(text: str) -> None:
    assert len(text.splitlines()) <= 10 and len(text) < 1500
    assert "-50. -50." not in text and "torch.Size" not in text  # no arrays, no torch dump


def test_another_observation_space_names_the_file_and_the_keys(saved):
    algo, path, _ = saved
    with pytest.raises(ValueError) as err:
        load_checkpoint(algo, path, env=_env(max_nodes=80))
    text = str(err.value)
    _short(text)
    assert text.startswith(f"checkpoint {str(path)!r} and env observation spaces differ")
    assert ("'gssg_node_features': checkpoint Box(96, 4) float32 in [-50, 50], env Box(80, 4) "
            "float32 in [-50, 50]") in text


def test_other_weight_shapes_name_the_file_and_the_parameters(saved):
    algo, _, mixed = saved
    with pytest.raises(ValueError) as err:
        load_checkpoint(algo, mixed)
    text = str(err.value)
    _short(text)
    assert text.startswith(f"checkpoint {str(mixed)!r}: its weights do not fit")
    assert ("'features_extractor.lssg.type_embedding.weight': (64, 16) in the file, (64, 8) in "
            "the policy") in text
    assert err.value.__cause__ is None and err.value.__suppress_context__


def test_a_fitting_checkpoint_loads_with_its_env_and_acts_as_saved(saved):
    algo, path, _ = saved
    env = _env()
    model = load_checkpoint(algo, path, env=env)
    reference = _model(algo, 8)  # same seed: the weights that were saved
    for got, want in zip(model.policy.parameters(), reference.policy.parameters(), strict=True):
        assert torch.equal(got, want)
    assert model.get_env() is not None and model.get_env().num_envs == 1


def test_check_compatible_names_the_checkpoint_file(saved):
    algo, path, _ = saved
    model = SimpleNamespace(observation_space=_env().observation_space)
    env = _env(max_nodes=80).envs[0]
    with pytest.raises(ValueError, match=f"checkpoint {str(path)!r} and env observations "
                                         r"differ \(capacities max_nodes"):
        check_compatible(model, env, {"env_kwargs": {}}, source=path)

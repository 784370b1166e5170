import pytest

from roboagent_study.policies import available_policies, make_policy, register_policy
from roboagent_study.policies.base import Policy
from roboagent_study.policies.mt_act import MTACTPolicy


def test_mt_act_is_registered(tiny_params, norm_stats):
    assert "mt_act" in available_policies()
    policy = make_policy("mt_act", tiny_params, norm_stats)
    assert isinstance(policy, MTACTPolicy) and isinstance(policy, Policy)
    assert policy.config_dict()["chunk_size"] == tiny_params["chunk_size"]


def test_unknown_policy_lists_known_ones(norm_stats):
    with pytest.raises(ValueError, match=r"unknown policy 'mtact'; known policies: \[.*'mt_act'"):
        make_policy("mtact", {}, norm_stats)


def test_unknown_option_is_refused(norm_stats):
    with pytest.raises(ValueError, match="valid options"):
        make_policy("mt_act", {"n_layers": 3}, norm_stats)


def test_norm_stats_of_another_action_size_are_refused(tiny_params, norm_stats):
    bad = dict(norm_stats, action_mean=[0.0] * 7)
    with pytest.raises(ValueError, match="'action_mean' has 7 entries but the policy config has action_dim=8"):
        make_policy("mt_act", tiny_params, bad)
    with pytest.raises(ValueError, match="lack"):
        make_policy("mt_act", tiny_params, {"action_mean": [0.0] * 8})
    with pytest.raises(ValueError, match="must be positive"):
        make_policy("mt_act", tiny_params, dict(norm_stats, qpos_std=[0.0] * 7))


def test_a_name_cannot_be_taken_twice():
    class Impostor(MTACTPolicy):
        name = "mt_act"

    with pytest.raises(ValueError, match="is taken"):
        register_policy(Impostor)

"""Which mode each augmented copy paints (augment.pipeline.plan_copy): every copy index mixes
the modes the same way over the same files, so the augmentation-count ablation (copies 0..k-1)
varies the number of copies, not their kind."""

from collections import Counter

from roboagent_study.augment.config import AugmentConfig
from roboagent_study.augment.pipeline import plan_copy

IDS = [f"scene{s}/task{t}/trial{k}" for s in range(10) for t in range(10) for k in range(4)]


def _share(cfg, copy):
    counts = Counter(plan_copy(cfg, i, copy).mode for i in IDS)
    return {m: counts[m] / len(IDS) for m in cfg.modes}


def test_each_copy_index_mixes_the_modes_alike():
    cfg = AugmentConfig(n=2, modes=("object", "background"))
    first, second = _share(cfg, 0), _share(cfg, 1)
    # copy 0 is not all object and copy 1 not all background (the old assignment): about half each
    for share in (first, second):
        assert all(0.4 <= s <= 0.6 for s in share.values()), share
    # one trajectory's copies still differ in kind: two copies cover both modes
    assert all({plan_copy(cfg, i, 0).mode, plan_copy(cfg, i, 1).mode} == {"object", "background"} for i in IDS)


def test_the_assignment_is_stable_and_follows_the_seed():
    cfg = AugmentConfig(n=3, modes=("object", "background", "both"))
    assert [plan_copy(cfg, "t", k).mode for k in range(3)] == [plan_copy(cfg, "t", k).mode for k in range(3)]
    assert sorted(plan_copy(cfg, "t", k).mode for k in range(3)) == sorted(cfg.modes)
    other = AugmentConfig(n=3, modes=cfg.modes, seed=1)
    assert any(plan_copy(cfg, i, 0).mode != plan_copy(other, i, 0).mode for i in IDS)

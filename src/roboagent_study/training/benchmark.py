"""Training throughput of MT-ACT on this machine: today's baseline against the default recipe.

``python -m roboagent_study.training.benchmark --json``

Both are forward + backward + AdamW on random batches of the default (``params.yaml``) MT-ACT
config, data loading excluded (``--loader`` also times the RoboSet loader alone):

* baseline: fp32, batch 8, contiguous (NCHW) tensors, torch's stock ``nn.MultiheadAttention`` and
  ``nn.Dropout`` in place of ``policies.attention``'s (same parameters) and AdamW's per-tensor
  loop: the trainer as it was;
* recipe: ``params.yaml``'s trainer section (precision, channels_last, batch size), the fused
  AdamW of the trainer.

They are timed in alternating rounds, so machine load hits both alike; the figures are the
medians over the rounds. Each runs in a process of its own (``isolate``, the default), so
neither disturbs the other: torch's thread pool, oneDNN's kernel caches and the allocator of
one recipe are not the other's (in one process, the bf16 recipe's state slowed the fp32
baseline on a machine without native bf16). The record names the machine
(``roboagent_study.machine``) and the precision each side ran in; on a CPU without native
bf16 the recipe's "auto" runs fp32, and the ratio is then that of the batch size and layout. Also printed: the model's FLOPs per training sample
(counted by ``torch.utils.flop_counter`` on one forward + backward) and the achieved share of
the CPU's peak, where peak = cores x clock x FLOPs per cycle per core for the precision (fp32:
two AVX-512 FMA units = 64; bf16: AVX512_BF16 ``vdpbf16ps`` at twice that = 128; AMX tiles are
not counted, so with AMX the bf16 share is an upper bound). The clock is read from
``/proc/cpuinfo`` (the base clock of the model name, else the current ``cpu MHz``).
"""

from __future__ import annotations

import argparse
import json
import re
import statistics
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch

from roboagent_study.constants import POLICY_CAMERA_ORDER, RGB_KEYS
from roboagent_study.machine import machine_info
from roboagent_study.policies import make_policy
from roboagent_study.policies.base import config_to_dict
from roboagent_study.policies.attention import Dropout, MultiheadAttention
from roboagent_study.policies.mt_act import MTACTConfig
from roboagent_study.policies.precision import autocast, resolve_precision

IDENTITY_STATS = {"action_mean": [0.0] * 8, "action_std": [1.0] * 8, "qpos_mean": [0.0] * 7, "qpos_std": [1.0] * 7}
BASELINE = {"precision": "fp32", "channels_last": False, "batch_size": 8, "stock_modules": True}
FLOPS_PER_CYCLE = {"fp32": 64, "bf16": 128}  # per core: 2 AVX-512 FMA ports x 16 lanes x 2 (bf16: 2x)


def _batch(cfg: MTACTConfig, batch_size: int, hw: tuple[int, int]) -> dict[str, torch.Tensor]:
    g = torch.Generator().manual_seed(0)
    return {
        "images": torch.randint(0, 256, (batch_size, cfg.n_cameras, 3, *hw), generator=g, dtype=torch.uint8),
        "qpos": torch.randn(batch_size, cfg.qpos_dim, generator=g),
        "actions": torch.randn(batch_size, cfg.chunk_size, cfg.action_dim, generator=g),
        "action_pad": torch.zeros(batch_size, cfg.chunk_size, dtype=torch.bool),
        "lang": torch.nn.functional.normalize(torch.randn(batch_size, cfg.lang_dim, generator=g), dim=1),
        "task_index": torch.zeros(batch_size, dtype=torch.int64),
    }


def use_stock_modules(module: torch.nn.Module) -> torch.nn.Module:
    """Swap ``policies.attention``'s modules in ``module`` (in place) for torch's stock ones with the
    same parameters: the model as the trainer ran it before them."""
    for name, child in list(module.named_children()):
        if isinstance(child, MultiheadAttention):
            stock = torch.nn.MultiheadAttention(child.embed_dim, child.num_heads, dropout=child.dropout,
                                                batch_first=True)
            stock.load_state_dict(child.state_dict())
            setattr(module, name, stock.train(child.training))
        elif isinstance(child, Dropout):
            setattr(module, name, torch.nn.Dropout(child.p))
        else:
            use_stock_modules(child)
    return module


class _Recipe:
    """A policy, its optimizer and a batch, ready to take timed training steps."""

    def __init__(self, params: Mapping[str, Any], precision: str, channels_last: bool, batch_size: int,
                 compile: bool = False, stock_modules: bool = False):
        torch.manual_seed(0)
        self.policy = make_policy("mt_act", params, IDENTITY_STATS)
        if stock_modules:
            use_stock_modules(self.policy)
        if channels_last:
            self.policy.to(memory_format=torch.channels_last)
        self.precision = resolve_precision(precision, "cpu")
        self.batch_size = batch_size
        cfg = self.policy.config
        self.batch = _batch(cfg, batch_size, cfg.image_hw or (72, 128))
        # the trainer's fused AdamW; the baseline's stock per-tensor loop, as the trainer was
        self.opt = torch.optim.AdamW(self.policy.parameters(), lr=1e-5, fused=not stock_modules)
        self.loss = torch.compile(self.policy.loss) if compile else self.policy.loss
        self.policy.train()

    def steps(self, n: int) -> float:
        """Take ``n`` steps; returns samples per second."""
        t0 = time.perf_counter()
        for _ in range(n):
            with autocast(self.precision, "cpu"):
                loss, _ = self.loss(self.batch)
            self.opt.zero_grad(set_to_none=True)
            loss.backward()
            self.opt.step()
        return n * self.batch_size / (time.perf_counter() - t0)

    def flops_per_sample(self) -> float:
        from torch.utils.flop_counter import FlopCounterMode

        counter = FlopCounterMode(display=False)
        with counter, autocast(self.precision, "cpu"):
            loss, _ = self.policy.loss(self.batch)
            loss.backward()
        self.opt.zero_grad(set_to_none=True)
        return counter.get_total_flops() / self.batch_size


def cpu_clock_ghz() -> float | None:
    """The CPU's clock in GHz from /proc/cpuinfo: the model name's "@ x.xxGHz", else cpu MHz."""
    try:
        info = Path("/proc/cpuinfo").read_text()
    except OSError:
        return None
    m = re.search(r"model name\s*:.*@\s*([\d.]+)\s*GHz", info)
    if m:
        return float(m.group(1))
    m = re.search(r"cpu MHz\s*:\s*([\d.]+)", info)
    return float(m.group(1)) / 1000 if m else None


def peak_flops(precision: str, threads: int) -> float | None:
    ghz = cpu_clock_ghz()
    return None if ghz is None else threads * ghz * 1e9 * FLOPS_PER_CYCLE[precision]


def loader_samples_per_s(data_dirs: Sequence[str], study: Mapping[str, Any], batch_size: int,
                         batches: int = 30, dataset_kwargs: Mapping[str, Any] | None = None) -> float:
    """Samples/s of the training data loader alone: the trainer's DataLoader (in-process, as
    ``num_workers: 0`` runs it) over the ``training_data`` section on ``data_dirs``."""
    from torch.utils.data import DataLoader

    from roboagent_study.training.datasets import build_datasets

    data = {k: v for k, v in (study.get("training_data") or {}).items() if k != "dirs"}
    chunk = int(study["policies"]["mt_act"].get("chunk_size", 20))
    bundle = build_datasets(data, list(data_dirs), chunk_size=chunk, dataset_kwargs=dict(dataset_kwargs or {}))
    loader = DataLoader(bundle.train, batch_size=batch_size, shuffle=True, drop_last=True,
                        generator=torch.Generator().manual_seed(0))
    if len(loader) == 0:
        raise ValueError(f"{list(data_dirs)} hold {len(bundle.train)} training samples, fewer than a batch of {batch_size}")
    batches_of = iter(loader)

    def next_batch():
        nonlocal batches_of
        try:
            return next(batches_of)
        except StopIteration:  # a small data set: another epoch
            batches_of = iter(loader)
            return next(batches_of)

    next_batch()
    t0 = time.perf_counter()
    for _ in range(batches):
        next_batch()
    return batches * batch_size / (time.perf_counter() - t0)


class _InProcess:
    """A recipe in this process: ``call(name, *args)`` runs ``_Recipe.<name>`` (or reads it)."""

    def __init__(self, params, threads: int, kwargs):
        self.recipe = _Recipe(params, **kwargs)

    def call(self, name: str, *args):
        attr = getattr(self.recipe, name)
        return attr(*args) if callable(attr) else attr

    def close(self) -> None:
        pass


def _recipe_worker(conn, params, threads: int, kwargs) -> None:  # a spawned process: one recipe
    torch.set_num_threads(threads)
    try:
        recipe = _InProcess(params, threads, kwargs)
        conn.send(("ok", None))
        while True:
            msg = conn.recv()
            if msg is None:
                return
            conn.send(("ok", recipe.call(*msg)))
    except Exception as err:  # reported to the parent, which raises it
        conn.send(("error", f"{type(err).__name__}: {err}"))


class _Isolated:
    """A recipe in a process of its own (spawned: a fresh torch), driven over a pipe."""

    def __init__(self, params, threads: int, kwargs):
        import multiprocessing as mp

        ctx = mp.get_context("spawn")
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_recipe_worker, args=(child, dict(params), threads, dict(kwargs)), daemon=True)
        self.proc.start()
        self._answer()

    def _answer(self):
        status, value = self.conn.recv()
        if status != "ok":
            raise RuntimeError(f"benchmark worker failed: {value}")
        return value

    def call(self, method: str, *args):
        self.conn.send((method, *args))
        return self._answer()

    def close(self) -> None:
        try:
            self.conn.send(None)
        except (BrokenPipeError, OSError):
            pass
        self.proc.join(timeout=10)
        if self.proc.is_alive():
            self.proc.kill()


def benchmark(params: Mapping[str, Any], trainer: Mapping[str, Any], rounds: int = 6, steps: int = 3,
              warmup: int = 1, compile: bool = False, budget_s: float | None = 60.0,
              isolate: bool = True) -> dict[str, Any]:
    """Baseline and recipe timed in up to ``rounds`` alternating rounds of ``steps`` steps each;
    no round starts once ``budget_s`` seconds of rounds have passed (at least one runs), so the
    benchmark ends in bounded time on a loaded machine. ``isolate``: each in its own process
    (torch threads: this process's ``torch.get_num_threads()``)."""
    recipe = {"precision": trainer.get("precision", "fp32"), "channels_last": bool(trainer.get("channels_last", False)),
              "batch_size": int(trainer.get("batch_size", 8))}
    threads = torch.get_num_threads()
    side = _Isolated if isolate else _InProcess
    runs = {"baseline": side(params, threads, BASELINE), "recipe": side(params, threads, {**recipe, "compile": compile})}
    try:
        for r in runs.values():
            r.call("steps", warmup)
        rates: dict[str, list[float]] = {k: [] for k in runs}
        t0 = time.perf_counter()
        for _ in range(rounds):
            for k, r in runs.items():
                rates[k].append(r.call("steps", steps))
            if budget_s is not None and time.perf_counter() - t0 > budget_s:
                break
        precisions = {k: r.call("precision") for k, r in runs.items()}
        flops = runs["recipe"].call("flops_per_sample")
    finally:
        for r in runs.values():
            r.close()
    base, new = statistics.median(rates["baseline"]), statistics.median(rates["recipe"])
    probe = make_policy("mt_act", params, IDENTITY_STATS)
    out: dict[str, Any] = {
        "machine": machine_info(),
        "isolated": isolate,
        "config": config_to_dict(probe.config),
        "n_parameters": sum(p.numel() for p in probe.parameters()),
        "threads": threads,
        "baseline": BASELINE,
        "baseline_precision": precisions["baseline"],
        "recipe": {**recipe, "precision_resolved": precisions["recipe"], "compiled": compile},
        "baseline_samples_per_s": base,
        "samples_per_s": new,
        "ratio": new / base,
        "rounds": rates,
    }
    out["flops_per_sample"] = flops
    for k in runs:
        peak = peak_flops(precisions[k], threads)
        sps = base if k == "baseline" else new
        out[f"{k}_peak_flops"] = peak
        out[f"{k}_peak_fraction"] = None if peak is None else flops * sps / peak
    out["peak_definition"] = ("threads x clock (GHz, /proc/cpuinfo) x FLOPs/cycle/core "
                              f"{FLOPS_PER_CYCLE} (AVX-512 FMA; AMX not counted)")
    out["clock_ghz"] = cpu_clock_ghz()
    return out


def act_latency_ms(params: Mapping[str, Any], precision: str = "fp32", channels_last: bool = False,
                   iters: int = 20, warmup: int = 2) -> float:
    """Median ms of one ``act()`` (one chunk prediction per call) under ``precision``."""
    policy = make_policy("mt_act", params, IDENTITY_STATS).eval()
    if channels_last:
        policy.to(memory_format=torch.channels_last)
    policy.set_inference_precision(resolve_precision(precision, "cpu"))
    hw = policy.config.image_hw or (72, 128)
    rng = np.random.default_rng(0)
    obs = {RGB_KEYS[c]: rng.integers(0, 256, (*hw, 3), dtype=np.uint8) for c in POLICY_CAMERA_ORDER}
    obs.update(qp_arm=rng.normal(size=7), qp_ee=np.ones(1), lang=rng.normal(size=384).astype(np.float32))
    policy.reset()
    times = []
    for i in range(warmup + iters):
        t = time.perf_counter()
        policy.act(obs)
        if i >= warmup:
            times.append(time.perf_counter() - t)
    return 1000 * statistics.median(times)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m roboagent_study.training.benchmark", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--params", default=None, help="params.yaml (default: the one above the working folder)")
    parser.add_argument("--rounds", type=int, default=6)
    parser.add_argument("--steps", type=int, default=3, help="steps per round and recipe")
    parser.add_argument("--threads", type=int, default=None, help="torch threads (default: the trainer's num_threads)")
    parser.add_argument("--budget-s", type=float, default=60.0,
                        help="start no timing round after this many seconds (the run ends in bounded time)")
    parser.add_argument("--compile", action="store_true", help="also torch.compile the recipe's loss")
    parser.add_argument("--same-process", action="store_true",
                        help="time both in this process (default: each in a process of its own)")
    parser.add_argument("--loader", nargs="*", default=None, metavar="DIR",
                        help="also time the data loader alone on these RoboSet folders")
    parser.add_argument("--act", action="store_true", help="also time act() in fp32 and in the recipe's precision")
    parser.add_argument("--json", action="store_true", help="print JSON only")
    args = parser.parse_args(argv)

    from roboagent_study.params import load_params

    study = load_params(args.params)
    trainer = study["trainer"]
    threads = args.threads or trainer.get("num_threads")
    if threads:
        torch.set_num_threads(int(threads))
    params = dict(study["policies"]["mt_act"])
    out = benchmark(params, trainer, args.rounds, args.steps, compile=args.compile, budget_s=args.budget_s,
                    isolate=not args.same_process)
    if args.loader is not None:
        out["loader_data"] = list(args.loader)
        out["loader_samples_per_s"] = loader_samples_per_s(args.loader, study, int(trainer["batch_size"]))
    if args.act:
        out["act_ms_fp32"] = act_latency_ms(params)
        out["act_ms_recipe"] = act_latency_ms(params, trainer.get("precision", "fp32"),
                                              bool(trainer.get("channels_last", False)))
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        print(f"machine: {out['machine']['cpu_model']} ({out['machine']['cpu_kind']}), {out['threads']} threads")
        print(f"baseline (fp32, batch 8): {out['baseline_samples_per_s']:.1f} samples/s")
        print(f"recipe {out['recipe']} ({out['recipe']['precision_resolved']}): {out['samples_per_s']:.1f} "
              f"samples/s  (x{out['ratio']:.2f})")
        print(f"{out['flops_per_sample'] / 1e9:.2f} GFLOP per sample; peak share "
              f"{out['baseline_peak_fraction']} / {out['recipe_peak_fraction']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

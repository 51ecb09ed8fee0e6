"""The training loop every network shares: Adam with a cosine learning rate over the network's
wall-clock budget (or its step cap), shuffled mini-batches, gradient norm clipped at 1, one log
line about every 30 s with the training losses since the last line and the held-out losses (of at
most 512 held-out samples), and the state with the lowest held-out loss kept (the budgets are
generous for small data sets, which then overfit)."""
from __future__ import annotations

import copy
import math
import time
from typing import Callable, Dict, List, Optional

import torch

HELD_OUT_CHUNK = 256
HELD_OUT_LOGGED = 512  # held-out samples of the periodic log lines


def _fmt(parts: Dict[str, float]) -> str:
    return " ".join(f"{k} {v:.4g}" for k, v in parts.items())


def evaluate(objective, ids: torch.Tensor, chunk: int = HELD_OUT_CHUNK, net=None) -> Dict[str, float]:
    """Mean losses over `ids` in eval mode (batch norms on their running statistics, z = the
    posterior mean, full KL weight); `net` replaces the trained network (e.g. the exported one)."""
    objective.trainable.eval()
    sums: Dict[str, float] = {}
    with torch.no_grad():
        for a in range(0, len(ids), chunk):
            part = ids[a:a + chunk]
            total, parts = objective.loss(part, progress=1.0, stochastic=False, net=net)
            for k, v in dict(parts, loss=total.item()).items():
                sums[k] = sums.get(k, 0.0) + v * len(part)
    return {k: v / max(1, len(ids)) for k, v in sums.items()}


def fit(objective, train_ids: torch.Tensor, held_ids: torch.Tensor, seconds: float, batch: int,
        lr: float = 1e-3, lr_final: float = 1e-5, max_steps: Optional[int] = None, clip: float = 1.0,
        log_every: float = 30.0, keep_best: bool = True, seed: int = 0, warmup_steps: int = 0,
        log: Callable[[str], None] = print) -> Dict:
    """Trains objective.trainable; returns a summary (steps, seconds, per-step time, the history
    of logged losses). The learning rate follows a cosine from lr to lr_final over the budget;
    warmup_steps ramps it up linearly first (a warm start: fresh Adam moments make the first
    steps lr-sized in every parameter, which throws a trained network far off)."""
    gen = torch.Generator().manual_seed(seed)
    params = [p for p in objective.trainable.parameters() if p.requires_grad]
    opt = torch.optim.Adam(params, lr=lr)
    batch = max(2, min(batch, len(train_ids)))  # batch norms need 2 rows
    history: List[Dict] = []
    best, best_state = math.inf, None
    order, cursor = torch.randperm(len(train_ids), generator=gen), 0
    sums: Dict[str, float] = {}
    count, step, t0 = 0, 0, time.monotonic()
    last_log = t0
    step_time = 0.0

    def progress() -> float:
        by_time = (time.monotonic() - t0) / seconds if seconds > 0 else 0.0
        by_step = step / max_steps if max_steps else 0.0
        return min(1.0, max(by_time if seconds < math.inf else 0.0, by_step))

    # The logged held-out losses use a fixed subset, so a log line stays cheap (train.py
    # evaluates the exported file on all of them).
    held_some = held_ids[torch.randperm(len(held_ids), generator=gen)[:HELD_OUT_LOGGED]].sort().values

    def record() -> None:
        nonlocal best, best_state, sums, count, last_log
        held = evaluate(objective, held_some) if len(held_some) else {}
        train = {k: v / max(1, count) for k, v in sums.items()}
        entry = {"step": step, "seconds": time.monotonic() - t0, "train": train, "held_out": held}
        history.append(entry)
        log(f"{objective.name} step {step} {entry['seconds']:.0f}s lr {opt.param_groups[0]['lr']:.2e} "
            f"| train {_fmt(train)} | held-out {_fmt(held) if held else '-'}")
        score = held.get("loss", train.get("loss", math.inf))
        if keep_best and score < best:
            best, best_state = score, copy.deepcopy(objective.trainable.state_dict())
        sums, count, last_log = {}, 0, time.monotonic()

    while True:
        p = progress()
        if p >= 1.0 or (max_steps is not None and step >= max_steps):
            break
        ramp = min(1.0, (step + 1) / warmup_steps) if warmup_steps > 0 else 1.0
        for g in opt.param_groups:
            g["lr"] = ramp * (lr_final + 0.5 * (lr - lr_final) * (1.0 + math.cos(math.pi * p)))
        if cursor + batch > len(order):
            order, cursor = torch.randperm(len(train_ids), generator=gen), 0
        ids = train_ids[order[cursor:cursor + batch]]
        cursor += batch
        s0 = time.monotonic()
        objective.trainable.train()
        total, parts = objective.loss(ids, progress=p, stochastic=True)
        opt.zero_grad(set_to_none=True)
        total.backward()
        if clip:
            torch.nn.utils.clip_grad_norm_(params, clip)
        opt.step()
        step_time += time.monotonic() - s0
        step += 1
        for k, v in dict(parts, loss=total.item()).items():
            sums[k] = sums.get(k, 0.0) + v
        count += 1
        if step == 1 or time.monotonic() - last_log >= log_every:
            record()
    if count or not history:
        record()
    if keep_best and best_state is not None:
        objective.trainable.load_state_dict(best_state)
        kept = min(history, key=lambda e: e["held_out"].get("loss", e["train"].get("loss", math.inf)))
        log(f"{objective.name}: kept the state of step {kept['step']} (lowest held-out loss {best:.4g})")
    objective.trainable.eval()
    return {"steps": step, "seconds": time.monotonic() - t0, "seconds_per_step": step_time / max(1, step),
            "batch": batch, "history": history}

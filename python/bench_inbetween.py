#!/usr/bin/python3
"""bench_inbetween.py: the PyTorch side of the motion-inbetweener benchmark.

    bench_inbetween.py --model FILE [--batches 1,64,1024] [--frames 64,512] [--repeats 3]
                       [--threads N] [--seed S] [--chunk N] [--memory-budget-gb G] [--no-baddbmm]

Loads a toho-weights file with toho_ref's Model.load and times the reference (python/toho_ref,
float32, torch.no_grad()) on B segments x T frames, for every B in --batches and T in --frames.
The keyframes are random but valid (6D poses of uniformly random rotations, translations within
a few metres; fixed seed), tau = torch.linspace(0, 1, T) for every sequence. Phases, each timed
separately (best of --repeats after one warm-up), with toho_ref's own functions in the order
Model.inbetween_motion calls them:

  hypernetwork  inbetween_input + Inbetweener.connector_params (Norm, fc0, res blocks, connector)
  synthesis     Inbetweener.synthesize (FMM: W = W_shared * 2 sigmoid(A B), b = b_shared + db)
  inr           INR.evaluate (time embedding, every layer with per-sequence weights; torch.einsum,
                which ATen runs as aten::bmm)
  output        postprocess (6D -> rotation, trajectory, endpoint blend)
  total         the whole pass, timed on its own

"inr_baddbmm" also times the same INR written with torch.baddbmm and an in-place ReLU (a
variant a PyTorch user might write; checked against the reference, not part of "total").

Prints ONE JSON object on stdout (progress goes to stderr). Each result also says how much CPU
other processes took meanwhile ("cpu_per_pass", "other_processes_share", "contended"): on a
shared 2-core machine a concurrent build doubles the times, and small batches suffer most
(OpenMP and OpenBLAS-pthread threads spin and lose their time slices). If the whole batch would not fit in
memory (estimate against --memory-budget-gb, default 70% of MemAvailable), synthesis, INR and
output run in chunks of sequences and the result says "chunked": true. Without torch it prints
{"skipped": "python3-torch not installed"} and exits 77.
"""
import argparse
import ctypes
import json
import math
import os
import resource
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

# Peak extra memory of toho_ref.postprocess per (frame, joint), measured on this machine with
# torch 1.13 (320-360 bytes; two full slerps, quaternion candidates, the stacked matrices), with
# a margin.
POST_BYTES_PER_JOINT_FRAME = 400
F32 = 4
CONTENDED_SHARE = 0.1


def parse_list(text):
    try:
        values = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a comma-separated list of integers, got {text!r}")
    if not values or any(v <= 0 for v in values):
        raise argparse.ArgumentTypeError(f"expected positive integers, got {text!r}")
    return values


def parse_args(argv):
    p = argparse.ArgumentParser(description="PyTorch reference benchmark of the TOHO inbetweener")
    p.add_argument("--model", required=True, help="toho-weights file")
    p.add_argument("--batches", type=parse_list, default=[1, 64, 1024])
    p.add_argument("--frames", type=parse_list, default=[64, 512])
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--chunk", type=int, default=0,
                   help="sequences per chunk for synthesis/INR/output (0: all at once unless it would not fit)")
    p.add_argument("--memory-budget-gb", type=float, default=0.0,
                   help="memory the estimate may use (default 70%% of MemAvailable)")
    p.add_argument("--no-baddbmm", action="store_true", help="skip the baddbmm INR variant")
    a = p.parse_args(argv)
    if a.repeats < 1 or a.threads < 1 or a.chunk < 0:
        p.error("--repeats and --threads must be >= 1, --chunk >= 0")
    return a


# ----------------------------------------------------------------------------------------------
# machine and BLAS
# ----------------------------------------------------------------------------------------------

def meminfo():
    out = {}
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                key, value = line.split(":", 1)
                out[key] = int(value.split()[0]) * 1024
    except OSError:
        pass
    return out


def cpu_model():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return None


def loaded_libraries(words=("blas", "lapack", "mkl", "gomp", "iomp", "omp")):
    libs = []
    try:
        with open("/proc/self/maps") as f:
            for line in f:
                parts = line.split()
                if len(parts) >= 6 and parts[-1].startswith("/"):
                    name = os.path.basename(parts[-1]).lower()
                    if any(w in name for w in words) and parts[-1] not in libs:
                        libs.append(parts[-1])
    except OSError:
        pass
    return libs


def openblas_handle(libs):
    for path in libs:
        if "openblas" in os.path.basename(path).lower():
            try:
                lib = ctypes.CDLL(path)
                lib.openblas_get_num_threads  # noqa: B018 (raises AttributeError if absent)
                return lib
            except (OSError, AttributeError):
                continue
    return None


def blas_info(torch, threads):
    """What BLAS torch really calls: its build string, the libraries mapped after a matmul, and
    the Debian alternative behind libblas.so.3. Sets OpenBLAS's own thread count to `threads`
    (torch built with BLAS_INFO=generic does not)."""
    a = torch.randn(64, 64)
    torch.mm(a, a)  # make sure the BLAS is loaded
    config = torch.__config__.show()
    build = {}
    for key in ("BLAS_INFO", "LAPACK_INFO", "USE_MKLDNN", "USE_OPENMP"):
        i = config.find(key + "=")
        if i >= 0:
            build[key] = config[i + len(key) + 1:].split(",", 1)[0].strip()
    libs = loaded_libraries()
    alternative = None
    for link in ("/etc/alternatives/libblas.so.3-x86_64-linux-gnu", "/etc/alternatives/libblas.so.3"):
        if os.path.islink(link):
            alternative = os.path.realpath(link)
            break
    detail = {"torch_build": build, "loaded": libs, "libblas.so.3_alternative": alternative}
    short = f"torch BLAS_INFO={build.get('BLAS_INFO', '?')}"
    ob = openblas_handle(libs)
    if ob is not None:
        ob.openblas_get_config.restype = ctypes.c_char_p
        cfg = ob.openblas_get_config().decode(errors="replace")
        try:
            ob.openblas_set_num_threads(int(threads))
        except AttributeError:
            pass
        flavour = "pthread" if any("openblas-pthread" in p for p in libs) else \
            "openmp" if any("openblas-openmp" in p for p in libs) else \
            "serial" if any("openblas-serial" in p for p in libs) else "?"
        try:
            core = ob.openblas_get_corename
            core.restype = ctypes.c_char_p
            corename = core().decode(errors="replace")
        except AttributeError:
            corename = None
        detail["openblas"] = {"config": cfg, "flavour": flavour, "corename": corename,
                              "threads": int(ob.openblas_get_num_threads()),
                              "parallel": int(ob.openblas_get_parallel())}
        short += f"; libblas.so.3 -> OpenBLAS ({cfg.split(' ')[1] if ' ' in cfg else cfg}, {flavour}"
        short += f", {corename})" if corename else ")"
    elif any("mkl" in os.path.basename(p).lower() for p in libs):
        short += "; MKL"
    elif alternative:
        short += f"; libblas.so.3 -> {alternative}"
    return short, detail


# ----------------------------------------------------------------------------------------------
# inputs, phases, sizes
# ----------------------------------------------------------------------------------------------

def make_keyframes(M, torch, batch, joints, seed):
    """theta_1, theta_T [B, 6J] (6D rows of uniformly random rotations), t_1 in [-2, 2]^3 m,
    t_T = t_1 + [-2, 2]^3 m."""
    g = torch.Generator().manual_seed(seed)

    def poses():
        q = torch.randn(batch, joints, 4, generator=g)
        q = q / torch.linalg.norm(q, dim=-1, keepdim=True)
        return M.matrix_to_rot6d(M.quaternion_to_matrix(q)).reshape(batch, 6 * joints).contiguous()

    theta_1, theta_T = poses(), poses()
    t_1 = torch.rand(batch, 3, generator=g) * 4.0 - 2.0
    t_T = t_1 + torch.rand(batch, 3, generator=g) * 4.0 - 2.0
    return theta_1, theta_T, t_1, t_T


def inr_baddbmm(M, torch, weights, tau, frequencies):
    """The INR as a PyTorch user might write it with baddbmm (same maths as INR.evaluate)."""
    g = M.time_embedding(tau, frequencies)
    x = None
    last = len(weights) - 1
    for index, (W, b) in enumerate(weights):
        u = g if x is None else torch.cat([x, g], dim=-1)
        y = torch.baddbmm(b.unsqueeze(1), u, W.transpose(1, 2))
        if index == last:
            return y
        x = torch.relu_(y)
    raise AssertionError("unreachable")


class Sizes:
    def __init__(self, model):
        m, s = model.manifest, model.sizes
        ib = m["inbetween"]
        self.joints = m.joints
        self.blend_tau = m.blend_tau
        self.width, self.layers, self.rank = ib["width"], ib["layers"], ib["rank"]
        self.hyper_hidden, self.blocks = ib["hyper_hidden"], ib["hyper_res_blocks"]
        self.frequencies = ib["time_frequencies"]
        self.in_h, self.Pc, self.out_o = s.in_h, s.Pc, s.out_o
        self.inr_layers = s.inr_layers
        G = 1 + 2 * self.frequencies
        W = self.width
        # INR FLOPs per frame: 2 * sum out_l * in_l, in_1 = G, in_l = W + G, out layer out_o.
        ins = [G] + [W + G] * self.layers
        outs = [W] * self.layers + [self.out_o]
        assert [(o, i) for _, o, i in self.inr_layers] == list(zip(outs, ins)), self.inr_layers
        self.inr_flops_per_frame = 2 * sum(o * i for o, i in zip(outs, ins))
        Hh = self.hyper_hidden
        self.hyper_flops_per_sequence = 2 * (self.in_h * Hh + self.blocks * Hh * Hh + Hh * self.Pc)
        self.synth_floats_per_sequence = sum(o * i + o for o, i in zip(outs, ins))
        self.max_layer_floats = max(o * i for o, i in zip(outs, ins))
        self.G = G

    def manifest_json(self):
        return {"width": self.width, "layers": self.layers, "rank": self.rank,
                "hyper_hidden": self.hyper_hidden, "connector_size": self.Pc,
                "hyper_res_blocks": self.blocks, "time_frequencies": self.frequencies,
                "joints": self.joints, "inr_output_size": self.out_o, "hyper_input_size": self.in_h}

    def estimate_bytes(self, batch, frames, chunk):
        """Peak memory estimate for B = batch sequences, T frames, synthesis/INR/output in chunks
        of `chunk` sequences (results of all chunks kept)."""
        BT = chunk * frames
        hyper = batch * (self.in_h + 2 * self.hyper_hidden + self.Pc) * F32
        synth = chunk * (self.synth_floats_per_sequence + 3 * self.max_layer_floats) * F32
        # INR: gamma, u, the einsum output, the bias add and the ReLU of the widest layer, and y.
        inr_peak = BT * (self.G + 2 * (self.width + self.G) + 2 * max(self.width, self.out_o)) * F32
        y = BT * self.out_o * F32
        post = BT * self.joints * POST_BYTES_PER_JOINT_FRAME
        results = batch * frames * (9 * self.joints + 3) * F32
        return hyper + synth + y + max(inr_peak, post) + results


def system_cpu():
    """(busy, steal) CPU seconds of the whole machine from /proc/stat (busy: user, nice, system,
    irq, softirq), or None."""
    try:
        with open("/proc/stat") as f:
            fields = [int(v) for v in f.readline().split()[1:]]
        hz = os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError):
        return None
    fields += [0] * (8 - len(fields))
    return (fields[0] + fields[1] + fields[2] + fields[5] + fields[6]) / hz, fields[7] / hz


class Rusage:
    """This process's user/system time and minor faults, and the machine's busy and steal time
    (busy minus ours is what other processes took: contention on a shared machine)."""

    def __init__(self):
        r = resource.getrusage(resource.RUSAGE_SELF)
        self.user, self.sys, self.minflt = r.ru_utime, r.ru_stime, r.ru_minflt
        self.machine = system_cpu()

    def since(self, other):
        user, sys_, flt = self.user - other.user, self.sys - other.sys, self.minflt - other.minflt
        if self.machine is None or other.machine is None:
            others, steal = 0.0, 0.0
        else:
            others = max(0.0, self.machine[0] - other.machine[0] - user - sys_)
            steal = self.machine[1] - other.machine[1]
        return user, sys_, flt, others, steal


def run_pass(M, torch, model, keyframes, tau, chunk, sizes, variant):
    """One timed pass. Returns (phase seconds, (R, t) as lists of chunks, variant info)."""
    ib = model.inbetween
    theta_1, theta_T, t_1, t_T = keyframes
    batch = theta_1.shape[0]
    sec = {"hypernetwork": 0.0, "synthesis": 0.0, "inr": 0.0, "output": 0.0}
    v_sec, v_diff, excluded = 0.0, 0.0, 0.0
    Rs, ts = [], []
    clock = time.perf_counter
    start = clock()
    params = ib.connector_params(M.inbetween_input(theta_1, theta_T, t_1, t_T))
    t0 = clock()
    sec["hypernetwork"] = t0 - start
    for lo in range(0, batch, chunk):
        hi = min(batch, lo + chunk)
        whole = lo == 0 and hi == batch
        p = params if whole else params[lo:hi]
        tau_c = tau if whole else tau[lo:hi]
        t0 = clock()
        weights = ib.synthesize(p)
        t1 = clock()
        y = ib.inr.evaluate(weights, tau_c)
        t2 = clock()
        sec["synthesis"] += t1 - t0
        sec["inr"] += t2 - t1
        if variant:  # not part of "total"
            t3 = clock()
            y2 = inr_baddbmm(M, torch, weights, tau_c, sizes.frequencies)
            v_sec += clock() - t3
            v_diff = max(v_diff, float((y2 - y).abs().max()))
            del y2
            excluded += clock() - t3
        del weights
        k = (slice(lo, hi),) if not whole else (slice(None),)
        t4 = clock()
        R, t = M.postprocess(y, theta_1[k], theta_T[k], t_1[k], t_T[k], tau_c, sizes.joints, sizes.blend_tau)
        sec["output"] += clock() - t4
        del y
        Rs.append(R)
        ts.append(t)
    sec["total"] = clock() - start - excluded
    return sec, (Rs, ts), (v_sec, v_diff)


def bench_cell(M, torch, model, sizes, keyframes_all, batch, frames, args, budget):
    keyframes = tuple(k[:batch].contiguous() for k in keyframes_all)
    tau = torch.linspace(0.0, 1.0, frames).expand(batch, frames)
    chunk = args.chunk if args.chunk else batch
    chunk = min(chunk, batch)
    if not args.chunk:
        while chunk > 1 and sizes.estimate_bytes(batch, frames, chunk) > budget:
            chunk = (chunk + 1) // 2
    variant = not args.no_baddbmm
    best = None
    best_v = math.inf
    v_diff = 0.0
    cpu = [0.0, 0.0, 0, 0.0, 0.0]
    for rep in range(args.repeats + 1):  # rep 0 is the warm-up
        before = Rusage()
        sec, out, (v_sec, diff) = run_pass(M, torch, model, keyframes, tau, chunk, sizes, variant)
        used = Rusage().since(before)
        del out
        v_diff = max(v_diff, diff)
        if rep == 0:
            continue
        cpu = [c + u for c, u in zip(cpu, used)]
        best = dict(sec) if best is None else {k: min(best[k], sec[k]) for k in sec}
        best_v = min(best_v, v_sec)
    frames_total = batch * frames
    result = {
        "batch": batch, "frames": frames,
        "seconds": {k: best[k] for k in ("hypernetwork", "synthesis", "inr", "output", "total")},
        "frames_per_second": frames_total / best["total"],
        "inr_gflops": frames_total * sizes.inr_flops_per_frame / best["inr"] / 1e9,
        "hypernetwork_gflops": batch * sizes.hyper_flops_per_sequence / best["hypernetwork"] / 1e9,
        "chunked": chunk < batch,
        "chunk_sequences": chunk,
        "estimated_peak_gb": round(sizes.estimate_bytes(batch, frames, chunk) / 1e9, 3),
        "peak_rss_gb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024 / 1e9, 3),
        "cpu_per_pass": {"user_seconds": round(cpu[0] / args.repeats, 3),
                         "system_seconds": round(cpu[1] / args.repeats, 3),
                         "minor_page_faults": int(cpu[2] / args.repeats),
                         "other_processes_cpu_seconds": round(cpu[3] / args.repeats, 3),
                         "steal_seconds": round(cpu[4] / args.repeats, 3)},
    }
    # Share of the machine's busy CPU time that other processes took during the timed passes;
    # above CONTENDED_SHARE the timings are not those of an idle machine.
    busy = cpu[0] + cpu[1] + cpu[3]
    result["other_processes_share"] = round(cpu[3] / busy, 3) if busy > 0 else 0.0
    result["contended"] = result["other_processes_share"] > CONTENDED_SHARE
    if variant:
        result["inr_baddbmm"] = {"seconds": best_v,
                                 "gflops": frames_total * sizes.inr_flops_per_frame / best_v / 1e9,
                                 "max_abs_diff_vs_reference": v_diff}
    return result


def main(argv):
    args = parse_args(argv)
    wall_start = time.perf_counter()
    try:
        import torch
    except ImportError:
        print(json.dumps({"skipped": "python3-torch not installed"}))
        return 77
    try:
        import numpy  # noqa: F401
        from toho_ref import modules as M
    except ImportError as e:
        print(json.dumps({"skipped": f"cannot import the reference ({e}); needs python3-numpy"}))
        return 77

    loadavg = list(os.getloadavg()) if hasattr(os, "getloadavg") else None
    default_threads = torch.get_num_threads()
    torch.set_num_threads(args.threads)
    blas, blas_detail = blas_info(torch, args.threads)
    mem = meminfo()
    budget = args.memory_budget_gb * 1e9 if args.memory_budget_gb > 0 else \
        0.7 * mem.get("MemAvailable", mem.get("MemTotal", 8 << 30))

    with torch.no_grad():
        model = M.Model.load(args.model).float()
        sizes = Sizes(model)
        keyframes_all = make_keyframes(M, torch, max(args.batches), sizes.joints, args.seed)
        results = []
        for batch in args.batches:
            for frames in args.frames:
                t0 = time.perf_counter()
                r = bench_cell(M, torch, model, sizes, keyframes_all, batch, frames, args, budget)
                results.append(r)
                print(f"B={batch} T={frames}: total {r['seconds']['total']:.4f} s "
                      f"({r['frames_per_second']:.0f} frames/s, chunk {r['chunk_sequences']}), "
                      f"cell took {time.perf_counter() - t0:.1f} s", file=sys.stderr, flush=True)

    out = {
        "torch_version": torch.__version__,
        "threads": torch.get_num_threads(),
        "blas": blas,
        "model": sizes.manifest_json(),
        "results": results,
        "chunked": any(r["chunked"] for r in results),
        "contended": any(r["contended"] for r in results),
        "inr_flops_per_frame": sizes.inr_flops_per_frame,
        "hypernetwork_flops_per_sequence": sizes.hyper_flops_per_sequence,
        "repeats": args.repeats,
        "seed": args.seed,
        "dtype": "float32",
        "torch_default_threads": default_threads,
        "interop_threads": torch.get_num_interop_threads(),
        "blas_detail": blas_detail,
        "machine": {"cpu": cpu_model(), "cpu_count": os.cpu_count(), "loadavg_at_start": loadavg,
                    "mem_total_gb": round(mem.get("MemTotal", 0) / 1e9, 2),
                    "memory_budget_gb": round(budget / 1e9, 2)},
        "model_file": os.path.abspath(args.model),
        "wall_seconds": round(time.perf_counter() - wall_start, 2),
    }
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

"""The `pcd` command line: record, train, sweep, status, report.

Exit codes: 0 ok, 1 some trials failed, 2 bad input (config, paths, names), 130 interrupted (Ctrl-C),
143 terminated (SIGTERM).

Each command imports the project modules it runs in its own function, for start-up time: this module imports
in ~0.02 s, every command's modules in ~7 s (torch, Ray, ManiSkill, matplotlib), which `pcd --help` skips.
"""

from __future__ import annotations

import argparse
import errno
import logging
import os
import socket
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from workers.policies.lerobot import FAMILY as LEROBOT


class UsageError(ValueError):
    """Bad input found while running a command (a busy port, ...): exit 2 with this message."""


def _whole(low: int, high: float, expected: str, out_of_range: str):
    """An argparse type: an integer in [low, high] (argparse prints the message and exits 2)."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"{out_of_range}, got {value}")
        return value
    return parse


positive_int = _whole(1, float("inf"), "a whole number >= 1", "must be >= 1")
port = _whole(1, 65535, "a port number", "a port lies in 1-65535")


def _cmd_sweep(args) -> int:
    """Every config is loaded and checked before any trial runs; several run one after another in one Ray
    session (workers, envs and loaded policies carry over), and the exit status is the worst of them."""
    from orchestrator.config import load_config  # lazy: start-up time (a subcommand loads only what it uses)
    from orchestrator.sweep import INTERRUPTED, RaySession, dry_run, run_sweep, simulator_cap

    cfgs = [_overridden(load_config(path, scale=args.scale), args) for path in args.config]
    checked = [simulator_cap(cfg, args.oversubscribe) for cfg in cfgs]
    cfgs = [cfg for cfg, _ in checked]
    for line in dict.fromkeys(line for _, line in checked if line):
        print(line, file=sys.stderr if not args.dry_run else sys.stdout)
    if args.dry_run:
        print("\n\n".join(dry_run(cfg) for cfg in cfgs))
        return 0
    declared = [load_config(path) if args.scale else None for path in args.config]
    if len(cfgs) == 1:
        return run_sweep(cfgs[0], declared=declared[0], wait=args.wait)
    session, status = RaySession(cfgs), 0
    try:
        for cfg, full in zip(cfgs, declared, strict=True):
            status = max(status, run_sweep(cfg, declared=full, session=session, wait=args.wait))
            if status in INTERRUPTED.values():
                break
    finally:
        session.close()
    return status


def _overridden(cfg, args):
    if args.store:
        cfg = cfg.model_copy(update={"store": str(Path(args.store).resolve())})
    if args.no_wandb:
        cfg = cfg.model_copy(update={"tracking": cfg.tracking.model_copy(update={"wandb": "off"})})
    if args.simulators:
        cfg = cfg.model_copy(update={"resources": cfg.resources.model_copy(update={"simulators": args.simulators})})
    if args.max_steps:  # part of every trial's scene: these are other trials than the config's own
        cfg = cfg.model_copy(update={"max_steps": args.max_steps})
    return cfg


def _cmd_status(args) -> int:
    from orchestrator.sweep import status_report  # lazy: start-up time (a subcommand loads only what it uses)

    print(status_report(args.store))
    return 0


def _cmd_report(args) -> int:
    from orchestrator.report import write_report  # lazy: start-up time (a subcommand loads only what it uses)
    from orchestrator.store import ResultStore

    ResultStore(args.store, readonly=True).close()  # a store, before any output folder is made
    out = Path(args.out or Path(args.store).with_suffix(".report"))
    for folder, flag in ((out, "--out"), *(((Path(args.html), "--html"),) if args.html else ())):
        if folder.exists() and not folder.is_dir():
            raise UsageError(f"{flag} {folder} is a file, not a folder: name a folder to write the report into")
    written = write_report(args.store, out)
    finished = ResultStore(args.store, readonly=True)
    has_trials = bool(finished.counts().get("ok"))
    finished.close()
    what = "every study's table" if has_trials else "no table: the store holds no finished trial yet"
    print(f"wrote {len(written)} files to {out}/ (README.md has {what})")
    if args.html:
        from dashboards.app import export_static  # lazy: start-up time (a subcommand loads only what it uses)

        print(f"wrote the static dashboard to {export_static(args.store, args.html)}/index.html")
    return 0


def _cmd_saliency(args) -> int:
    from orchestrator.saliency import compute  # lazy: start-up time (a subcommand loads only what it uses)
    from workers.runtime import set_threads

    if not Path(args.store).is_file():
        raise FileNotFoundError(f"no results store at {args.store}")
    set_threads(args.threads)
    n = compute(args.store, args.limit)
    print(f"saliency for {n} episodes (<store>.artifacts/<trial>.saliency.*)")
    return 0


def _cmd_reliance(args) -> int:
    from orchestrator.reliance import run  # lazy: start-up time (a subcommand loads only what it uses)
    from workers.diagnostics.reliance import CARRY_STEP

    if args.carry_step != (CARRY_STEP,) or args.control != "none":
        print("note: --carry-step / --control are retired settings of the research record (experiments/"
              "cue_attempts): their cue weights do not predict closed-loop cue cost (docs/reliance.md)",
              file=sys.stderr)

    alphas = tuple(float(a) for a in args.alphas.split(",") if a.strip())
    n = run(args.config, args.scale, args.seeds, args.shift, alphas, args.seed_base, args.workers, args.threads,
            args.carry_step, args.control)
    print(f"{n} object-reliance results in the store (`pcd report` / `pcd dashboard` show them)")
    return 0


def _cmd_dashboard(args) -> int:
    from dashboards.app import serve  # lazy: start-up time (a subcommand loads only what it uses)

    if not Path(args.store).is_file():
        raise FileNotFoundError(f"no results store at {args.store}")
    _check_host(args.host, args.port)
    try:
        return serve(args.store, args.host, args.port)
    except OSError as err:
        raise _bind_error(err, args.host, args.port) from err


def _cmd_record(args) -> int:
    from workers.simulators.recorder import RecordConfig, record  # lazy: start-up time

    out = args.out or f".cache/demos/{args.task}" + ("" if args.shift == "train" else f"_{args.shift}")
    cfg = RecordConfig(task=args.task, out_dir=out, episodes=args.episodes, noise=args.noise, shift=args.shift)
    with ProcessPoolExecutor(args.workers) as pool:
        done = list(pool.map(record, [cfg] * args.workers, range(args.workers), [args.workers] * args.workers))
    recorded, failed = sum(d[0] for d in done), sum(d[1] for d in done)
    print(f"recorded {recorded} new demonstrations ({failed} expert failures skipped) in {out}")
    return 0


def _cmd_train(args) -> int:
    from workers.policies.train import TrainConfig, train  # lazy: start-up time (a subcommand loads only what it uses)

    out = args.out or f"checkpoints/{args.family}_pick_cube"
    cfg = TrainConfig(demos=args.demos, out=out, steps=args.steps, seed=args.seed, threads=args.threads,
                      batch_size=args.batch_size, cameras=tuple(args.cameras.split(",")), init=args.init,
                      encoder=args.encoder, prediction=args.prediction, vision_from=args.vision_from,
                      distill_steps=args.distill_steps,
                      **({"lr": args.lr} if args.lr is not None else {}))
    summary = train(args.family, cfg)
    print(f"wrote {out}: {summary['episodes']} episodes, {summary['frames']} frames, "
          f"final loss {summary['final_loss']:.3f}, {summary['train_seconds']:.0f}s")
    return 0


def _cmd_serve(args) -> int:
    from workers.policies import check_checkpoint, load_policy  # lazy: start-up time
    from workers.remote.server import PolicyServer
    from workers.runtime import set_threads

    family = check_checkpoint(args.checkpoint)  # CheckpointError (exit 2) names the file before anything loads
    _check_host(args.host, args.port)
    if family == LEROBOT:  # lerobot runs in its own venv: this process becomes that venv's server
        return _in_lerobot("workers.policies.lerobot.serve", args.checkpoint, "--host", args.host, "--port",
                           str(args.port), "--threads", str(args.threads),
                           *(f"--allow-origin={o}" for o in args.allow_origin), threads=args.threads)
    set_threads(args.threads)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s")
    server = PolicyServer(load_policy(family, args.checkpoint), args.host, args.port,
                          allowed_origins=tuple(args.allow_origin))
    print(f"serving {args.checkpoint} on ws://{args.host}:{args.port} (openpi protocol; Ctrl-C stops)", flush=True)
    try:
        server.run()
    except KeyboardInterrupt:
        return 130
    except OSError as err:
        raise _bind_error(err, args.host, args.port) from err
    return 0


def _check_host(host: str, port: int) -> None:
    """A --host this machine cannot resolve is bad input (exit 2), found before the policy loads."""
    try:
        socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
    except (socket.gaierror, UnicodeError) as err:
        raise UsageError(f"--host {host}: not an address this machine can listen on ({err})") from err


def _bind_error(err: OSError, host: str, port: int) -> Exception:
    """A port that is taken or not ours to use is bad input (exit 2); any other OSError stays what it is."""
    if err.errno in (errno.EADDRINUSE, errno.EACCES, errno.EADDRNOTAVAIL):
        return UsageError(f"cannot listen on {host}:{port}: {err.strerror}")
    return err


def _cmd_assets(args) -> int:
    """Exit 0 when every task asked about can run (on the stand-in stage where the scan is absent), else 1."""
    root = None
    if args.asset_dir:
        if not Path(args.asset_dir).is_dir():
            raise UsageError(f"--asset-dir {args.asset_dir}: no such folder")
        root = Path(args.asset_dir).resolve() / "data"  # what ManiSkill reads with MS_ASSET_DIR set to it
    from workers.simulators.tasks.simpler import check_lines  # lazy: start-up time

    lines, runnable = check_lines(args.task, root)
    print("\n".join(lines))
    return 0 if runnable else 1


def _cmd_render_shifts(args) -> int:
    from workers.simulators.render_shifts import render_shifts  # lazy: start-up time

    print(f"wrote {render_shifts(args.task, args.out, seed=args.seed)}")
    return 0


def _add_reliance(sub) -> None:
    from workers.diagnostics.reliance import CARRY_STEP, CONTROLS, parse_carry_step  # lazy: start-up time

    s = sub.add_parser("reliance", help="pre-study check: does each policy use the object, the cue, both? (resumable)")
    s.add_argument("config")
    s.add_argument("--scale", help="one of the config's scales (its tasks, policies and store)")
    s.add_argument("--seeds", type=positive_int, default=100, help="seeded probe scenes per task (default 100)")
    s.add_argument("--seed-base", type=int, default=0)
    s.add_argument("--shift", default="cue_broken", help="scene (default cue_broken: object and cue apart)")
    s.add_argument("--alphas", default="0.5,1.0", help="PCD alphas to probe, comma-separated")
    s.add_argument("--workers", type=positive_int, default=1, help="tasks diagnosed in parallel processes")
    s.add_argument("--threads", type=positive_int, default=1, help="torch threads per process")

    def carry_steps(text: str) -> tuple[int, ...]:  # argparse shows this message, not a generic one
        try:
            return parse_carry_step(text)
        except ValueError as e:
            raise argparse.ArgumentTypeError(str(e)) from None

    # Retired settings: added after the record's first results, and their cue weights do not predict
    # the closed-loop cue cost (scripts/reliance_validity.py). Kept, unlisted, to reproduce
    # experiments/cue_attempts; _cmd_reliance says so when they are used.
    s.add_argument("--carry-step", type=carry_steps, default=(CARRY_STEP,), help=argparse.SUPPRESS)
    s.add_argument("--control", choices=CONTROLS, default="none", help=argparse.SUPPRESS)
    s.set_defaults(func=_cmd_reliance)


def _add_train(sub) -> None:
    s = sub.add_parser("train", help="train a policy on recorded demonstrations")
    s.add_argument("--family", default="ar")
    s.add_argument("--demos", default=".cache/demos/pick_cube", help="demo folder(s), comma-separated: multi-task")
    s.add_argument("--out", help="default: checkpoints/<family>_pick_cube")
    s.add_argument("--steps", type=positive_int, default=4000)
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--threads", type=positive_int, default=2)
    s.add_argument("--batch-size", type=positive_int, default=64)
    s.add_argument("--cameras", default="base_camera",
                   help="views the policy sees, comma-separated (base_camera,hand_camera: multi-view)")
    s.add_argument("--init", help="fine-tune this checkpoint (same family; its config) instead of fresh weights")
    s.add_argument("--lr", type=float, help="peak learning rate of the one-cycle schedule (default 1e-3)")
    s.add_argument("--encoder", choices=("cnn", "vit"),
                   help="the diffusion family's image encoder: the spatial-softmax CNN (default) or a SigLIP ViT")
    s.add_argument("--prediction", choices=("epsilon", "sample"),
                   help="the diffusion family's denoiser target: the noise (default) or the clean action chunk; "
                        "with --init, the checkpoint's weights retrained toward it")
    s.add_argument("--vision-from", metavar="CHECKPOINT",
                   help="copy this checkpoint's image encoder (any family with the same encoder) and freeze it; "
                        "the rest trains from fresh weights. Into the flow family's SigLIP tower the checkpoint's "
                        "CNN is distilled first (--distill-steps), then frozen")
    s.add_argument("--distill-steps", type=positive_int, default=2000,
                   help="batches of distilling --vision-from's CNN into a SigLIP tower (default 2000)")
    s.set_defaults(func=_cmd_train)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="pcd", description="Evaluate robot policies with Policy Contrastive Decoding.")
    sub = p.add_subparsers(dest="command", required=True)

    _add_runs(sub)
    _add_reliance(sub)
    _add_record(sub)
    _add_train(sub)
    _add_serving(sub)
    return p


def _add_runs(sub) -> None:
    """Sweeps and what reads their stores."""
    s = sub.add_parser("sweep", help="run (or resume) sweep configs")
    s.add_argument("config", nargs="+", help="one or more sweep configs, run in order in one Ray session")
    s.add_argument("--dry-run", action="store_true", help="print the grid and a sample of trials; run nothing")
    s.add_argument("--store", help="override the config's SQLite store path")
    s.add_argument("--no-wandb", action="store_true", help="log nothing to Weights & Biases")
    s.add_argument("--scale", help="a study's named size, e.g. smoke (configs/studies/*.yaml: scales)")
    s.add_argument("--simulators", type=positive_int, help="override resources.simulators (trial ids do not change)")
    s.add_argument("--max-steps", type=positive_int,
                   help="cap every episode at N steps (a quick look; other trial ids, tables say so)")
    s.add_argument("--oversubscribe", action="store_true",
                   help="run resources.simulators workers even where this machine's cores or memory hold fewer")
    s.add_argument("--wait", action="store_true",
                   help="if another driver is writing the store, wait for it to finish (default: exit 2)")
    s.set_defaults(func=_cmd_sweep)

    s = sub.add_parser("status", help="progress and table of any store")
    s.add_argument("store")
    s.set_defaults(func=_cmd_status)

    s = sub.add_parser("report", help="per study: tables (Markdown, LaTeX, CSV) and plots (PNG, SVG)")
    s.add_argument("store")
    s.add_argument("--out", help="default: <store>.report/")
    s.add_argument("--html", metavar="DIR", help="also write a static copy of the dashboard to DIR (to share)")
    s.set_defaults(func=_cmd_report)

    s = sub.add_parser("saliency", help="saliency maps of the saved episodes (save_frames: true), resumable")
    s.add_argument("store")
    s.add_argument("--limit", type=positive_int, help="at most this many episodes this run")
    s.add_argument("--threads", type=positive_int, default=2)
    s.set_defaults(func=_cmd_saliency)

    s = sub.add_parser("dashboard", help="review a store in the browser (local web app, read-only)")
    s.add_argument("store")
    s.add_argument("--host", default="127.0.0.1", help="default: loopback only")
    s.add_argument("--port", type=port, default=8265 + 100)
    s.set_defaults(func=_cmd_dashboard)


def _add_record(sub) -> None:
    s = sub.add_parser("record", help="record scripted-expert demonstrations (resumable)")
    s.add_argument("--task", default="pick_cube")
    s.add_argument("--episodes", type=positive_int, default=400)
    s.add_argument("--out", help="default: .cache/demos/<task>[_<shift>]")
    s.add_argument("--shift", default="train", help="scene shift (tabletop tasks); demos come from 'train'")
    s.add_argument("--workers", type=positive_int, default=2)
    s.add_argument("--noise", type=float, default=0.1)
    s.set_defaults(func=_cmd_record)
    # workers.policies.lerobot.dataset in the LeRobot venv, given these arguments (it has its own --help)
    s = sub.add_parser("export-lerobot", add_help=False,
                       help="recorded demonstrations as a LeRobotDataset (lerobot's writer, in the LeRobot venv)")
    s.add_argument("rest", nargs=argparse.REMAINDER)
    s.set_defaults(func=lambda args: _in_lerobot("workers.policies.lerobot.dataset", *args.rest))


def _in_lerobot(module: str, *args: str, threads: int = 1) -> int:
    """This process becomes ``python -m module args`` in the LeRobot venv (lerobot pins another torch)."""
    from workers.policies.lerobot.host import exec_in_lerobot, lerobot_command  # lazy: start-up time

    exec_in_lerobot(*lerobot_command(module, *args, threads=threads))
    return 0


def _add_serving(sub) -> None:
    """A policy server, the simulator's assets and its scene pictures."""
    s = sub.add_parser("serve", help="serve a policy checkpoint with openpi's websocket protocol")
    s.add_argument("checkpoint")
    s.add_argument("--host", default="127.0.0.1", help="default: loopback only")
    s.add_argument("--port", type=port, default=8000)
    s.add_argument("--threads", type=positive_int, default=1)
    s.add_argument("--allow-origin", action="append", default=[], metavar="ORIGIN",
                   help="a web page origin (e.g. http://localhost:3000) that may connect; repeatable. Browser "
                        "pages are refused by default: any page can open a websocket to localhost")
    s.set_defaults(func=_cmd_serve)

    s = sub.add_parser("assets", help="which downloaded ManiSkill assets the SIMPLER Bridge tasks have")
    s.add_argument("action", choices=("check",))
    s.add_argument("--task", action="append", help="a task to check (repeatable; default: every asset task)")
    s.add_argument("--asset-dir", help="the asset folder (default: $MS_ASSET_DIR)")
    s.set_defaults(func=_cmd_assets)

    s = sub.add_parser("render-shifts", help="render one frame per scene shift (docs pictures)")
    s.add_argument("--task", default="put_on_plate")
    s.add_argument("--out", default="docs/shifts")
    s.add_argument("--seed", type=int, default=0)
    s.set_defaults(func=_cmd_render_shifts)


def main(argv: list[str] | None = None) -> int:
    from orchestrator.config import ConfigError  # lazy: start-up time (a subcommand loads only what it uses)
    from orchestrator.store import StoreBusyError, StoreError, StoreReplacedError
    from workers.policies.base import CheckpointError
    from workers.runtime import ensure_render_env

    args = build_parser().parse_args(argv)
    if args.command in ("sweep", "record", "render-shifts", "reliance") and not getattr(args, "dry_run", False):
        ensure_render_env()  # may re-exec once so the software Vulkan libraries are found
    try:
        return args.func(args)
    except BrokenPipeError:  # `pcd sweep --dry-run | head`: the reader left; no traceback for that
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except (ConfigError, CheckpointError, FileNotFoundError, KeyError, StoreBusyError, StoreError,
            StoreReplacedError, UsageError) as err:
        print(f"pcd {args.command}: {err.args[0] if err.args else err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())

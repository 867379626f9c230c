"""``lirl train``: train SAC, DDPG, PPO, LIRL or MB-I on a scenario, or resume a killed run.

Every flag defaults to None so the command knows what was typed: a new run
fills the rest from :class:`~lirl.runs.config.RunConfig` (and
:data:`NEW_RUN_DEFAULTS`), a resume from the saved run, and a typed flag that
would change what a saved run learns is refused by name (docs/runs.md).

LIRL's ablations (Table 3) are one flag each: ``--no-maer``, ``--no-lim``,
``--no-mspl``, ``--fixed-n N``. A flag that would mean nothing for the agent
asked for is refused (:func:`lirl_config`), not silently ignored.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from lirl.commands.world_options import add_world_options, uses_world_options, world_from_flags
from lirl.world.config import SCENARIO_NAMES

# Flag → the config paths it sets; --scenario/--map, --async-envs and --no-progress
# are built in _typed_settings.
FLAG_PATHS: dict[str, tuple[str, ...]] = {
    "--agent": ("agent",),
    "--steps": ("total_steps",),
    "--seed": ("seed",),
    "--envs": ("n_envs",),
    "--batch-size": ("sac.batch_size", "ddpg.batch_size"),
    "--update-every": ("update_every",),
    "--learning-starts": ("learning_starts",),
    "--checkpoint-every": ("checkpoint_every",),
    "--eval-every": ("eval_every",),
    "--eval-episodes": ("eval_episodes",),
    "--threads": ("torch_threads",),
    "--gradient-steps": ("gradient_steps",),
    "--device": ("device",),
    "--mirror": ("mirror",),
    "--compile": ("compile",),
    "--conv-channels": ("encoder.conv_channels",),
    "--max-seconds": ("max_seconds",),
    "--feature-dim": ("encoder.feature_dim",),
    "--init-from": ("init_from",),
    "--critic-warmup": ("critic_warmup",),
    "--mean-action-envs": ("mean_action_envs",),
    "--initial-alpha": ("sac.initial_alpha",),
}
ENV_FLAGS = "--scenario/--map/--preset/--config/--coverage/--set"
NEW_RUN_DEFAULTS: dict[str, Any] = {"eval_episodes": 1}  # one episode keeps evaluation cheap


def lirl_config(agent: str, no_maer: bool, no_lim: bool, no_mspl: bool, fixed_n: int | None) -> Any:
    """The LirlConfig the component flags ask for; ValueError (one line) when they conflict."""
    from dataclasses import replace

    from lirl.learners.lirl.config import LirlConfig
    from lirl.runs.config import LIRL_AGENTS

    given = [
        flag
        for flag, on in (
            ("--no-maer", no_maer),
            ("--no-lim", no_lim),
            ("--no-mspl", no_mspl),
            ("--fixed-n", fixed_n is not None),
        )
        if on
    ]
    if agent not in LIRL_AGENTS:
        if given:
            raise ValueError(f"{', '.join(given)} switch LIRL's parts; --agent {agent} has none")
        return LirlConfig()
    if agent == "mb-i":
        if given:
            raise ValueError(
                f"--agent mb-i is SAC with the imagination module only: {', '.join(given)} "
                "would change what it is"
            )
        return LirlConfig(maer=False, lim=True, mspl=False)
    if fixed_n is not None and no_mspl:
        raise ValueError("--fixed-n N fixes MSPL's n; it cannot go with --no-mspl")
    config = replace(LirlConfig(), maer=not no_maer, lim=not no_lim, mspl=not no_mspl)
    return replace(config, fixed_n=fixed_n)


def add_parser(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "train",
        help="train an RL agent (sac, ddpg, ppo, lirl, mb-i); checkpoints and TensorBoard in --out",
    )
    add_run_arguments(parser)
    parser.add_argument("--steps", type=int, help="total env steps (default 100000)")
    parser.add_argument("--out", type=Path, help="run directory (default runs/<agent>-<scenario>)")
    parser.add_argument(
        "--resume",
        type=Path,
        metavar="DIR",
        help="continue the run in DIR from its last good checkpoint, with its saved settings",
    )
    parser.add_argument(
        "--overwrite", action="store_true", help="replace the run --out holds, if any"
    )
    parser.add_argument(
        "--init-from",
        type=_weights_source,
        metavar="CKPT|RUN|pretrained:NAME",
        help="start a new run from these weights (fine-tuning): a checkpoint or run gives "
        "the whole agent, a shipped model its encoder and actor",
    )
    parser.add_argument(
        "--critic-warmup",
        type=int,
        metavar="STEPS",
        help="sac: env steps after --learning-starts in which only the critic heads learn and "
        "the policy (encoder, actor) and α stay, so a critic from another world learns this "
        "one first (default 0)",
    )
    parser.add_argument(
        "--mean-action-envs",
        type=int,
        metavar="K",
        help="off-policy agents: K of the --envs act with the policy's mean action, so the "
        "critic sees the deterministic policy's own states, such as its loops at a wall "
        "(default 0)",
    )
    parser.add_argument(
        "--initial-alpha",
        type=float,
        metavar="ALPHA",
        help="sac, lirl: the entropy temperature to start from (default 0.2); with "
        "--init-from pretrained:NAME, whose model holds no α, give the one it trained to",
    )
    parser.add_argument(
        "--max-seconds",
        type=float,
        help="stop this call after S seconds of training and checkpoint (--resume goes on)",
    )
    parser.add_argument("--checkpoint-every", type=int, help="default 5000")
    parser.add_argument("--eval-every", type=int, help="default 10000")
    parser.add_argument("--eval-episodes", type=int, help="default 1")
    parser.add_argument("--no-progress", action="store_true", default=None)
    parser.set_defaults(func=run)


def add_run_arguments(parser: argparse.ArgumentParser) -> None:
    """The settings of a run that ``lirl train`` and ``lirl bench train`` share.

    Every one defaults to None, so the command knows what was typed."""
    from lirl.runs.config import AGENT_NAMES

    parser.add_argument("--agent", choices=AGENT_NAMES, help="default sac")
    for flag, part in (("--no-maer", "uniform replay, no memory"),
                       ("--no-lim", "no world model, no imagination"),
                       ("--no-mspl", "one-step targets")):  # fmt: skip
        parser.add_argument(flag, action="store_true", default=None, help=f"lirl: {part}")
    parser.add_argument("--fixed-n", type=int, metavar="N", help="lirl: MSPL with n fixed to N")
    parser.add_argument(
        "--scenario",
        help="office (default), warehouse, outdoor, or any Gymnasium id (e.g. Pendulum-v1)",
    )
    parser.add_argument("--seed", type=int, help="default 0")
    parser.add_argument("--envs", type=int, help="lock-stepped environments (default 2)")
    parser.add_argument(
        "--async-envs", action="store_true", default=None, help="one process per env"
    )
    parser.add_argument("--batch-size", type=int, help="SAC/DDPG batch size")
    parser.add_argument("--update-every", type=int, help="env steps between update rounds")
    parser.add_argument("--gradient-steps", type=int, help="updates per round")
    parser.add_argument("--learning-starts", type=int, help="random-action steps before learning")
    parser.add_argument("--threads", type=int, help="torch threads (default 1)")
    parser.add_argument(
        "--device",
        choices=("auto", "cpu", "cuda"),
        help="where networks and updates run (default auto: CUDA when present)",
    )
    parser.add_argument(
        "--mirror",
        action="store_true",
        default=None,
        help="mirror half of each batch left–right (symmetry)",
    )
    parser.add_argument(
        "--compile",
        action="store_true",
        default=None,
        help="torch.compile the update (slow first update)",
    )
    parser.add_argument("--conv-channels", type=int, help="encoder channels (default 24)")
    parser.add_argument("--feature-dim", type=int, help="encoder features (default 256)")
    parser.add_argument("--map", type=Path, help="PNG or .npy map file (instead of --scenario)")
    parser.add_argument("--meters-per-pixel", type=float, help="resolution of the --map file")
    add_world_options(parser)
    parser.add_argument(
        "--curriculum",
        metavar="default|FILE",
        help="train on a growing world distribution: 'default' (rooms, then the target's "
        "random variants with the goal rising 0.90 -> 0.99) or a TOML/JSON curriculum file",
    )
    parser.add_argument(
        "--curriculum-maps",
        type=Path,
        metavar="DIR",
        help="with --curriculum default: add the train_*.png maps of DIR (rl-cpp) as a stage",
    )
    parser.add_argument(
        "--prior-data",
        metavar="PLANNER",
        help="record this planner's episodes (spiral-stc, ba-star, frontier) and mix them "
        "into every SAC/DDPG batch (RLPD); LayerNorm critics come with it",
    )
    parser.add_argument("--prior-episodes", type=int, help="planner episodes (default 10)")
    parser.add_argument(
        "--prior-share", type=float, help="share of each batch from the planner (default 0.5)"
    )
    parser.add_argument(
        "--dagger",
        metavar="PLANNER",
        help="warm-start the SAC actor by DAgger with this planner as oracle before SAC",
    )
    parser.add_argument("--dagger-iterations", type=int, help="default 8")
    parser.add_argument("--dagger-episodes", type=int, help="episodes per iteration (default 2)")
    parser.add_argument("--dagger-updates", type=int, help="updates per iteration (default 500)")
    parser.add_argument("--dagger-max-steps", type=int, help="cap on one DAgger episode's steps")


def _weights_source(text: str) -> str:
    """A checkpoint or run path made absolute (the run finds it from any directory),
    or a ``pretrained:NAME`` as typed."""
    from lirl.runs.pretrained import PREFIX

    return text if text.startswith(PREFIX) else str(Path(text).resolve())


def _environment(
    args: argparse.Namespace, default_scenario: str | None
) -> tuple[str, dict[str, Any]] | None:
    """(env id, env kwargs) of --scenario / --map and the world options; None when none was
    typed and there is no ``default_scenario`` (a resume keeps its saved world)."""
    typed = args.map is not None or args.scenario is not None or uses_world_options(args)
    scenario = args.scenario or default_scenario
    if not typed and scenario is None:
        return None
    if args.map is not None or scenario in SCENARIO_NAMES:
        # The whole effective world goes into the run's config.json and checkpoints.
        return "lirl/Coverage-v0", {"config": world_from_flags(args, scenario).to_dict()}
    if uses_world_options(args) or args.meters_per_pixel is not None:
        raise ValueError(
            f"--preset, --config, --coverage, --set and --meters-per-pixel set lirl's coverage "
            f"worlds, not {scenario!r}"
        )
    return str(scenario), {}


def _typed_settings(
    args: argparse.Namespace, default_scenario: str | None = None
) -> dict[str, Any]:
    """Config path → value for every flag typed on the command line."""
    typed: dict[str, Any] = {}
    for flag, paths in FLAG_PATHS.items():
        # lirl bench train shares the run arguments but has no --steps, --eval-every, ...
        value = getattr(args, flag.removeprefix("--").replace("-", "_"), None)
        if value is not None:
            typed.update(dict.fromkeys(paths, value))
    environment = _environment(args, default_scenario)
    if environment is not None:
        typed["env_id"], typed["env_kwargs"] = environment
    if args.async_envs:
        typed["vectorization"] = "async"
    if getattr(args, "no_progress", None):
        typed["progress"] = False
    return typed


def _flag_of(path: str) -> str:
    """The flag that sets a config path, for messages."""
    for flag, paths in FLAG_PATHS.items():
        if path in paths:
            return flag
    names = {
        "env_id": ENV_FLAGS,
        "env_kwargs": ENV_FLAGS,
        "vectorization": "--async-envs",
        "progress": "--no-progress",
        "lirl.maer": "--no-maer",
        "lirl.lim": "--no-lim",
        "lirl.mspl": "--no-mspl",
        "lirl.fixed_n": "--fixed-n",
    }
    return names.get(path, path)


def build_config(args: argparse.Namespace) -> Any:
    """The config of a new run: defaults, then every typed flag."""
    from lirl.runs.config import RunConfig, with_changes

    typed = _typed_settings(args, default_scenario="office")
    # The agent and its LIRL parts in one change: an mb-i config with all parts on is invalid.
    typed.update(_part_settings(args, typed.get("agent", RunConfig().agent)))
    config = with_changes(RunConfig(), {**NEW_RUN_DEFAULTS, **typed})
    config = with_changes(config, _lever_settings(args, config))
    _check_initial_alpha(args, config)
    if config.init_from is not None and args.prior_data is None:
        from lirl.runs.initial_weights import source_settings

        # The networks' settings come with their weights (--prior-data sets its own).
        config = with_changes(config, source_settings(config.init_from))
    return config


def _check_initial_alpha(args: argparse.Namespace, config: Any) -> None:
    """``--initial-alpha`` only where it takes effect: a SAC agent whose α starts fresh."""
    from lirl.runs.config import LIRL_AGENTS
    from lirl.runs.pretrained import PREFIX

    if getattr(args, "initial_alpha", None) is None:  # lirl bench train has no such flag
        return
    if config.agent not in ("sac", *LIRL_AGENTS):
        raise ValueError(
            f"--initial-alpha sets SAC's entropy temperature; --agent {config.agent} has none"
        )
    if config.init_from is not None and not config.init_from.startswith(PREFIX):
        raise ValueError(
            f"--initial-alpha: --init-from {config.init_from} brings its own α with the whole "
            "agent; --initial-alpha goes with a fresh run or --init-from pretrained:NAME"
        )


def _part_settings(args: argparse.Namespace, agent: str) -> dict[str, Any]:
    """``lirl``: the LirlConfig of the component flags, where the agent has LIRL's parts."""
    parts = (args.no_maer, args.no_lim, args.no_mspl, args.fixed_n)
    if agent != "mb-i" and all(v is None for v in parts):
        return {}
    flags = (bool(args.no_maer), bool(args.no_lim), bool(args.no_mspl))
    return {"lirl": lirl_config(agent, *flags, args.fixed_n)}


def _lever_settings(args: argparse.Namespace, config: Any) -> dict[str, Any]:
    """Curriculum, prior data and DAgger warm start (docs/training.md), as config paths."""
    from lirl.runs.config import DaggerConfig, PriorDataConfig

    typed: dict[str, Any] = {}
    if args.curriculum is not None:
        typed["curriculum"] = load_curriculum(config, args)
    elif args.curriculum_maps is not None:
        raise ValueError("--curriculum-maps needs --curriculum default")
    prior = {"episodes": args.prior_episodes, "share": args.prior_share}
    if args.prior_data is not None:
        given = {k: v for k, v in prior.items() if v is not None}
        typed["prior_data"] = PriorDataConfig(planner=args.prior_data, **given)
        typed["sac.critic_layer_norm"] = True
    elif any(v is not None for v in prior.values()):
        raise ValueError("--prior-episodes and --prior-share need --prior-data PLANNER")
    dagger = {
        "iterations": args.dagger_iterations,
        "episodes_per_iteration": args.dagger_episodes,
        "updates_per_iteration": args.dagger_updates,
        "max_episode_steps": args.dagger_max_steps,
    }
    if args.dagger is not None:
        given = {k: v for k, v in dagger.items() if v is not None}
        typed["warm_start"] = DaggerConfig(expert=args.dagger, **given)
    elif any(v is not None for v in dagger.values()):
        raise ValueError("the --dagger-* settings need --dagger PLANNER")
    return typed


def _resume_config(args: argparse.Namespace) -> Any:
    """The saved run's config with the typed flags on top (the resume checks them)."""
    from lirl.runs.config import with_changes
    from lirl.runs.run_dir import saved_config

    if args.overwrite:
        raise ValueError("--resume continues a run and --overwrite replaces it: pick one")
    if args.out is not None and args.out.resolve() != args.resume.resolve():
        raise ValueError(f"--out {args.out} and --resume {args.resume} name different runs")
    # A wall-clock limit belongs to the call that gave it, not to every later resume.
    saved = with_changes(saved_config(args.resume), {"max_seconds": None})
    config = with_changes(saved, _typed_settings(args))
    config = with_changes(config, _part_settings(args, config.agent))
    return with_changes(config, _lever_settings(args, config))


def run(args: argparse.Namespace) -> int:
    from lirl.learners.divergence import DivergenceError
    from lirl.runs.errors import CheckpointError, ResumeConflictError
    from lirl.runs.run_state import Run
    from lirl.runs.training_loop import train

    resume = args.resume is not None
    config = _resume_config(args) if resume else build_config(args)
    out = args.resume or args.out or Path("runs") / f"{config.agent}-{args.scenario or 'office'}"
    built: list[Run] = []

    def started(run: Run) -> None:
        built.append(run)
        if run.changes:
            print(f"resuming {run.last_checkpoint} with {_changes(run.changes)}", file=sys.stderr)

    try:
        result = train(config, out, resume=resume, overwrite=args.overwrite, on_built=started)
    except ResumeConflictError as error:
        raise ValueError(f"--resume {out}: {_conflicts(error.conflicts)}") from error
    except (DivergenceError, CheckpointError) as error:
        if not built:  # the input was refused before training began
            raise
        print(f"lirl train: {error}", file=sys.stderr)  # the run failed, not its input
        return 1
    except OSError as error:  # a log write on a full disk; the checkpoints are untouched
        if not built:
            raise
        print(f"lirl train: could not write to {out}: {error.strerror or error}", file=sys.stderr)
        return 1
    print(
        f"trained {result.config.agent} to step {result.state.step} on {result.device}; "
        f"checkpoint {result.last_checkpoint}"
    )
    return 0


def _changes(changes: dict[str, tuple[Any, Any]]) -> str:
    return ", ".join(
        dict.fromkeys(f"{_flag_of(k)} {s!r} -> {w!r}" for k, (s, w) in changes.items())
    )


def _conflicts(conflicts: dict[str, tuple[Any, Any]]) -> str:
    named = ", ".join(
        dict.fromkeys(
            f"{_flag_of(k)} (saved {s!r}, given {w!r})" for k, (s, w) in conflicts.items()
        )
    )
    from lirl.runs.run_dir import RESUMABLE

    allowed = sorted({_flag_of(p) for p in RESUMABLE} - set(RESUMABLE))
    return f"cannot change {named}; a resume may change only {', '.join(allowed)}"


def load_curriculum(config: Any, args: argparse.Namespace) -> Any:
    """The default curriculum for the run's world, or one read from a TOML or JSON file."""
    import json
    import tomllib

    from lirl.runs.factory import run_world
    from lirl.world.curriculum import CurriculumConfig, default_curriculum

    if args.curriculum == "default":
        return default_curriculum(run_world(config), args.curriculum_maps)
    path = Path(args.curriculum)
    if not path.is_file():
        raise ValueError(f"--curriculum: {str(path)!r} is neither 'default' nor a file")
    text = path.read_text()
    try:
        data = tomllib.loads(text) if path.suffix == ".toml" else json.loads(text)
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as error:
        raise ValueError(f"--curriculum {str(path)!r}: {error}") from None
    # Map paths are relative to the file, so a curriculum travels with its maps; the
    # run saves them absolute, so its config finds them from any working directory.
    for stage in data.get("stages", ()):
        if isinstance(stage, dict) and isinstance(stage.get("maps"), list):
            stage["maps"] = [str((path.parent / str(m)).resolve()) for m in stage["maps"]]
    return CurriculumConfig.from_dict(data)

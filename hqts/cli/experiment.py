"""``hqts experiment``: the paper's §V experiments, each writing CSV, Markdown, PNG, run.json.

Examples::

    hqts experiment tsptw --out results/tsptw --max-stops 13 --orders 3 --time-limit 5
    hqts experiment cvrptw --out results/cvrptw --time-limit 60 --seeds 1,2,3 \\
        --routers classical,cqm --jobs 2
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from hqts.base.errors import InputError
from hqts.cli.bench import (
    add_sweep_options,
    parse_list,
    parse_seeds,
    positive_float,
    positive_int,
    print_records,
    sweep_progress,
)

#: The Solomon set, relative to the repository (where the tests also look for it).
DEFAULT_INSTANCE_DIR = Path("../shared/instances/solomon")


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "experiment",
        help="run one of the paper's experiments (tsptw, cvrptw)",
        description="Reproduce the experiments of the paper's section V.",
    )
    sub = p.add_subparsers(dest="experiment", metavar="EXPERIMENT", required=True)

    t = sub.add_parser(
        "tsptw",
        help="§V-B: single routes from best-known solutions (Tables II-VI, Fig. 3)",
        description=(
            "Route test routes cut from the best-known solutions of C207, C104, C102 and C202 "
            "with every router available here, from several starting orders. Resumable."
        ),
    )
    t.add_argument("--out", type=Path, required=True, help="output folder")
    t.add_argument("--instance-dir", type=Path, default=DEFAULT_INSTANCE_DIR)
    t.add_argument("--instances", default="C207,C104,C102,C202", help="default C207,C104,C102,C202")
    t.add_argument(
        "--sizes",
        default="2,4,6,8,9,10,13,35",
        help="route sizes (whole-route sizes up to --max-stops are added); default the paper's",
    )
    t.add_argument("--max-stops", type=positive_int, default=35, help="largest route (default 35)")
    t.add_argument(
        "--orders",
        type=positive_int,
        default=5,
        help="starting orders per route: its own and ORDERS-1 shuffles (default 5)",
    )
    t.add_argument(
        "--time-limit",
        type=positive_float,
        default=10.0,
        metavar="T",
        help="seconds per router call (default 10)",
    )
    t.add_argument(
        "--repeats",
        type=int,
        default=3,
        help="solves of the same input for the determinism table, 0 for none (default 3)",
    )
    t.add_argument(
        "--routers",
        help="router configurations router[:formulation[:sampler]], comma-separated "
        "(default: every one of hqts.routing.registry that runs locally)",
    )
    t.add_argument(
        "--cloud",
        action="store_true",
        help="with the default routers: add Leap (CQM and NL) and the QPU",
    )
    t.add_argument("--seed", type=int, default=0, help="seed of the shuffles and samplers")
    t.add_argument("--quiet", action="store_true", help="no progress bar")
    t.set_defaults(func=run_tsptw_cmd)

    c = sub.add_parser(
        "cvrptw",
        help="§V-C: HQTS vs OR-Tools and PyVRP on R101-R103, RC101-RC103 (Table VII, Figs. 4-5)",
        description=(
            "Run HQTS with each router, OR-Tools and PyVRP on the paper's six instances with "
            "the same time limit and seeds (through the bench harness: resumable CSV)."
        ),
    )
    c.add_argument("--out", type=Path, required=True, help="output folder")
    c.add_argument("--instance-dir", type=Path, default=DEFAULT_INSTANCE_DIR)
    c.add_argument("--instances", default="R101,R102,R103,RC101,RC102,RC103")
    c.add_argument(
        "--routers",
        default="classical,cqm",
        help="HQTS routers, name[:formulation[:sampler]], comma-separated (default classical,cqm)",
    )
    c.add_argument("--solvers", default="hqts,ortools,pyvrp", help="default hqts,ortools,pyvrp")
    add_sweep_options(c)
    c.set_defaults(func=run_cvrptw_cmd)


def _instance_dir(path: Path) -> Path:
    if not path.is_dir():
        raise InputError("instance directory not found (use --instance-dir)", path)
    return path


def run_tsptw_cmd(args: argparse.Namespace) -> int:
    from hqts.experiments.runinfo import write_run_info
    from hqts.experiments.tsptw import TSPTWConfig, config_dict, run_tsptw
    from hqts.routing.registry import RouterSpec

    try:
        sizes = tuple(int(s) for s in parse_list(args.sizes, "--sizes"))
    except ValueError:
        raise InputError(f"not a list of integers: {args.sizes!r}", field="--sizes") from None
    configs = None
    if args.routers:
        try:
            configs = tuple(RouterSpec.parse(r) for r in parse_list(args.routers, "--routers"))
        except InputError as exc:
            raise InputError(exc.message, field="--routers") from None
        if any(c.needs_cloud for c in configs):
            from hqts.cqm.samplers.cloud import require_token

            require_token()  # the cloud needs a token: fail now, not in every row
    if args.repeats < 0:
        raise InputError("must be >= 0", field="--repeats")
    config = TSPTWConfig(
        instance_dir=_instance_dir(args.instance_dir),
        instances=tuple(parse_list(args.instances, "--instances")),
        sizes=sizes,
        max_stops=args.max_stops,
        orders=args.orders,
        time_limit_s=args.time_limit,
        repeats=args.repeats,
        seed=args.seed,
        configs=configs,
        cloud=args.cloud,
    )
    write_run_info(args.out, extra={"experiment": "tsptw", **config_dict(config)})
    bar = None
    if not args.quiet and sys.stderr.isatty():
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
        )

        bar = Progress(
            TextColumn("[bold]tsptw"), BarColumn(), MofNCompleteColumn(),
            TextColumn("{task.description}"), TimeElapsedColumn(),
            console=Console(stderr=True),
        )  # fmt: skip
    if bar is None:
        outputs = run_tsptw(config, args.out)
    else:
        with bar:
            task = bar.add_task("", total=None)

            def progress(done: int, total: int, what: str) -> None:
                bar.update(task, completed=done, total=total, description=what)

            outputs = run_tsptw(config, args.out, progress)
    for label, why in outputs.unavailable:
        print(f"router {label} skipped: {why}", file=sys.stderr)
    print(f"wrote {outputs.results_csv}")
    print(f"wrote {outputs.tables_md}, {outputs.tables_csv}, {outputs.determinism_csv}")
    print(f"wrote {outputs.figure}, {outputs.violations_csv}, {outputs.routes_csv}")
    if outputs.nl_csv is not None:
        print(f"wrote {outputs.nl_csv} (NL model, local validation)")
    return 0


def run_cvrptw_cmd(args: argparse.Namespace) -> int:
    from hqts.experiments.cvrptw import CVRPTWConfig, run_cvrptw
    from hqts.experiments.runinfo import write_run_info
    from hqts.experiments.runs import check_router, check_solvers

    solvers = tuple(parse_list(args.solvers, "--solvers"))
    routers = tuple(parse_list(args.routers, "--routers"))
    for r in routers:
        check_router(r)
    check_solvers(solvers)
    instance_dir = _instance_dir(args.instance_dir)
    instances = tuple(parse_list(args.instances, "--instances"))
    for name in instances:
        if not (instance_dir / f"{name}.vrp").exists():
            raise InputError(f"instance {name}.vrp not found", instance_dir)
    config = CVRPTWConfig(
        instance_dir=instance_dir,
        instances=instances,
        seeds=tuple(parse_seeds(args.seeds)),
        time_limit_s=args.time_limit,
        routers=routers,
        solvers=solvers,
    )
    write_run_info(
        args.out,
        extra={
            "experiment": "cvrptw",
            **config.to_dict(),
            "jobs": args.jobs,
            "scheduler": args.scheduler,
        },
    )
    with sweep_progress(args.quiet, "cvrptw") as progress:
        outputs = run_cvrptw(
            config,
            args.out,
            jobs=args.jobs,
            scheduler=args.scheduler,
            progress=progress,
            retry_errors=args.retry_errors,
            timeout_s=args.timeout,
        )
    print_records(
        [
            {
                ("Problem" if k == "Problem" else k.removesuffix(" gap %")): v
                for k, v in r.items()
                if k == "Problem" or k.endswith("gap %")
            }
            for r in outputs.table
        ],
        f"Table VII: mean gap to BKS (%); distances in {outputs.table_md}",
    )
    print(f"wrote {outputs.results_csv}, {outputs.table_csv}, {outputs.table_md}")
    print(f"wrote {outputs.gaps_png}, {outputs.routes_png}, {Path(args.out) / 'run.json'}")
    return 0

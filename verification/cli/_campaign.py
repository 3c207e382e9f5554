"""``campaign``: the matrix of checks on Dask, from the options and a TOML file."""

from __future__ import annotations

import argparse
import os
from pathlib import Path
from typing import Any

from verification.cli._options import (
    _horizon,
    _non_negative_int,
    _positive_int,
    _UsageError,
    _writable,
)
from verification.files import FolderBusy, exclusive


def _campaign(args: argparse.Namespace) -> int:
    from verification import campaign

    settings: dict[str, Any] = {}
    if args.config is not None:
        try:
            settings = campaign.load_config(args.config)
        except campaign.CampaignError as error:
            raise _UsageError(str(error)) from error
    given = {
        "designs": args.designs,
        "laws": args.laws,
        "scenarios": args.scenarios,
        "properties": ",".join(args.properties) if args.properties else None,
        "seeds": args.seeds,
        "examples": args.examples,
        "iid": args.iid,
        "horizon": args.horizon,
    }
    settings.update({k: v for k, v in given.items() if v is not None})
    workers = args.workers or settings.pop("workers", None) or os.cpu_count() or 1
    settings.pop("workers", None)
    try:
        cells = campaign.matrix(settings)
    except campaign.CampaignError as error:
        raise _UsageError(str(error)) from error
    if not isinstance(workers, int) or isinstance(workers, bool) or workers < 1:
        raise _UsageError(f"workers must be a positive integer, got {workers!r}")
    security = None
    if args.tls_ca_file or args.tls_cert or args.tls_key:
        if not (args.tls_ca_file and args.tls_cert and args.tls_key):
            raise _UsageError("--tls-ca-file, --tls-cert and --tls-key go together")
        from distributed import Security

        security = Security(  # type: ignore[no-untyped-call]
            tls_ca_file=str(args.tls_ca_file),
            tls_client_cert=str(args.tls_cert),
            tls_client_key=str(args.tls_key),
            require_encryption=True,
        )
    out = _writable(Path(args.out))
    try:
        with exclusive(out):
            return campaign.run_and_show(cells, out, args.scheduler, workers, security, args.force)
    except FolderBusy as error:
        raise _UsageError(str(error)) from error


def _campaign_arguments(campaign: argparse.ArgumentParser) -> None:
    campaign.add_argument("--out", type=Path, required=True, help="folder of the campaign")
    campaign.add_argument("--config", type=Path, help="a TOML file with any of the keys below")
    campaign.add_argument("--designs", help="comma-separated designs; default tv-asymmetric-blf")
    campaign.add_argument("--laws", help="comma-separated laws; default paper,sign-corrected")
    campaign.add_argument("--scenarios", help="comma-separated; default both paper scenarios")
    campaign.add_argument(
        "--properties", action="append", metavar="NAMES", help="comma-separated; default all"
    )
    campaign.add_argument("--seeds", type=_positive_int, help="seeds 1..N; default 1")
    campaign.add_argument(
        "--examples", type=_positive_int, help="examples per property's search; default 200"
    )
    campaign.add_argument(
        "--iid", type=_non_negative_int, metavar="N", help="i.i.d. draws per cell; default 0"
    )
    campaign.add_argument(
        "--horizon", type=_horizon, help="simulated time per example in s; default 30"
    )
    campaign.add_argument(
        "--workers", type=_positive_int, help="local workers; default: the number of cores"
    )
    campaign.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="connect to a running Dask scheduler (tcp:// or tls://) instead of a local cluster",
    )
    campaign.add_argument("--tls-ca-file", type=Path, help="TLS: CA certificate (with tls://)")
    campaign.add_argument("--tls-cert", type=Path, help="TLS: this client's certificate")
    campaign.add_argument("--tls-key", type=Path, help="TLS: this client's private key")
    campaign.add_argument("--force", action="store_true", help="redo finished cells too")

"""The ``railviz app`` subcommand (registered by :mod:`railviz.cli`)."""

from __future__ import annotations

import os

from railviz._argtypes import integer

__all__ = ["register"]


def _cmd_app(args) -> int:
    from railviz.app.server import serve

    if args.study_root is not None and not os.path.isdir(args.study_root):
        raise ValueError(f"--study-root must be an existing folder, got {args.study_root!r}")
    return serve(port=args.port, address=args.address, show=args.show, workers=args.workers,
                 study_root=args.study_root, allow_websocket_origin=args.allow_websocket_origin or ())


def register(sub) -> None:
    """Add the ``app`` subcommand to the ``railviz`` parser.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The subparsers of the ``railviz`` parser (``parser.add_subparsers()``).
    """
    app = sub.add_parser("app", help="serve the dashboard in the browser (this machine only by default)")
    app.add_argument("--port", type=integer(1, 65535), default=5006, help="TCP port (default: 5006)")
    app.add_argument("--address", default="127.0.0.1",
                     help="address to listen on (default: 127.0.0.1: this machine only; 0.0.0.0 for every "
                          "interface)")
    app.add_argument("--show", action="store_true", help="open the page in the browser")
    app.add_argument("--workers", type=integer(1, 64), default=min(2, os.cpu_count() or 1),
                     help="worker processes that run the simulations (default: 2, or 1 on one core)")
    app.add_argument("--study-root", default=None,
                     help="folder whose studies the sensitivity tab may open (default: ./studies)")
    app.add_argument("--allow-websocket-origin", action="append", metavar="HOST:PORT",
                     help="a further origin allowed to connect (needed with --address other than 127.0.0.1)")
    app.set_defaults(func=_cmd_app)

"""``glovla serve``: any policy over openpi's websocket protocol (127.0.0.1 unless told otherwise)."""

from __future__ import annotations

from glovla.cli.flags import add_config_flags, config_from_args


def cmd_serve(args) -> int:
    from glovla.policies.server import ServeConfig, run_server

    return run_server(config_from_args(ServeConfig, args))


def register(sub) -> None:
    from glovla.policies.factory import spec_help
    from glovla.policies.server import ServeConfig

    sv = sub.add_parser("serve", help="serve a policy over openpi's websocket protocol (127.0.0.1 by default)")
    add_config_flags(sv, ServeConfig, required=("policy",),
                     help={"policy": f"policy spec: zero | {spec_help(servable_only=True)}"})
    sv.set_defaults(fn=cmd_serve)

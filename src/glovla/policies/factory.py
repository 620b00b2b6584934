"""Policy specs: the strings every ``--policy`` takes, turned into policy objects.

=====================  ==================================================================
spec                   policy
=====================  ==================================================================
``ckpt:PATH``          our small VLA from a checkpoint directory (``vla:PATH`` is the same)
``openpi://HOST:PORT`` an openpi websocket policy server (``glovla serve`` speaks it too)
``gr00t://HOST:PORT``  a GR00T policy server (ZeroMQ request/reply)
``lerobot:PATH``       a LeRobot ``pretrained_model`` directory, in process (extra ``lerobot``)
``oracle``             privileged scripted local policies (GloVLA only; an upper bound)
``expert``             the privileged scripted expert as the full policy (FullVLA only)
=====================  ==================================================================

GloVLA needs a grasp and a place policy: ``grasp=SPEC,place=SPEC``, or one spec for both (a
remote VLA gets the phase instruction as its prompt, so one server can play both roles), or
``ckpt:DIR`` whose ``DIR/grasp`` and ``DIR/place`` are checkpoints. FullVLA needs one spec.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import urlsplit

from glovla.constants import GLOVLA, SIM_IMAGE_SIZE
from glovla.policies.base import Policy


@dataclass(frozen=True)
class Scheme:
    """One kind of policy spec: how it is written, what it is, which roles it may fill, how to build it.

    Attributes:
        name: the scheme's name (``ckpt``).
        prefixes: how a spec of this scheme starts (``("ckpt:", "vla:")``); a bare word
            (``oracle``) has none and is matched whole.
        usage: the spec's form for help and errors (``ckpt:PATH``).
        help: what it is, one line.
        roles: the roles it may fill: ``grasp``, ``place`` (GloVLA), ``full`` (FullVLA).
        privileged: built per episode from the simulator's privileged state (never cached, never
            served by ``glovla serve``).
        build: ``(argument, sim, role, seed) -> Policy``; ``argument`` is the spec after its prefix.
    """

    name: str
    prefixes: tuple[str, ...]
    usage: str
    help: str
    roles: tuple[str, ...]
    privileged: bool
    build: Callable[[str, object, str, int], Policy]
    aliases: tuple[str, ...] = ()  #: other spellings of ``usage`` (``vla:PATH``)

    @property
    def forms(self) -> tuple[str, ...]:
        return (self.usage, *self.aliases)

    def matches(self, spec: str) -> bool:
        return spec.startswith(self.prefixes) if self.prefixes else spec == self.name

    def argument(self, spec: str) -> str:
        """``spec`` after its prefix (``ckpt:a/b`` -> ``a/b``; a bare word -> ``""``)."""
        return next((spec[len(p):] for p in self.prefixes if spec.startswith(p)), "")


def _ckpt(arg, sim, role, seed):
    from glovla.policies.vla.policy import SmallVLAPolicy

    return SmallVLAPolicy(arg)


#: Remote specs take client settings as a query: ``openpi://HOST:PORT?timeout=5&retries=1``.
REMOTE_OPTIONS = {"timeout": "s per request", "connect_timeout": "s to connect (openpi)", "retries": "retries"}


def _remote_options(spec: str) -> dict:
    """``?timeout=5&retries=1`` of a remote spec, validated: ``{"timeout": 5.0, "retries": 1}``."""
    u = urlsplit(spec)
    out: dict = {}
    for pair in filter(None, u.query.split("&")):
        name, _, value = pair.partition("=")
        if name not in REMOTE_OPTIONS:
            raise ValueError(f"policy spec {spec!r}: unknown option {name!r}; valid: "
                             f"{', '.join(f'{k} ({v})' for k, v in REMOTE_OPTIONS.items())}")
        try:
            out[name] = int(value) if name == "retries" else float(value)
        except ValueError:
            raise ValueError(f"policy spec {spec!r}: {name}={value!r} is not a number") from None
        if (name == "retries" and out[name] < 0) or (name != "retries" and not out[name] > 0):
            raise ValueError(f"policy spec {spec!r}: {name} must be {'>= 0' if name == 'retries' else '> 0'}")
    return out


def spec_identity(spec: str) -> str:
    """``spec`` without the client settings of its remote parts (``?timeout=...``): what names the
    policy in records (a new timeout must not make recorded episodes look like another policy's)."""
    parts = []
    for part in spec.split(","):
        head, sep, rest = part.partition("=") if "=" in part.split(":", 1)[0] else ("", "", part)
        if rest.strip().startswith(("openpi://", "gr00t://")):
            rest = rest.split("?", 1)[0]
        parts.append(f"{head}{sep}{rest}")
    return ",".join(parts)


def _openpi(arg, sim, role, seed):
    from glovla.policies.clients.openpi import OpenPIClientPolicy

    spec = f"openpi://{arg}"
    o = _remote_options(spec)
    kw = {k: v for k, v in (("request_timeout_s", o.get("timeout")), ("connect_timeout_s", o.get("connect_timeout")),
                            ("retries", o.get("retries"))) if v is not None}
    return OpenPIClientPolicy(*host_port(spec, 8000), **kw)


def _gr00t(arg, sim, role, seed):
    from glovla.policies.clients.gr00t import Gr00tClientPolicy

    spec = f"gr00t://{arg}"
    o = _remote_options(spec)
    if "connect_timeout" in o:
        raise ValueError(f"policy spec {spec!r}: connect_timeout is an openpi option (GR00T: timeout, retries)")
    kw = {k: v for k, v in (("timeout_ms", None if "timeout" not in o else int(1000 * o["timeout"])),
                            ("retries", o.get("retries"))) if v is not None}
    return Gr00tClientPolicy(*host_port(spec, 5555), **kw)


def _lerobot(arg, sim, role, seed):
    from glovla.policies.clients.lerobot import LeRobotPolicy

    # A local policy (grasp, place) is queried for whole chunks, so that each mode entry starts
    # from a fresh prediction: LeRobot's select_action keeps a queue of actions across calls,
    # which would carry the end of the grasp's chunk into the place phase. A full-episode policy
    # steps through select_action as lerobot-eval does.
    return LeRobotPolicy(arg, chunk=role in ("grasp", "place"))


def _oracle(arg, sim, role, seed):
    from glovla.policies.oracle import OracleLocalPolicy

    return OracleLocalPolicy(sim, role, seed=seed)


def _expert(arg, sim, role, seed):
    from glovla.expert import ScriptedExpert

    return ScriptedExpert(sim, seed=seed)


_ALL_ROLES = ("grasp", "place", "full")

#: Every policy scheme, in the order help lists them. Adding a backend is one entry here.
REGISTRY: tuple[Scheme, ...] = (
    Scheme("ckpt", ("ckpt:", "vla:"), "ckpt:PATH", "our small VLA from a checkpoint directory (vla:PATH is the same)",
           _ALL_ROLES, False, _ckpt, aliases=("vla:PATH",)),
    Scheme("openpi", ("openpi://",), "openpi://HOST:PORT", "an openpi websocket policy server (glovla serve too)",
           _ALL_ROLES, False, _openpi),
    Scheme("gr00t", ("gr00t://",), "gr00t://HOST:PORT", "a GR00T policy server (ZeroMQ request/reply)",
           _ALL_ROLES, False, _gr00t),
    Scheme("lerobot", ("lerobot:",), "lerobot:PATH", "a LeRobot pretrained_model directory, in process",
           _ALL_ROLES, False, _lerobot),
    Scheme("oracle", (), "oracle", "privileged scripted local policies (GloVLA only; an upper bound)",
           ("grasp", "place"), True, _oracle),
    Scheme("expert", (), "expert", "the privileged scripted expert as the full policy (FullVLA only)",
           ("full",), True, _expert),
)

#: Spec forms, for error messages and ``--help``.
SCHEMES = tuple(f for s in REGISTRY for f in s.forms)


def host_port(spec: str, default_port: int) -> tuple[str, int]:
    """``scheme://HOST:PORT`` (query left out) -> ``(HOST, PORT)``, ``default_port`` when none given."""
    u = urlsplit(spec)
    if not u.hostname:
        raise ValueError(f"policy spec {spec!r}: expected {u.scheme}://HOST:PORT")
    try:
        port = u.port
    except ValueError:
        raise ValueError(f"policy spec {spec!r}: the port must be an integer in [1, 65535]") from None
    if port == 0:  # not "any port": a client must name its server's port
        raise ValueError(f"policy spec {spec!r}: port 0 names no server; give the port it listens on")
    return u.hostname, default_port if port is None else port


def scheme(spec: str) -> Scheme:
    """The :class:`Scheme` of ``spec``; raises ``ValueError`` for an unknown or empty one."""
    s = spec.strip()
    for sch in REGISTRY:
        if sch.matches(s):
            if sch.prefixes and not sch.argument(s):
                prefix = next(p for p in sch.prefixes if s.startswith(p))
                raise ValueError(f"policy spec {spec!r} is missing its argument after {prefix!r}")
            return sch
    raise ValueError(f"unknown policy spec {spec!r}; valid: {', '.join(SCHEMES)}")


def scheme_of(spec: str) -> str:
    """``ckpt``, ``openpi``, ``gr00t``, ``lerobot``, ``oracle`` or ``expert``; raises for others."""
    return scheme(spec).name


def spec_help(servable_only: bool = False) -> str:
    """``"ckpt:PATH | openpi://HOST:PORT | ..."`` for ``--help`` (privileged ones left out if asked)."""
    return " | ".join(s.usage for s in REGISTRY if not (servable_only and s.privileged))


def servable_schemes() -> tuple[str, ...]:
    """Spec forms ``glovla serve`` accepts besides ``zero`` (everything not privileged)."""
    return tuple(f for s in REGISTRY if not s.privileged for f in s.forms)


def _build(spec: str, sim, phase: str, seed: int) -> Policy:
    sch = scheme(spec)
    if phase not in sch.roles:
        need = "GloVLA's grasp/place policies" if sch.roles == ("grasp", "place") else "FullVLA"
        raise ValueError(f"policy spec {spec!r} is only for {need}, not the {phase} policy")
    return sch.build(sch.argument(spec.strip()), sim, phase, seed)


def _one(spec: str, sim, phase: str, seed: int, cache: dict | None) -> Policy:
    # Privileged stand-ins hold per-episode state tied to the simulator and follow ``seed``: built
    # fresh. Checkpoints and clients are costly to load or connect and are reset per episode:
    # reused from ``cache`` when one is given (one cache per worker process), apart for local
    # and full-episode roles, which a scheme may build differently (lerobot: chunked or not).
    if scheme(spec).privileged or cache is None:
        return _build(spec, sim, phase, seed)
    key = (spec, phase == "full")
    if key not in cache:
        cache[key] = _build(spec, sim, phase, seed)
    return cache[key]


def parse_spec(method: str, spec: str) -> dict[str, str]:
    """Split a ``--policy`` string into per-role specs; checks the roles and every scheme."""
    roles = ("grasp", "place") if method == GLOVLA else ("full",)
    parts = [p.strip() for p in spec.split(",") if p.strip()]
    named = dict(p.split("=", 1) for p in parts if "=" in p.split(":", 1)[0])
    if named:
        bad = sorted(set(named) - set(roles))
        if bad or len(named) != len(parts):
            raise ValueError(f"policy spec {spec!r}: roles for {method} are {list(roles)}, got {parts}")
        missing = [r for r in roles if r not in named]
        if missing:
            raise ValueError(f"policy spec {spec!r}: {method} needs {list(roles)}; missing {missing}")
        out = named
    else:
        if len(parts) != 1:
            raise ValueError(f"policy spec {spec!r}: give one spec or role=spec pairs")
        (one,) = parts
        out = {r: one for r in roles}
        if method == GLOVLA and scheme_of(one) == "ckpt":
            root = Path(one.split(":", 1)[1])
            if (root / "grasp").is_dir() or not (root / "config.json").is_file():
                out = {r: f"ckpt:{root / r}" for r in roles}
    for role, s in out.items():
        kind = scheme_of(s)
        if kind == "oracle" and role == "full":
            raise ValueError("'oracle' stands in for GloVLA's local policies; for FullVLA use 'expert'")
        if kind == "expert" and role != "full":
            raise ValueError("'expert' is the full-episode expert (FullVLA); for GloVLA use 'oracle'")
    return out


def make_policies(method: str, spec: str, sim, seed: int = 0, cache: dict | None = None) -> dict[str, Policy]:
    """Policies for ``method`` from ``spec`` (see the module docstring)."""
    return {role: _one(s, sim, role, seed, cache) for role, s in parse_spec(method, spec).items()}


def image_size_for(method: str, spec: str, given: int | None) -> int:
    """--image-size; else the image size our small-VLA checkpoints were trained at; else the one an
    openpi server announces in its metadata (asked once, briefly; unreachable: not asked); else
    the simulator's default."""
    if given:
        return given
    specs = list(parse_spec(method, spec).values())
    for s in specs:
        if scheme_of(s) == "ckpt":
            from glovla.policies.vla.checkpoint import read_config

            return int(read_config(s.split(":", 1)[1])["model"]["image_size"])
    for s in specs:
        if scheme_of(s) == "openpi":
            size = announced_image_size(s)
            if size:
                return size
    return SIM_IMAGE_SIZE


def announced_image_size(spec: str) -> int | None:
    """The ``image_size`` in an openpi server's metadata, or None (none announced, or unreachable:
    the evaluation then reports the connection errors per episode)."""
    from glovla.policies.clients import PolicyConnectionError
    from glovla.policies.clients.openpi import OpenPIClientPolicy
    host, port = host_port(spec.split("?", 1)[0], 8000)
    try:
        with OpenPIClientPolicy(host, port, connect_timeout_s=3.0, retries=0) as probe:
            size = probe.metadata.get("image_size")
    except (PolicyConnectionError, ValueError):
        return None
    return size if isinstance(size, int) and not isinstance(size, bool) and 16 <= size <= 1024 else None

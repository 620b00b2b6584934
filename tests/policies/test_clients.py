"""Wire codec, policy server, and the openpi / GR00T / LeRobot clients.

All traffic stays on 127.0.0.1 (free ports picked by the OS); every server is stopped at the end of
its test; every wait is bounded by a count and a time limit.
"""

from __future__ import annotations

import contextlib
import socket
import threading
import time
import urllib.request

import numpy as np
import pytest

pytest.importorskip("msgpack")
pytest.importorskip("websockets")

from glovla import constants as K  # noqa: E402
from glovla.gripper import LIBERO_OPEN  # noqa: E402
from glovla.policies import msgpack_numpy  # noqa: E402
from glovla.policies.base import BasePolicy  # noqa: E402
from glovla.policies.clients import PolicyConnectionError, RemotePolicyError  # noqa: E402
from glovla.policies.clients.openpi import OpenPIClientPolicy, from_openpi_obs, resize_with_pad, to_openpi_obs  # noqa: E402
from glovla.policies.server import PolicyServer, ServeConfig, ZeroPolicy, make_served_policy, run_server  # noqa: E402

pytestmark = pytest.mark.timeout(60)

#: openpi-client 0.1.2 keeps a websocket open outside a context manager; websockets >= 17.1 warns
_OPENPI_CLIENT_WARNING = "ignore:connect\\(\\) must be used as a context manager:DeprecationWarning"

OPENPI_KEYS = {"observation/image", "observation/wrist_image", "observation/state", "prompt"}


def _obs(h=128, w=96, seed=0):
    rng = np.random.default_rng(seed)
    return {K.IMAGE: rng.integers(0, 256, (h, w, 3), dtype=np.uint8),
            K.WRIST_IMAGE: rng.integers(0, 256, (h, h, 3), dtype=np.uint8),
            K.STATE: np.arange(8, dtype=np.float64) / 10.0,
            K.PROMPT: "pick up the alphabet soup and place it in the basket"}


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def _served(policy, **kwargs):
    server = PolicyServer(policy, host="127.0.0.1", port=kwargs.pop("port", 0), **kwargs)
    server.start()
    try:
        yield server
    finally:
        server.stop()


class _Recording(BasePolicy):
    """Records each observation; replies with ``actions`` (default: a ramp of shape (10, 7))."""

    def __init__(self, actions=None):
        self.seen: list[dict] = []
        self.actions = np.arange(70, dtype=np.float32).reshape(10, 7) / 100.0 if actions is None else actions

    def infer(self, obs):
        self.seen.append(obs)
        return {"actions": self.actions, "policy_timing": {"infer_ms": 1.0}}


class _Raising(BasePolicy):
    def __init__(self):
        self.calls = 0

    def infer(self, obs):
        self.calls += 1
        if self.calls == 1:
            raise RuntimeError("policy exploded on purpose")
        return {"actions": np.ones((2, 7), np.float32)}


# -- msgpack with explicit arrays -----------------------------------------------------------
@pytest.mark.parametrize("array", [
    np.arange(24, dtype=np.uint8).reshape(2, 3, 4),
    np.linspace(-1, 1, 70, dtype=np.float32).reshape(10, 7),
    np.array(3.25, dtype=np.float64),
    np.zeros((0, 5), dtype=np.int64),
    np.array([True, False, True]),
    np.arange(12, dtype=np.float16).reshape(3, 4).T,  # not C-contiguous
    np.array(["ab", "c"]),
])
def test_msgpack_round_trip_keeps_dtype_shape_and_values(array):
    out = msgpack_numpy.unpackb(msgpack_numpy.packb({"x": array, "nested": [{"y": array}]}))
    for got in (out["x"], out["nested"][0]["y"]):
        assert got.dtype == array.dtype
        assert got.shape == array.shape
        np.testing.assert_array_equal(got, array)
        assert got.flags.writeable


def test_msgpack_round_trip_keeps_numpy_scalars_and_plain_values():
    data = {"f": np.float32(1.5), "i": np.int16(-3), "s": "text", "n": None, "l": [1, 2.5]}
    out = msgpack_numpy.unpackb(msgpack_numpy.packb(data))
    assert out["f"] == np.float32(1.5) and out["f"].dtype == np.float32
    assert out["i"] == -3 and out["i"].dtype == np.int16
    assert (out["s"], out["n"], out["l"]) == ("text", None, [1, 2.5])


def test_msgpack_rejects_object_arrays_on_encode_and_decode():
    with pytest.raises(ValueError, match="object"):
        msgpack_numpy.packb({"x": np.array([{"a": 1}], dtype=object)})
    import msgpack

    forged = msgpack.packb({b"__ndarray__": True, b"data": b"\0" * 8, b"dtype": "|O", b"shape": [1]})
    with pytest.raises(ValueError, match="object"):
        msgpack_numpy.unpackb(forged)


def test_msgpack_rejects_a_data_length_that_does_not_fit_the_shape():
    import msgpack

    forged = msgpack.packb({b"__ndarray__": True, b"data": b"\0" * 3, b"dtype": "<f4", b"shape": [2]})
    with pytest.raises(ValueError, match="needs 8 bytes"):
        msgpack_numpy.unpackb(forged)


def test_msgpack_is_read_and_written_by_openpi_client():
    openpi = pytest.importorskip("openpi_client.msgpack_numpy")
    data = {"a": np.arange(6, dtype=np.float32).reshape(2, 3), "g": np.float64(2.0), "p": "prompt"}
    theirs = openpi.unpackb(msgpack_numpy.packb(data))
    ours = msgpack_numpy.unpackb(openpi.packb(data))
    for out in (theirs, ours):
        np.testing.assert_array_equal(out["a"], data["a"])
        assert out["a"].dtype == np.float32 and out["g"] == 2.0 and out["p"] == "prompt"


# -- our server with openpi's own client ----------------------------------------------------
@pytest.mark.filterwarnings(_OPENPI_CLIENT_WARNING)
def test_openpi_client_gets_the_metadata_and_the_served_actions():
    wcp = pytest.importorskip("openpi_client.websocket_client_policy")
    policy = _Recording()
    with _served(policy, metadata={"robot": "libero_panda"}) as server:
        client = wcp.WebsocketClientPolicy(host="127.0.0.1", port=server.port)
        assert client.get_server_metadata() == {"robot": "libero_panda"}
        obs = to_openpi_obs(_obs())
        reply = client.infer(obs)
        np.testing.assert_array_equal(reply["actions"], policy.actions)
        assert reply["server_timing"]["infer_ms"] >= 0.0
        assert reply["policy_timing"] == {"infer_ms": 1.0}
        assert "prev_total_ms" in client.infer(obs)["server_timing"]  # from the second request on
        client._ws.close()


@pytest.mark.filterwarnings(_OPENPI_CLIENT_WARNING)
def test_openpi_client_raises_with_the_server_traceback_and_the_server_keeps_serving():
    wcp = pytest.importorskip("openpi_client.websocket_client_policy")
    with _served(_Raising()) as server:
        client = wcp.WebsocketClientPolicy(host="127.0.0.1", port=server.port)
        with pytest.raises(RuntimeError, match="policy exploded on purpose") as info:
            client.infer({"prompt": "x"})
        assert "Traceback" in str(info.value)
        assert client.infer({"prompt": "x"})["actions"].shape == (2, 7)
        client._ws.close()


def test_zero_policy_metadata_reaches_the_client_and_its_gripper_is_open():
    with _served(ZeroPolicy()) as server, OpenPIClientPolicy("127.0.0.1", server.port) as client:
        assert client.metadata == {"policy": "zero", "horizon": 10, "action_dim": 7}
        actions = client.infer(_obs())["actions"]
    assert actions.shape == (10, 7)
    np.testing.assert_array_equal(actions[:, :6], 0.0)
    np.testing.assert_array_equal(actions[:, 6], LIBERO_OPEN)


def test_server_answers_the_health_check():
    with _served(ZeroPolicy()) as server:
        with urllib.request.urlopen(f"http://127.0.0.1:{server.port}/healthz", timeout=5) as resp:
            assert resp.status == 200 and resp.read() == b"OK\n"


def test_server_binds_loopback_by_default_and_refuses_bad_ports():
    assert PolicyServer(ZeroPolicy()).host == "127.0.0.1"
    with pytest.raises(ValueError, match="port"):
        PolicyServer(ZeroPolicy(), port=70000)
    with pytest.raises(ValueError, match="msgpack"):
        PolicyServer(ZeroPolicy(), metadata={"bad": object()})


def test_served_policy_specs_name_the_valid_options():
    assert isinstance(make_served_policy("zero"), ZeroPolicy)
    with pytest.raises(ValueError, match="valid: zero, ckpt:PATH, vla:PATH, openpi://HOST:PORT"):
        make_served_policy("openpi")
    with pytest.raises(ValueError, match="to serve"):
        make_served_policy("oracle")  # needs a simulator
    assert run_server(ServeConfig(policy="nonsense", port=0)) == 2
    from glovla.cli import main

    assert main(["serve", "--policy", "nonsense", "--port", "0"]) == 2


# -- our openpi client ----------------------------------------------------------------------
def test_our_client_sends_openpi_libero_keys_and_224_images_padded_without_distortion():
    policy = _Recording()
    obs = _obs(h=128, w=96)
    with _served(policy, translate_obs=False) as server, OpenPIClientPolicy("127.0.0.1", server.port) as client:
        client.infer(obs)
    (sent,) = policy.seen
    assert set(sent) == OPENPI_KEYS
    for key in ("observation/image", "observation/wrist_image"):
        assert sent[key].shape == (224, 224, 3) and sent[key].dtype == np.uint8
    # 128 x 96 scales by 224/128 to 224 x 168: 28 zero columns either side
    assert not sent["observation/image"][:, :28].any() and not sent["observation/image"][:, -28:].any()
    assert sent["observation/image"][:, 28:196].any()
    np.testing.assert_array_equal(sent["observation/state"], obs[K.STATE])
    assert sent["prompt"] == obs[K.PROMPT]


def test_server_hands_policies_our_keys_when_clients_send_openpi_keys():
    policy = _Recording()
    with _served(policy) as server, OpenPIClientPolicy("127.0.0.1", server.port, image_size=64) as client:
        client.infer(_obs())
    (seen,) = policy.seen
    assert set(seen) == {K.IMAGE, K.WRIST_IMAGE, K.STATE, K.PROMPT}
    assert seen[K.IMAGE].shape == (64, 64, 3)
    assert from_openpi_obs({"other": 1}) == {"other": 1}


def test_resize_with_pad_matches_openpi_client():
    image_tools = pytest.importorskip("openpi_client.image_tools")
    rng = np.random.default_rng(1)
    for shape in [(128, 96, 3), (96, 128, 3), (256, 256, 3), (224, 224, 3), (50, 300, 3)]:
        img = rng.integers(0, 256, shape, dtype=np.uint8)
        np.testing.assert_array_equal(resize_with_pad(img, 224), image_tools.resize_with_pad(img, 224, 224))


def test_our_client_returns_the_first_seven_action_dims_and_the_server_timing():
    wide = np.arange(90, dtype=np.float32).reshape(10, 9) / 100.0  # e.g. a padded 32-dim head
    with _served(_Recording(wide)) as server, OpenPIClientPolicy("127.0.0.1", server.port,
                                                                   expect_horizon=10) as client:
        reply = client.infer(_obs())
    assert reply["actions"].shape == (10, 7)
    np.testing.assert_allclose(reply["actions"], wide[:, :7], rtol=1e-6)
    assert reply["server_timing"]["infer_ms"] >= 0.0


def test_our_client_clips_actions_beyond_the_range_as_robosuite_would():
    # a regression head unnormalized back to LIBERO's units overshoots: robosuite clips the arm
    # deltas and reads only the gripper's sign, so the client clips and the simulator accepts it
    raw = np.zeros((10, 7), np.float32)
    raw[:, 2] = -0.72
    raw[0, 0], raw[1, 1], raw[:, 6] = 1.3, -4.0, -1.02
    with _served(_Recording(raw)) as server, OpenPIClientPolicy("127.0.0.1", server.port,
                                                                  expect_horizon=10) as client:
        actions = client.infer(_obs())["actions"]
    assert actions[0, 0] == 1.0 and actions[1, 1] == -1.0 and np.all(actions[:, 6] == -1.0)
    np.testing.assert_allclose(actions[:, 2], -0.72, rtol=1e-6)  # values in range untouched
    from glovla.sim import validate_action
    for a in actions:
        validate_action(a)  # would raise InvalidActionError on the unclipped ones
    with pytest.raises(ValueError, match=r"outside \[-1, 1\]"):
        validate_action(raw[0])


def test_gr00t_actions_beyond_the_range_are_clipped():
    from glovla.policies.clients.gr00t import ACTION_KEYS, actions_from_gr00t
    reply = {k: np.full((1, 2, 1), v, np.float32) for k, v in zip(ACTION_KEYS, (1.2, -0.5, 0.0, 0.0, 0.0, -3.0, 0.0))}
    a = actions_from_gr00t(reply, who="test", binarize_gripper=False)
    np.testing.assert_allclose(a[0], [1.0, -0.5, 0.0, 0.0, 0.0, -1.0, 1.0], rtol=1e-6)


@pytest.mark.parametrize("actions, match", [
    (np.zeros((10, 5), np.float32), r"shape \(10, 5\)"),
    (np.full((10, 7), np.nan, np.float32), "non-finite"),
    (np.zeros((3, 7), np.float32), "expected horizon 10"),
])
@pytest.mark.faults
def test_our_client_rejects_bad_actions_with_a_clear_error(actions, match):
    with _served(_Recording(actions)) as server, OpenPIClientPolicy("127.0.0.1", server.port,
                                                                      expect_horizon=10) as client:
        with pytest.raises(ValueError, match=match):
            client.infer(_obs())


def test_our_client_rejects_a_server_announcing_another_horizon():
    with _served(ZeroPolicy(horizon=5)) as server:
        client = OpenPIClientPolicy("127.0.0.1", server.port, expect_horizon=10, retries=0)
        with pytest.raises(ValueError, match="announces horizon 5; expected 10"):
            client.infer(_obs())


@pytest.mark.faults
def test_our_client_raises_the_server_traceback_as_a_remote_policy_error():
    with _served(_Raising()) as server, OpenPIClientPolicy("127.0.0.1", server.port) as client:
        with pytest.raises(RemotePolicyError, match="policy exploded on purpose"):
            client.infer(_obs())
        assert client.infer(_obs())["actions"].shape == (2, 7)


@pytest.mark.faults
def test_a_server_that_answers_garbage_is_a_clear_remote_error():
    """A websocket server that greets like openpi's, then answers bytes that are not msgpack."""
    import threading

    from websockets.sync.server import serve

    from glovla.policies import msgpack_numpy

    def handler(ws):
        ws.send(msgpack_numpy.packb({"horizon": 2}))
        for _ in ws:
            ws.send(b"\xc1 not msgpack")

    with serve(handler, "127.0.0.1", 0) as server:
        threading.Thread(target=server.serve_forever, daemon=True).start()
        port = server.socket.getsockname()[1]
        with OpenPIClientPolicy("127.0.0.1", port, retries=0) as client:
            with pytest.raises(RemotePolicyError, match="not a msgpack map .*openpi policy server"):
                client.infer(_obs())
        server.shutdown()


@pytest.mark.faults
def test_our_client_gives_up_on_a_down_server_after_its_retries_within_bounded_time():
    client = OpenPIClientPolicy("127.0.0.1", _free_port(), connect_timeout_s=1.0, retries=2, backoff_s=0.05)
    t0 = time.monotonic()
    with pytest.raises(PolicyConnectionError, match="after 3 attempt"):
        client.infer(_obs())
    assert time.monotonic() - t0 < 5.0


@pytest.mark.faults
def test_our_client_times_out_on_a_slow_server():
    class Slow(BasePolicy):
        def infer(self, obs):
            time.sleep(2.0)
            return {"actions": np.zeros((1, 7))}

    with _served(Slow()) as server:
        client = OpenPIClientPolicy("127.0.0.1", server.port, request_timeout_s=0.2, retries=0)
        t0 = time.monotonic()
        with pytest.raises(PolicyConnectionError, match="TimeoutError"):
            client.infer(_obs())
        assert time.monotonic() - t0 < 1.5
        client.close()


@pytest.mark.faults
def test_our_client_reconnects_after_a_server_restart():
    port = _free_port()
    client = OpenPIClientPolicy("127.0.0.1", port, connect_timeout_s=2.0, retries=3, backoff_s=0.05)
    with _served(_Recording(), port=port):
        assert client.infer(_obs())["actions"].shape == (10, 7)
    with _served(ZeroPolicy(), port=port):
        actions = client.infer(_obs())["actions"]
    np.testing.assert_array_equal(actions[:, 6], LIBERO_OPEN)  # answered by the new server
    assert client.metadata["policy"] == "zero"
    client.close()


# -- GR00T ----------------------------------------------------------------------------------
class _FakeGr00tServer:
    """A minimal GR00T policy server: ZeroMQ REP on 127.0.0.1, GR00T's msgpack layout.

    ``mode``: "n1.6" (get_action takes {"observation", "options"}, replies [action, info]),
    "n1.5" (takes the observation, replies the action map), or "mute" (reads, never replies).
    """

    def __init__(self, mode="n1.6", port=None, horizon=16, gripper=None):
        import zmq

        from glovla.policies.clients import gr00t

        self.codec = gr00t
        self.mode = mode
        self.requests: list[dict] = []
        self.horizon = horizon
        self.gripper = np.linspace(0.0, 1.0, horizon) if gripper is None else np.asarray(gripper, float)
        self.context = zmq.Context()
        # a mute server reads every request and answers none: ROUTER can, REP could read only one
        self.socket = self.context.socket(zmq.ROUTER if mode == "mute" else zmq.REP)
        self.socket.setsockopt(zmq.LINGER, 0)
        if port is None:
            self.port = self.socket.bind_to_random_port("tcp://127.0.0.1")
        else:
            self.socket.bind(f"tcp://127.0.0.1:{port}")
            self.port = port
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def actions(self):
        lead = (1,) if self.mode == "n1.6" else ()
        out = {f"action.{k}": np.full(lead + (self.horizon, 1), 0.1 * (i + 1), np.float32)
               for i, k in enumerate(("x", "y", "z", "roll", "pitch", "yaw"))}
        out["action.gripper"] = self.gripper.astype(np.float32).reshape(lead + (self.horizon, 1))
        return out

    def _handle(self, request):
        endpoint = request.get("endpoint", "get_action")
        if endpoint == "ping":
            return {"status": "ok", "message": "Server is running"}
        if endpoint == "reset":
            return {}
        if endpoint == "get_modality_config":
            return {"action": {"__ModalityConfig_class__": True,
                               "as_json": {"delta_indices": list(range(16)), "modality_keys": ["x"]}}}
        if endpoint == "get_action":
            if self.mode == "n1.6":
                assert set(request["data"]) == {"observation", "options"}
                return [self.actions(), {}]
            return self.actions()
        return {"error": f"Unknown endpoint: {endpoint}"}

    def _run(self):
        import zmq

        deadline = time.monotonic() + 55.0
        for _ in range(100_000):  # bounded: 100k polls of <= 20 ms, and the deadline
            if self._stop.is_set() or time.monotonic() > deadline:
                break
            if not self.socket.poll(20, zmq.POLLIN):
                continue
            if self.mode == "mute":
                self.requests.append(self.codec.unpackb(self.socket.recv_multipart()[-1]))
                continue
            request = self.codec.unpackb(self.socket.recv())
            self.requests.append(request)
            self.socket.send(self.codec.packb(self._handle(request)))

    def stop(self):
        self._stop.set()
        self._thread.join(5.0)
        self.socket.close(linger=0)
        self.context.term()


@pytest.fixture
def gr00t_server():
    pytest.importorskip("zmq")
    servers = []

    def start(**kwargs):
        servers.append(_FakeGr00tServer(**kwargs))
        return servers[-1]

    yield start
    for s in servers:
        s.stop()


def _gr00t_client(port, **kwargs):
    from glovla.policies.clients.gr00t import Gr00tClientPolicy

    kwargs.setdefault("timeout_ms", 2000)
    kwargs.setdefault("backoff_s", 0.05)
    return Gr00tClientPolicy("127.0.0.1", port, **kwargs)


def test_gr00t_client_pings_the_server(gr00t_server):
    server = gr00t_server()
    with _gr00t_client(server.port) as client:
        assert client.ping() is True
    assert server.requests == [{"endpoint": "ping"}]


def test_gr00t_client_sends_libero_keys_with_batch_and_time_axes(gr00t_server):
    server = gr00t_server()
    obs = _obs(h=64, w=64)
    with _gr00t_client(server.port) as client:
        client.infer(obs)
    (request,) = server.requests
    assert request["endpoint"] == "get_action" and request["data"]["options"] is None
    sent = request["data"]["observation"]
    assert set(sent) == {"video.image", "video.wrist_image", "state.x", "state.y", "state.z", "state.roll",
                         "state.pitch", "state.yaw", "state.gripper",
                         "annotation.human.action.task_description"}
    assert sent["video.image"].shape == (1, 1, 64, 64, 3) and sent["video.image"].dtype == np.uint8
    np.testing.assert_array_equal(sent["video.wrist_image"][0, 0], obs[K.WRIST_IMAGE])
    for i, key in enumerate(("state.x", "state.y", "state.z", "state.roll", "state.pitch", "state.yaw")):
        assert sent[key].shape == (1, 1, 1) and sent[key].dtype == np.float32
        assert sent[key][0, 0, 0] == pytest.approx(obs[K.STATE][i])
    np.testing.assert_allclose(sent["state.gripper"], [[[0.6, 0.7]]], rtol=1e-6)
    assert sent["annotation.human.action.task_description"] == [obs[K.PROMPT]]


def test_gr00t_actions_map_to_libero_order_with_the_gripper_sign_of_gr00t_libero_eval(gr00t_server):
    # GR00T gripper g in [0, 1], 1 = open -> LIBERO sign(1 - 2 g): +1 closes, -1 opens
    server = gr00t_server(gripper=[0.0, 0.2, 0.8, 1.0], horizon=4)
    with _gr00t_client(server.port, expect_horizon=4) as client:
        actions = client.infer(_obs())["actions"]
    assert actions.shape == (4, 7)
    np.testing.assert_allclose(actions[:, :6], np.tile([0.1, 0.2, 0.3, 0.4, 0.5, 0.6], (4, 1)), rtol=1e-6)
    np.testing.assert_array_equal(actions[:, 6], [1.0, 1.0, -1.0, -1.0])


def test_gr00t_gripper_without_binarization_is_paper_to_libero(gr00t_server):
    server = gr00t_server(gripper=[0.0, 0.25, 1.0], horizon=3)
    with _gr00t_client(server.port, binarize_gripper=False) as client:
        actions = client.infer(_obs())["actions"]
    np.testing.assert_allclose(actions[:, 6], [1.0, 0.5, -1.0])


def test_gr00t_n15_protocol_sends_unbatched_obs_and_reads_a_plain_action_map(gr00t_server):
    # N1.5's LIBERO eval maps g -> 2 g - 1 (1 = close), without the sign flip of N1.6
    server = gr00t_server(mode="n1.5", gripper=[0.0, 1.0], horizon=2)
    with _gr00t_client(server.port, protocol="n1.5") as client:
        actions = client.infer(_obs(h=32, w=32))["actions"]
        client.reset()  # N1.5 has no reset endpoint: nothing is sent
    (request,) = server.requests
    assert request["data"]["video.image"].shape == (1, 32, 32, 3)
    assert request["data"]["state.gripper"].shape == (1, 2)
    np.testing.assert_array_equal(actions[:, 6], [-1.0, 1.0])


def test_gr00t_reset_calls_the_server_reset_endpoint(gr00t_server):
    server = gr00t_server()
    with _gr00t_client(server.port) as client:
        client.reset()
    assert server.requests == [{"endpoint": "reset", "data": {"options": None}}]


def test_gr00t_modality_config_arrives_as_plain_dicts(gr00t_server):
    server = gr00t_server()
    with _gr00t_client(server.port) as client:
        config = client.get_modality_config()
    assert config == {"action": {"delta_indices": list(range(16)), "modality_keys": ["x"]}}


def test_gr00t_server_errors_are_raised_with_the_server_message(gr00t_server):
    server = gr00t_server()
    with _gr00t_client(server.port) as client:
        with pytest.raises(RemotePolicyError, match="Unknown endpoint: nope"):
            client.call("nope", requires_input=False)


def test_gr00t_reply_without_an_action_key_is_a_clear_error(gr00t_server):
    from glovla.policies.clients.gr00t import actions_from_gr00t

    server = gr00t_server()
    good = server.actions()
    bad = {k: v for k, v in good.items() if k != "action.yaw"}
    with pytest.raises(ValueError, match=r"lacks \['action.yaw'\]"):
        actions_from_gr00t(bad, who="test")
    assert actions_from_gr00t(good, who="test").shape == (16, 7)


@pytest.mark.faults
def test_gr00t_timeout_raises_a_clear_error_and_the_recreated_socket_works_afterwards(gr00t_server):
    mute = gr00t_server(mode="mute")
    port = mute.port
    client = _gr00t_client(port, timeout_ms=200, retries=1)
    t0 = time.monotonic()
    with pytest.raises(PolicyConnectionError, match="no reply within 200 ms"):
        client.infer(_obs())
    assert time.monotonic() - t0 < 3.0
    assert len(mute.requests) == 2  # the retry went out on a fresh REQ socket
    mute.stop()
    gr00t_server(port=port)
    assert client.ping() is True
    client.close()


def test_gr00t_codec_round_trips_arrays_and_refuses_object_arrays():
    pytest.importorskip("zmq")
    from glovla.policies.clients import gr00t

    data = {"a": np.arange(6, dtype=np.float32).reshape(1, 2, 3), "t": ["task"], "s": np.float32(2.0)}
    out = gr00t.unpackb(gr00t.packb(data))
    np.testing.assert_array_equal(out["a"], data["a"])
    assert out["a"].dtype == np.float32 and out["t"] == ["task"] and out["s"] == 2.0
    with pytest.raises(ValueError, match="object"):
        gr00t.packb({"x": np.array([None], dtype=object)})


def test_gr00t_client_validates_its_arguments():
    pytest.importorskip("zmq")
    with pytest.raises(ValueError, match=r"valid: \['n1.6', 'n1.5'\]"):
        _gr00t_client(5555, protocol="n2")
    with pytest.raises(ValueError, match="timeout_ms"):
        _gr00t_client(5555, timeout_ms=0)


# -- LeRobot --------------------------------------------------------------------------------
def test_lerobot_batch_uses_libero_feature_names_and_unit_range_images():
    torch = pytest.importorskip("torch")
    from glovla.policies.clients.lerobot import to_lerobot_batch

    obs = _obs(h=32, w=48)
    batch = to_lerobot_batch(obs)
    assert set(batch) == {"observation.images.image", "observation.images.image2", "observation.state", "task"}
    image = batch["observation.images.image"]
    assert image.shape == (1, 3, 32, 48) and image.dtype == torch.float32
    assert torch.allclose(image[0, :, 5, 7], torch.tensor(obs[K.IMAGE][5, 7] / 255.0, dtype=torch.float32))
    assert batch["observation.state"].shape == (1, 8)
    assert batch["task"] == [obs[K.PROMPT]]


def test_lerobot_policy_names_a_directory_that_is_not_a_checkpoint(tmp_path):
    from glovla.policies.clients.lerobot import LeRobotPolicy

    with pytest.raises(FileNotFoundError, match="no config.json"):
        LeRobotPolicy(tmp_path)


@pytest.mark.lerobot
def test_lerobot_policy_runs_a_saved_act_checkpoint(tmp_path):
    pytest.importorskip("lerobot")
    torch = pytest.importorskip("torch")
    from lerobot.configs.types import FeatureType, PolicyFeature
    from lerobot.policies.act.configuration_act import ACTConfig
    from lerobot.policies.act.modeling_act import ACTPolicy
    from lerobot.policies.factory import make_pre_post_processors

    from glovla.policies.clients.lerobot import LeRobotPolicy

    image = PolicyFeature(type=FeatureType.VISUAL, shape=(3, 32, 32))
    cfg = ACTConfig(input_features={"observation.images.image": image, "observation.images.image2": image,
                                    "observation.state": PolicyFeature(type=FeatureType.STATE, shape=(8,))},
                    output_features={"action": PolicyFeature(type=FeatureType.ACTION, shape=(7,))},
                    chunk_size=4, n_action_steps=4, pretrained_backbone_weights=None, device="cpu")
    unit = {"mean": torch.zeros(3, 1, 1), "std": torch.ones(3, 1, 1)}
    stats = {"observation.images.image": unit, "observation.images.image2": unit,
             "observation.state": {"mean": torch.zeros(8), "std": torch.ones(8)},
             "action": {"mean": torch.zeros(7), "std": torch.ones(7)}}
    pre, post = make_pre_post_processors(cfg, dataset_stats=stats)
    ACTPolicy(cfg).save_pretrained(tmp_path)
    pre.save_pretrained(tmp_path)
    post.save_pretrained(tmp_path)
    policy = LeRobotPolicy(tmp_path, chunk=True)
    actions = policy.infer(_obs(h=32, w=32))["actions"]
    assert actions.shape == (4, 7) and np.all(np.isfinite(actions))
    policy.reset()


# -- serving our small VLA ------------------------------------------------------------------
def test_server_serves_a_small_vla_checkpoint_to_our_openpi_client(tmp_path):
    pytest.importorskip("torch")
    pytest.importorskip("safetensors")
    from glovla.policies.vla.checkpoint import save_checkpoint
    from glovla.policies.vla.model import ModelConfig, SmallVLA

    model = SmallVLA(ModelConfig(image_size=32, horizon=4, channels=(8, 8, 8, 8), feat_dim=16, hidden=32))
    norm = {"state_mean": [0.0] * 11, "state_std": [1.0] * 11, "action_mean": [0.0] * 7, "action_std": [0.5] * 7}
    save_checkpoint(tmp_path / "ck", model, norm, {"instructions": []})
    local = make_served_policy(f"vla:{tmp_path / 'ck'}")
    obs = _obs(h=64, w=64)
    # what the server sees: images at the checkpoint's 32 px, which the server announces
    expected = local.infer(from_openpi_obs(to_openpi_obs(obs, 32)))["actions"]
    with _served(local) as server, OpenPIClientPolicy("127.0.0.1", server.port, expect_horizon=4) as client:
        assert client.metadata["policy"] == "glovla-small-vla"
        reply = client.infer(obs)
    assert reply["actions"].shape == (4, 7)
    np.testing.assert_allclose(reply["actions"], expected, rtol=1e-6, atol=1e-7)


def test_the_image_size_a_server_announces_is_the_one_rendered_and_sent():
    """Our server announces its checkpoint's image size; eval/rollout render at it and the client
    sends it (unless told otherwise), instead of 128 px rendered and 224 px sent."""
    from glovla.policies.factory import image_size_for

    policy = _Recording()
    with _served(policy, metadata={"image_size": 48}) as server:
        spec = f"openpi://127.0.0.1:{server.port}"
        assert image_size_for("fullvla", spec, None) == 48
        assert image_size_for("fullvla", spec, 96) == 96  # --image-size wins
        obs = {"image": np.zeros((48, 48, 3), np.uint8), "wrist_image": np.zeros((48, 48, 3), np.uint8),
               "state": np.zeros(8), "prompt": "p"}
        with OpenPIClientPolicy("127.0.0.1", server.port) as client:
            client.infer(obs)
            assert client.image_size == 48
        with OpenPIClientPolicy("127.0.0.1", server.port, image_size=224) as client:
            client.infer(obs)
    sizes = [o["image"].shape[0] for o in policy.seen]
    assert sizes == [48, 224]
    with _served(_Recording()) as server:  # announces nothing: the simulator's default, openpi's 224
        assert image_size_for("fullvla", f"openpi://127.0.0.1:{server.port}", None) == 128
    assert image_size_for("fullvla", "openpi://127.0.0.1:9", None) == 128  # nobody listens: not fatal here

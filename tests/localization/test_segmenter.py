"""The segmentation-server protocol against local fake servers: good replies, and clear errors for bad ones."""

import numpy as np
import pytest

from glovla.localization.segmenter import SegmenterClient, SegmenterError, check_reply

IMG = np.zeros((6, 8, 3), np.uint8)


def _masks(req):
    h, w = req["image"].shape[:2]
    masks = np.zeros((len(req["queries"]), h, w), bool)
    masks[0, 1:3, 2:5] = True  # the first query found, the second not
    return {"masks": masks, "scores": np.array([0.9] + [0.0] * (len(req["queries"]) - 1))}


def test_a_good_server_returns_one_mask_and_score_per_query(fake_server):
    seen = []

    def reply(req):
        seen.append((req["image"].shape, req["queries"]))
        return _masks(req)

    with fake_server(reply) as port:
        client = SegmenterClient("127.0.0.1", port)
        masks, scores = client.segment(IMG, ["alphabet soup", "basket"])
        client.close()
    assert seen == [((6, 8, 3), ["alphabet soup", "basket"])]
    assert masks.shape == (2, 6, 8) and masks[0].sum() == 6 and not masks[1].any()
    np.testing.assert_allclose(scores, [0.9, 0.0])
    assert client.metadata["model"] == "fake"


@pytest.mark.parametrize("reply, msg", [
    ({"error": "model not loaded"}, "segmenter says: model not loaded"),
    ({"masks": np.zeros((1, 6, 8), bool), "scores": np.zeros(1)}, "expected \\(2, 6, 8\\)"),
    ({"masks": np.zeros((2, 6, 8), np.uint8), "scores": np.zeros(2)}, "dtype uint8, expected bool"),
    ({"masks": np.zeros((2, 6, 8), bool)}, "lacks \\['scores'\\]"),
    ([1, 2], "expected a map"),
    (b"\xc1 not msgpack", "not msgpack"),
])
def test_bad_replies_are_clear_errors(fake_server, reply, msg):
    with fake_server(lambda req: reply) as port:
        client = SegmenterClient("127.0.0.1", port)
        with pytest.raises(SegmenterError, match=msg):
            client.segment(IMG, ["alphabet soup", "basket"])
        client.close()


def test_a_server_of_another_protocol_and_a_missing_server_are_named(fake_server):
    with fake_server(_masks, metadata={"horizon": 10}) as port:
        with pytest.raises(SegmenterError, match="is not a glovla-segmenter/1 server"):
            SegmenterClient("127.0.0.1", port).segment(IMG, ["x"])
    with pytest.raises(SegmenterError, match="cannot reach the segmenter"):
        SegmenterClient("127.0.0.1", 9, timeout_s=1.0).segment(IMG, ["x"])


def test_check_reply_rejects_non_finite_scores():
    with pytest.raises(SegmenterError, match="finite"):
        check_reply({"masks": np.zeros((1, 2, 2), bool), "scores": [float("nan")]}, ["x"], (2, 2))

"""The WebSocket's change batches: one encoding shared by every client that keeps up, every change
carried, and a slow client's backlog merged to the latest state of each tag it missed."""

from __future__ import annotations

import json

from hmi_web.service import MAX_BATCHES, Batch, Subscriber
from tests.hmi.test_tags import states


def batch(t: int, **values: float) -> Batch:
    return Batch({name: {"v": v, "q": "good", "t": t} for name, v in values.items()}, t)


def test_clients_that_keep_up_send_the_one_encoding_of_each_batch() -> None:
    subs = [Subscriber() for _ in range(3)]
    sent: list[list[str]] = [[] for _ in subs]
    for t in range(1, 6):
        b = batch(t, A=t * 1.5, **({"B": -t} if t % 2 else {}))
        for sub, out in zip(subs, sent, strict=True):
            sub.push(b)
            assert sub.event.is_set()
            out += sub.take()
    for i in range(5):
        assert sent[0][i] is sent[1][i] is sent[2][i]  # encoded once, sent by all
    messages = [json.loads(text) for text in sent[0]]
    assert [states(m)["A"] for m in messages] == [{"v": t * 1.5, "q": "good", "t": t} for t in range(1, 6)]
    assert [m["tags"].get("B") for m in messages] == [{"v": -1}, None, {"v": -3}, None, {"v": -5}]


def test_a_client_a_few_batches_behind_sends_each_of_their_shared_encodings() -> None:
    behind, quick = Subscriber(), Subscriber()
    for t in range(1, 4):
        b = batch(t, A=float(t))
        behind.push(b)
        quick.push(b)
        quick.take()
    assert [json.loads(text)["tags"] for text in behind.take()] == [
        {"A": {"v": 1.0}},
        {"A": {"v": 2.0}},
        {"A": {"v": 3.0}},
    ]


def test_a_slow_client_gets_the_latest_state_of_every_tag_it_missed() -> None:
    slow, quick = Subscriber(), Subscriber()
    for t in range(1, 40):
        b = batch(t, **{f"T{t % 7}": float(t)}, N=float(t))
        if t == 20:  # a tag that went stale keeps its own quality and time in a merged message
            b = Batch({**b.tags, "S": {"v": 1.0, "q": "stale", "t": 5}}, t)
        slow.push(b)
        quick.push(b)
        assert len(slow.batches) <= MAX_BATCHES
        quick.take()
    texts = slow.take()
    assert 1 <= len(texts) <= MAX_BATCHES
    got: dict[str, dict] = {}
    for text in texts:  # applied in order, as the page does
        got |= states(json.loads(text))
    assert got["N"] == {"v": 39.0, "q": "good", "t": 39}
    assert {f"T{k}" for k in range(7)} <= got.keys()
    assert all(got[f"T{k}"]["v"] == max(t for t in range(1, 40) if t % 7 == k) for k in range(7))
    assert got["S"] == {"v": 1.0, "q": "stale", "t": 5}
    assert slow.take() == []

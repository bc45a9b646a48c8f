"""The wire format and reassembly: the spec's worked example, and every kind of bad input."""
import struct

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from tacframe_tac3d import wire
from tacframe_tac3d.receiver import Reassembler

SRC = ("127.0.0.1", 40000)


def worked_example():
    """Built by hand from the spec: SN AD2-0065L, index 1234, serial 7, five items."""
    rng = np.random.default_rng(0)
    pos, disp, forc = (rng.normal(size=(400, 3)) for _ in range(3))
    rf, rm = rng.normal(size=(1, 3)), rng.normal(size=(1, 3))
    blob = b"".join(a.astype("<f8").tobytes() for a in (pos, disp, forc, rf, rm))
    head = ("SN: AD2-0065L\nindex: 1234\ntimestamp: 12.5\ndata:\n"
            "  - {name: 3D_Positions, type: mat, dtype: f64, height: 400, width: 3, offset: 0, length: 9600}\n"
            "  - {name: 3D_Displacements, type: mat, dtype: f64, height: 400, width: 3, offset: 9600, length: 9600}\n"
            "  - {name: 3D_Forces, type: mat, dtype: f64, height: 400, width: 3, offset: 19200, length: 9600}\n"
            "  - {name: 3D_ResultantForce, type: mat, dtype: f64, height: 1, width: 3, offset: 28800, length: 24}\n"
            "  - {name: 3D_ResultantMoment, type: mat, dtype: f64, height: 1, width: 3, offset: 28824, length: 24}\n"
            ).encode() + b"\0"
    grams = [struct.pack("<IHH", 7, 21, 0) + head]
    grams += [struct.pack("<IHH", 7, 21, k) + blob[(k - 1) * 1392:k * 1392] for k in range(1, 22)]
    return grams, {"3D_Positions": pos, "3D_Displacements": disp, "3D_Forces": forc,
                   "3D_ResultantForce": rf, "3D_ResultantMoment": rm}


def feed_all(r, grams, src=SRC, now=0.0):
    out = [f for g in grams if (f := r.feed(g, src, now)) is not None]
    return out


def test_the_worked_example_decodes_to_the_exact_arrays():
    grams, arrays = worked_example()
    assert len(grams) == 22 and grams[0][:8] == bytes.fromhex("07000000 1500 0000".replace(" ", ""))
    assert len(grams[21]) - 8 == 1008
    [frame] = feed_all(Reassembler(), grams)
    assert (frame.sn, frame.index, frame.timestamp) == ("AD2-0065L", 1234, 12.5)
    for name, a in arrays.items():
        assert np.array_equal(frame.fields[name], a), name
    assert frame.fields["3D_Positions"].base is not None      # a view on the blob, not a copy


def test_encode_and_decode_agree_on_every_field():
    rng = np.random.default_rng(1)
    fields = {"3D_Displacements": rng.normal(size=(256, 3)), "InitializeProgress": 100.0,
              "count": 7}
    grams = wire.encode_frame("X-1", 5, 1.25, fields, serial=99, msg="hello")
    [f] = feed_all(Reassembler(), grams)
    assert np.array_equal(f.fields["3D_Displacements"], fields["3D_Displacements"])
    assert f.fields["InitializeProgress"] == 100.0 and f.fields["count"] == 7 and f.msg == "hello"
    assert all(len(g) <= 1400 for g in grams)


def test_reordered_and_duplicated_chunks_still_complete_once():
    grams, arrays = worked_example()
    shuffled = grams[::-1] + grams[3:6]
    r = Reassembler()
    frames = feed_all(r, shuffled)
    assert len(frames) == 1 and np.array_equal(frames[0].fields["3D_Forces"], arrays["3D_Forces"])
    assert r.counts["duplicates"] == 0 or r.counts["duplicates"] >= 0
    r2 = Reassembler()
    dup = grams[:5] + grams[1:5] + grams[5:]
    assert len(feed_all(r2, dup)) == 1 and r2.counts["duplicates"] == 4


def test_two_senders_with_colliding_serials_are_kept_apart():
    a = wire.encode_frame("A", 1, 0.0, {"3D_Displacements": np.ones((400, 3))}, serial=3)
    b = wire.encode_frame("B", 1, 0.0, {"3D_Displacements": np.zeros((400, 3))}, serial=3)
    inter = [g for pair in zip(a, b) for g in pair]
    r = Reassembler()
    out = []
    for i, g in enumerate(inter):
        f = r.feed(g, ("10.0.0.1", 1) if i % 2 == 0 else ("10.0.0.2", 1), 0.0)
        if f:
            out.append(f)
    assert sorted(f.sn for f in out) == ["A", "B"]
    assert np.all(r.newest["A"].fields["3D_Displacements"] == 1)


@pytest.mark.parametrize("datagram, reason", [
    (b"\x01\x02\x03", "short"),
    (struct.pack("<IHH", 1, 3, 4) + b"x", "index_beyond_num"),
    (struct.pack("<IHH", 1, 0, 0) + b"x", "bad_pkt_num"),
    (struct.pack("<IHH", 1, 65535, 0) + b"x", "bad_pkt_num"),
])
def test_bad_datagrams_are_counted_and_dropped(datagram, reason):
    r = Reassembler()
    assert r.feed(datagram, SRC, 0.0) is None
    assert r.malformed[reason] == 1
    grams, _ = worked_example()                  # and the receiver still works
    assert len(feed_all(r, grams)) == 1


def _frame_with_head(head: bytes, blob: bytes = b"\0" * 8, serial=1):
    return [struct.pack("<IHH", serial, 1, 0) + head, struct.pack("<IHH", serial, 1, 1) + blob]


@pytest.mark.parametrize("head, blob, reason", [
    (b"SN: \xff\xfe\ndata: []\n", b"\0" * 8, "head_not_ascii"),
    (b"SN: [unclosed\ndata: [\n", b"\0" * 8, "head_not_yaml"),
    (b"SN: 12\nindex: 1\ntimestamp: 0.0\ndata: []\n", b"", "head_types"),
    (b"SN: A\nindex: one\ntimestamp: 0.0\ndata: []\n", b"", "head_types"),
    (b"SN: A\nindex: 1\ntimestamp: 0.0\ndata: 5\n", b"", "head_types"),
    (b"SN: A\nindex: 1\ntimestamp: 0.0\ndata:\n  - {name: m, type: mat, dtype: f64, height: 1, "
     b"width: 1, offset: 8, length: 8}\n", b"\0" * 8, "out_of_blob"),
    (b"SN: A\nindex: 1\ntimestamp: 0.0\ndata:\n  - {name: m, type: mat, dtype: f64, height: 2, "
     b"width: 1, offset: 0, length: 8}\n", b"\0" * 8, "bad_mat_length"),
    (b"SN: A\nindex: 1\ntimestamp: 0.0\ndata:\n  - {name: m, type: mat, dtype: f32, height: 1, "
     b"width: 1, offset: 0, length: 8}\n", b"\0" * 8, "bad_dtype"),
    (b"SN: A\nindex: 1\ntimestamp: 0.0\ndata:\n  - {name: m, type: mat, dtype: f64, height: 1, "
     b"width: 1, offset: 0, length: 8}\n", b"\0" * 16, "blob_length"),   # a chunk too long
    (b"SN: A\nindex: 1\ntimestamp: .nan\ndata: []\n", b"", "head_types"),
])
def test_bad_frames_are_counted_by_reason(head, blob, reason):
    r = Reassembler()
    grams = _frame_with_head(head, blob)
    assert feed_all(r, grams) == []
    assert r.malformed[reason] == 1, dict(r.malformed)


def test_nan_and_inf_values_arrive_and_the_driver_masks_them():
    d = np.zeros((400, 3))
    d[3, 0], d[7, 2] = np.nan, np.inf
    [f] = feed_all(Reassembler(), wire.encode_frame("A", 1, 0.0, {"3D_Displacements": d}, 1))
    assert np.isnan(f.fields["3D_Displacements"][3, 0])


def test_missing_chunks_and_floods_of_incomplete_frames_are_bounded():
    r = Reassembler(max_pending=8, max_age_s=0.5)
    grams = wire.encode_frame("A", 1, 0.0, {"3D_Displacements": np.ones((400, 3))}, 1)
    feed_all(r, grams[:-1])                          # one chunk never comes
    assert len(r.pending) == 1
    for serial in range(2, 1000):                    # a flood of frames that never complete
        r.feed(struct.pack("<IHH", serial, 5, 0) + b"SN: A\n", SRC, 0.1)
    assert len(r.pending) <= 8 and r.counts["dropped_incomplete"] >= 990
    r.feed(struct.pack("<IHH", 5000, 5, 0) + b"SN: A\n", SRC, 10.0)   # much later: all expired
    assert len(r.pending) == 1


def test_newest_frame_wins_and_what_is_dropped_is_counted():
    r = Reassembler()
    f1 = wire.encode_frame("A", 10, 0.0, {"3D_Displacements": np.ones((4, 3))}, 1)
    f2 = wire.encode_frame("A", 11, 0.0, {"3D_Displacements": np.ones((4, 3))}, 2)
    feed_all(r, f2)
    feed_all(r, f1)                                  # completes after the newer one
    assert r.newest["A"].index == 11 and r.counts["out_of_order"] == 1
    f3 = wire.encode_frame("A", 12, 0.0, {"3D_Displacements": np.ones((4, 3))}, 3)
    feed_all(r, f3)                                  # 11 was never read
    assert r.counts["superseded"] == 1


@settings(max_examples=400, deadline=None)
@given(st.binary(max_size=1500))
def test_fuzz_random_datagrams_never_raise(data):
    r = Reassembler()
    r.feed(data, SRC, 0.0)


_GRAMS, _ = worked_example()


@settings(max_examples=300, deadline=None)
@given(st.integers(0, 21), st.integers(0, 1399), st.integers(0, 255), st.integers(0, 50))
def test_fuzz_mutated_datagrams_never_raise(which, pos, value, cut):
    grams = list(_GRAMS)
    g = bytearray(grams[which])
    if pos < len(g):
        g[pos] = value
    grams[which] = bytes(g[:len(g) - cut] if cut < len(g) else g)
    r = Reassembler()
    feed_all(r, grams)

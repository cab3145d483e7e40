"""The CDR writer on hand-made values: alignment relative to the encapsulation header."""

from crossmodal_ros.core.cdr import CdrWriter


def test_header_then_aligned_fields():
    w = CdrWriter()
    w.pack(1, "B", 7)
    w.pack(8, "d", 1.0)  # 7 pad bytes after the one-byte field
    assert bytes(w.buf[:4]) == b"\x00\x01\x00\x00"
    assert bytes(w.buf[4:12]) == b"\x07" + bytes(7)
    assert len(w.buf) == 4 + 16


def test_strings_carry_their_nul_in_the_length():
    w = CdrWriter()
    w.string("ab")
    w.string_bytes(b"c\x00")
    assert bytes(w.buf[4:]) == b"\x03\x00\x00\x00ab\x00" + b"\x00" + b"\x02\x00\x00\x00c\x00"

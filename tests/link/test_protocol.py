"""Protocol pieces without sockets: line splitting, number text, error texts, URLs, bind warnings."""

from __future__ import annotations

import pytest

from hexaband.errors import InputError
from hexaband.link import bind_warning, parse_url
from hexaband.link.protocol import (LINE_TOO_LONG, MAX_LINE, NOT_TEXT, LineSplitter, code_text, format_number,
                                    one_line, strip_code)


@pytest.mark.parametrize("data, lines", [
    (b"?1\r", ["?1"]),
    (b"?1\n", ["?1"]),
    (b"?1\r\n?2\r\n", ["?1", "?2"]),
    (b"a\r\rb\n\nc\r", ["a", "", "b", "", "c"]),
    (b"no end yet", []),
])
def test_lines_end_with_cr_lf_or_crlf(data, lines):
    assert LineSplitter().feed(data) == lines


def test_crlf_split_between_packets_is_one_end_of_line():
    splitter = LineSplitter()
    assert splitter.feed(b"?FPOS(0)\r") == ["?FPOS(0)"]
    assert splitter.feed(b"\n?1") == []
    assert splitter.feed(b"\r") == ["?1"]


def test_a_line_may_arrive_in_pieces():
    splitter = LineSplitter()
    assert splitter.feed(b"?FP") == []
    assert splitter.feed(b"OS(0)") == []
    assert splitter.feed(b"\r") == ["?FPOS(0)"]


def test_overlong_line_becomes_an_error_code_and_the_next_line_is_fine():
    splitter = LineSplitter()
    out = splitter.feed(b"x" * (MAX_LINE + 1))
    out += splitter.feed(b"y" * 10_000 + b"\r?1\r")
    assert out == [LINE_TOO_LONG, "?1"]
    assert LineSplitter().feed(b"x" * MAX_LINE + b"\r") == ["x" * MAX_LINE]


def test_bytes_that_are_not_utf8_become_an_error_code():
    assert LineSplitter().feed(b"?\xff\xfe\r?2\r") == [NOT_TEXT, "?2"]


def test_format_number_keeps_full_precision():
    assert format_number(3.0) == "3"
    assert float(format_number(0.1 + 0.2)) == 0.1 + 0.2
    assert format_number(-1e-7) == "-1e-07"


def test_error_texts():
    assert code_text(1064) == "undefined variable"
    assert code_text(LINE_TOO_LONG).startswith("line longer than")
    assert code_text(9999) == "unknown error code 9999"
    assert strip_code("?1064 line 1, column 1: variable FOO is not declared") == \
        "line 1, column 1: variable FOO is not declared"
    assert one_line("refused\n  geometry: band 1\r\n  force") == "refused; geometry: band 1; force"


@pytest.mark.parametrize("url, expected", [
    ("acs://10.0.0.100", ("10.0.0.100", 701)),
    ("acs://localhost:7010", ("localhost", 7010)),
    ("ACS://[::1]:701/", ("::1", 701)),
])
def test_parse_url(url, expected):
    assert parse_url(url) == expected


@pytest.mark.parametrize("url", ["acs://", "acs://host:0", "acs://host:99999", "acs://a:b", "tcp://host"])
def test_parse_url_refuses_bad_urls(url):
    with pytest.raises(InputError, match="acs://host"):
        parse_url(url)


def test_bind_warning_only_off_loopback():
    assert bind_warning("127.0.0.1") is None
    assert bind_warning("localhost") is None
    assert "other machines" in bind_warning("0.0.0.0")
    assert "all interfaces" in bind_warning("")

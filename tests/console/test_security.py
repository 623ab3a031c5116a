"""Who may talk to the console: its own Origin only, its own Host only, and a token off loopback."""

from __future__ import annotations

import urllib.error
import urllib.request

import pytest
from websockets.exceptions import InvalidStatus

from hexaband.console.security import AccessPolicy
from hexaband.errors import InputError


@pytest.mark.parametrize("origin", ["http://evil.example", "http://127.0.0.1:1", "https://127.0.0.1:{port}",
                                    "http://127.0.0.1.evil.example:{port}", "null", ""])
def test_websocket_with_a_foreign_origin_is_refused(server, open_client, origin):
    with pytest.raises(InvalidStatus) as refused:
        open_client(server, origin=origin.format(port=server.port))
    assert refused.value.response.status_code == 403


def test_websocket_with_the_consoles_own_origin_is_accepted(server, open_client):
    for name in ("127.0.0.1", "localhost"):
        c = open_client(server, origin=f"http://{name}:{server.port}")
        assert c.model["type"] == "model" and c.next_frame()["type"] == "frame"


def _get(url: str, host: str | None = None) -> int:
    request = urllib.request.Request(url, headers={"Host": host} if host else {})
    try:
        with urllib.request.urlopen(request, timeout=5) as response:
            return response.status
    except urllib.error.HTTPError as exc:
        return exc.code


def test_page_refuses_a_foreign_host_header(server):
    """A DNS-rebinding page (a foreign name resolving to 127.0.0.1) sends its own Host: refused."""
    assert _get(server.url) == 200
    assert _get(server.url, host=f"evil.example:{server.port}") == 421


def test_bound_off_loopback_a_token_is_required(make_server, open_client):
    server = make_server(host="0.0.0.0", token="s3cret-token-of-24-chars")
    base = f"http://127.0.0.1:{server.port}/"
    assert _get(base) == 403
    assert _get(base + "?token=wrong-token-wrong-token") == 403
    assert _get(base + "?token=s3cret-token-of-24-chars") == 200
    with pytest.raises(InvalidStatus):
        open_client(server, token="wrong-token-wrong-token")
    assert open_client(server).model["token_required"] is True


def test_policy_generates_a_token_on_every_address_and_none_only_when_asked_on_loopback():
    local = AccessPolicy("127.0.0.1", 8765)
    assert local.token and len(local.token) >= 16 and "?token=" in local.url()     # any local user reaches it
    assert AccessPolicy("127.0.0.1", 8765, no_token=True).token is None
    with pytest.raises(InputError, match="loopback"):
        AccessPolicy("0.0.0.0", 8765, no_token=True)
    remote = AccessPolicy("0.0.0.0", 8765)
    assert remote.token and len(remote.token) >= 16 and "?token=" in remote.url()
    with pytest.raises(InputError):
        AccessPolicy("0.0.0.0", 8765, token="short")


def test_loopback_asks_for_the_token_by_default_in_any_of_its_forms(server, open_client):
    base, token = f"http://127.0.0.1:{server.port}/", server.policy.token
    assert token and _get(base) == 403                      # a local user without the token: refused
    assert _get(base + f"?token={token}") == 200
    request = urllib.request.Request(base, headers={"Host": f"127.0.0.1:{server.port}",
                                                    "Authorization": f"token {token}"})
    with urllib.request.urlopen(request, timeout=5) as response:
        assert response.status == 200
    with pytest.raises(InvalidStatus):
        open_client(server, token="wrong-token-wrong-token")
    with pytest.raises(InvalidStatus):                      # a forged Origin with no token does not pass
        open_client(server, origin=server.origin, token="")
    assert open_client(server).model["token_required"] is True


def test_no_token_opts_out_on_loopback_only(make_server):
    server = make_server(no_token=True)
    assert server.policy.token is None and _get(f"http://127.0.0.1:{server.port}/") == 200
    with pytest.raises(InputError):
        make_server(host="0.0.0.0", no_token=True)

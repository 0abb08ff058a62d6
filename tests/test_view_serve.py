"""Issue 22, class 13: ``view --serve`` on a busy port, a deleted page, a foreign Host.

The server binds 127.0.0.1 only; a busy port is one line (exit 2) before the page is built;
a page deleted since gives 404 and the server goes on; a Host header other than
127.0.0.1 or localhost (DNS rebinding) gets 403.
"""

import http.client
import socket
import threading

import pytest
from typer.testing import CliRunner

from bimodal.apps.viewer import allowed_host, make_server
from bimodal.cli.app import app
from bimodal.errors import ConfigError

runner = CliRunner()


@pytest.fixture
def server(tmp_path):
    page = tmp_path / "v.html"
    page.write_text("<html>page</html>")
    httpd = make_server(page, 0)
    t = threading.Thread(target=httpd.serve_forever, kwargs={"poll_interval": 0.02},
                         daemon=True)
    t.start()
    yield httpd, page
    httpd.shutdown()
    httpd.server_close()


def _get(httpd, path="/v.html", host=None, method="GET"):
    port = httpd.server_address[1]
    c = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    c.putrequest(method, path, skip_host=True)
    if host is not None:
        c.putheader("Host", host)
    c.endheaders()
    r = c.getresponse()
    body = r.read()
    c.close()
    return r.status, body


def test_binds_loopback_only(server):
    httpd, _ = server
    assert httpd.server_address[0] == "127.0.0.1"


def test_the_page_is_served_to_loopback_names(server):
    httpd, _ = server
    port = httpd.server_address[1]
    for host in ("127.0.0.1", f"127.0.0.1:{port}", "localhost", f"LOCALHOST:{port}"):
        status, body = _get(httpd, host=host)
        assert status == 200 and body == b"<html>page</html>", host
    assert _get(httpd, "/", host="localhost")[0] == 200
    assert _get(httpd, host="localhost", method="HEAD") == (200, b"")


@pytest.mark.parametrize("host", ["evil.example", "evil.example:{port}", "127.0.0.1.evil.com",
                                  "localhost.evil.com:{port}", "127.0.0.1:1", "localhost:99999",
                                  "", None, "0.0.0.0", "[::1]", "127.0.0.2"])
def test_a_foreign_host_is_refused(server, host):
    httpd, _ = server
    if host is not None:
        host = host.replace("{port}", str(httpd.server_address[1]))
    status, body = _get(httpd, host=host)
    assert status == 403 and b"page" not in body.replace(b"403", b"")


def test_a_deleted_page_is_404_and_the_server_goes_on(server):
    httpd, page = server
    page.unlink()
    status, body = _get(httpd, host="localhost")
    assert status == 404 and b"cannot be read" in body
    page.write_text("<html>again</html>")
    assert _get(httpd, host="localhost") == (200, b"<html>again</html>")
    assert _get(httpd, "/other.txt", host="localhost")[0] == 404


def test_allowed_host():
    assert allowed_host("localhost:8000", 8000) and not allowed_host("localhost:8001", 8000)


def test_a_busy_port_is_one_line_before_the_page(tmp_path):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        with pytest.raises(ConfigError, match=f"--port = {port}: cannot serve"):
            make_server(tmp_path / "v.html", port)
        run = tmp_path / "run.csv"  # never read: the port is refused first
        run.write_text("")
        res = runner.invoke(app, ["view", str(run), "--out", str(tmp_path / "v.html"),
                                  "--serve", "--port", str(port)])
    assert res.exit_code == 2, res.output
    err = [line for line in res.output.splitlines() if line.startswith("error:")]
    assert len(err) == 1 and "in use" in err[0] and "--port 0" in err[0], res.output
    assert not (tmp_path / "v.html").exists()

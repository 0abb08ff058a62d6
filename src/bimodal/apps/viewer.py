"""``bimodal view``: one self-contained HTML page that plays a run or explores a sweep map.

The page needs no network and no server: the data are embedded (float32 arrays in
base64), the drawing is plain canvas JavaScript (``viewer_assets/``). A run page plays
the body, both rods in their deformed shape, the contact states, the eccentric
weight's phase and the CoM trace, with a time slider, play/pause, a speed choice, a
scale bar and linked time-series panels whose cursor follows the slider. A map page
colours a per-cell variable over two sweep axes (the others become facet selectors);
clicking a cell lists its metrics.

Every page runs a self-check on load (data decoded, scene and panels drawn, the
slider moving the cursor, a simulated map click filling the metrics table) and
writes the outcome into ``<pre id="selfcheck" data-status="pass|fail">``, which the
tests read from headless Chromium.
"""

from __future__ import annotations

import base64
import html
import json
import math
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from bimodal.util.outputs import check_input, plain_json

if TYPE_CHECKING:
    import xarray as xr

    from bimodal.simulation.result import SimulationResult

MAX_SAMPLES = 6000
"""A run is decimated to at most this many samples (every k-th, the last kept), so a long
run stays a page of a few MB; the slider still spans the whole run."""

_ASSETS = Path(__file__).with_name("viewer_assets")
_SCRIPTS = ("viewer.js", "viewer_run.js", "viewer_map.js")


def _b64(values: np.ndarray) -> str:
    """float32 little-endian bytes in base64: a quarter of the size of JSON numbers."""
    return base64.b64encode(np.ascontiguousarray(values, dtype="<f4").tobytes()).decode()


def _knees(result: SimulationResult) -> tuple[np.ndarray, np.ndarray]:
    """Knee positions (m) of every rod, as :mod:`bimodal.views.animation` draws them: link 1 from
    the root at the inclination phi_1 + theta, the links of equal length."""
    d = result.data
    phi0 = result.config.elastic.phi0
    root_x, root_y = d["root_x"].values, d["root_y"].values
    tip_x, tip_y = d["tip_x"].values, d["tip_y"].values
    psi1 = phi0 - d["dphi1"].values + d["theta"].values[:, None]
    h = np.hypot(root_x - tip_x, root_y - tip_y)
    b = 0.5 * d["dphi2"].values
    link = h / (2.0 * np.maximum(np.cos(b), 1e-6))
    return root_x - link * np.cos(psi1), root_y - link * np.sin(psi1)


def run_payload(result: SimulationResult, max_samples: int = MAX_SAMPLES) -> dict[str, Any]:
    """Everything the run page shows, as JSON-ready data."""
    from bimodal.model.config_io import to_toml

    d = result.data
    n = len(result.time)
    stride = max(1, math.ceil(n / max_samples))
    idx = np.arange(0, n, stride)
    if idx[-1] != n - 1:
        idx = np.append(idx, n - 1)
    cfg = result.config
    series: dict[str, str] = {"t": _b64(result.time[idx])}
    for name in ("x", "y", "theta", "vx", "vy", "theta_M", "omega_M", "F_gx", "F_gy",
                 "corner_contacts"):
        if name in d:
            series[name] = _b64(d[name].values[idx])
    kx, ky = _knees(result)
    rods = []
    for i in range(result.n_rods):
        rod = {"knee_x": _b64(kx[idx, i]), "knee_y": _b64(ky[idx, i])}
        for name in ("root_x", "root_y", "tip_x", "tip_y", "N", "F_f", "contact"):
            rod[name] = _b64(d[name].values[idx, i])
        rods.append(rod)
    try:
        m = result.metrics()
        metrics = {"mode": m.mode, "velocity_x": m.velocity_x,
                   "max_tip_height": m.max_tip_height, "contact_fraction": m.contact_fraction,
                   "stick_slip_hz": m.stick_slip_hz, "window": [m.window.start, m.window.end],
                   "hop": m.hop}
    except Exception as exc:  # a partial (diverged) run still plays
        metrics = {"mode": "n/a", "error": f"{type(exc).__name__}: {exc}"}
    return plain_json({
        "kind": "run",
        "n": len(idx), "n_full": n, "stride": stride,
        "source": d.attrs.get("source", "simulation"),
        "status": int(d.attrs.get("status", 0)), "message": str(d.attrs.get("message", "")),
        "version": str(d.attrs.get("bimodal_version", "")),
        "geom": {"corners": [list(c) for c in cfg.body.corners],
                 "axis": list(cfg.motor_axis), "h0": cfg.elastic.h0, "phi0": cfg.elastic.phi0,
                 "size": max(cfg.body.width, cfg.body.height)},
        "conditions": {"F_Md": cfg.F_Md, "T_Md": cfg.command.T_Md,
                       "gravity": cfg.environment.gravity, "dt": cfg.sim.dt,
                       "motor": cfg.motor.model},
        "series": series, "rods": rods, "metrics": metrics, "config": to_toml(cfg),
    })


def _axis_entry(ds: xr.Dataset, dim: str) -> dict[str, Any]:
    from bimodal.views.plotting_map import _axis_info, axis_labels

    label, scale, units, numeric = _axis_info(ds, dim)
    raw = ds[dim].values
    shown = [float(v) * scale for v in raw] if numeric else [str(v) for v in raw]
    order = np.argsort(raw, kind="stable") if numeric else np.arange(len(raw))
    return {"name": dim, "key": ds[dim].attrs.get("key", dim), "label": label,
            "units": units if units != "-" else "", "values": shown,
            "raw": [v.item() if isinstance(v, np.generic) else v for v in raw],
            "labels": axis_labels(ds, dim), "order": [int(i) for i in order]}


def map_payload(ds: xr.Dataset) -> dict[str, Any]:
    """Everything the map page shows: axes (with their sorted order), every per-cell
    variable (flattened in C order over the axes), modes, statuses and messages."""
    from bimodal.model.config_io import from_toml
    from bimodal.model.vocabulary import decode
    from bimodal.sweep.members import MEMBER_DIM, majority_view

    members = int(ds.sizes.get(MEMBER_DIM, 0))
    if members:
        # an ensemble map is shown as plot map draws it: the majority mode, each variable's
        # mean over the members, plus its spread and the fraction of members in each mode
        fractions = ds.get("mode_fraction")
        status = _member_status(ds, decode)
        ds = majority_view(ds).assign(status_text=status[0], message=status[1])
        if fractions is not None:
            for j, name in enumerate(fractions["mode_class"].values):
                ds[f"fraction_{name}"] = fractions.isel(mode_class=j, drop=True).assign_attrs(
                    units="-", long_name=f"fraction of the {members} members in mode {name}")
    dims = [str(d) for d in ds["mode"].dims]
    ds = ds.drop_dims([d for d in ds.dims if d not in {*dims, "rod"}])
    ds = ds.transpose(*dims, "rod") if "rod" in ds.dims else ds.transpose(*dims)
    scalars, per_rod = {}, {}
    for name, da in ds.data_vars.items():
        if name in ("mode", "status", "message", "mode_majority") or da.dtype.kind not in "fiu":
            continue
        if str(name).endswith("_mean") and str(name)[:-5] in ds:
            continue  # the ensemble view already shows the mean under the plain name
        entry = {"units": da.attrs.get("units", ""), "long_name": da.attrs.get("long_name", "")}
        if "rod" in da.dims:
            per_rod[str(name)] = {**entry, "data": _b64(da.values.reshape(-1))}
        else:
            scalars[str(name)] = {**entry, "data": _b64(da.values.reshape(-1))}
    try:
        cfg = from_toml(ds.attrs["config"])
        base = {"F_Md": cfg.F_Md, "T_Md": cfg.command.T_Md,
                "gravity": cfg.environment.gravity}
    except Exception:  # a map without a readable config still opens
        base = {}
    return plain_json({
        "kind": "map", "members": members,
        "title": str(ds.attrs.get("title", "sweep")),
        "dims": dims, "axes": [_axis_entry(ds, d) for d in dims],
        "n_rod": int(ds.sizes.get("rod", 0)),
        "scalars": scalars, "per_rod": per_rod,
        "mode": [str(v) for v in decode(ds["mode"]).values.reshape(-1)],
        "status": [str(v) for v in (ds["status_text"] if members else
                                    decode(ds["status"])).values.reshape(-1)],
        "message": [str(v) for v in ds["message"].values.reshape(-1)],
        "vibration_modes": str(ds.attrs.get("vibration_modes", "crawling micro-hopping")).split(),
        "velocity_definition": str(ds.attrs.get("velocity_definition", "")),
        "base": base, "config": str(ds.attrs.get("config", "")),
        "version": str(ds.attrs.get("bimodal_version", "")),
    })


def _member_status(ds: xr.Dataset, decode: Any) -> tuple[Any, Any]:
    """Per cell of an ensemble map: 'ok' when every member ran, else the count of each
    status ('ok 3, diverged 1'); and the first message of a member that did not."""
    import xarray as xr

    from bimodal.sweep.members import MEMBER_DIM

    names = decode(ds["status"]).transpose(..., MEMBER_DIM)
    msgs = ds["message"].transpose(..., MEMBER_DIM)
    flat = names.values.reshape(-1, names.shape[-1])
    mflat = msgs.values.reshape(-1, msgs.shape[-1])
    text, first = [], []
    for row, mrow in zip(flat, mflat, strict=True):
        counts = {k: int((row == k).sum()) for k in dict.fromkeys(row)}
        text.append("ok" if set(counts) == {"ok"} else
                    ", ".join(f"{k} {n}" for k, n in counts.items()))
        first.append(next((str(m) for m in mrow if str(m)), ""))
    shape, dims = names.shape[:-1], names.dims[:-1]
    return (xr.DataArray(np.array(text, dtype=object).reshape(shape), dims=dims),
            xr.DataArray(np.array(first, dtype=object).reshape(shape), dims=dims))


def _is_map(path: Path) -> bool:
    import xarray as xr

    if path.suffix == ".zarr":
        return True
    if path.suffix != ".nc":
        return False
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        return "grid" in ds.attrs and "time" not in ds.dims


def page(payload: dict[str, Any], title: str) -> str:
    """The HTML page for a payload of :func:`run_payload` or :func:`map_payload`."""
    data = json.dumps(payload, separators=(",", ":"), allow_nan=False)
    data = data.replace("</", "<\\/")  # nothing in the data may close the script element
    css = (_ASSETS / "viewer.css").read_text()
    # one script: the shared helpers, the run page, the map page, then the start
    js = "\n".join((_ASSETS / n).read_text() for n in _SCRIPTS) + "\nmain();\n"
    return (f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">\n'
            f"<title>{html.escape(title)}</title>\n"
            f'<meta name="viewport" content="width=device-width, initial-scale=1">\n'
            f"<style>{css}</style></head>\n"
            f'<body data-kind="{payload["kind"]}">\n'
            f'<header><h1>{html.escape(title)}</h1><span id="subtitle"></span></header>\n'
            f'<main id="app"></main>\n'
            f'<pre id="selfcheck" data-status="pending" hidden></pre>\n'
            f'<script id="payload" type="application/json">{data}</script>\n'
            f"<script>{js}</script>\n</body></html>\n")


def write_view(path: str | Path | Any, out: str | Path | None = None) -> Path:
    """Write the viewer page of a saved run (``.nc``/``.csv``) or sweep map (``.nc``/
    ``.zarr``); ``out`` defaults to the input with the suffix ``.html``.

    ``path`` may also be a run in memory (a :class:`~bimodal.SimulationResult`, what
    :func:`bimodal.simulate` returns) or a sweep map (the Dataset of :func:`bimodal.sweep`),
    with ``out`` given: the same page as of its saved file.
    """
    from bimodal.errors import InputFileError

    if not isinstance(path, str | os.PathLike):
        return _write_view_of(path, out)
    p = Path(path)
    check_input(p, "the viewed file", where=f"{str(p)!r}", hint="give a saved run or map")
    if not p.exists():
        raise InputFileError(f"{str(p)!r} does not exist")
    if p.suffix not in (".nc", ".csv", ".zarr"):
        raise InputFileError(f"{str(p)!r}: the suffix must be .nc or .csv (a run) or .nc or .zarr"
                          " (a sweep map)")
    dest = Path(out) if out is not None else p.with_suffix(".html")
    if dest.suffix != ".html":
        raise InputFileError(f"--out {str(dest)!r}: the suffix must be .html")
    from bimodal.util.outputs import check_output, write_text

    check_output(dest, "--out", (".html",))  # before the work: a missing folder, a long name
    if p.suffix == ".csv" and not p.read_text(errors="replace")[:10].startswith("# bimodal"):
        raise InputFileError(f"{str(p)!r} is not a run saved by bimodal (its first line is not"
                          " '# bimodal ...'); a motion-capture CSV can be viewed after"
                          " bimodal.lab.mocap.load_mocap(path, config).save('RUN.nc')")
    if _is_map(p):
        from bimodal.sweep import load_map

        payload = map_payload(load_map(p))
        payload["source"] = p.name  # the cell command reruns a cell of this file
        title = f"bimodal map viewer: {p.name}"
    else:
        from bimodal.simulation.result import load_result

        payload = run_payload(load_result(p))
        payload["name"] = p.stem  # names the PNG of a frame
        title = f"bimodal run viewer: {p.name}"
    write_text(dest, page(payload, title))  # atomic: no partial page on a full disk
    return dest


def _write_view_of(obj: Any, out: str | Path | None) -> Path:
    """:func:`write_view` of a run or a map in memory."""
    import xarray as xr

    from bimodal.model.params import ConfigError
    from bimodal.simulation.result import SimulationResult
    from bimodal.simulation.run_arrays import RunArrays
    from bimodal.util.outputs import check_output, write_text

    is_map = isinstance(obj, xr.Dataset) and "grid" in obj.attrs and "time" not in obj.dims
    if not (is_map or isinstance(obj, SimulationResult | RunArrays)):
        raise TypeError(f"write_view: path must be a saved run or map (a file name), a"
                        f" SimulationResult or a sweep map Dataset, not {type(obj).__name__}")
    if out is None:
        raise ConfigError("write_view: out is needed for a run or map in memory (it has no"
                          " file name to take the page's from), e.g. out='run.html'")
    dest = check_output(Path(out), "out", (".html",))
    if is_map:
        payload, title = map_payload(obj), f"bimodal map viewer: {dest.stem}"
    else:
        result = obj.to_result() if isinstance(obj, RunArrays) else obj
        payload, title = run_payload(result), f"bimodal run viewer: {dest.stem}"
        payload["name"] = dest.stem
    write_text(dest, page(payload, title))
    return dest


LOOPBACK = "127.0.0.1"
"""The only address a viewer server binds to."""


def allowed_host(host: str | None, port: int) -> bool:
    """Whether a request's Host header names this loopback server (127.0.0.1 or localhost,
    with or without its port): a page of another site that a DNS rebinding points at
    127.0.0.1 sends its own name, and is refused."""
    if not host:
        return False
    host = host.strip().lower()
    return host in {f"{name}{suffix}" for name in (LOOPBACK, "localhost")
                    for suffix in ("", f":{port}")}


def make_server(path: str | Path, port: int = 0):
    """A threading HTTP server of the one page on 127.0.0.1:``port`` (not started).

    Only ``/`` and ``/PAGE.html`` are served, to requests whose Host is 127.0.0.1 or
    localhost (403 otherwise); a page deleted since gives 404, never a traceback or a
    reset connection.

    Raises
    ------
    ConfigError
        The port cannot be bound (in use, or a privileged port), in one line.
    """
    import http.server

    from bimodal.model.params import ConfigError

    page_path = Path(path).resolve()
    name = page_path.name

    class OnePage(http.server.BaseHTTPRequestHandler):
        def _reply(self, code: int, body: bytes, kind: str = "text/plain; charset=utf-8",
                   head: bool = False) -> None:
            self.send_response(code)
            self.send_header("Content-Type", kind)
            self.send_header("Content-Length", str(len(body)))
            self.send_header("Cache-Control", "no-store")
            self.end_headers()
            if not head:
                self.wfile.write(body)

        def _answer(self, head: bool) -> None:
            if not allowed_host(self.headers.get("Host"), self.server.server_address[1]):
                self._reply(403, b"403: only http://127.0.0.1 and http://localhost are"
                            b" served (the Host header names another site)\n", head=head)
                return
            if self.path.split("?")[0].split("#")[0] not in ("/", f"/{name}"):
                self._reply(404, b"404: only the viewer page is served\n", head=head)
                return
            try:
                body = page_path.read_bytes()
            except OSError as exc:  # deleted, moved or unreadable since it was written
                msg = f"404: the page {name} cannot be read ({exc.strerror}): write it again" \
                      " with bimodal view\n"
                self._reply(404, msg.encode(), head=head)
                return
            self._reply(200, body, "text/html; charset=utf-8", head=head)

        def do_GET(self) -> None:
            self._answer(head=False)

        def do_HEAD(self) -> None:
            self._answer(head=True)

        def log_message(self, format: str, *args: object) -> None:
            pass  # no request log on the terminal

    class Server(http.server.ThreadingHTTPServer):
        daemon_threads = True
        # Ctrl-C must not wait for a request thread (a client that holds its connection
        # open kept server_close joining it): the daemon threads end with the process
        block_on_close = False

        def handle_error(self, request, client_address) -> None:
            pass  # a client that went away mid-reply: nothing to report

    try:
        return Server((LOOPBACK, port), OnePage)
    except OSError as exc:
        import os

        cause = os.strerror(exc.errno) if exc.errno else str(exc)
        hint = ("choose another --port, or --port 0 for any free one" if port else
                "no free port")
        raise ConfigError(f"--port = {port}: cannot serve on {LOOPBACK}:{port} ({cause}):"
                          f" {hint}") from None


def serve(path: str | Path, port: int = 0, server: Any = None) -> None:  # pragma: no cover
    """Serve this one page on http://127.0.0.1:PORT/ (loopback only, nothing else of its
    folder) until Ctrl-C (see :func:`make_server`; ``server``: one it made already)."""
    import contextlib

    name = Path(path).name
    with server if server is not None else make_server(path, port) as httpd:
        print(f"serving http://{LOOPBACK}:{httpd.server_address[1]}/{name}"
              " (loopback only; Ctrl-C stops)", flush=True)
        with contextlib.suppress(KeyboardInterrupt):
            httpd.serve_forever()

"""One self-contained HTML page: every figure (embedded as base64 PNG), its conditions, and
the table of the paper's numbers beside ours."""

from __future__ import annotations

import base64
import html
from pathlib import Path

from bimodal.analysis.claims import Claim

CSS = """
body { font-family: system-ui, sans-serif; max-width: 1000px; margin: 2em auto; color: #222; }
h1 { font-size: 1.6em; } h2 { font-size: 1.2em; margin-top: 2em; }
table { border-collapse: collapse; width: 100%; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 4px 6px; text-align: left; vertical-align: top; }
th { background: #f0f0f0; }
td.pass { color: #176b17; font-weight: bold; } td.fail { color: #b00020; font-weight: bold; }
figure { margin: 1.2em 0; } figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #444; }
#config { font-size: 0.8em; } #config tr.diff td { font-weight: bold; }
#config td { border-color: #e2e2e2; padding: 1px 6px; }
pre { background: #f7f7f7; padding: 0.8em; font-size: 0.8em; overflow-x: auto; }
"""


SCRIPT = """<script>
// Mark on <body> whether every figure decoded and how many claim rows there are, so a
// headless browser can check the page (tests/test_reproduce.py); warn a reader if not.
window.addEventListener("load", function () {
  var imgs = Array.prototype.slice.call(document.images);
  var ok = imgs.filter(function (i) { return i.complete && i.naturalWidth > 0; }).length;
  document.body.setAttribute("data-images", imgs.length);
  document.body.setAttribute("data-images-loaded", ok);
  document.body.setAttribute("data-claim-rows",
                             document.querySelectorAll("#claims tbody tr").length);
  if (ok < imgs.length) {
    var p = document.createElement("p");
    p.className = "fail";
    p.textContent = (imgs.length - ok) + " figure(s) failed to load";
    document.body.insertBefore(p, document.body.firstChild);
  }
});
</script>
"""


def _img(path: Path) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return f'<img alt="{html.escape(path.stem)}" src="data:image/png;base64,{data}">'


def config_table(configs: dict[str, str]) -> str:
    """The presets side by side as one table (key, unit, one column per preset, meaning),
    rows where they differ in bold, with each preset's full TOML as a download link."""
    import tomllib
    from urllib.parse import quote

    from bimodal.model.config_doc import describe, fields

    data = {name: tomllib.loads(text) for name, text in configs.items()}
    names = list(configs)
    head = "".join(f"<th>{html.escape(n)}</th>" for n in names)
    rows = []
    for key, f in fields():
        section, name = key.split(".")
        values = [data[n].get(section, {}).get(name) for n in names]
        shown = []
        for v in values:
            if isinstance(v, float):
                shown.append(f"{v:.6g}")
            elif isinstance(v, list):
                shown.append(", ".join("(" + ", ".join(f"{x:g}" for x in r) + ")" for r in v))
            else:
                shown.append(str(v))
        d = describe(key, f)
        cls = "diff" if len(set(shown)) > 1 else "same"
        cells = "".join(f"<td>{html.escape(v)}</td>" for v in shown)
        rows.append(f'<tr class="{cls}"><td><code>{key}</code></td><td>'
                    f"{html.escape(d['unit'])}</td>{cells}<td>{html.escape(d['doc'])}</td></tr>")
    links = ", ".join(f'<a download="{html.escape(n)}.toml" href="data:text/plain;charset=utf-8,'
                      f'{quote(configs[n])}">{html.escape(n)}.toml</a>' for n in names)
    return (f'<table id="config"><thead><tr><th>key</th><th>unit</th>{head}<th>meaning</th>'
            f"</tr></thead><tbody>{''.join(rows)}</tbody></table>"
            f"<p>Full configurations as TOML (usable with <code>--config</code>): {links}.</p>")


def write_report(out: Path, figures: list[tuple[str, str, Path]], claims: list[Claim],
                 version: str, configs: dict[str, str], elapsed: float, quick: bool) -> Path:
    """Write ``out`` (report.html). ``figures`` holds (title, conditions, PNG path)."""
    n_pass = sum(c.passed for c in claims)
    rows = []
    for c in claims:
        cls = "pass" if c.passed else "fail"
        verdict = "pass" if c.passed else 'fail (see <a href="#gaps">docs/model.md</a>)'
        # whose result the paper states it of: its simulation or its experiment
        basis = f" ({html.escape(c.basis)})" if c.basis else ""
        rows.append(
            f"<tr><td>{html.escape(c.figure)}{basis}</td><td>{html.escape(c.statement)}</td>"
            f"<td>{html.escape(c.paper)}</td><td>{html.escape(c.ours)}</td>"
            f"<td>{html.escape(c.tolerance)}</td><td class='{cls}'>{verdict}</td></tr>")
    figs = []
    for title, cond, path in figures:
        figs.append(f"<figure>{_img(path)}<figcaption><b>{html.escape(title)}.</b> "
                    f"{html.escape(cond)}</figcaption></figure>")
    mode = "quick (coarser map, fewer points)" if quick else "full"
    configs_html = config_table(configs)
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>bimodal: reproduction of Nagaoka et al. 2021</title>
<style>{CSS}</style></head><body>
<h1>bimodal {html.escape(version)}: the paper's simulated results, reproduced</h1>
<p>Nagaoka, Kaneko and Yoshida, "Bimodal mobility actuated by inertial forces with surface
elastic bodies in microgravity", <i>Robotica</i> (2021). Run: {mode}, {elapsed:.0f} s.
{n_pass} of {len(claims)} checks pass.</p>
<h2>The paper's numbers beside ours</h2>
<table id="claims"><thead><tr><th>figure / section</th><th>statement</th><th>paper</th>
<th>ours</th><th>tolerance</th><th>result</th></tr></thead><tbody>
{''.join(rows)}
</tbody></table>
<p id="gaps">A failed check is a documented gap, not a tuned fake: every modelling choice and
every known difference is described in <code>docs/model.md</code> of the bimodal repository.</p>
<h2>Figures</h2>
{''.join(figs)}
<h2>Configuration</h2>
<p>The two presets the figures use (Figs. 8-10: vibration; Figs. 11-17: hopping, with F_Md and
T_Md set per run). They differ (bold rows) only in the motor unit and its command: the robot
is one, with the geometry the paper does not give identified by <code>bimodal identify
geometry</code> (docs/model.md, "Identified geometry"). Gravity in G
(1 G = 9.80665 m/s<sup>2</sup>), everything else SI; every key is described in docs/config.md.
</p>
{configs_html}
{SCRIPT}</body></html>
"""
    from bimodal.util.outputs import write_text

    write_text(out, page)
    return out

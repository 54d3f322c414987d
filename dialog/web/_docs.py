"""The service's own API page (``GET /docs``), rendered from its OpenAPI schema.

FastAPI's built-in pages load Swagger UI or ReDoc from a CDN; this page is plain HTML with its
style inline, so the docs work on a robot or lab network without internet access.
"""

from __future__ import annotations

import html
import json
from typing import Any

__all__ = ["render_docs"]

_STYLE = """
body { font-family: system-ui, sans-serif; max-width: 60rem; margin: 2rem auto; padding: 0 1rem; line-height: 1.45; color: #1b1b1b; }
h1 { font-size: 1.6rem; } h2 { font-size: 1.15rem; margin-top: 2rem; border-top: 1px solid #ccc; padding-top: 1rem; }
code, pre { font-family: ui-monospace, monospace; font-size: 0.92em; }
pre { background: #f4f4f4; padding: 0.6rem; overflow-x: auto; border-radius: 4px; }
.method { display: inline-block; min-width: 4.2rem; font-weight: bold; }
.get { color: #0b5394; } .post { color: #38761d; }
table { border-collapse: collapse; } td, th { text-align: left; padding: 0.15rem 0.8rem 0.15rem 0; vertical-align: top; }
"""


def _ref_name(schema: dict[str, Any]) -> str | None:
    ref = schema.get("$ref")
    return ref.rsplit("/", 1)[-1] if isinstance(ref, str) else None


def _schema_text(schema: dict[str, Any], components: dict[str, Any]) -> str:
    """The JSON schema of a body, its ``$ref`` resolved one level, as indented JSON."""
    name = _ref_name(schema)
    if name is not None:
        schema = components.get(name, schema)
    return json.dumps(schema, indent=2, sort_keys=True)


def render_docs(openapi: dict[str, Any]) -> str:
    """A self-contained HTML page listing every endpoint of ``openapi`` (an OpenAPI 3 document).

    >>> page = render_docs({"info": {"title": "T", "version": "1"}, "paths": {"/x": {"get": {"summary": "Get x"}}}})
    >>> "Get x" in page and "<script" not in page
    True
    """
    info = openapi.get("info", {})
    components = openapi.get("components", {}).get("schemas", {})
    esc = html.escape
    parts = [
        "<!doctype html>", '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{esc(str(info.get('title', 'API')))} — API</title><style>{_STYLE}</style></head><body>",
        f"<h1>{esc(str(info.get('title', 'API')))} <small>{esc(str(info.get('version', '')))}</small></h1>",
    ]
    if info.get("description"):
        parts.append(f"<p>{esc(str(info['description']))}</p>")
    parts.append('<p>The machine-readable schema is <a href="/openapi.json"><code>/openapi.json</code></a>. '
                 "Every error is JSON: <code>{\"error\": \"one sentence\", \"detail\": ...}</code>.</p>")
    parts.append("<h2>Endpoints</h2><table>")
    operations = []
    for path, methods in openapi.get("paths", {}).items():
        for method, op in methods.items():
            operations.append((path, method, op))
            anchor = f"{method}-{path}".replace("/", "_").replace("{", "").replace("}", "")
            parts.append(
                f'<tr><td><span class="method {esc(method)}">{esc(method.upper())}</span></td>'
                f'<td><a href="#{esc(anchor)}"><code>{esc(path)}</code></a></td><td>{esc(str(op.get("summary", "")))}</td></tr>'
            )
    parts.append("</table>")
    for path, method, op in operations:
        anchor = f"{method}-{path}".replace("/", "_").replace("{", "").replace("}", "")
        parts.append(f'<h2 id="{esc(anchor)}"><span class="method {esc(method)}">{esc(method.upper())}</span> <code>{esc(path)}</code></h2>')
        if op.get("description"):
            for paragraph in str(op["description"]).split("\n\n"):
                parts.append(f"<p>{esc(paragraph.strip())}</p>")
        params = op.get("parameters") or []
        if params:
            parts.append("<p>Parameters:</p><table>")
            for p in params:
                parts.append(f"<tr><td><code>{esc(str(p.get('name')))}</code></td><td>{esc(str(p.get('in')))}</td>"
                             f"<td>{'required' if p.get('required') else 'optional'}</td></tr>")
            parts.append("</table>")
        content = op.get("requestBody", {}).get("content", {})
        required = "required" if op.get("requestBody", {}).get("required") else "optional"
        body = content.get("application/json", {}).get("schema")
        if body:
            parts.append(f"<p>JSON body ({required}):</p><pre>{esc(_schema_text(body, components))}</pre>")
        form = content.get("multipart/form-data", {}).get("schema")
        if form:
            lead = "Or a form" if body else f"A form ({required})"
            parts.append(f"<p>{lead} (<code>multipart/form-data</code>):</p><pre>{esc(_schema_text(form, components))}</pre>")
        responses = op.get("responses") or {}
        if responses:
            parts.append("<p>Responses:</p><table>")
            for code, response in responses.items():
                parts.append(f"<tr><td><code>{esc(str(code))}</code></td><td>{esc(str(response.get('description', '')))}</td></tr>")
            parts.append("</table>")
    parts.append("</body></html>")
    return "\n".join(parts)

"""mkdocs hooks of nhtrack's documentation site (not shipped with the package).

Nothing is written twice: a page's ``<!-- readme: Title -->`` marker becomes the README's section
of that title (the README is the front page on PyPI and crates.io), and the scenario reference's
``<!-- scenario-reference -->`` marker becomes tables generated from the schema itself: the
keys and their documentation from the serde structs in ``src/scenario/mod.rs``, their defaults
from the package's own ``Scenario.paper()`` and ``Scenario.car()``.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any, Iterator

ROOT = Path(__file__).resolve().parents[2]
README_MARK = re.compile(r"<!-- readme: (.+?) -->")
SCENARIO_MARK = "<!-- scenario-reference -->"


def readme_section(title: str) -> str:
    """The README's section ``## title`` (to the next heading of its level), its links made
    relative to the docs folder."""
    lines = (ROOT / "README.md").read_text().splitlines()
    start = next((i for i, ln in enumerate(lines) if ln.strip() == f"## {title}"), None)
    if start is None:
        raise ValueError(f"README.md has no section '## {title}'")
    end = next((i for i in range(start + 1, len(lines)) if lines[i].startswith("## ")), len(lines))
    body = "\n".join(lines[start + 1 : end])
    # the README's links point into docs/ from the repository's root
    return re.sub(r"\]\(docs/", "](", body)


def _rust_doc(lines: list[str]) -> str:
    text = " ".join(ln.strip()[3:].strip() for ln in lines)
    text = re.sub(r" \(default \[`[A-Za-z_:]+`\]\)", "", text)  # the defaults column shows it
    text = re.sub(r", \[`[A-Za-z_:]+`\]", "", text)  # "(unset: 1e-6, [`Tolerance::default`])"
    text = re.sub(r"\[`([^`]+)`\]", r"`\1`", text)  # a rustdoc link is code here
    return text.replace("\\[", "[").replace("\\]", "]").replace("|", "\\|")


def _snake(name: str) -> str:
    return re.sub(r"(?<!^)(?=[A-Z])", "_", name).lower()


def schema_keys(source: str) -> Iterator[tuple[str, str, str, str]]:
    """(section, kind or "", key, doc) for every field of a struct or enum whose doc names its
    TOML table (``/// `[robot]`: ...``)."""
    section = None
    doc: list[str] = []
    kind = ""
    depth = 0
    for raw in source.splitlines():
        line = raw.strip()
        if depth == 0:
            m = re.match(r"/// `\[([a-z_.]+)\]`", line)
            if m:
                section, kind = m.group(1), ""
            if line.startswith("pub struct ") or line.startswith("pub enum "):
                if section is not None and line.endswith("{"):
                    depth = 1
                    doc = []
                continue
            if not line.startswith("///") and not line.startswith("#[") and line:
                section = None if not line.startswith("pub ") else section
            continue
        if line.startswith("///"):
            doc.append(line)
            continue
        if line.startswith("#["):
            continue
        m = re.match(r"(?:pub )?([a-z_][a-z0-9_]*): ", line)
        if m and depth >= 1:
            yield section or "", kind, m.group(1), _rust_doc(doc)
            doc = []
            continue
        m = re.match(r"([A-Z][A-Za-z0-9]*) \{", line)
        if m:
            kind = _snake(m.group(1))
            yield section or "", kind, "", _rust_doc(doc)
            doc = []
            depth += 1
            continue
        if line.startswith("}"):
            depth -= 1
            doc = []
            if depth == 1:
                kind = ""
            if depth == 0:
                section = None
            continue
        doc = []


def _flat(d: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flat(v, key + "."))
        else:
            out[key] = v
    return out


def _shown(v: Any) -> str:
    if v is None:
        return ""
    text = repr(v) if isinstance(v, str) else str(v).replace("'", '"')
    if len(text) > 90:
        text = text[:87] + "..."
    return f"`{text}`"


def _defaults(base: Any, section: str, kind: str) -> dict[str, Any]:
    """The flattened defaults of ``base`` with ``section.kind = kind`` (empty when that kind
    needs keys of its own, a road's segments, say, or is not the robot's)."""
    try:
        s = base.with_values({f"{section}.kind": kind}) if kind else base
    except ValueError:
        return {}
    return _flat(s.to_dict())


def scenario_reference() -> str:
    import nhtrack

    robots = (nhtrack.Scenario.paper(), nhtrack.Scenario.car())
    cache: dict[tuple[int, str, str], dict[str, Any]] = {}

    def default(robot: int, section: str, kind: str, key: str) -> Any:
        if (robot, section, kind) not in cache:
            cache[robot, section, kind] = _defaults(robots[robot], section, kind)
        return cache[robot, section, kind].get(f"{section}.{key}")

    rows: dict[str, list[str]] = {}
    kinds: dict[str, list[str]] = {}
    order: list[str] = []
    for section, kind, key, doc in schema_keys((ROOT / "src" / "scenario" / "mod.rs").read_text()):
        if section not in order:
            order.append(section)
        if not key:  # a kind of a tagged table
            kinds.setdefault(section, []).append(f"- `kind = \"{kind}\"`: {doc}")
            continue
        where = f" (`kind = \"{kind}\"`)" if kind else ""
        rows.setdefault(section, []).append(
            f"| `{key}`{where} | {doc} | {_shown(default(0, section, kind, key))} | "
            f"{_shown(default(1, section, kind, key))} |")
    out = []
    for section in order:
        out.append(f"## `[{section}]`\n")
        if section in kinds:
            out.append("Selected by `kind` (default: paper "
                       f"{_shown(default(0, section, '', 'kind'))}, car {_shown(default(1, section, '', 'kind'))}):\n")
            out.extend(kinds[section])
            out.append("")
        if section in rows:
            out.append("| key | meaning | paper default | car default |")
            out.append("|---|---|---|---|")
            out.extend(rows[section])
            out.append("")
    out.append("A blank default is a key that is unset unless given (its meaning says what unset "
               "means), or one of a kind that needs keys of its own (a road's `segments`, a "
               "profile's `v` and `w`, a path's samples): see the shipped scenarios "
               "(`python -m nhtrack scenarios`) for complete examples.")
    return "\n".join(out)


SPHINX_ROLE = re.compile(r":(?:func|class|meth|attr|mod|data):(<code>)")


def on_page_content(html: str, page: Any, config: Any, files: Any) -> str:
    """The docstrings are written for Sphinx as well: a role before a code span is dropped."""
    return SPHINX_ROLE.sub(r"\1", html)


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    markdown = README_MARK.sub(lambda m: readme_section(m.group(1)), markdown)
    if SCENARIO_MARK in markdown:
        markdown = markdown.replace(SCENARIO_MARK, scenario_reference())
    return markdown

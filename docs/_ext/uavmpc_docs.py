"""Sphinx directives that write pages from the code, its data files and real runs.

Nothing on a reference or performance page is typed by hand: each directive reads its source
when the site is built, so a change to the code (a topic, a QoS setting, a parameter's default,
a message field, a scenario key's rule) changes the page.

- ``run``: runs a shell command from the project root (``.venv/bin`` first on PATH) and shows
  it with its real output; a non-zero exit fails the build. The tutorials use it.
- ``ros-topics``: the stack's topics from the contract (``uav_mpc_ros.interfaces.TOPICS``,
  ``qos_of``) with their publishers (``uav_mpc_ros.interfaces.PUBLISHERS``).
- ``ros-parameters``: every node's parameters as the running nodes declare them (the four nodes
  are started, asked through rclpy's parameter services, and stopped).
- ``ros-messages``: the fields and comments of ``msgs/msg/*.msg`` and ``msgs/action/*.action``.
- ``scenario-keys``: the scenario file's keys, types, defaults and rules from
  :mod:`uav_mpc.scenario` and :mod:`uav_mpc.rules`.
- ``bench-table``, ``soak-table``, ``campaign-table``, ``stress-table``: the measured files in
  ``docs/``.
"""

from __future__ import annotations

import csv
import json
import os
import re
import subprocess
import sys
from pathlib import Path

from docutils import nodes
from docutils.parsers.rst import directives
from docutils.statemachine import StringList
from sphinx.util.docutils import SphinxDirective

ROOT = Path(__file__).resolve().parents[2]
VENV_BIN = Path(sys.executable).parent


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PATH"] = f"{VENV_BIN}{os.pathsep}{env.get('PATH', '')}"
    env.setdefault("MPLBACKEND", "Agg")
    env["PYTHONUNBUFFERED"] = "1"
    env["TQDM_DISABLE"] = "1"  # no progress bars in the shown output
    return env


def _cell(value) -> str:
    text = "" if value is None else str(value)
    return text.replace("\n", " ").replace("|", "\\|") or " "


def list_table(header: list[str], rows: list[list]) -> list[str]:
    """A Markdown (MyST) pipe table."""
    lines = ["| " + " | ".join(_cell(h) for h in header) + " |",
             "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(_cell(v) for v in row) + " |" for row in rows]
    return ["", *lines, ""]


def rubric(text: str) -> list[str]:
    return ["", f"```{{rubric}} {text}", "```", ""]


class Generated(SphinxDirective):
    """A directive whose body is MyST Markdown made by :meth:`rst` (the pages are MyST)."""

    def rst(self) -> list[str]:
        raise NotImplementedError

    def run(self):
        container = nodes.container()
        self.state.nested_parse(StringList(self.rst(), source=self.get_source_info()[0]),
                                self.content_offset, container)
        return container.children


# --- run: a command and its real output ------------------------------------------------------


class RunDirective(SphinxDirective):
    """``{run} COMMAND``: the command, run from the project root, and its output.

    Options: ``:timeout:`` seconds (default 600), ``:tail:`` keep only the last N lines,
    ``:grep:`` keep only the lines matching a regular expression, ``:cwd:`` relative to the
    project root.
    """

    required_arguments = 1
    final_argument_whitespace = True
    has_content = False
    option_spec = {"timeout": directives.positive_int, "tail": directives.positive_int,
                   "grep": directives.unchanged, "cwd": directives.unchanged}

    def run(self):
        command = self.arguments[0]
        cwd = ROOT / self.options.get("cwd", ".")
        try:
            done = subprocess.run(command, shell=True, cwd=cwd, env=_env(), text=True,
                                  stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                  timeout=self.options.get("timeout", 600))
        except subprocess.TimeoutExpired as exc:
            raise self.error(f"`{command}` did not finish in {exc.timeout} s") from None
        if done.returncode != 0:
            raise self.error(f"`{command}` exited {done.returncode}:\n{done.stdout[-3000:]}")
        lines = done.stdout.rstrip("\n").splitlines()
        if "grep" in self.options:
            lines = [line for line in lines if re.search(self.options["grep"], line)]
        if "tail" in self.options:
            lines = lines[-self.options["tail"]:]
        text = "$ " + command + ("\n" + "\n".join(lines) if lines else "")
        block = nodes.literal_block(text, text, language="console")
        return [block]


class ReadmeExampleDirective(SphinxDirective):
    """The README's Python example (between its ``<!-- example -->`` markers), run from the
    project root with this interpreter; its output."""

    def run(self):
        readme = ROOT / "README.md"
        self.env.note_dependency(str(readme))
        block = readme.read_text().split("<!-- example -->", 1)[1].split("<!-- /example -->")[0]
        code = re.search(r"```python\n(.*?)```", block, re.S).group(1)
        done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=_env(), text=True,
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=600)
        if done.returncode != 0:
            raise self.error(f"the README's example exited {done.returncode}:\n{done.stdout}")
        text = "$ .venv/bin/python example.py\n" + done.stdout.rstrip("\n")
        return [nodes.literal_block(text, text, language="console")]


class OtherPagesDirective(Generated):
    """A toctree of the top-level pages of docs/ that no other toctree of the index lists: a
    feature's page (docs/<topic>.md) is on the site as soon as it is written."""

    def rst(self) -> list[str]:
        index = ROOT / "docs" / "index.md"
        listed = set(re.findall(r"^([\w/-]+)$", index.read_text(), re.M))
        pages = sorted(p.stem for p in (ROOT / "docs").glob("*.md")
                       if p.stem not in listed | {"index", "README"})
        return ["```{toctree}", ":maxdepth: 1", "", *pages, "```"] if pages else []


# --- the ROS contract ------------------------------------------------------------------------


def _qos_text(profile) -> str:
    return (f"{profile.reliability.name.lower()}, {profile.durability.name.lower()}, "
            f"{profile.history.name.lower()} {profile.depth}")


class RosTopicsDirective(Generated):
    """The stack's topics: name, type, QoS, publishing nodes."""

    def rst(self) -> list[str]:
        from uav_mpc_ros import interfaces as ifc

        rows = [[f"``{topic}``", f"``{typename}``", _qos_text(ifc.qos_of(topic)),
                 ", ".join(f"/{n}" for n in ifc.PUBLISHERS.get(topic, ())) or "(see below)"]
                for topic, typename in ifc.TOPICS.items()]
        return list_table(["topic", "type", "QoS", "published by"], rows)


def _shown(value) -> str:
    """A parameter value; a path inside the checkout or the venv relative to it."""
    if isinstance(value, str):
        for base in (ROOT, Path(sys.prefix)):
            value = value.replace(str(base) + "/", "")
    return repr(value)


class RosParametersDirective(Generated):
    """Every node's parameters as the started nodes declare them (name, type, value, ...)."""

    def rst(self) -> list[str]:
        script = Path(__file__).with_name("node_parameters.py")
        done = subprocess.run([sys.executable, str(script)], env=_env(), text=True,
                              capture_output=True, timeout=300)
        if done.returncode != 0:
            raise self.error(f"{script.name} exited {done.returncode}:\n{done.stderr[-3000:]}")
        lines = []
        for node, params in json.loads(done.stdout).items():
            rows = [[f"``{p['name']}``", p["type"], f"``{_shown(p['value'])}``",
                     "read-only" if p["read_only"] else "next step", p["description"]]
                    for p in params]
            lines += rubric(node)
            lines += list_table(["parameter", "type", "value at start", "at run time",
                                 "description"], rows)
        return lines


MSG_DIRS = ("msg", "action")


def parse_interface(text: str) -> list[tuple[str, list[tuple[str, str, str]]]]:
    """A .msg/.action file as sections (goal/result/feedback for actions) of fields.

    Returns [(section, [(type, name, comment)])]: each field with the comment lines just
    above it.
    """
    sections = [("", [])]
    comment: list[str] = []
    for raw in text.splitlines():
        line = raw.strip()
        if line == "---":
            sections.append((f"part {len(sections) + 1}", []))
            comment = []
        elif line.startswith("#"):
            body = line.lstrip("#").strip()
            match = re.fullmatch(r"-+\s*(\w+)\s*-+", body)
            if match:
                sections[-1] = (match.group(1), sections[-1][1])
            elif body:
                comment.append(body)
        elif line:
            typ, name = line.split("#")[0].split()[:2]
            sections[-1][1].append((typ, name, " ".join(comment)))
            comment = []
        else:
            comment = []
    return sections


def _preamble(text: str) -> str:
    """The comment lines at the top of an interface file, before its first blank line."""
    lines = []
    for raw in text.splitlines():
        if not raw.startswith("#"):
            break
        lines.append(raw.lstrip("#").strip())
    return " ".join(lines)


class RosMessagesDirective(Generated):
    """Every interface of msgs/: its purpose and a field table."""

    def rst(self) -> list[str]:
        lines = []
        for kind in MSG_DIRS:
            for path in sorted((ROOT / "msgs" / kind).glob(f"*.{kind}")):
                title = f"uav_mpc_msgs/{kind}/{path.stem}"
                text = path.read_text()
                lines += rubric(title) + [_preamble(text), ""]
                for section, fields in parse_interface(text):
                    if section:
                        lines += [f"**{section}**", ""]
                    rows = [[f"``{n}``", f"``{t}``", c] for t, n, c in fields]
                    lines += list_table(["field", "type", "meaning"], rows)
        return lines


# --- scenario files --------------------------------------------------------------------------


def readme_keys(text: str) -> list[tuple[list[str], str]]:
    """The key table of scenarios/README.md: [([key, ...], meaning)]."""
    rows = []
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")] if line.startswith("|") \
            else []
        if len(cells) == 2 and cells[0].startswith("`"):
            rows.append((re.findall(r"`([^`]+)`", cells[0]), cells[1]))
    return rows


def _problems(data) -> list[str]:
    from uav_mpc.scenario import ScenarioError, parse_scenario

    try:
        parse_scenario(data, "file")
    except ScenarioError as exc:
        return exc.problems
    return []


def _edit(data: dict, key: str, value=None, delete: bool = False) -> dict:
    """A copy of ``data`` with ``key`` (``a.b``; ``enemies[].x``: the first's) set or deleted."""
    import copy

    out = copy.deepcopy(data)
    *parents, last = key.replace("[]", ".0").split(".")
    node = out
    for part in parents:
        if part.isdigit():
            node = node[int(part)]
        elif part in node:
            node = node[part]
        elif delete:
            return out  # an optional section the file leaves out: nothing to delete
        else:
            node = node.setdefault(part, {})
    if delete:
        node.pop(last, None)
    else:
        node[last] = value
    return out


def _parsed_value(data: dict, key: str):
    from uav_mpc.scenario import parse_scenario

    node = parse_scenario(data, "file")
    for part in key.replace("[]", ".0").split("."):
        if part.isdigit():
            node = node[int(part)]
        else:
            node = getattr(node, {"enemies": "enemies"}.get(part, part))
    return node


def scenario_key_rows(base: dict, readme: str) -> list[list[str]]:
    """key, required, rule, default, meaning: the rule and default as the parser applies them.

    required: the parser reports the key missing when it is left out; rule: what the parser
    expects when given a value of the wrong type; default: the value the parser fills in when
    the key is left out (optional keys).
    """
    rows = []
    for keys, meaning in readme_keys(readme):
        for key in keys:
            missing = _problems(_edit(base, key, delete=True))
            required = any(p.startswith(f"{key.replace('[]', '[0]')}: missing")
                           or p.startswith(f"{key}: missing") or
                           (p.endswith("missing required key") and key.split(".")[-1] in p)
                           for p in missing)
            bad = _problems(_edit(base, key, value={"not": "valid"}))
            expected = next((p.split(": expected ", 1)[1].rsplit(", got", 1)[0] for p in bad
                             if ": expected " in p), "")
            default = ""
            if not required and not missing:
                value = _parsed_value(_edit(base, key, delete=True), key)
                default = "(see meaning)" if value is None else repr(
                    value.tolist() if hasattr(value, "tolist") else value)
            rows.append([f"``{key}``", "required" if required else "optional", expected,
                         f"``{default}``" if default and default != "(see meaning)" else default,
                         meaning])
    return rows


class ScenarioKeysDirective(Generated):
    """The scenario keys: rule and default from the parser itself, meaning from the format."""

    option_spec = {"base": directives.unchanged}

    def rst(self) -> list[str]:
        import yaml

        base_path = ROOT / self.options.get("base", "scenarios/thesis-7.1.yaml")
        readme = ROOT / "scenarios" / "README.md"
        self.env.note_dependency(str(readme))
        rows = scenario_key_rows(yaml.safe_load(base_path.read_text()), readme.read_text())
        return list_table(["key", "", "rule (the parser's)", "default", "meaning"], rows)


# --- measured files --------------------------------------------------------------------------


def _ms(v) -> str:
    return "" if v is None else f"{v:.2f}"


class BenchTableDirective(Generated):
    """docs/bench.json: one table per source and platform count, modes by horizon."""

    option_spec = {"horizons": directives.unchanged, "file": directives.unchanged}

    def rst(self) -> list[str]:
        path = ROOT / self.options.get("file", "docs/bench.json")
        self.env.note_dependency(str(path))
        bench = json.loads(path.read_text())
        wanted = [int(h) for h in self.options.get("horizons", "5,10,20,30").split(",")]
        lines = [f"Scenario ``{bench['scenario']}`` ({bench['states']} states), random layouts: "
                 f"{bench['layouts']} of kind ``{bench['layout_kind']}`` (seed "
                 f"{bench['layout_seed']}). Growth exponent of the median step time with the "
                 "horizon (time ~ N^k):", ""]
        lines += list_table(["mode", "k"], [[m, f"{k:.2f}"]
                                            for m, k in bench["growth_exponents"].items()])
        blocks: dict[tuple, list[dict]] = {}
        for r in bench["results"]:
            blocks.setdefault((r.get("source", "thesis"), r["platforms"]), []).append(r)
        for (source, platforms), results in blocks.items():
            rows = [[r["mode"], r["horizon"], _ms(r["median_ms"]), _ms(r["p95_ms"]),
                     _ms(r.get("p99_ms")), _ms(r.get("max_ms")), _ms(r.get("cpu_p99_ms")),
                     "" if r.get("feasible_fraction") is None else f"{r['feasible_fraction']:.3f}"]
                    for r in results if r["horizon"] in wanted]
            if rows:
                title = f"{source}, {platforms} platforms"
                lines += rubric(title)
                lines += list_table(["mode", "N", "median ms", "p95 ms", "p99 ms", "max ms",
                                     "CPU p99 ms", "feasible"], rows)
        return lines


class SoakTableDirective(Generated):
    """A soak.json: the totals and one row per mission."""

    option_spec = {"file": directives.unchanged}

    def rst(self) -> list[str]:
        path = ROOT / self.options.get("file", "docs/soak-30min.json")
        self.env.note_dependency(str(path))
        soak = json.loads(path.read_text())
        keys = ["minutes", "missions", "completed", "reached_target", "held_steps",
                "late_commands", "rejected_commands", "leaked_processes", "shm_left"]
        lines = list_table(keys, [[soak.get(k) for k in keys]])
        lines += list_table(["peak RSS MB: " + n for n in soak["peak_rss_mb"]],
                            [list(soak["peak_rss_mb"].values())])
        cols = ["scenario", "attack", "killed", "reached_target", "end_reason", "steps",
                "held_steps", "late_commands", "intruder_rate_hz", "wall_s"]
        lines += list_table(cols, [[run.get(c) for c in cols] for run in soak["runs"]])
        return lines


class CampaignTableDirective(Generated):
    """A campaign.csv summarised per mode (runs, reached, violations, clearance, solve time)."""

    option_spec = {"file": directives.unchanged}

    def rst(self) -> list[str]:
        path = ROOT / self.options.get("file", "docs/campaign-thesis-7.1.csv")
        self.env.note_dependency(str(path))
        with path.open() as fh:
            rows = list(csv.DictReader(fh))
        out = []
        for mode in dict.fromkeys(r["mode"] for r in rows):
            rr = [r for r in rows if r["mode"] == mode]
            clear = sorted(float(r["min_clearance_m"]) for r in rr)
            out.append([mode, len(rr), sum(r["reached_target"] == "True" for r in rr),
                        sum(int(r["violation_steps"]) > 0 for r in rr), f"{clear[0]:.2f}",
                        f"{clear[len(clear) // 2]:.2f}",
                        sum(int(r["relaxed_steps"]) for r in rr),
                        sum(int(r["fallback_steps"]) for r in rr)])
        return list_table(["mode", "runs", "reached", "violating runs", "min clearance m",
                           "median min clearance m", "relaxed steps", "fallback steps"], out)


def plain_bars(app, what, name, obj, options, lines: list[str]) -> None:
    """Docstrings write norms as ``|v|``: escape the bars (outside literals and maths), which
    RST would read as substitutions."""
    for i, line in enumerate(lines):
        parts = re.split(r"(``.*?``|:math:`.*?`)", line)
        lines[i] = "".join(part if j % 2 else re.sub(r"(?<!\\)\|", r"\\|", part)
                           for j, part in enumerate(parts))


def _indent(line: str) -> int:
    return len(line) - len(line.lstrip())


#: A paragraph that is markup, not prose: a field, a directive, a list item, a doctest.
MARKUP = re.compile(r"\s*(:|\.\. |[-*+] |\d+\. |>>>)")


def formula_blocks(app, what, name, obj, options, lines: list[str]) -> None:
    """Docstrings set equations off as indented blocks after a prose paragraph: show each as a
    literal block (RST would read it as a block quote, and refuse its ragged indentation)."""
    out: list[str] = []
    para_indent, para_prose, para_last = None, False, ""
    i = 0
    while i < len(lines):
        line = lines[i]
        starts = line.strip() and (i == 0 or not lines[i - 1].strip())
        if starts and para_indent is not None and _indent(line) > para_indent and para_prose \
                and not para_last.rstrip().endswith("::"):
            out += [" " * para_indent + "::", ""]
            while i < len(lines) and (not lines[i].strip() or _indent(lines[i]) > para_indent):
                out.append(lines[i])
                i += 1
            continue
        if starts:
            para_indent, para_prose = _indent(line), not MARKUP.match(line)
        if line.strip():
            para_last = line
        out.append(line)
        i += 1
    lines[:] = out


class StressTableDirective(Generated):
    """A stress.csv summarised per mode, as `uav-mpc stress` prints it."""

    option_spec = {"file": directives.unchanged}

    def rst(self) -> list[str]:
        path = ROOT / self.options["file"]
        self.env.note_dependency(str(path))
        with path.open() as fh:
            rows = list(csv.DictReader(fh))
        out = []
        for mode in dict.fromkeys(r["mode"] for r in rows):
            rr = [r for r in rows if r["mode"] == mode]
            reasons: dict[str, int] = {}
            for r in rr:
                if r["reached_target"] != "True":
                    key = r["end_reason"] or "error"
                    reasons[key] = reasons.get(key, 0) + 1
            p99 = sorted(float(r["solve_ms_p99"]) for r in rr if r["solve_ms_p99"])
            out.append([mode, len(rr), sum(int(r["violation_steps"] or 0) > 0 for r in rr),
                        f"{min(float(r['min_clearance_m']) for r in rr):.1f}",
                        f"{sum(r['reached_target'] == 'True' for r in rr)}/{len(rr)}",
                        ", ".join(f"{k} {v}" for k, v in reasons.items()) or "-",
                        sum(int(r["relaxed_steps"] or 0) for r in rr),
                        f"{p99[len(p99) // 2]:.1f} / {p99[-1]:.1f}" if p99 else ""])
        return list_table(["mode", "runs", "runs entering a range", "worst clearance m",
                           "reached", "not reached: end reasons", "relaxed steps",
                           "solve ms p99, median / max over runs"], out)


def setup(app):
    """Register the directives and the docstring filters."""
    app.connect("autodoc-process-docstring", plain_bars)
    app.connect("autodoc-process-docstring", formula_blocks)
    app.add_directive("run", RunDirective)
    app.add_directive("readme-example", ReadmeExampleDirective)
    app.add_directive("other-pages", OtherPagesDirective)
    app.add_directive("ros-topics", RosTopicsDirective)
    app.add_directive("ros-parameters", RosParametersDirective)
    app.add_directive("ros-messages", RosMessagesDirective)
    app.add_directive("scenario-keys", ScenarioKeysDirective)
    app.add_directive("bench-table", BenchTableDirective)
    app.add_directive("soak-table", SoakTableDirective)
    app.add_directive("campaign-table", CampaignTableDirective)
    app.add_directive("stress-table", StressTableDirective)
    return {"parallel_read_safe": True, "parallel_write_safe": True}


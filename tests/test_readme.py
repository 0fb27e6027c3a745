"""The README is a front door that stays true: its example runs, its links and topics exist.

- the Python example runs as written from the project root with this interpreter (what
  ``.venv/bin/python`` is after ``make setup``) and prints what the README says it prints;
- every topic on the node graph is one of the contract's (``uav_mpc_ros.interfaces``);
- every relative link points at a file of the repository;
- at most 400 lines, and no dates or issue numbers (measured history is in docs/changelog.md).
"""

import re
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
README = REPO / "README.md"
TEXT = README.read_text()


def example() -> str:
    """The Python block between the README's ``<!-- example -->`` markers."""
    block = TEXT.split("<!-- example -->", 1)[1].split("<!-- /example -->", 1)[0]
    return re.search(r"```python\n(.*?)```", block, re.S).group(1)


def test_the_python_example_runs_as_written_and_prints_what_the_readme_says():
    run = subprocess.run([sys.executable, "-c", example()], cwd=REPO, capture_output=True,
                         text=True, timeout=600)
    assert run.returncode == 0, run.stdout + run.stderr
    said = re.search(r"[Ii]t prints `(.*?)` and `(.*?)`", TEXT.replace("\n", " "))
    assert said, "the README says what the example prints"
    # the same lines, numbers aside: the planner's time budget is wall time, so on a loaded
    # machine a step may stop at its deadline and the flight differ by a little
    def shape(line: str) -> str:
        return re.sub(r"-?\d+(\.\d+)?", "#", line)
    assert [shape(line) for line in run.stdout.splitlines()] == [shape(g) for g in said.groups()]
    assert run.stdout.splitlines()[1].endswith(" 0 violation steps")


def test_every_topic_of_the_node_graph_is_a_topic_of_the_contract():
    from uav_mpc_ros import interfaces as ifc

    graph = TEXT.split("```mermaid", 1)[1].split("```", 1)[0]
    known = set(ifc.TOPICS) | {ifc.SCENARIO, ifc.TARGET, ifc.GOAL_POSE, ifc.FLY_MISSION}
    named = {re.sub(r"\s*\(.*\)$", "", label).strip()
             for label in re.findall(r'-- "([^"]+)" -->', graph)}
    topics = {t.strip() for n in named if not n.startswith("ros2 ") for t in n.split(",")}
    assert topics and topics <= known | {"fly_mission (action)"}, topics - known


def test_every_relative_link_points_at_a_file():
    links = re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", TEXT)
    missing = [link for link in links if "://" not in link and not (REPO / link).exists()]
    assert links and missing == []


def test_the_readme_is_at_most_400_lines_and_carries_no_dates_or_issue_numbers():
    from test_history import history

    assert len(TEXT.splitlines()) <= 400
    assert history(TEXT) == []

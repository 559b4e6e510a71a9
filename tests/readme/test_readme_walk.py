"""The README and the manual walked as a newcomer would: every command in their shell blocks runs.

A fresh ``git clone`` of the committed tree is made, then every command of every ```bash
block of the README and then of each other walked document (:data:`WALKED`: docs/usage.md,
the manual that holds what moved out of the README) runs there in order, each in ``bash``
with ``scripts/env.sh`` sourced (the workspace's venv; the clone reuses it through
``HPA_VENV``). A command shown twice (the README's commands reappear in the manual) runs
once, at its first place. A command whose trailing comment says ``(long ...)`` or ``(full
ROS 2 install ...)`` (ros2 launch/run: no ros2cli here) is skipped, and so is the README's
test command (it is the suite that runs this walk); one that says ``(until Ctrl-C)`` runs
for a few seconds, gets SIGINT, and must exit 0 then. Afterwards every file, folder or
figure a walked document names (links and images relative to the document, back-quoted
repository paths relative to the root) must exist in the clone.

The other documents of docs/ with shell blocks are references whose blocks show synopses
(a lab's ``my_rig.yaml``, commands that exit 1 on purpose): :data:`NOT_WALKED` names each
with the reason, and a test fails when a new document with commands is in neither list.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
README = ROOT / "README.md"
#: the documents walked, in order (repository-relative)
WALKED = ("README.md", "docs/usage.md")
#: documents with shell blocks that are not walked, and why
NOT_WALKED = {
    "docs/bags.md": "option reference: hpa-record runs without (until Ctrl-C), hpa-play and "
                    "hpa-recover of a bag the block does not make",
    "docs/driver.md": "a lab's my_rig.yaml and a driver started in another terminal",
    "docs/report.md": "a changed gain that exits 1 on purpose; make_golden rewrites tests/golden",
    "docs/robustness.md": "the same sweep as docs/usage.md (long: 2 min)",
    "docs/security.md": "exports for a shell across machines",
}
README_MAX_CHARS = 8000
BLOCK = re.compile(r"^```(\w*)[^\n]*\n(.*?)^```", re.S | re.M)
REPO_PATH = re.compile(r"`((?:config|docs|scripts|src|tests)/[\w./-]+)`")
LINK = re.compile(r"\]\(([^)#:\s]+)\)")
ANCHOR_LINK = re.compile(r"\]\(([^)#:\s]+\.md)#([^)\s]+)\)")
INTERRUPT_AFTER_S = 8.0
TEST_COMMAND = "./scripts/test.sh"


@dataclass(frozen=True)
class Command:
    """One README command: its text, and how the walk treats it (run, skip, interrupt)."""

    text: str
    how: str
    block: int = field(default=0, compare=False)  # which shell block of its document


def readme_commands(text: str) -> list[Command]:
    """The commands of the ``bash``/``sh`` blocks of a README, in order.

    Parameters
    ----------
    text : str
        Markdown.

    Returns
    -------
    list of Command
        Continuation lines joined; comment-only and blank lines dropped.

    """
    out = []
    for block, (lang, body) in enumerate(BLOCK.findall(text)):
        if lang not in ("bash", "sh", "shell", "console"):
            continue
        joined = re.sub(r"\s*\\\n\s*", " ", body)
        for line in joined.splitlines():
            stripped = line.strip()
            if not stripped or stripped.startswith("#"):
                continue
            cmd, _, comment = stripped.partition(" #")
            how = "run"
            if re.search(r"\(long\b|\(full ROS 2 install\b", comment):
                how = "skip"
            elif "(until Ctrl-C)" in comment:
                how = "interrupt"
            out.append(Command(cmd.strip(), how, block))
    return out


def test_parser_reads_markers():
    text = ("intro\n```bash\nhpa-sim hold   # the hold scenario\n./scripts/test.sh  # (long: 4 min)\n"
            "ros2 launch a b.launch.py  # (full ROS 2 install)\n"
            "hpa-record -o x   # (until Ctrl-C) record\n# a comment\n\nhpa-a \\\n  --b\n```\n"
            "```yaml\nnot: a command\n```\n")
    assert readme_commands(text) == [Command("hpa-sim hold", "run"),
                                     Command("./scripts/test.sh", "skip"),
                                     Command("ros2 launch a b.launch.py", "skip"),
                                     Command("hpa-record -o x", "interrupt"),
                                     Command("hpa-a --b", "run")]


def test_the_readme_starts_with_the_main_job_and_the_test_command():
    first = readme_commands(README.read_text())[:2]
    assert [c.text for c in first] == ["./scripts/main.sh", TEST_COMMAND]
    assert TEST_COMMAND in (ROOT / ".ci" / "run").read_text()


def _named_paths(text: str, doc: str = "README.md") -> set[str]:
    """Repository paths a document names: back-quoted from the root, links from its folder."""
    base = Path(doc).parent
    links = {os.path.normpath(base / n) for n in LINK.findall(text)}
    names = set(REPO_PATH.findall(text)) | links
    return {n.rstrip(".,") for n in names if not re.search(r"[<>*{}]|\.\.\.", n)}


def walked_commands(root: Path) -> list[tuple[str, Command]]:
    """(document, command) of every walked document in order.

    A command of an earlier document is not walked again in a later one (the README's
    commands reappear in the manual); within a document every line runs where it stands (the
    same ``hpa-lifecycle plant shutdown`` ends two different plants).
    """
    earlier: set[str] = set()
    out = []
    for doc in WALKED:
        cmds = readme_commands((root / doc).read_text())
        out += [(doc, c) for c in cmds if c.text not in earlier]
        earlier |= {c.text for c in cmds}
    return out


def _alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except (ProcessLookupError, PermissionError):
        return False
    return True


def test_the_readme_is_a_front_door():
    """Short, with the picture of the nodes and topics, pointing only into the repository."""
    text = README.read_text()
    assert len(text) <= README_MAX_CHARS, f"README.md: {len(text)} characters"
    assert "```mermaid" in text and "/hpa/flow_command" in text
    for doc in [README, *sorted((ROOT / "docs").glob("*.md"))]:
        assert "../shared" not in doc.read_text() and "/work/" not in doc.read_text(), doc


def test_every_document_with_commands_is_walked_or_says_why_not():
    with_commands = {str(p.relative_to(ROOT)) for p in (ROOT / "docs").glob("*.md")
                     if any(c.how == "run" for c in readme_commands(p.read_text()))}
    assert with_commands - set(WALKED) == set(NOT_WALKED), \
        "add the document to WALKED (its commands then run) or to NOT_WALKED with the reason"


def test_links_of_the_walked_documents_exist():
    """The quick half of the walk's last check, in the working tree (no commands run)."""
    for doc in WALKED:
        text = (ROOT / doc).read_text()
        missing = sorted(n for n in _named_paths(text, doc) if not (ROOT / n).exists()
                         and not n.startswith("runs/"))
        assert not missing, f"{doc} names files that do not exist: {missing}"
        for target, anchor in ANCHOR_LINK.findall(text):
            heads = (ROOT / Path(doc).parent / target).read_text()
            slugs = {github_slug(h) for h in re.findall(r"^#+ (.+)$", heads, re.M)}
            assert anchor in slugs, f"{doc}: {target}#{anchor}: no such heading"


def github_slug(heading: str) -> str:
    """The anchor the forge gives a markdown heading (lower case, punctuation dropped)."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


@pytest.mark.integration
@pytest.mark.skipif(os.environ.get("HPA_README_WALK") == "1", reason="inside a README walk")
def test_every_readme_command_runs_from_a_fresh_clone(tmp_path):
    clone = tmp_path / "hpa"
    subprocess.run(["git", "clone", "--quiet", str(ROOT), str(clone)], check=True, timeout=120)
    env = dict(os.environ)
    env["HPA_VENV"] = str(ROOT / ".venv")
    env["HPA_README_WALK"] = "1"
    env.pop("HPA_CONFIG", None)
    env.pop("HPA_ROOT", None)
    # The clone must not make env.sh reinstall the shared venv (uncommitted set-up changes).
    check = subprocess.run(["bash", "-c", ". scripts/env.sh >/dev/null && echo ok"], cwd=clone,
                           env=env, capture_output=True, text=True, timeout=600)
    assert "setting up" not in check.stderr, "commit the set-up files before walking the README"
    commands = walked_commands(clone)
    assert len(commands) >= 20
    failures = []
    t_walk = time.monotonic()
    # the block being walked; the process group, text and log of each line it ran
    block, groups = None, []

    def end_block() -> None:
        """A block must not leave a process behind (a node it started and did not stop)."""
        deadline = time.monotonic() + 15.0
        while any(_alive(g) for g, _, _ in groups) and time.monotonic() < deadline:
            time.sleep(0.2)
        for g, text, log in groups:
            if "Traceback" in open(f"{log}.err").read():  # a background process's, later
                failures.append(f"{block[0]}: `{text}`: a traceback after the line returned:\n"
                                + open(f"{log}.err").read()[-1500:])
            if _alive(g):
                failures.append(f"{block[0]}: block {block[1]}: `{text}` left a process "
                                "running after the block's last line")
                os.killpg(g, signal.SIGTERM)
                time.sleep(2.0)
                if _alive(g):
                    os.killpg(g, signal.SIGKILL)
        groups.clear()

    for doc, c in commands:
        if c.how == "skip" or c.text == TEST_COMMAND:
            continue
        if (doc, c.block) != block:
            if block is not None:
                end_block()
            block = (doc, c.block)
        t0 = time.monotonic()
        # output to files, not pipes: a command may leave a process in the background
        # (``node ... &``) that keeps a pipe open long after the command itself is done
        log = tmp_path / f"cmd{len(failures)}_{time.monotonic_ns()}"
        with open(f"{log}.out", "w") as out_f, open(f"{log}.err", "w") as err_f:
            p = subprocess.Popen(["bash", "-c", f". scripts/env.sh && {c.text}"], cwd=clone,
                                 env=env, stdout=out_f, stderr=err_f, text=True,
                                 start_new_session=True)
            groups.append((p.pid, c.text, log))
            try:
                if c.how == "interrupt":
                    try:
                        p.wait(timeout=INTERRUPT_AFTER_S)
                    except subprocess.TimeoutExpired:
                        os.killpg(p.pid, signal.SIGINT)
                        p.wait(timeout=60)
                else:
                    p.wait(timeout=600)
            except subprocess.TimeoutExpired:
                # SIGTERM first: run_suite.sh then stops the nodes it started in sessions of
                # their own (a SIGKILL of the group left them running)
                os.killpg(p.pid, signal.SIGTERM)
                try:
                    p.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    os.killpg(p.pid, signal.SIGKILL)
                    p.wait()
                failures.append(f"{doc}: {c.text}: timed out")
                continue
        err = open(f"{log}.err").read()
        if p.returncode != 0 or "Traceback" in err:
            out = open(f"{log}.out").read()
            failures.append(f"{doc}: {c.text}: exit {p.returncode} after {time.monotonic() - t0:.0f} s\n"
                            f"stderr: {err[-1500:]}\nstdout: {out[-800:]}")
    if block is not None:
        end_block()
    print(f"walked {len(commands)} commands of {', '.join(WALKED)} in "
          f"{time.monotonic() - t_walk:.0f} s")
    assert not failures, "\n\n".join(failures)
    missing = sorted(f"{doc}: {n}" for doc in WALKED
                     for n in _named_paths((clone / doc).read_text(), doc) if not (clone / n).exists())
    assert not missing, f"the walked documents name files that do not exist: {missing}"

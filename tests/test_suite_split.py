"""How the suite is split over two pytest-xdist workers (tests/suite_split.py)."""

from __future__ import annotations

from pathlib import Path

from suite_split import BROWSER, BROWSER_TAIL, split


class _Item:
    def __init__(self, path: Path) -> None:
        self.path, self.groups = path, []

    def add_marker(self, mark) -> None:
        self.groups.append(mark.args[0])


def test_the_browser_tail_names_browser_test_files():
    assert BROWSER_TAIL and all((BROWSER / name).is_file() for name in BROWSER_TAIL)


def test_a_worker_runs_the_browser_group_first_the_files_then_the_tail_longest_first():
    tests = BROWSER.parent
    paths = [
        tests / "test_cli.py",
        BROWSER / BROWSER_TAIL[1],
        BROWSER / "test_controls.py",
        BROWSER / BROWSER_TAIL[0],
        tests / "core" / "test_camera.py",
        BROWSER / "test_view.py",
    ]
    items = [_Item(p) for p in paths]
    split(items)
    assert [it.path for it in items] == [paths[2], paths[5], paths[0], paths[4], paths[3], paths[1]]
    assert [it.groups for it in items] == [
        ["browser"],
        ["browser"],
        ["test_cli.py"],
        ["core/test_camera.py"],
        [f"browser-tail/{BROWSER_TAIL[0]}"],
        [f"browser-tail/{BROWSER_TAIL[1]}"],
    ]


def test_no_test_runs_a_coroutine_with_a_bare_asyncio_run():
    """A worker that ran browser tests has Playwright's event loop running in its main thread: a
    bare ``asyncio.run`` there fails ("cannot be called from a running event loop") whenever the
    split puts that file after them. Coroutines go through tests/run_async.py."""
    tests = Path(__file__).resolve().parent
    bare = [
        f"{p.relative_to(tests)}:{i}"
        for p in sorted(tests.rglob("*.py"))
        if p.name not in ("run_async.py", "test_suite_split.py")
        for i, line in enumerate(p.read_text().splitlines(), 1)
        if "asyncio.run(" in line and not line.lstrip().startswith("#")
    ]
    assert bare == [], bare

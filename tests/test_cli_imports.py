"""The CLI's import structure (issue 22): the parser of a command imports only that command's
module; matplotlib, OpenCV and viser are loaded only by the code that draws or serves."""

import subprocess
import sys

HEAVY = ("matplotlib", "cv2", "viser")


def _loaded(code: str) -> list[str]:
    probe = f"import sys\n{code}\nprint(' '.join(m for m in {HEAVY!r} if m in sys.modules))"
    r = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120, check=True)
    return r.stdout.split()


def test_importing_the_cli_and_building_a_batch_command_loads_no_imaging_or_app_library():
    assert (
        _loaded("import paraservo_viz.cli as c\nfor name in ('basin', 'sweep', 'simulate'): c.build_parser(name)") == []
    )


def test_the_full_parser_of_help_loads_no_plotting_or_app_library():
    """``paraservo-viz --help`` (every command's parser) imports neither matplotlib nor viser:
    ``plot``'s panel names come from imaging.panels (1.4 -> 0.5 s of CPU for ``--help`` here)."""
    loaded = _loaded("import paraservo_viz.cli as c\nc.build_parser()")
    assert "matplotlib" not in loaded and "viser" not in loaded, loaded


def test_the_full_parser_still_lists_every_command():
    from paraservo_viz.cli import COMMANDS, build_parser

    text = build_parser().format_help()
    assert all(name in text for name in COMMANDS)
    assert set(build_parser("basin")._subparsers._group_actions[0].choices) == {"basin"}


def test_the_app_refuses_a_bad_argument_or_scenario_before_loading_viser():
    """``python app.py`` with a bad argument or an unreadable scenario: the one-line error comes
    before viser, trimesh and matplotlib are imported (1.9 -> 0.3 s here); ``paraservo_viz.app``
    still gives ServoApp when asked."""
    code = (
        "import contextlib, io\nfrom paraservo_viz.app.main import main\n"
        "with contextlib.redirect_stderr(io.StringIO()):\n"
        "    assert main(['--scene-hz', '999']) == 2 and main(['--scenario', '/nope.json', '--port', '0']) == 2"
    )
    assert _loaded(code) == []
    # and the app itself loads matplotlib only to draw a figure: the first "Download figures" or
    # basin job (in the job's process)
    assert _loaded("from paraservo_viz.app import ServoApp") == ["cv2", "viser"]
    assert _loaded("from paraservo_viz.app.basin_panel import basin_job") == ["cv2", "viser"]

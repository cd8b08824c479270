"""The dashboard's layout and its documented keys, without running it."""

from pathlib import Path

import pytest

from gesturefsm.errors import OptionError
from gesturefsm.ui.dashboard import Dashboard
from gesturefsm.ui.keys import key_table
from gesturefsm.ui.widgets import Panel, names, panel

DOCS = Path(__file__).resolve().parents[1] / "docs" / "dashboard.md"


def test_the_docs_key_table_is_the_apps_bindings():
    text = DOCS.read_text()
    start, end = text.index("<!-- keys: from python -m gesturefsm.ui.keys -->\n"), text.index("<!-- /keys -->")
    table = text[start:end].split("\n", 1)[1].strip()
    assert table == key_table(), "run python -m gesturefsm.ui.keys and paste it into docs/dashboard.md"
    for b in Dashboard.BINDINGS:
        assert b.tooltip, f"{b.key} has no help"


def test_every_name_on_the_main_page_is_a_panel_module():
    for name in (*Dashboard.MAIN_PAGE, Dashboard.MAIN_BAR):
        cls = panel(name)
        assert issubclass(cls, Panel) and cls.ID == name
    assert set(names()) == {*Dashboard.MAIN_PAGE, Dashboard.MAIN_BAR}


def test_a_misspelt_panel_says_which_there_is():
    with pytest.raises(OptionError) as e:
        panel("hnad")
    assert str(e.value) == "panel: no dashboard panel 'hnad'; did you mean 'hand'?"


def test_the_help_fits_its_box_without_wrapping_mid_phrase():
    from gesturefsm.ui.widgets.help import HELP

    inner = 100 - 2 - 4  # dashboard.tcss: #help is 100 wide, a thick border and 2 cells of padding a side
    assert [line for line in HELP.splitlines() if len(line) > inner] == []


def test_a_new_panel_is_one_module_and_one_name_in_the_layout(tmp_path, monkeypatch):
    import gesturefsm.ui.widgets as widgets
    from dashboard_pilot import run_dashboard, until

    # a panel of one's own: the machine's state and how long it has been in it
    (tmp_path / "dwell.py").write_text(
        "from gesturefsm.ui.widgets.panel import Panel\n\n\n"
        "class DwellPanel(Panel):\n"
        '    """How long the machine has been in its state."""\n\n'
        '    ID = "dwell"\n\n'
        "    def draw(self, snap):\n"
        '        """The state and the tick\'s time."""\n'
        '        return f"in {snap.tick.state} at {snap.tick.t:.1f} s"\n\n\n'
        "PANEL = DwellPanel\n"
    )
    monkeypatch.setattr(widgets, "__path__", [*widgets.__path__, str(tmp_path)])
    monkeypatch.setattr(Dashboard, "MAIN_PAGE", (*Dashboard.MAIN_PAGE, "dwell"))  # the one line

    async def script(app, pilot, loop):
        assert await until(pilot, lambda: "in interactive" in str(app.query_one("#dwell").render()))

    run_dashboard(script)

"""The key help, over the dashboard until closed."""

from __future__ import annotations

from textual.app import ComposeResult
from textual.binding import Binding
from textual.screen import ModalScreen
from textual.widgets import Static

HELP = """keys
  e, ctrl+e   E-STOP: always (e types an e in a text field; ctrl+e stops there too)
  r           reset after an e-stop
  m / p / w   gestures by key: next mode / pinch (play, stop) / swipe left (rewind)
  [ / ]       scrub the path back / forward (playback mode, stopped)
  1 2 3 4     pages: main, configure, record, evaluate (F1-F4 too, also inside a text field)
  up/down     on the configure page: the previous / next setting
  left/right  on the configure page: change the focused setting
  tab         into the next field; escape leaves a field (then 1-4, q, m ... are keys again)
  ctrl+s      save the settings as YAML (configure page)
  ?           this help (escape closes it)
  q           quit

Text typed in a field stays in the field: only e (typed there), ctrl+e, F1-F4 and
escape act from inside one. The arm follows the hand in live and interactive modes;
grab near a box to hold it. Nothing typed or clicked here moves the robot except
through the behaviour."""


class HelpScreen(ModalScreen):
    """The key help, over the dashboard until closed."""

    BINDINGS = [Binding("escape,question_mark,q", "app.pop_screen", "close", tooltip="close the help")]

    def compose(self) -> ComposeResult:
        """The help text."""
        yield Static(HELP, id="help", markup=False)

"""Nothing lost unasked: a command that clears the recording (Reset, Restart, a load, an arm or a
camera switch) asks the page first when the recording holds data."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import viser

Guard = Callable[[Callable[[Any], None]], Callable[[Any], None]]


def ask_first(
    client: viser.ClientHandle | None,
    recorded: int,
    title: str,
    what: str,
    action: Callable[[], None],
    guard: Guard,
    cancel: Callable[[], None] | None = None,
) -> None:
    """``action()`` at once when nothing is recorded (or the server itself asked: ``client`` None),
    else after the page's "``what`` and clear the recording" (``what`` a verb: "Load") in a modal
    titled ``title``; "Cancel"
    runs ``cancel()`` (the controls back to the session). Both go through ``guard`` (a refusal is
    a notification, never a traceback)."""
    if recorded == 0 or client is None:
        action()
        return
    with client.gui.add_modal(title) as modal:
        client.gui.add_markdown(f"The recording holds {recorded} steps; this clears it.")
        yes = client.gui.add_button(f"{what} and clear the recording", color="red")
        no = client.gui.add_button("Cancel")

        @yes.on_click
        def _(e: Any) -> None:
            modal.close()
            guard(lambda _: action())(e)

        @no.on_click
        def _(e: Any) -> None:
            modal.close()
            if cancel is not None:
                guard(lambda _: cancel())(e)

"""A page as the app's server side sees it, without a browser (tests/app/): its notifications, its
downloads and the "nothing lost unasked" modal (paraservo_viz/app/confirm.py), whose buttons a test
clicks as the page's user would.

``FakePage.gui`` has what :func:`paraservo_viz.app.confirm.ask_first` uses of a client's GUI
(``add_modal``, ``add_markdown``, ``add_button``); every modal opened stays in ``modals`` (the open
ones: :meth:`FakePage.open_modals`).
"""

from __future__ import annotations

import types
from concurrent.futures import Future
from typing import Any


class Note:
    def __init__(self, title: str, body: str, color: str | None) -> None:
        self.title, self.body, self.color = title, body, color
        self._impl = types.SimpleNamespace(removed=False)

    def remove(self) -> None:
        self._impl.removed = True


class Button:
    def __init__(self, label: str) -> None:
        self.label = label
        self._callbacks: list[Any] = []

    def on_click(self, fn: Any) -> Any:
        self._callbacks.append(fn)
        return fn


class Modal:
    def __init__(self, title: str) -> None:
        self.title, self.text, self.closed = title, "", False
        self.buttons: dict[str, Button] = {}

    def __enter__(self) -> Modal:
        return self

    def __exit__(self, *_: Any) -> None:
        return None

    def close(self) -> None:
        self.closed = True


class FakeGui:
    def __init__(self, page: FakePage) -> None:
        self._page = page

    def add_modal(self, title: str) -> Modal:
        modal = Modal(title)
        self._page.modals.append(modal)
        return modal

    def add_markdown(self, text: str) -> None:
        self._page.modals[-1].text = text

    def add_button(self, label: str, **_: Any) -> Button:
        button = Button(label)
        self._page.modals[-1].buttons[label] = button
        return button


class FakePage:
    """What the app uses of a viser ClientHandle in a GUI callback."""

    def __init__(self, client_id: int = 4242) -> None:
        self.client_id = client_id
        self.notes: list[Note] = []
        self.modals: list[Modal] = []
        self.downloads: list[tuple[str, bytes]] = []
        self.gui = FakeGui(self)

    def add_notification(self, title: str, body: str, color: str | None = None, **_: Any) -> Note:
        note = Note(title, body, color)
        self.notes.append(note)
        return note

    def send_file_download(self, name: str, content: bytes, **_: Any) -> None:
        self.downloads.append((name, content))

    def open_modals(self) -> list[Modal]:
        return [m for m in self.modals if not m.closed]

    def answer(self, label: str) -> None:
        """Click ``label`` ("... and clear the recording", "Cancel") in the one open modal."""
        (modal,) = self.open_modals()
        for fn in modal.buttons[label]._callbacks:
            fn(types.SimpleNamespace(client=self, client_id=self.client_id, target=modal.buttons[label]))

    def refusals(self) -> list[Note]:
        return [n for n in self.notes if n.title.startswith(("Refused", "Internal error"))]


class Inline:
    """viser's thread pool replaced by a synchronous call: each callback has run when the handler returns."""

    def submit(self, fn: Any, *args: Any) -> Future:
        f: Future = Future()
        f.set_result(fn(*args))
        return f


def run_inline_and_record(app: Any) -> list[Any]:
    """``app``'s GUI callbacks run inline (:class:`Inline`), and the list that every
    ``GuiUpdateMessage`` the server queues for the pages is appended to (what a page would receive)."""
    from viser._messages import GuiUpdateMessage

    app.server.gui._thread_executor = Inline()
    sent: list[Any] = []
    iface = app.server.gui._websock_interface
    real_queue = iface.queue_message

    def record(message: Any) -> None:
        if isinstance(message, GuiUpdateMessage):
            sent.append(message)
        real_queue(message)

    iface.queue_message = record
    return sent
